//! Inverse dynamics of a motion: from a reference, and from recorded samples.

use armdyn_control::{ControlError, differentiate, recorded_torques, reference_torques};
use armdyn_plan::{IkError, PlanError, PointToPoint, Profile, Trajectory};
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::{SVector, Vector2, Vector3};
use armdyn_runtime::reference::{Rnea, TwoLinkClosedForm};
use armdyn_sim::{Method, SimOptions, simulate};
use proptest::prelude::*;

/// The known input: smooth torques about the gravity torques at the start.
fn input(t: f64, _q: &Vector2<f64>, _qd: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(3.0 + 1.5 * (3.0 * t).sin(), 1.0 - 0.8 * (5.0 * t).cos())
}

/// Simulates the input, samples `q` at `times`, and returns the worst `|τ̂ − τ|` over rows.
fn recovery_error(times: Vec<f64>) -> f64 {
    let arm = TwoLinkClosedForm::<f64>::default();
    let t_end = *times.last().unwrap();
    let options =
        SimOptions::new(Method::dopri5(1e-13, 1e-13), t_end, 1.0).with_output_times(times);
    let q0 = Vector2::new(0.3, 0.5);
    let run = simulate(&arm, &input, &q0, &Vector2::zeros(), &options).unwrap();
    let samples: Vec<(f64, Vector2<f64>)> = run.samples.iter().map(|s| (s.t, s.q)).collect();
    let rows = recorded_torques(&arm, &samples).unwrap();
    rows.iter()
        .map(|r| (r.tau - input(r.t, &r.q, &r.qd)).norm())
        .fold(0.0, f64::max)
}

#[test]
fn recorded_motion_gives_back_the_torque_with_second_order_error() {
    let mut errors = Vec::new();
    for h in [0.02f64, 0.01, 0.005] {
        let n = (1.0 / h).round() as usize;
        errors.push(recovery_error((0..=n).map(|k| k as f64 * h).collect()));
    }
    eprintln!("uniform grid, h = 20, 10, 5 ms: max |τ̂ − τ| = {errors:.3?} N·m");
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (3.3..4.7).contains(&ratio),
            "halving h divided the error by {ratio}"
        );
    }
    assert!(errors[0] < 0.2 && errors[2] < 0.015, "{errors:?}");
}

#[test]
fn non_uniform_sampling_is_second_order_too() {
    // Spacing alternating between 0.6 h and 1.4 h: the error still falls four-fold per halving.
    let mut errors = Vec::new();
    for h in [0.02f64, 0.01, 0.005] {
        let mut times = vec![0.0f64];
        let mut k = 0;
        while *times.last().unwrap() < 1.0 - 1e-12 {
            let step = if k % 2 == 0 { 0.6 * h } else { 1.4 * h };
            times.push((times.last().unwrap() + step).min(1.0));
            k += 1;
        }
        errors.push(recovery_error(times));
    }
    eprintln!("alternating 0.6 h / 1.4 h, h = 20, 10, 5 ms: max |τ̂ − τ| = {errors:.3?} N·m");
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (3.0..5.0).contains(&ratio),
            "halving h divided the error by {ratio}"
        );
    }
}

#[test]
fn reference_torques_are_inverse_dynamics_of_the_exact_derivatives() {
    let arm = Rnea::new(
        [1.0, 0.8, 0.5],
        [0.3, 0.25, 0.2],
        [0.15, 0.12, 0.1],
        [0.01; 3],
        [0.1; 3],
        9.81,
    );
    let plan = PointToPoint::new(
        Profile::Quintic,
        Vector3::new(0.0, 0.2, -0.1),
        Vector3::new(1.0, -0.5, 0.8),
        2.0,
    )
    .unwrap();
    let times: Vec<f64> = (0..=40).map(|k| k as f64 * 0.05).collect();
    let rows = reference_torques(&arm, &plan, &times).unwrap();
    for r in &rows {
        let s = plan.sample(r.t);
        assert_eq!(r.q, s.position);
        assert_eq!(r.qdd, s.acceleration);
        // Forward dynamics of the torques gives back the planned acceleration.
        assert!((arm.forward_dynamics(&r.q, &r.qd, &r.tau) - s.acceleration).norm() < 1e-10);
    }
    // At rest at the end: the torques hold the arm against gravity alone.
    let last = rows.last().unwrap();
    assert!((last.tau - arm.gravity(&plan.end())).norm() < 1e-12);
    // The numerical route agrees with the exact one to O(h²).
    let samples: Vec<(f64, Vector3<f64>)> = rows.iter().map(|r| (r.t, r.q)).collect();
    let numerical = recorded_torques(&arm, &samples).unwrap();
    let worst = rows
        .iter()
        .zip(&numerical)
        .map(|(a, b)| (a.tau - b.tau).norm())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "{worst}");
    let e = reference_torques(&arm, &plan, &[0.0, f64::NAN]).unwrap_err();
    assert_eq!(e.to_string(), "row 1: t = NaN is not finite");
}

/// A hand reference that inverse kinematics cannot follow after `t = 0.5 s`.
struct LeavesTheWorkspace(PointToPoint<2>);

impl Trajectory<2> for LeavesTheWorkspace {
    fn duration(&self) -> f64 {
        self.0.duration()
    }
    fn sample(&self, t: f64) -> armdyn_plan::Sample<2> {
        self.0.sample(t)
    }
    fn try_sample(&self, t: f64) -> Result<armdyn_plan::Sample<2>, PlanError> {
        if t > 0.5 {
            let source = IkError::OutOfReach {
                x: 1.0,
                y: 0.0,
                distance: 0.2,
                max_reach: 0.8,
            };
            Err(PlanError::Ik { time: t, source })
        } else {
            Ok(self.0.sample(t))
        }
    }
}

#[test]
fn reference_torques_stop_where_the_reference_cannot_be_followed() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let plan = LeavesTheWorkspace(
        PointToPoint::new(Profile::Cubic, Vector2::zeros(), Vector2::repeat(1.0), 1.0).unwrap(),
    );
    assert_eq!(
        reference_torques(&arm, &plan, &[0.0, 0.25, 0.5])
            .unwrap()
            .len(),
        3
    );
    let e = reference_torques(&arm, &plan, &[0.0, 0.5, 0.75]).unwrap_err();
    assert!(
        matches!(&e, ControlError::Reference(PlanError::Ik { time, .. }) if *time == 0.75),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("the reference cannot be followed: "),
        "{e}"
    );
}

#[test]
fn sample_errors_name_the_row() {
    let q = Vector2::new(0.1, 0.2);
    let e = differentiate(&[(0.0, q), (0.1, q), (0.2, q)]).unwrap_err();
    assert_eq!(e, ControlError::TooFewSamples { got: 3, need: 4 });
    let e = differentiate(&[(0.0, q), (0.1, q), (0.1, q), (0.3, q)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "row 2: t = 0.1 s is not after the previous row's t = 0.1 s"
    );
    let e = differentiate(&[
        (0.0, q),
        (0.1, q),
        (0.2, Vector2::new(0.0, f64::INFINITY)),
        (0.3, q),
    ])
    .unwrap_err();
    assert_eq!(e.to_string(), "row 2: q2 = inf is not finite");
    let e = differentiate(&[(0.0, q), (f64::NAN, q), (0.2, q), (0.3, q)]).unwrap_err();
    assert!(matches!(e, ControlError::NonFinite { row: 1, .. }));
}

proptest! {
    /// q̇ is exact for quadratics and q̈ for cubics, on any strictly increasing grid, ends
    /// included.
    #[test]
    fn derivatives_are_exact_for_low_degree_polynomials(
        gaps in proptest::collection::vec(0.05f64..1.0, 3..12),
        c in proptest::array::uniform4(-2.0f64..2.0),
    ) {
        let mut t = 0.0;
        let mut times = vec![0.0];
        for g in &gaps { t += g; times.push(t); }
        let quad = |t: f64| c[0] + c[1] * t + c[2] * t * t;
        let cubic = |t: f64| quad(t) + c[3] * t * t * t;
        let samples: Vec<(f64, SVector<f64, 2>)> =
            times.iter().map(|&t| (t, Vector2::new(quad(t), cubic(t)))).collect();
        for d in differentiate(&samples).unwrap() {
            let t = d.t;
            prop_assert!((d.qd[0] - (c[1] + 2.0 * c[2] * t)).abs() < 1e-9);
            prop_assert!((d.qdd[0] - 2.0 * c[2]).abs() < 1e-7);
            prop_assert!((d.qdd[1] - (2.0 * c[2] + 6.0 * c[3] * t)).abs() < 1e-7);
        }
    }
}
