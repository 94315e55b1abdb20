"""Planar chains against SymPy's own Euler–Lagrange derivation."""

import numpy as np
import pytest

import armdyn

from conftest import peer

# A 3-link relative chain with damping, and a double pendulum with absolute angles.
LINKS = [
    # mass, length, com, inertia, damping
    (1.9, 0.41, 0.17, 0.031, 0.2),
    (1.3, 0.33, 0.15, 0.012, 0.1),
    (0.6, 0.21, 0.08, 0.004, 0.05),
]
GRAVITY = 9.7


def toml(links, angles, damping=None):
    text = f'name = "chain"\ngravity = {GRAVITY}\nangles = "{angles}"\n'
    if damping is not None:
        text += f'damping = "{damping}"\n'
    for m, l, r, i, b in links:
        text += (
            f"[[links]]\nmass = {m}\nlength = {l}\ncom = {r}\ninertia = {i}\ndamping = {b}\n"
        )
    return text


def lagrange(links, absolute, damp_absolute=None, derivatives=False):
    """M, C, G, D of a planar chain by SymPy: positions of the centres of mass, T and U,
    then M = ∂²T/∂q̇², C = (∂(∂T/∂q̇)/∂q) q̇ − ∂T/∂q, G = ∂U/∂q; D = ∂R/∂q̇ with
    R = ½ Σ bⱼ ρ̇ⱼ², ρ̇ the links' absolute rates φ̇ⱼ or their relative rates φ̇ⱼ − φ̇ⱼ₋₁
    (default: the rates of the model's own coordinates)."""
    sp = peer("sympy")
    n = len(links)
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}"))
    qd = sp.Matrix(sp.symbols(f"qd1:{n + 1}"))
    phi = [q[i] if absolute else sum(q[: i + 1]) for i in range(n)]
    x, y = 0, 0
    kinetic, potential = 0, 0
    for i, (m, l, r, inertia, _) in enumerate(links):
        cx, cy = x + r * sp.sin(phi[i]), y - r * sp.cos(phi[i])
        vx = sp.Matrix([cx]).jacobian(q) * qd
        vy = sp.Matrix([cy]).jacobian(q) * qd
        w = sp.Matrix([phi[i]]).jacobian(q) * qd
        kinetic += sp.Rational(1, 2) * (m * (vx[0] ** 2 + vy[0] ** 2) + inertia * w[0] ** 2)
        potential += m * GRAVITY * cy
        x, y = x + l * sp.sin(phi[i]), y - l * sp.cos(phi[i])
    dt_dqd = sp.Matrix([kinetic]).jacobian(qd).T
    mass = dt_dqd.jacobian(qd)
    cor = dt_dqd.jacobian(q) * qd - sp.Matrix([kinetic]).jacobian(q).T
    grav = sp.Matrix([potential]).jacobian(q).T
    if damp_absolute is None:
        damp_absolute = absolute
    phid = [(sp.Matrix([p]).jacobian(q) * qd)[0] for p in phi]
    rates = phid if damp_absolute else [phid[0]] + [phid[j] - phid[j - 1] for j in range(1, n)]
    dissipation = sum(sp.Rational(1, 2) * links[j][4] * rates[j] ** 2 for j in range(n))
    damp = sp.Matrix([dissipation]).jacobian(qd).T
    # The partial derivatives of τ = M q̈ + C + G + D, with q̈ symbols.
    qdd = sp.Matrix(sp.symbols(f"qdd1:{n + 1}"))
    tau = mass * qdd + cor + grav + damp
    args = (list(q), list(qd), list(qdd))
    outputs = dict(mass=mass, cor=cor, grav=grav, damp=damp)
    if derivatives:
        outputs.update(dq=tau.jacobian(q), dqd=tau.jacobian(qd))
    f = {k: sp.lambdify(args, v, "numpy", cse=True) for k, v in outputs.items()}
    return {k: (lambda g: lambda a, b, c=np.zeros(n): np.array(g(a, b, c), dtype=float))(v)
            for k, v in f.items()}


@pytest.mark.parametrize(
    "links, angles, damping",
    [
        (LINKS, "relative", None),
        (LINKS[:2], "absolute", None),
        (LINKS, "absolute", None),
        (LINKS[:2], "relative", "absolute"),
        (LINKS[:2], "absolute", "relative"),
    ],
    ids=[
        "three_link_relative",
        "double_pendulum_absolute",
        "three_link_absolute",
        "relative_angles_absolute_damping",
        "absolute_angles_relative_damping",
    ],
)
def test_m_c_g_d_equal_sympys_lagrangian(links, angles, damping, rng):
    arm = armdyn.load_str(toml(links, angles, damping), "chain.toml")
    ref = lagrange(
        links,
        absolute=angles == "absolute",
        damp_absolute=None if damping is None else damping == "absolute",
        # SymPy's ∂τ/∂q of the 3-link chains takes seconds: the 2-link ones.
        derivatives=len(links) == 2,
    )
    n = len(links)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-3, 3, (3, n))
        m = ref["mass"](q, qd)
        c = ref["cor"](q, qd).ravel()
        g = ref["grav"](q, qd).ravel()
        d = ref["damp"](q, qd).ravel()
        np.testing.assert_allclose(arm.mass_matrix(q), m, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(arm.coriolis(q, qd), c, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(arm.gravity(q), g, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(arm.damping(qd), d, rtol=1e-12, atol=1e-14)
        tau = m @ qdd + c + g + d
        np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), tau, rtol=1e-10, atol=1e-11)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
        if "dq" in ref:
            # ∂τ/∂q and ∂τ/∂q̇ against SymPy's derivatives of its τ.
            dq, dqd, mass = arm.inverse_dynamics_derivatives(q, qd, qdd)
            np.testing.assert_allclose(dq, ref["dq"](q, qd, qdd), rtol=1e-10, atol=1e-11)
            np.testing.assert_allclose(dqd, ref["dqd"](q, qd, qdd), rtol=1e-10, atol=1e-11)
            np.testing.assert_allclose(mass, m, rtol=1e-11, atol=1e-13)


def zero(e):
    """`e` reduced: expanded in the sines and cosines of the single angles, then simplified
    if that leaves anything (sin² + cos² = 1)."""
    sp = peer("sympy")
    e = sp.expand(sp.expand_trig(e))
    return e if e == 0 else sp.simplify(e)


# Binary-exact numbers, so that the graph's constants are the exact rationals SymPy uses.
NICE = [(2.0, 1.0, 0.5, 0.25, 0.5), (1.0, 0.5, 0.25, 0.125, 0.25)]


@pytest.mark.parametrize("angles", ["relative", "absolute"])
def test_equations_are_sympys_lagrangian_exactly(angles):
    sp = peer("sympy")
    arm = armdyn.load_str(toml(NICE, angles), "nice.toml")
    eqs = arm.equations().numeric()
    assert eqs.M.shape == (2, 2) and eqs.C.shape == eqs.G.shape == eqs.D.shape == (2, 1)
    n = 2
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}"))
    qd = sp.Matrix(sp.symbols(f"qd1:{n + 1}"))
    assert eqs.q == q and eqs.qd == qd
    assert eqs.M.free_symbols <= set(q)
    assert eqs.G.free_symbols <= set(q)
    # SymPy's own derivation, symbolic.
    phi = [q[i] if angles == "absolute" else sum(q[: i + 1]) for i in range(n)]
    x = y = 0
    kinetic = potential = 0
    for i, (m, l, r, inertia, _) in enumerate([[sp.nsimplify(v) for v in link] for link in NICE]):
        cx, cy = x + r * sp.sin(phi[i]), y - r * sp.cos(phi[i])
        v = sp.Matrix([cx, cy]).jacobian(q) * qd
        w = (sp.Matrix([phi[i]]).jacobian(q) * qd)[0]
        kinetic += (m * (v[0] ** 2 + v[1] ** 2) + inertia * w**2) / 2
        potential += m * sp.nsimplify(GRAVITY) * cy
        x, y = x + l * sp.sin(phi[i]), y - l * sp.cos(phi[i])
    dt_dqd = sp.Matrix([kinetic]).jacobian(qd).T
    mass = dt_dqd.jacobian(qd)
    cor = dt_dqd.jacobian(q) * qd - sp.Matrix([kinetic]).jacobian(q).T
    grav = sp.Matrix([potential]).jacobian(q).T
    exact = lambda e: sp.nsimplify(e, rational=True)  # noqa: E731
    # Damping of the model's own coordinates' rates (the defaults of both conventions).
    damp = sp.Matrix([sp.nsimplify(NICE[j][4]) * qd[j] for j in range(n)])
    for ours, theirs in [(eqs.M, mass), (eqs.C, cor), (eqs.G, grav), (eqs.D, damp)]:
        diff = (ours.applyfunc(exact) - theirs).applyfunc(zero)
        assert diff == sp.zeros(*diff.shape), diff
    # T = ½ q̇ᵀ M q̇ is the kinetic energy.
    assert zero(exact(eqs.T) - kinetic) == 0
    assert "\\begin{aligned}" in eqs.latex() and "M &=" in eqs.latex()
    # The parameters are symbols with their model values.
    values = {str(k): v for k, v in arm.equations().values.items()}
    assert values["m1"] == 2.0 and values["m2"] == 1.0 and values["g"] == GRAVITY
