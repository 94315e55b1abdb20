#!/usr/bin/env python3
"""Time SymPy's LagrangesMethod on the planar n-link arm that armdyn derives.

The arm moves in a vertical plane with gravity along -y. Joint angles are
relative: theta_1 is measured from the negative y-axis and theta_i (i > 1)
from link i-1, so with phi_i = theta_1 + ... + theta_i

    x_1 = r_1 sin(phi_1),            y_1 = -r_1 cos(phi_1)
    x_2 = l_1 sin(phi_1) + r_2 sin(phi_2), ...

Link i is a rigid body of mass m_i, length l_i, centre of mass at r_i from its
proximal joint and inertia I_i about its centre of mass (axis z). Every
parameter (m_i, l_i, r_i, I_i, g) is a SymPy symbol.

Timed: building the kinematics (frames, points, velocities, bodies), forming
the Lagrangian, LagrangesMethod(L, q).form_lagranges_equations() and
extracting mass_matrix and forcing. Not timed: importing SymPy and creating the
symbols. Nothing is simplified, so LagrangesMethod's result is unsimplified.

Usage:
    python3 bench/sympy_lagrange.py --n 4      # prints {"n": 4, "seconds": ...}
    python3 bench/sympy_lagrange.py --check    # n = 2 against the closed form
"""

import argparse
import json
import random
import sys
import time

try:
    import sympy as sp
    from sympy.physics.mechanics import (
        LagrangesMethod,
        Lagrangian,
        Point,
        ReferenceFrame,
        RigidBody,
        dynamicsymbols,
        inertia,
    )
except ImportError as exc:  # reported to the caller, who decides what to do
    print(
        f"sympy is not available ({exc}); install it with: python3 -m pip install sympy",
        file=sys.stderr,
    )
    sys.exit(3)


def make_symbols(n):
    """Joint angles q_i(t) and the parameters m_i, l_i, r_i, I_i, g."""
    q = dynamicsymbols(f"theta1:{n + 1}")
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    l = sp.symbols(f"l1:{n + 1}", positive=True)
    r = sp.symbols(f"r1:{n + 1}", positive=True)
    I = sp.symbols(f"I1:{n + 1}", positive=True)
    g = sp.symbols("g", positive=True)
    return q, m, l, r, I, g


def lagrange(q, m, l, r, I, g):
    """Forms L = T - U and Lagrange's equations; returns (mass matrix, forcing)."""
    n = len(q)
    qd = [qi.diff() for qi in q]
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    frame, joint = N, O
    bodies = []
    for i in range(n):
        # A_i is rotated by phi_i about z from N, so -A_i.y = sin(phi_i) N.x - cos(phi_i) N.y
        # points along link i, and theta_i = 0 continues link i-1 straight on.
        A = frame.orientnew(f"A{i + 1}", "Axis", [q[i], frame.z])
        A.set_ang_vel(frame, qd[i] * frame.z)
        G = joint.locatenew(f"G{i + 1}", -r[i] * A.y)
        G.v2pt_theory(joint, N, A)
        body = RigidBody(f"B{i + 1}", G, A, m[i], (inertia(A, 0, 0, I[i]), G))
        body.potential_energy = m[i] * g * G.pos_from(O).dot(N.y)
        bodies.append(body)
        P = joint.locatenew(f"P{i + 1}", -l[i] * A.y)
        P.v2pt_theory(joint, N, A)
        frame, joint = A, P
    L = Lagrangian(N, *bodies)
    lm = LagrangesMethod(L, q, frame=N)
    lm.form_lagranges_equations()
    return lm.mass_matrix, lm.forcing


def run(n):
    q, m, l, r, I, g = make_symbols(n)
    start = time.perf_counter()
    M, F = lagrange(q, m, l, r, I, g)
    seconds = time.perf_counter() - start
    return M, F, seconds


def check():
    """n = 2: M and the forcing at a random state against the textbook closed form."""
    q, m, l, r, I, g = make_symbols(2)
    M, F = lagrange(q, m, l, r, I, g)
    t1, t2 = q
    d1, d2 = [qi.diff() for qi in q]
    m1, m2 = m
    l1, _ = l
    r1, r2 = r
    I1, I2 = I
    c2 = sp.cos(t2)
    s2 = sp.sin(t2)
    M_ref = sp.Matrix(
        [
            [I1 + I2 + m1 * r1**2 + m2 * (l1**2 + r2**2 + 2 * l1 * r2 * c2), I2 + m2 * (r2**2 + l1 * r2 * c2)],
            [I2 + m2 * (r2**2 + l1 * r2 * c2), I2 + m2 * r2**2],
        ]
    )
    # M q'' + C + G = 0, and LagrangesMethod's forcing is -(C + G).
    C_ref = sp.Matrix([-m2 * l1 * r2 * s2 * (2 * d1 * d2 + d2**2), m2 * l1 * r2 * s2 * d1**2])
    G_ref = sp.Matrix(
        [
            g * (m1 * r1 + m2 * l1) * sp.sin(t1) + g * m2 * r2 * sp.sin(t1 + t2),
            g * m2 * r2 * sp.sin(t1 + t2),
        ]
    )
    F_ref = -(C_ref + G_ref)

    rng = random.Random()
    worst = 0.0
    for _ in range(5):
        # derivatives first, so that theta_i(t) inside d/dt theta_i is not replaced by a number
        state = {d1: rng.uniform(-3, 3), d2: rng.uniform(-3, 3)}
        angles = {t1: rng.uniform(-3.1, 3.1), t2: rng.uniform(-3.1, 3.1)}
        params = {s: rng.uniform(0.1, 2.0) for s in (*m, *l, *r, *I, g)}
        for got, want, what in ((M, M_ref, "mass matrix"), (F, F_ref, "forcing")):
            diff = (got - want).subs(state).subs(angles).subs(params).evalf()
            scale = max(1.0, max(abs(float(v)) for v in want.subs(state).subs(angles).subs(params).evalf()))
            err = max(abs(float(v)) for v in diff) / scale
            worst = max(worst, err)
            if err > 1e-9:
                print(f"check FAILED: {what} differs from the closed form by {err:.3e}", file=sys.stderr)
                print(f"  state {angles} {state}, parameters {params}", file=sys.stderr)
                return 1
    print(
        f"check passed: n = 2 mass matrix and forcing equal the closed form at 5 random states "
        f"(largest relative difference {worst:.1e})"
    )
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=2, help="number of links (default 2)")
    parser.add_argument("--check", action="store_true", help="verify n = 2 against the closed form and exit")
    args = parser.parse_args()
    if args.check:
        return check()
    if args.n < 1:
        parser.error("--n must be at least 1")
    _, _, seconds = run(args.n)
    print(json.dumps({"n": args.n, "seconds": seconds, "sympy": sp.__version__, "simplified": False}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
