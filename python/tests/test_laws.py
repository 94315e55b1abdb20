"""Physical laws on shipped arms, planar and spatial: M symmetric positive definite,
G = ∂U/∂q, the Jacobian = ∂x/∂q, Ṁ − 2C skew-symmetric, forward ∘ inverse dynamics = id,
and conservation of energy in an undamped, unforced simulation."""

import numpy as np
import pytest

import armdyn

from conftest import peer

ARMS = ["two_link", "three_link", "double_pendulum", "ur5", "puma560", "scara"]


def random_states(arm, rng, count=8):
    n = arm.dof
    return rng.uniform(-1.5, 1.5, (count, n)), rng.uniform(-2, 2, (count, n))


@pytest.mark.parametrize("name", ARMS)
def test_mass_matrix_is_symmetric_positive_definite(name, rng):
    arm = armdyn.load(name)
    q, _ = random_states(arm, rng)
    for m in arm.mass_matrix(q):
        np.testing.assert_allclose(m, m.T, rtol=1e-12, atol=1e-14)
        assert np.linalg.eigvalsh(m).min() > 0


@pytest.mark.parametrize("name", ARMS)
def test_gravity_and_jacobian_are_derivatives(name, rng):
    arm = armdyn.load(name)
    q, _ = random_states(arm, rng, 4)
    h = 1e-6
    for x in q:
        eye = np.eye(arm.dof) * h
        du = [(arm.potential_energy(x + e) - arm.potential_energy(x - e)) / (2 * h) for e in eye]
        np.testing.assert_allclose(arm.gravity(x), du, rtol=1e-6, atol=1e-6)
        dx = np.array(
            [(arm.hand_position(x + e) - arm.hand_position(x - e)) / (2 * h) for e in eye]
        ).T
        np.testing.assert_allclose(arm.jacobian(x), dx, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("name", ARMS)
def test_coriolis_matrix_makes_mdot_minus_2c_skew(name, rng):
    arm = armdyn.load(name)
    q, qd = random_states(arm, rng, 4)
    h = 1e-6
    for x, v in zip(q, qd):
        mdot = (arm.mass_matrix(x + h * v) - arm.mass_matrix(x - h * v)) / (2 * h)
        c = arm.coriolis_matrix(x, v)
        np.testing.assert_allclose(c @ v, arm.coriolis(x, v), rtol=1e-10, atol=1e-10)
        s = mdot - 2 * c
        np.testing.assert_allclose(s, -s.T, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("name", ARMS)
def test_forward_dynamics_inverts_inverse_dynamics(name, rng):
    arm = armdyn.load(name)
    q, qd = random_states(arm, rng)
    qdd = rng.uniform(-4, 4, q.shape)
    tau = arm.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_an_undamped_simulation_conserves_energy(name):
    arm = armdyn.load(name)
    n = arm.dof
    q0 = np.full(n, 0.4)
    q0[0] = np.pi - 0.1
    qd0 = np.linspace(0.5, -0.5, n)
    run = arm.simulate(q0, 1.0, qd0=qd0, rtol=1e-10, atol=1e-10, dt=0.05)
    assert run["t"].shape == (21,)
    assert run["q"].shape == run["qd"].shape == run["qdd"].shape == (21, n)
    assert run["hand"].shape == (21, arm.dim)
    np.testing.assert_allclose(run["q"][0], q0)
    np.testing.assert_allclose(run["qd"][0], qd0)
    # The damping of the shipped UR5 is zero, as in the two-link arm.
    np.testing.assert_array_equal(arm.damping(np.ones(n)), np.zeros(n))
    e0 = run["total"][0]
    assert np.abs(run["total"] - e0).max() < 1e-6 * max(1.0, abs(e0))
    np.testing.assert_allclose(run["kinetic"] + run["potential"], run["total"], rtol=1e-12)
    # Its accelerations are the forward dynamics of its states.
    np.testing.assert_allclose(
        run["qdd"], arm.forward_dynamics(run["q"], run["qd"], run["tau"]), rtol=1e-9, atol=1e-9
    )
    # and it moved.
    assert np.abs(run["q"][-1] - q0).max() > 0.1


def test_the_lectures_release_from_upright_matches_the_rk4_integrator():
    arm = armdyn.load("two_link")
    q0 = np.radians([180.0, 1.0])
    adaptive = arm.simulate(q0, 1.0, rtol=1e-11, atol=1e-11)
    fixed = arm.simulate(q0, 1.0, method="rk4", step=1e-4)
    np.testing.assert_allclose(adaptive["q"], fixed["q"], rtol=1e-7, atol=1e-7)


def test_the_double_pendulum_in_absolute_angles_conserves_energy():
    arm = armdyn.load("double_pendulum")
    run = arm.simulate([2.0, -0.5], 2.0, qd0=[0.3, 1.0], rtol=1e-11, atol=1e-11, dt=0.1)
    e0 = run["total"][0]
    assert np.abs(run["total"] - e0).max() < 1e-7 * abs(e0)
    # Point masses at the ends of unit links: the hand is Σ (sin θᵢ, −cos θᵢ).
    theta = run["q"]
    hand = np.stack([np.sin(theta).sum(axis=1), -np.cos(theta).sum(axis=1)], axis=1)
    np.testing.assert_allclose(run["hand"], hand, atol=1e-12)


def test_torques_that_hold_gravity_keep_the_arm_at_rest():
    arm = armdyn.load("two_link")
    q0 = np.array([0.7, -0.4])
    hold = arm.gravity(q0)
    constant = arm.simulate(q0, 1.0, torque=hold, dt=0.1)
    np.testing.assert_allclose(constant["q"], np.tile(q0, (11, 1)), atol=1e-12)
    np.testing.assert_allclose(constant["tau"], np.tile(hold, (11, 1)), atol=0)
    # τ = G(q) as a function of the state: every posture is an equilibrium.
    feedback = arm.simulate(q0, 1.0, torque=lambda t, q, qd: arm.gravity(q), dt=0.1)
    np.testing.assert_allclose(feedback["q"], np.tile(q0, (11, 1)), atol=1e-12)


def reference(t):
    """A smooth joint motion of the two-link arm and its rates and accelerations."""
    w = np.array([2.0, 3.0])
    t = np.asarray(t, dtype=float)[..., None]
    return (
        np.array([0.3, 0.8]) + 0.5 * np.sin(w * t),
        0.5 * w * np.cos(w * t),
        -0.5 * w**2 * np.sin(w * t),
    )


@pytest.mark.parametrize("name", ["two_link", "double_pendulum"])
def test_replayed_inverse_dynamics_reproduces_the_motion(name):
    arm = armdyn.load(name)
    q, qd, qdd = reference(0.0)
    # The torques as a function of time: the motion up to the integrator's error.
    def feedforward(t, _q, _qd):
        return arm.inverse_dynamics(*reference(t))

    run = arm.simulate(q, 1.0, qd0=qd, torque=feedforward, rtol=1e-11, atol=1e-11, dt=0.1)
    np.testing.assert_allclose(run["q"], reference(run["t"])[0], atol=1e-8)
    np.testing.assert_allclose(run["tau"], arm.inverse_dynamics(*reference(run["t"])), atol=1e-12)
    # The same torques as a table every millisecond, linearly interpolated: the motion up to
    # the interpolation error (h² τ''/8 ≈ 1e-6 N·m).
    times = np.linspace(0.0, 1.0, 1001)
    table = arm.inverse_dynamics(*reference(times))
    run = arm.simulate(q, 1.0, qd0=qd, torque=table, torque_times=times, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(run["q"], reference(run["t"])[0], atol=1e-5)
    # Rows every dt by default.
    every = arm.simulate(q, 1.0, qd0=qd, torque=table, dt=0.001, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(every["q"][::100], run["q"][::10], atol=1e-9)


def test_the_work_of_the_torques_is_the_change_of_energy():
    arm = armdyn.load("three_link")
    n = arm.dof
    run = arm.simulate(
        np.zeros(n), 2.0, torque=lambda t, q, qd: np.sin(t * np.arange(1, n + 1)), dt=0.001,
        rtol=1e-11, atol=1e-11,
    )
    # Power τ·q̇ minus the damping's dissipation, integrated (Simpson on 2001 rows).
    power = (run["tau"] * run["qd"]).sum(axis=1) - (arm.damping(run["qd"]) * run["qd"]).sum(axis=1)
    work = peer("scipy.integrate").simpson(power, x=run["t"])
    assert abs(work - (run["total"][-1] - run["total"][0])) < 1e-8 * max(1.0, abs(work))
    assert np.abs(run["q"][-1]).max() > 0.1


def test_bad_torques_are_refused_or_raised_again():
    arm = armdyn.load("two_link")
    with pytest.raises(ValueError, match=r"^torque: shape \(3,\); expected \(2,\) for constant"):
        arm.simulate([0.1, 0.2], 1.0, torque=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"^torque_times: shape \(2,\); expected \(3,\)"):
        arm.simulate([0.1, 0.2], 1.0, torque=np.zeros((3, 2)), torque_times=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"^torque: row 1: t = 0\S* is not finite and larger"):
        arm.simulate([0.1, 0.2], 1.0, torque=np.zeros((2, 2)), torque_times=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"^torque_times: given without a torque table"):
        arm.simulate([0.1, 0.2], 1.0, torque_times=[0.0])
    with pytest.raises(ValueError, match=r"^torque: row 0: tau2 = \S+ is not finite"):
        arm.simulate([0.1, 0.2], 1.0, torque=[[0.0, np.nan]])
    with pytest.raises(ValueError, match=r"^torque\(t, q, qd\) at t = 0 returned shape \(3,\)"):
        arm.simulate([0.1, 0.2], 1.0, torque=lambda t, q, qd: np.zeros(3))
    with pytest.raises(ValueError, match=r"returned NaN at \[1\]; expected finite"):
        arm.simulate([0.1, 0.2], 1.0, torque=lambda t, q, qd: [0.0, float("nan")])

    def failing(t, q, qd):
        if t > 0.5:
            raise ZeroDivisionError("from the torque function")
        return np.zeros(2)

    with pytest.raises(ZeroDivisionError, match="from the torque function"):
        arm.simulate([0.1, 0.2], 1.0, torque=failing)
