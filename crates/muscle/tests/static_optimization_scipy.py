"""SciPy's SLSQP on static-optimization problems, for static_optimization_p.rs.

Reads a JSON list of problems {"B": N x K muscle columns, "b": N, "rho", "p"} on stdin; for each
solves  min sum a_i^p + sum |u_j|^p  s.t.  B a + rho u = b,  0 <= a <= 1  (u free), and prints
a JSON list of {"a": [...], "u": [...], "cost": ...}.
"""

import json
import sys

import numpy as np
from scipy.optimize import minimize


def solve(problem):
    B = np.array(problem["B"], dtype=float)
    b = np.array(problem["b"], dtype=float)
    rho, p = float(problem["rho"]), float(problem["p"])
    n, k = B.shape

    def split(z):
        return z[:k], z[k:]

    def cost(z):
        return float(np.sum(np.abs(z) ** p))

    def grad(z):
        return p * np.sign(z) * np.abs(z) ** (p - 1.0)

    cons = {
        "type": "eq",
        "fun": lambda z: B @ split(z)[0] + rho * split(z)[1] - b,
        "jac": lambda z: np.hstack([B, rho * np.eye(n)]),
    }
    bounds = [(0.0, 1.0)] * k + [(None, None)] * n
    best = None
    for start in (np.full(k + n, 0.1), np.concatenate([np.full(k, 0.5), b / rho])):
        r = minimize(cost, start, jac=grad, bounds=bounds, constraints=[cons],
                     method="SLSQP", options={"ftol": 1e-15, "maxiter": 1000})
        if best is None or (r.fun < best.fun and np.max(np.abs(cons["fun"](r.x))) < 1e-8):
            best = r
    a, u = split(best.x)
    return {"a": a.tolist(), "u": u.tolist(), "cost": cost(best.x)}


def main():
    problems = json.load(sys.stdin)
    json.dump([solve(p) for p in problems], sys.stdout)


if __name__ == "__main__":
    main()
