"""Planned, tracked and optimal motions (`Arm.plan`, `Arm.track`, `Arm.optimize`, the CLI's
`plan`, `track`, `optimize`) against closed forms and physical laws: the minimum-jerk profile
and its peak speed 1.875 D/T, replayed torques reproduce the planned motion, work equals the
change in energy, the computed-torque error obeys ë + Kd ė + Kp e = 0, a PD controller's
equilibrium Kp e = G(q), and an optimum costs no more than the minimum-jerk motion with the
same ends."""

import numpy as np
import pytest

import armdyn

from conftest import peer


def min_jerk(q0, q1, T, t):
    """The quintic rest-to-rest profile s = 10τ³ − 15τ⁴ + 6τ⁵ and its derivatives."""
    tau = np.clip(np.asarray(t) / T, 0.0, 1.0)[:, None]
    d = np.asarray(q1) - np.asarray(q0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
    return q0 + d * s, d * ds, d * dds


@pytest.fixture(scope="module")
def two_link():
    return armdyn.load("two_link")


@pytest.fixture(scope="module")
def ur5():
    return armdyn.load("ur5")


def test_joint_plan_is_the_minimum_jerk_profile(two_link):
    q0, q1, T = np.array([0.2, 0.4]), np.array([1.1, -0.5]), 1.5
    run = two_link.plan(q0, q1, duration=T, dt=0.01)
    t = run["t"]
    assert t[0] == 0 and abs(t[-1] - T) < 1e-12 and len(t) == 151
    q, qd, qdd = min_jerk(q0, q1, T, t)
    np.testing.assert_allclose(run["q"], q, atol=1e-12)
    np.testing.assert_allclose(run["qd"], qd, atol=1e-12)
    np.testing.assert_allclose(run["qdd"], qdd, atol=1e-10)
    # The bell: peak speed 1.875 D/T at T/2.
    np.testing.assert_allclose(run["qd"][75], 1.875 * (q1 - q0) / T, rtol=1e-12)
    assert run["report"]["duration"] == pytest.approx(T)


def test_cubic_profile_peaks_at_one_and_a_half_d_over_t(two_link):
    run = two_link.plan([0, 0], [1, 2], duration=2.0, profile="cubic", dt=0.01)
    np.testing.assert_allclose(run["qd"][100], 1.5 * np.array([1, 2]) / 2.0, rtol=1e-12)
    # s = 3τ² − 2τ³: at rest at both ends, but with end accelerations ±6 D/T².
    np.testing.assert_allclose(run["qdd"][0], 6 * np.array([1, 2]) / 4.0, rtol=1e-12)


def test_planned_torques_replayed_reproduce_the_motion(two_link):
    q0, q1 = np.array([0.3, 0.2]), np.array([-0.4, 1.2])
    plan = two_link.plan(q0, q1, duration=1.0, dt=0.001)
    run = two_link.simulate(q0, 1.0, torque=plan["tau"], torque_times=plan["t"], dt=0.01,
                            rtol=1e-11, atol=1e-11)
    # Linear interpolation of torques sampled every ms: O(dt²) torque error.
    np.testing.assert_allclose(run["q"], plan["q"][::10], atol=2e-6)


def test_planned_work_equals_the_change_in_energy(two_link):
    integrate = peer("scipy.integrate")
    plan = two_link.plan([0.0, 0.5], [1.2, 0.1], duration=0.8, dt=0.0005)
    power = np.sum(plan["tau"] * plan["qd"], axis=1)
    work = integrate.simpson(power, x=plan["t"])
    assert work == pytest.approx(plan["total"][-1] - plan["total"][0], abs=1e-9)
    assert abs(work) > 1.0


def test_speed_limit_gives_the_shortest_quintic(two_link):
    q0, q1 = np.array([0.0, 0.0]), np.array([1.0, -2.0])
    run = two_link.plan(q0, q1, max_velocity=3.0, dt=0.001)
    T = 1.875 * 2.0 / 3.0  # the largest joint travel at the peak rate
    assert run["report"]["duration"] == pytest.approx(T, rel=1e-12)
    assert np.abs(run["qd"]).max() == pytest.approx(3.0, rel=1e-4)
    assert np.abs(run["qd"]).max() <= 3.0 * (1 + 1e-12)


def test_t_end_after_the_plan_holds_the_end_at_rest(two_link):
    run = two_link.plan([0, 0], [0.5, 0.5], duration=0.5, t_end=1.0, dt=0.1)
    assert len(run["t"]) == 11
    np.testing.assert_allclose(run["q"][6:], 0.5, atol=1e-15)
    np.testing.assert_allclose(run["qd"][6:], 0.0, atol=1e-15)
    # At rest the torques hold the arm against gravity.
    np.testing.assert_allclose(run["tau"][-1], two_link.gravity([0.5, 0.5]), rtol=1e-12)


def test_via_points_are_passed_at_their_times(two_link):
    via = np.array([[0.5, 0.5], [1.0, -0.2]])
    run = two_link.plan([0, 0], [0.2, 0.3], via=via, via_times=[0.4, 1.2], duration=2.0,
                        dt=0.01)
    np.testing.assert_allclose(run["q"][40], via[0], atol=1e-12)
    np.testing.assert_allclose(run["q"][120], via[1], atol=1e-12)
    np.testing.assert_allclose(run["qd"][[0, -1]], 0.0, atol=1e-12)
    # Without times they are spread evenly: T/3, 2T/3.
    even = two_link.plan([0, 0], [0.2, 0.3], via=via, duration=1.5, dt=0.01)
    np.testing.assert_allclose(even["q"][[50, 100]], via, atol=1e-12)


def straight_line_distance(hand, a, b):
    u = (b - a) / np.linalg.norm(b - a)
    rel = hand - a
    return np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)


def test_hand_plan_is_straight_with_the_bell_profile(two_link):
    a, b, T = np.array([0.3, -0.5]), np.array([-0.2, -0.4]), 0.8
    run = two_link.plan(hand_from=a, hand_to=b, duration=T, dt=0.01)
    np.testing.assert_allclose(run["hand"], min_jerk(a, b, T, run["t"])[0], atol=1e-9)
    # The joints' rates move the hand at J q̇ = ẋ: peak speed 1.875 D/T at T/2.
    speed = np.linalg.norm(np.einsum("kij,kj->ki", two_link.jacobian(run["q"]), run["qd"]),
                           axis=1)
    assert speed[40] == pytest.approx(1.875 * np.linalg.norm(b - a) / T, rel=1e-8)
    assert straight_line_distance(run["hand"], a, b).max() < 1e-9


def test_spatial_hand_plan_stays_on_the_line(ur5):
    a, b = np.array([0.4, 0.1, 0.4]), np.array([0.3, -0.2, 0.5])
    run = ur5.plan(hand_from=a, hand_to=b, duration=1.0, dt=0.02)
    np.testing.assert_allclose(run["hand"][[0, -1]], [a, b], atol=1e-9)
    assert straight_line_distance(run["hand"], a, b).max() < 1e-8
    assert run["q"].shape == (51, 6)


def test_plan_errors_name_the_argument(two_link, ur5):
    cases = [
        (dict(from_q=[0, 0], to_q=[1, 1]), "timing"),
        (dict(from_q=[0, 0], to_q=[1, 1], duration=1, max_velocity=2), "not both"),
        (dict(from_q=[0, 0], to_q=[1, 1], duration=-1), "duration"),
        (dict(from_q=[0, 0], to_q=[0, 0], max_velocity=1), "same point"),
        (dict(from_q=[0, 0, 0], to_q=[1, 1], duration=1), "from_q: shape (3,); expected (2,)"),
        (dict(from_q=[0, np.nan], to_q=[1, 1], duration=1), "from_q[1] is NaN"),
        (dict(from_q=[0, 0], duration=1), "end points"),
        (dict(from_q=[0, 0], to_q=[1, 1], via=[[0.5, 0.5]]), "needs duration"),
        (dict(from_q=[0, 0], to_q=[1, 1], via=[[0.5, 0.5]], duration=1, profile="cubic"),
         "profile"),
        (dict(from_q=[0, 0], to_q=[1, 1], via=[[0.5, 0.5]], via_times=[1.5], duration=1),
         "not before the end"),
        (dict(from_q=[0, 0], to_q=[1, 1], via=[[0.5, 0.5, 1]], duration=1), "via: shape"),
        (dict(from_q=[0, 0], to_q=[1, 1], duration=1, profile="linear"), "profile: `linear`"),
        (dict(from_q=[0, 0], to_q=[1, 1], duration=1, seed=[0, 0]), "seed"),
        (dict(hand_from=[0.3, -0.5], duration=1), "hand_to"),
        (dict(hand_from=[0.3, -0.5], hand_to=[2.0, 0.0], duration=1), "reach"),
        (dict(from_q=[0, 0], to_q=[1, 1], duration=1, dt=0), "dt"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError, match=None) as e:
            two_link.plan(**kwargs)
        assert message in str(e.value), (kwargs, str(e.value))
    with pytest.raises(ValueError, match="joint limits of model `ur5`") as e:
        ur5.plan(np.zeros(6), [0, 0, 7.0, 0, 0, 0], duration=1.0)
    assert "q3 (joint `elbow`)" in str(e.value) or "q3" in str(e.value)


def test_computed_torque_error_obeys_its_closed_form(two_link):
    # ë + Kd ė + Kp e = 0 with Kp = ω², Kd = 2ω, ė(0) = 0: e(t) = e₀ (1 + ωt) e^(−ωt).
    omega, e0 = 10.0, np.array([0.05, -0.03])
    q0 = np.array([0.2, 0.6])
    run = two_link.track(q0, [1.0, 0.1], duration=1.0, controller="computed_torque",
                         kp=omega**2, kd=2 * omega, q0=q0 - e0, dt=0.01, rtol=1e-11,
                         atol=1e-11)
    e = run["q_d"] - run["q"]
    t = run["t"][:, None]
    np.testing.assert_allclose(e, e0 * (1 + omega * t) * np.exp(-omega * t), atol=1e-8)
    np.testing.assert_allclose(run["q_d"], min_jerk(q0, [1.0, 0.1], 1.0, run["t"])[0],
                               atol=1e-12)
    assert run["report"]["max_joint_error"] == pytest.approx(np.abs(e).max(), rel=1e-12)
    hand_error = np.linalg.norm(two_link.hand_position(run["q_d"]) - run["hand"], axis=1)
    assert run["report"]["max_hand_error"] == pytest.approx(hand_error.max(), rel=1e-12)


def test_pd_settles_where_its_torque_balances_gravity(two_link):
    kp, end = 60.0, np.array([0.8, 0.4])
    run = two_link.track([0.0, 0.0], end, duration=0.5, controller="pd", kp=kp, kd=15.0,
                         t_end=8.0, dt=0.05)
    q = run["q"][-1]
    np.testing.assert_allclose(run["qd"][-1], 0.0, atol=1e-6)
    # At rest Kp (q_d − q) = G(q): the sag of a PD controller without gravity compensation.
    np.testing.assert_allclose(kp * (end - q), two_link.gravity(q), atol=1e-5)
    assert np.abs(end - q).max() > 0.05
    held = two_link.track([0.0, 0.0], end, duration=0.5, controller="pd_gravity", kp=kp,
                          kd=15.0, t_end=8.0, dt=0.05)
    np.testing.assert_allclose(held["q"][-1], end, atol=1e-6)


def test_hand_pd_follows_a_hand_plan(two_link):
    a, b = np.array([0.3, -0.5]), np.array([-0.2, -0.4])
    run = two_link.track(hand_from=a, hand_to=b, duration=1.0, controller="hand_pd",
                         kp=[2000, 2000], kd=200, t_end=2.0, dt=0.01)
    np.testing.assert_allclose(run["hand"][-1], b, atol=1e-3)
    assert run["report"]["max_hand_error"] < 0.02
    assert run["q_d"].shape == run["q"].shape == (201, 2)


def test_track_errors(two_link):
    plan = dict(from_q=[0, 0], to_q=[1, 1], duration=1.0)
    with pytest.raises(ValueError, match="controller: `lqr`"):
        two_link.track(**plan, controller="lqr")
    with pytest.raises(ValueError, match=r"kp: shape \(3,\); expected one value or \(2,\)"):
        two_link.track(**plan, kp=[1, 2, 3])
    with pytest.raises(ValueError, match="kp/kd"):
        two_link.track(**plan, kp=-1.0)
    with pytest.raises(ValueError, match=r"q0: shape \(1,\)"):
        two_link.track(**plan, q0=[0.0])
    with pytest.raises(ValueError, match="method"):
        two_link.track(**plan, method="euler")


HORIZONTAL = dict(hand_from=[0.65, 0.0], hand_to=[-0.1, -0.45], duration=0.6, horizontal=True)


@pytest.fixture(scope="module")
def reaches(two_link):
    return {cost: two_link.optimize(cost, **HORIZONTAL)
            for cost in ("min-jerk", "min-torque-change", "min-torque")}


def test_minimum_jerk_reach_is_straight_with_the_bell(reaches):
    run = reaches["min-jerk"]
    a, b = np.array(HORIZONTAL["hand_from"]), np.array(HORIZONTAL["hand_to"])
    assert straight_line_distance(run["hand"], a, b).max() < 1e-9
    np.testing.assert_allclose(run["hand_speed"][60], 1.875 * np.linalg.norm(b - a) / 0.6,
                               rtol=1e-9)
    assert run["report"]["peak_speed_time"] == pytest.approx(0.3)
    assert run["report"]["criterion"] == "minimum jerk"


def test_minimum_torque_change_beats_minimum_jerk_on_its_cost(reaches):
    jerk, change = reaches["min-jerk"], reaches["min-torque-change"]
    a, b = np.array(HORIZONTAL["hand_from"]), np.array(HORIZONTAL["hand_to"])
    # Same ends, at rest.
    np.testing.assert_allclose(change["hand"][[0, -1]], [a, b], atol=1e-9)
    np.testing.assert_allclose(change["qd"][[0, -1]], 0.0, atol=1e-9)
    # The optimum costs less than the feasible minimum-jerk motion (the lecture: 1761
    # against 4753 (N·m)²/s), and its hand path bows out (7.3 % of the distance).
    r = change["report"]
    assert r["cost"] < 0.5 * jerk["report"]["torque-change_cost"]
    assert r["cost"] == pytest.approx(1761, rel=2e-3)
    assert jerk["report"]["torque-change_cost"] == pytest.approx(4753, rel=2e-3)
    assert r["path_deviation"] / r["path_distance"] == pytest.approx(0.073, abs=2e-3)
    assert r["relative_gradient"] < 1e-8
    # The cost from the rows: ½ ∫ Σ (dτ/dt)² dt with τ differentiated numerically.
    integrate = peer("scipy.integrate")
    dtau = np.gradient(change["tau"], change["t"], axis=0, edge_order=2)
    cost = 0.5 * integrate.simpson(np.sum(dtau**2, axis=1), x=change["t"])
    assert cost == pytest.approx(r["cost"], rel=2e-2)


def test_minimum_torque_has_the_least_torque_cost(reaches):
    integrate = peer("scipy.integrate")
    costs = {k: 0.5 * integrate.simpson(np.sum(r["tau"] ** 2, axis=1), x=r["t"])
             for k, r in reaches.items()}
    assert costs["min-torque"] < costs["min-torque-change"] < costs["min-jerk"]
    assert costs["min-torque"] == pytest.approx(reaches["min-torque"]["report"]["cost"],
                                                rel=2e-2)
    # Horizontal: gravity does no work, the potential energy stays 0.
    np.testing.assert_allclose(reaches["min-torque"]["potential"], 0.0, atol=1e-12)


def test_joint_space_optimum_keeps_its_postures(two_link):
    q0, q1 = np.array([0.3, 1.2]), np.array([1.0, 0.6])
    run = two_link.optimize("min-torque", from_q=q0, to_q=q1, duration=0.5, intervals=40)
    np.testing.assert_allclose(run["q"][[0, -1]], [q0, q1], atol=1e-9)
    np.testing.assert_allclose(run["qd"][[0, -1]], 0.0, atol=1e-9)
    # Its torque cost is below the quintic's with the same ends (the optimizer's start).
    plan = two_link.plan(q0, q1, duration=0.5, dt=0.005)
    integrate = peer("scipy.integrate")
    quintic = 0.5 * integrate.simpson(np.sum(plan["tau"] ** 2, axis=1), x=plan["t"])
    assert run["report"]["cost"] < quintic


def test_optimize_errors(two_link, ur5):
    with pytest.raises(ValueError, match="cost: `fast`"):
        two_link.optimize("fast", **HORIZONTAL)
    with pytest.raises(ValueError, match="hand-jerk"):
        two_link.optimize("min-jerk", from_q=[0, 1], to_q=[1, 1])
    with pytest.raises(ValueError, match="intervals"):
        two_link.optimize(**HORIZONTAL, intervals=4)
    with pytest.raises(ValueError, match="needs its start"):
        two_link.optimize(hand_to=[0.2, -0.5])
    with pytest.raises(ValueError, match="elbow: `up`"):
        two_link.optimize(**HORIZONTAL, elbow="up")
    with pytest.raises(ValueError, match="elbow"):
        ur5.optimize(hand_from=[0.4, 0.1, 0.4], hand_to=[0.3, -0.2, 0.5], elbow="positive")
    with pytest.raises(ValueError, match="out of reach"):
        two_link.optimize(hand_from=[0.65, 0.0], hand_to=[1.5, 0.0])
    with pytest.raises(ValueError, match="torque_bound"):
        two_link.optimize(**HORIZONTAL, torque_bound=[1, 2, 3])
