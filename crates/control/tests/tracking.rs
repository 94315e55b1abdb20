//! Tracking errors against closed forms: a shoulder offset `δ` turns the two-link hand about
//! the base, so the hand error is the chord `2 |H| sin(δ/2)`.

use armdyn_control::TrackingErrors;
use armdyn_plan::{PointToPoint, Profile, Trajectory};
use armdyn_runtime::nalgebra::Vector2;
use armdyn_runtime::reference::TwoLinkClosedForm;

#[test]
fn shoulder_offsets_give_the_joint_error_and_the_chord_of_the_hand() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let (l1, l2) = (arm.params.l1, arm.params.l2);
    let plan = PointToPoint::new(
        Profile::Quintic,
        Vector2::new(0.2, 0.4),
        Vector2::new(1.0, 1.8),
        1.0,
    )
    .unwrap();
    let offsets = [
        0.0, 0.01, -0.02, 0.015, -0.05, 0.03, 0.0, 0.04, -0.01, 0.0, 0.02,
    ];
    let motion: Vec<(f64, Vector2<f64>)> = offsets
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let t = k as f64 * 0.1;
            (t, plan.sample(t).position + Vector2::new(*d, 0.0))
        })
        .collect();
    let e = TrackingErrors::of(&arm, &plan, motion.iter().copied());
    // Streamed one row at a time, as a simulation's rows pass, the errors are the same.
    let mut streamed = TrackingErrors::default();
    for (t, q) in &motion {
        streamed.add(&arm, &plan, *t, q);
    }
    assert_eq!(streamed, e);
    assert!((e.joint - 0.05).abs() < 1e-15, "{}", e.joint);
    assert_eq!(e.joint_index, 0);
    assert!((e.joint_time - 0.4).abs() < 1e-15);
    // |H| from the law of cosines on the elbow angle.
    let (hand, at) = offsets
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let q2 = plan.sample(k as f64 * 0.1).position[1];
            let r = (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * q2.cos()).sqrt();
            (2.0 * r * (d.abs() / 2.0).sin(), k as f64 * 0.1)
        })
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert!((e.hand - hand).abs() < 1e-14, "{} vs {hand}", e.hand);
    assert_eq!(e.hand_time, at);
}

#[test]
fn no_samples_no_error_and_a_nan_is_the_largest() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let plan =
        PointToPoint::new(Profile::Cubic, Vector2::zeros(), Vector2::repeat(1.0), 1.0).unwrap();
    let none = TrackingErrors::of(&arm, &plan, std::iter::empty());
    assert_eq!(none, TrackingErrors::default());
    let motion = [
        (0.0, Vector2::new(0.5, 0.0)),
        (0.5, Vector2::new(0.5, f64::NAN)),
        (1.0, Vector2::new(2.0, 1.0)),
    ];
    let e = TrackingErrors::of(&arm, &plan, motion);
    assert!(e.joint.is_nan() && e.hand.is_nan());
    assert_eq!((e.joint_time, e.joint_index, e.hand_time), (0.5, 1, 0.5));
}
