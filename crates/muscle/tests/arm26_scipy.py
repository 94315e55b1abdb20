"""An independent re-creation of MotorNet's arm26 with De Groote (2016) musculotendons, from
the published equations, integrated with SciPy, for tests/arm26_scipy.rs.

Everything is written out here from the sources, in MotorNet's angles (shoulder from +x):
the two-link skeleton of MotorNet's TwoDofArm (inertia about the centres of mass), MotorNet's
polynomial muscle paths with its torque sign (tau = -sum(dl/dtheta * F)), the De Groote et al.
(2016) curves with SymPy's constants, the rigid-tendon force with fibre damping and the
explicit fibre-length elastic tendon, and De Groote's activation dynamics.

Reads {"excitation": [6], "activation0": [6], "theta0": [2], "times": [...], "elastic": bool} on stdin
and prints, for each time, {"theta": [2], "omega": [2], "activation": [6], "fiber": [6]}.
"""
import json
import sys

import numpy as np
from scipy.integrate import solve_ivp

M1, M2, L1, L2, R1, R2, I1, I2 = 1.82, 1.43, 0.309, 0.333, 0.135, 0.165, 0.051, 0.057
FMAX = np.array([838, 1207, 1422, 1549, 414, 603], dtype=float)
LTS = np.array([0.039, 0.066, 0.172, 0.187, 0.204, 0.217])
LOPT = np.array([0.134, 0.140, 0.092, 0.093, 0.137, 0.127])
A0 = np.array([0.151, 0.2322, 0.2859, 0.2355, 0.3329, 0.2989])
A1 = np.array([[-.03, .03, 0, 0, -.03, .03], [0, 0, -.014, .025, -.016, .03]])
A2 = np.array([[0, 0, 0, 0, 0, 0], [0, 0, -4e-3, -2.2e-3, -5.7e-3, -3.2e-3]])
A3 = np.array([np.pi / 2, 0.0])
VMAX = 10.0 * LOPT  # m/s
BETA = 0.1


def tendon(lt):
    return 0.2 * np.exp(33.93669377311689 * (lt - 0.995)) - 0.25


def passive(lm):
    return (np.exp(4.0 * (lm - 1.0) / 0.6) - 1.0) / (np.exp(4.0) - 1.0)


def active(lm):
    b = [(0.814, 1.06, 0.162, 0.0633), (0.433, 0.717, -0.0299, 0.2), (0.1, 1.0, 0.354, 0.0)]
    return sum(h * np.exp(-0.5 * ((lm - c) / (w0 + w1 * lm)) ** 2) for h, c, w0, w1 in b)


def velocity(v):
    return -0.318 * np.arcsinh(-8.149 * v - 0.374) + 0.886


def velocity_inverse(f):
    return (np.sinh((f - 0.886) / -0.318) + 0.374) / -8.149


def activation_rate(a, e):
    f = 0.5 * np.tanh(10.0 * (e - a)) + 0.5
    s = 0.5 + 1.5 * a
    return (f / (0.015 * s) + s * (1.0 - f) / 0.060) * (e - a)


def geometry(theta, omega):
    d = theta[:, None] - A3[:, None]
    length = A0 + np.sum((A1 + A2 * d) * d, axis=0)
    dl = A1 + 2.0 * A2 * d  # dl/dtheta, (joint, muscle)
    return length, omega @ dl, dl


def skeleton(theta, omega, tau):
    c2, s2 = np.cos(theta[1]), np.sin(theta[1])
    m11 = M1 * R1**2 + I1 + M2 * (L1**2 + R2**2 + 2 * L1 * R2 * c2) + I2
    m12 = M2 * (R2**2 + L1 * R2 * c2) + I2
    m22 = M2 * R2**2 + I2
    h = M2 * L1 * R2 * s2
    bias = np.array([-h * (2 * omega[0] + omega[1]) * omega[1], h * omega[0] ** 2])
    return np.linalg.solve(np.array([[m11, m12], [m12, m22]]), tau - bias)


def rhs_rigid(e):
    def f(t, x):
        theta, omega, a = x[0:2], x[2:4], x[4:10]
        length, lengthening, dl = geometry(theta, omega)
        lm = (length - LTS) / LOPT  # no pennation
        v = lengthening / VMAX
        force = FMAX * (a * active(lm) * velocity(v) + passive(lm) + BETA * v)
        return np.concatenate([omega, skeleton(theta, omega, -dl @ force), activation_rate(a, e)])

    return f


def rhs_elastic(e):
    def f(t, x):
        theta, omega, a, lm = x[0:2], x[2:4], x[4:10], x[10:16]
        length, _, dl = geometry(theta, omega)
        ft = tendon((length - LOPT * lm) / LTS)
        v = velocity_inverse((ft - passive(lm)) / (a * active(lm)))
        return np.concatenate([omega, skeleton(theta, omega, -dl @ (FMAX * ft)), activation_rate(a, e), 10.0 * v])

    return f


def bench(req):
    """Median seconds of the NumPy right-hand side per state (over the given states) and of a
    1 s rigid-tendon run with solve_ivp's RK45 at the given tolerance."""
    import time

    e = np.array(req["excitation"])
    f = rhs_rigid(e)
    states = [np.array(x) for x in req["states"]]
    per_state = []
    for _ in range(5):
        t = time.perf_counter()
        for x in states:
            f(0.0, x)
        per_state.append((time.perf_counter() - t) / len(states))
    theta0 = np.array(req["theta0"])
    x0 = np.concatenate([theta0, np.zeros(2), e])
    runs, evaluations = [], 0
    for _ in range(5):
        t = time.perf_counter()
        sol = solve_ivp(f, (0.0, 1.0), x0, method="RK45", rtol=req["rtol"], atol=req["rtol"])
        runs.append(time.perf_counter() - t)
        evaluations = int(sol.nfev)
    return {"rhs_seconds": sorted(per_state)[2], "run_seconds": sorted(runs)[2], "run_evaluations": evaluations, "numpy": np.__version__}


def main():
    req = json.load(sys.stdin)
    if req.get("bench"):
        json.dump(bench(req), sys.stdout)
        return
    e = np.array(req["excitation"])
    theta0 = np.array(req["theta0"])
    length0, _, _ = geometry(theta0, np.zeros(2))
    x0 = np.concatenate([theta0, np.zeros(2), np.array(req["activation0"])])
    if req["elastic"]:
        x0 = np.concatenate([x0, (length0 - LTS) / LOPT])
        f = rhs_elastic(e)
    else:
        f = rhs_rigid(e)
    times = req["times"]
    sol = solve_ivp(f, (0.0, times[-1]), x0, method="DOP853", t_eval=times, rtol=1e-11, atol=1e-11)
    assert sol.success, sol.message
    out = []
    # DOP853 takes 12 evaluations per step.
    steps = int(sol.nfev) // 12
    for x in sol.y.T:
        row = {"theta": list(x[0:2]), "omega": list(x[2:4]), "activation": list(x[4:10]), "steps": steps}
        if req["elastic"]:
            row["fiber"] = list(x[10:16])
        out.append(row)
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
