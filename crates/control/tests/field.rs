//! Hand force fields against physical laws: the field's work computed in hand space from the
//! hand positions alone equals the arm's energy change (power balance, `∫ Fᵀẋ dt = ∫ τ·q̇ dt`
//! with `τ = JᵀF`), a curl field does no work, a spring field conserves the arm's energy plus
//! its own, a constant force's static equilibrium satisfies `G(q) = J(q)ᵀ F`, and the field's
//! torque derivatives equal central differences, for a planar and a spatial arm.

use armdyn_control::{HandField, InField};
use armdyn_runtime::nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
use armdyn_runtime::reference::{
    JointKind, SpatialChain, SpatialJoint, SpatialLink, TwoLinkClosedForm, TwoLinkParams,
};
use armdyn_runtime::{ArmDynamics, HandKinematics, TorqueInput, ZeroTorque};
use armdyn_sim::{Method, SimOptions, simulate};

fn planar(damping: f64, gravity: f64) -> TwoLinkClosedForm<f64> {
    TwoLinkClosedForm::new(TwoLinkParams {
        b1: damping,
        b2: damping,
        g: gravity,
        ..TwoLinkParams::default()
    })
}

fn spatial(damping: f64) -> SpatialChain<f64, 3> {
    let joint = |axis: Vector3<f64>, z: f64| SpatialJoint {
        kind: JointKind::Revolute,
        origin: armdyn_runtime::nalgebra::IsometryMatrix3::translation(0.0, 0.0, z),
        axis,
        damping,
    };
    let link = |mass: f64, com: f64, i: f64| SpatialLink {
        mass,
        com: Vector3::new(0.0, 0.0, -com),
        inertia: Matrix3::from_diagonal(&Vector3::new(i, i, 0.2 * i)),
    };
    SpatialChain::new(
        [
            joint(Vector3::z(), 0.0),
            joint(Vector3::y(), 0.0),
            joint(Vector3::y(), -0.3),
        ],
        [
            link(0.5, 0.02, 0.002),
            link(2.0, 0.13, 0.015),
            link(1.5, 0.15, 0.012),
        ],
        Vector3::new(0.0, 0.0, -9.81),
        armdyn_runtime::nalgebra::IsometryMatrix3::translation(0.0, 0.0, -0.32),
    )
    .unwrap()
}

fn options(t_end: f64, dt: f64) -> SimOptions<'static> {
    SimOptions::new(Method::dopri5(1e-11, 1e-12), t_end, dt)
}

/// The field's work from the sampled hand positions alone: `∫ F(x, ẋ)ᵀ ẋ dt` on an even
/// number of equal output steps by composite Simpson's rule, `ẋ` by five-point central
/// differences of the positions (one-sided five-point formulas at the ends): fourth order in
/// the output step.
fn hand_space_work<const D: usize>(field: &HandField<D>, t: &[f64], x: &[SVector<f64, D>]) -> f64 {
    let n = x.len();
    assert!(
        n >= 5 && (n - 1).is_multiple_of(2),
        "{n} samples: an even number of steps"
    );
    let h = (t[n - 1] - t[0]) / (n - 1) as f64;
    assert!(
        t.windows(2).all(|w| ((w[1] - w[0]) - h).abs() < 1e-9 * h),
        "equal output steps"
    );
    let velocity = |k: usize| {
        // Five-point stencils: forward at the first two samples, backward at the last two.
        let (c, first): ([f64; 5], usize) = match k {
            0 => ([-25.0, 48.0, -36.0, 16.0, -3.0], 0),
            1 => ([-3.0, -10.0, 18.0, -6.0, 1.0], 0),
            _ if k == n - 1 => ([3.0, -16.0, 36.0, -48.0, 25.0], n - 5),
            _ if k == n - 2 => ([-1.0, 6.0, -18.0, 10.0, 3.0], n - 5),
            _ => ([1.0, -8.0, 0.0, 8.0, -1.0], k - 2),
        };
        c.iter()
            .enumerate()
            .fold(SVector::<f64, D>::zeros(), |v, (i, ci)| {
                v + x[first + i] * *ci
            })
            / (12.0 * h)
    };
    let power = |k: usize| {
        let v = velocity(k);
        field.force(&x[k], &v).dot(&v)
    };
    let weight = |k: usize| match k {
        0 => 1.0,
        _ if k == n - 1 => 1.0,
        _ if k % 2 == 1 => 4.0,
        _ => 2.0,
    };
    (0..n).map(|k| weight(k) * power(k)).sum::<f64>() * h / 3.0
}

fn power_balance<A, const N: usize, const D: usize>(
    arm: A,
    field: HandField<D>,
    q0: SVector<f64, N>,
    qd0: SVector<f64, N>,
) -> (f64, f64)
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D> + Copy,
{
    let input = InField::new(arm, ZeroTorque, field);
    let run = simulate(&arm, &input, &q0, &qd0, &options(0.5, 5e-4)).unwrap();
    let s = &run.samples;
    let t: Vec<f64> = s.iter().map(|r| r.t).collect();
    let x: Vec<SVector<f64, D>> = s.iter().map(|r| r.hand).collect();
    let change = s.last().unwrap().total - s[0].total;
    (change, hand_space_work(&field, &t, &x))
}

#[test]
fn the_fields_work_is_the_arms_energy_change() {
    // Undamped arms: the only work done is the field's.
    let (change, work) = power_balance(
        planar(0.0, 9.81),
        HandField::shadmehr_1994(),
        Vector2::new(0.6, 1.1),
        Vector2::new(2.0, -1.5),
    );
    assert!(work.abs() > 0.05, "the field works: {work} J");
    assert!(
        (change - work).abs() < 1e-5 * (1.0 + work.abs()),
        "{change} vs {work}"
    );
    let b3 = SMatrix::<f64, 3, 3>::new(-10.1, -11.2, 0.0, -11.2, 11.1, 0.0, 0.0, 0.0, -3.0);
    let (change, work) = power_balance(
        spatial(0.0),
        HandField::viscous(b3),
        Vector3::new(0.3, 0.8, 1.0),
        Vector3::new(1.0, -1.0, 2.0),
    );
    assert!(work.abs() > 0.05, "the field works: {work} J");
    assert!(
        (change - work).abs() < 1e-5 * (1.0 + work.abs()),
        "{change} vs {work}"
    );
}

#[test]
fn a_curl_field_does_no_work_and_a_spring_stores_its_energy() {
    let arm = planar(0.0, 9.81);
    let (q0, qd0) = (Vector2::new(0.6, 1.1), Vector2::new(2.0, -1.5));
    let curl = HandField::curl(15.0);
    let input = InField::new(arm, ZeroTorque, curl);
    let run = simulate(&arm, &input, &q0, &qd0, &options(1.0, 1e-3)).unwrap();
    let e0 = run.samples[0].total;
    let drift = run
        .samples
        .iter()
        .map(|s| (s.total - e0).abs())
        .fold(0.0, f64::max);
    // The field pushes the hand hard (its torques are not small) but does no work.
    let peak = run
        .samples
        .iter()
        .map(|s| input.field_torque(&s.q, &s.qd).amax())
        .fold(0.0, f64::max);
    assert!(peak > 1.0, "{peak} N·m");
    assert!(drift < 1e-8 * (1.0 + e0.abs()), "drift {drift} J");

    let spring = HandField::spring(
        Matrix2::new(80.0, 10.0, 10.0, 50.0),
        Vector2::new(0.2, -0.3),
    )
    .plus(&HandField::constant(Vector2::new(1.0, -2.0)));
    let input = InField::new(arm, ZeroTorque, spring);
    let run = simulate(&arm, &input, &q0, &qd0, &options(1.0, 1e-3)).unwrap();
    let total = |s: &armdyn_sim::Sample<2>| s.total + spring.potential(&s.hand);
    let e0 = total(&run.samples[0]);
    let swing = run
        .samples
        .iter()
        .map(|s| (s.total - run.samples[0].total).abs())
        .fold(0.0, f64::max);
    let drift = run
        .samples
        .iter()
        .map(|s| (total(s) - e0).abs())
        .fold(0.0, f64::max);
    assert!(
        swing > 0.1,
        "energy moves between arm and spring: {swing} J"
    );
    assert!(drift < 1e-8 * (1.0 + e0.abs()), "drift {drift} J");
}

/// A damped arm under gravity and a constant hand force comes to rest where
/// `G(q) = J(q)ᵀ F`.
#[test]
fn a_constant_force_is_held_where_gravity_balances_jt_f() {
    let arm = planar(1.5, 9.81);
    let force = Vector2::new(6.0, 10.0);
    let input = InField::new(arm, ZeroTorque, HandField::constant(force));
    let run = simulate(
        &arm,
        &input,
        &Vector2::new(0.3, 0.2),
        &Vector2::zeros(),
        &options(40.0, 1.0),
    )
    .unwrap();
    let end = run.samples.last().unwrap();
    assert!(end.qd.amax() < 1e-9, "at rest: {}", end.qd);
    let residual = arm.gravity(&end.q) - arm.hand_jacobian(&end.q).transpose() * force;
    assert!(residual.amax() < 1e-8, "G − Jᵀ F = {residual}");
    assert!(
        (end.q - Vector2::new(0.3, 0.2)).amax() > 0.1,
        "the force moved the arm"
    );

    let arm = spatial(0.8);
    let force = Vector3::new(3.0, -2.0, 12.0);
    let input = InField::new(arm, ZeroTorque, HandField::constant(force));
    let run = simulate(
        &arm,
        &input,
        &Vector3::new(0.2, 0.5, 0.7),
        &Vector3::zeros(),
        &options(60.0, 1.0),
    )
    .unwrap();
    let end = run.samples.last().unwrap();
    assert!(end.qd.amax() < 1e-8, "at rest: {}", end.qd);
    let residual = arm.gravity(&end.q) - arm.hand_jacobian(&end.q).transpose() * force;
    assert!(residual.amax() < 1e-7, "G − Jᵀ F = {residual}");
}

fn check_derivatives<A, const N: usize, const D: usize>(
    arm: A,
    field: HandField<D>,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
) where
    A: HandKinematics<f64, N, D> + Copy,
{
    let input = InField::new(arm, ZeroTorque, field);
    let d = input.torque_derivatives(0.0, &q, &qd).unwrap();
    let h = 1e-6;
    for k in 0..N {
        let e = SVector::<f64, N>::from_fn(|i, _| if i == k { h } else { 0.0 });
        let by_q =
            (input.torque(0.0, &(q + e), &qd) - input.torque(0.0, &(q - e), &qd)) / (2.0 * h);
        let by_qd =
            (input.torque(0.0, &q, &(qd + e)) - input.torque(0.0, &q, &(qd - e))) / (2.0 * h);
        let scale = 1.0 + d.dtau_dq.amax() + d.dtau_dqd.amax();
        assert!(
            (d.dtau_dq.column(k) - by_q).amax() < 1e-7 * scale,
            "∂τ/∂q{k}"
        );
        assert!(
            (d.dtau_dqd.column(k) - by_qd).amax() < 1e-7 * scale,
            "∂τ/∂q̇{k}"
        );
    }
}

#[test]
fn field_torque_derivatives_equal_central_differences() {
    let all = HandField::shadmehr_1994()
        .plus(&HandField::spring(
            Matrix2::new(80.0, 10.0, 10.0, 50.0),
            Vector2::new(0.2, -0.3),
        ))
        .plus(&HandField::constant(Vector2::new(1.0, -2.0)));
    check_derivatives(
        planar(0.0, 9.81),
        all,
        Vector2::new(0.6, 1.1),
        Vector2::new(2.0, -1.5),
    );
    let all3 = HandField::<3>::curl(12.0)
        .plus(&HandField::spring(
            Matrix3::from_diagonal_element(40.0),
            Vector3::new(0.1, 0.0, -0.4),
        ))
        .plus(&HandField::constant(Vector3::new(0.0, 2.0, -3.0)));
    check_derivatives(
        spatial(0.0),
        all3,
        Vector3::new(0.3, 0.8, 1.0),
        Vector3::new(1.0, -1.0, 2.0),
    );
}

/// `FieldArm`: its inverse dynamics (the actuator torques of a motion in the field) replayed
/// open loop in the simulator with the field on reproduce the motion, and its derivatives equal
/// central differences of its inverse dynamics.
#[test]
fn an_arm_in_a_field_plans_the_torques_the_simulator_needs() {
    use armdyn_control::FieldArm;
    use armdyn_plan::{PointToPoint, Profile, Trajectory};
    use armdyn_runtime::ArmDerivatives;
    let arm = planar(0.1, 9.81);
    let field = HandField::shadmehr_1994().plus(&HandField::constant(Vector2::new(2.0, -1.0)));
    let planned = FieldArm::new(arm, field);
    let plan = PointToPoint::new(
        Profile::Quintic,
        Vector2::new(0.3, 0.9),
        Vector2::new(1.0, 0.4),
        0.5,
    )
    .unwrap();
    let actuators = |t: f64, _: &Vector2<f64>, _: &Vector2<f64>| {
        let s = plan.sample(t);
        planned.inverse_dynamics(&s.position, &s.velocity, &s.acceleration)
    };
    let input = InField::new(arm, actuators, field);
    let start = plan.sample(0.0);
    let run = simulate(
        &arm,
        &input,
        &start.position,
        &start.velocity,
        &options(0.5, 0.01),
    )
    .unwrap();
    let worst = run
        .samples
        .iter()
        .map(|s| (s.q - plan.sample(s.t).position).amax())
        .fold(0.0, f64::max);
    assert!(worst < 1e-7, "replay error {worst} rad");
    // Without the field the same torques miss.
    let run = simulate(
        &arm,
        &actuators,
        &start.position,
        &start.velocity,
        &options(0.5, 0.01),
    )
    .unwrap();
    let miss = (run.samples.last().unwrap().q - plan.sample(0.5).position).amax();
    assert!(miss > 1e-2, "{miss} rad");

    let (q, qd, qdd) = (
        Vector2::new(0.6, 1.1),
        Vector2::new(2.0, -1.5),
        Vector2::new(-1.0, 3.0),
    );
    let d = planned.inverse_dynamics_derivatives(&q, &qd, &qdd);
    assert_eq!(d.tau, planned.inverse_dynamics(&q, &qd, &qdd));
    let h = 1e-6;
    for k in 0..2 {
        let e = Vector2::from_fn(|i, _| if i == k { h } else { 0.0 });
        let by_q = (planned.inverse_dynamics(&(q + e), &qd, &qdd)
            - planned.inverse_dynamics(&(q - e), &qd, &qdd))
            / (2.0 * h);
        let by_qd = (planned.inverse_dynamics(&q, &(qd + e), &qdd)
            - planned.inverse_dynamics(&q, &(qd - e), &qdd))
            / (2.0 * h);
        assert!((d.dtau_dq.column(k) - by_q).amax() < 1e-7 * (1.0 + d.dtau_dq.amax()));
        assert!((d.dtau_dqd.column(k) - by_qd).amax() < 1e-7 * (1.0 + d.dtau_dqd.amax()));
    }
}
