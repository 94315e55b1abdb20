"""Reference values of the De Groote (2016) curves, activation and musculotendon from
sympy.physics.biomechanics, for tests/sympy_degroote.rs.

Reads a JSON object of sample points on stdin and prints the same object with the values
SymPy computes (at 30 significant digits) on stdout.
"""
import json
import sys

import sympy as sm
from sympy.physics import biomechanics as bm
from sympy.physics.mechanics import LinearPathway, Point, ReferenceFrame, dynamicsymbols

DIGITS = 30


def num(expr):
    return float(sm.N(expr, DIGITS))


def curves(points):
    out = {}
    table = {
        "tendon": bm.TendonForceLengthDeGroote2016,
        "tendon_inverse": bm.TendonForceLengthInverseDeGroote2016,
        "passive": bm.FiberForceLengthPassiveDeGroote2016,
        "passive_inverse": bm.FiberForceLengthPassiveInverseDeGroote2016,
        "active": bm.FiberForceLengthActiveDeGroote2016,
        "velocity": bm.FiberForceVelocityDeGroote2016,
        "velocity_inverse": bm.FiberForceVelocityInverseDeGroote2016,
    }
    for name, xs in points.items():
        cls = table[name]
        out[name] = [num(cls.with_defaults(sm.Rational(repr(x))).doit()) for x in xs]
    return out


def activation(pairs):
    act = bm.FirstOrderActivationDeGroote2016.with_defaults("m")
    rhs = act.rhs()[0]
    a, e = act.x[0], act.r[0]
    return [num(rhs.subs({a: sm.Rational(repr(x)), e: sm.Rational(repr(y))})) for x, y in pairs]


def musculotendon(cases, formulation):
    frame = ReferenceFrame("N")
    origin, insertion = sm.symbols("O, I", cls=Point)
    q, u = dynamicsymbols("q, u", real=True)
    insertion.set_pos(origin, q * frame.x)
    origin.set_vel(frame, 0)
    insertion.set_vel(frame, u * frame.x)
    out = []
    for case in cases:
        act = bm.FirstOrderActivationDeGroote2016.with_defaults("m")
        p = {k: sm.Rational(repr(v)) for k, v in case["params"].items()}
        mt = bm.MusculotendonDeGroote2016(
            "m",
            LinearPathway(origin, insertion),
            act,
            musculotendon_dynamics=formulation,
            tendon_slack_length=p["tendon_slack_length"],
            peak_isometric_force=p["max_isometric_force"],
            optimal_fiber_length=p["optimal_fiber_length"],
            # SymPy's maximal fibre velocity is in m/s: armdyn's v_max times l_opt.
            maximal_fiber_velocity=p["max_contraction_velocity"] * p["optimal_fiber_length"],
            optimal_pennation_angle=p["optimal_pennation_angle"],
            fiber_damping_coefficient=p["fiber_damping"],
            with_defaults=True,
        )
        subs = {q.diff(): sm.Rational(repr(case["velocity"])), act.x[0]: sm.Rational(repr(case["activation"]))}
        if formulation == bm.MusculotendonFormulation.FIBER_LENGTH_EXPLICIT:
            subs[mt.x[0]] = sm.Rational(repr(case["fiber"]))
        subs[q] = sm.Rational(repr(case["length"]))
        # SymPy's force acts on the path's points: negative in tension.
        force = -mt.force.subs(subs).doit()
        row = {"tendon_force": num(force)}
        if formulation == bm.MusculotendonFormulation.FIBER_LENGTH_EXPLICIT:
            row["fiber_rate"] = num(mt.rhs()[0].subs(subs).doit())
        out.append(row)
    return out


def main():
    points = json.load(sys.stdin)
    result = {
        "curves": curves(points["curves"]),
        "activation": activation(points["activation"]),
        "rigid": musculotendon(points["rigid"], bm.MusculotendonFormulation.RIGID_TENDON),
        "elastic": musculotendon(points["elastic"], bm.MusculotendonFormulation.FIBER_LENGTH_EXPLICIT),
    }
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()
