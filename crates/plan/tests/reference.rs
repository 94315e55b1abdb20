//! `Path`, `Reference` and `HandOf`: one reference type for joint and hand plans, and the hand
//! motion of a joint reference.

use armdyn_plan::{
    DlsIk, HandOf, HandPlan, Path, PointToPoint, Profile, Reference, Trajectory, ViaPoints,
};
use armdyn_runtime::nalgebra::{Vector2, Vector3};
use armdyn_runtime::reference::{Rnea, TwoLinkClosedForm};

fn two_link() -> TwoLinkClosedForm<f64> {
    TwoLinkClosedForm::default()
}

#[test]
fn a_path_is_the_profile_or_spline_it_holds() {
    let p2p = PointToPoint::new(
        Profile::Quintic,
        Vector2::new(0.1, 0.2),
        Vector2::new(0.9, -0.4),
        1.5,
    )
    .unwrap();
    let via = ViaPoints::new(&[
        (0.0, Vector2::new(0.0, 0.0)),
        (0.4, Vector2::new(0.5, 0.3)),
        (1.0, Vector2::new(1.0, 0.0)),
    ])
    .unwrap();
    let (a, b) = (Path::from(p2p), Path::from(via.clone()));
    assert_eq!(a.duration(), 1.5);
    assert_eq!(b.duration(), 1.0);
    for t in [-0.1, 0.0, 0.3, 0.75, 1.0, 2.0] {
        assert_eq!(a.sample(t), p2p.sample(t));
        assert_eq!(b.sample(t), via.sample(t));
        assert_eq!(b.try_sample(t), Ok(via.sample(t)));
    }
}

/// `HandOf` against the closed-form forward kinematics of the two-link arm and central
/// differences of its own position and velocity.
#[test]
fn hand_of_a_joint_reference_is_its_forward_kinematics_and_derivatives() {
    let arm = two_link();
    let (l1, l2) = (arm.params.l1, arm.params.l2);
    let joints = Path::from(
        PointToPoint::new(
            Profile::Quintic,
            Vector2::new(0.3, 0.4),
            Vector2::new(1.2, 1.6),
            0.8,
        )
        .unwrap(),
    );
    let hand = HandOf::new(arm, &joints);
    assert_eq!(hand.duration(), 0.8);
    let h = 1e-6;
    for k in 1..40 {
        let t = 0.8 * k as f64 / 40.0;
        let q = joints.sample(t).position;
        let s = hand.sample(t);
        // Angles from the downward vertical: H = (l1 sin q1 + l2 sin(q1+q2), −l1 cos q1 − …).
        let x = Vector2::new(
            l1 * q[0].sin() + l2 * (q[0] + q[1]).sin(),
            -l1 * q[0].cos() - l2 * (q[0] + q[1]).cos(),
        );
        assert!((s.position - x).norm() < 1e-14, "t = {t}");
        let (a, c) = (hand.sample(t - h), hand.sample(t + h));
        let v = (c.position - a.position) / (2.0 * h);
        let acc = (c.velocity - a.velocity) / (2.0 * h);
        assert!(
            (v - s.velocity).norm() < 1e-7,
            "t = {t}: {v} vs {}",
            s.velocity
        );
        assert!((acc - s.acceleration).norm() < 1e-6, "t = {t}");
        assert_eq!(hand.try_sample(t), Ok(s));
    }
}

/// A hand-space reference, mapped back to the hand by `HandOf`, is the planned hand path.
#[test]
fn hand_reference_round_trips_through_hand_of() {
    let arm: Rnea<f64, 3> = Rnea::new(
        [1.0; 3],
        [0.3, 0.25, 0.2],
        [0.15, 0.125, 0.1],
        [0.01; 3],
        [0.0; 3],
        9.81,
    );
    let path = Path::from(
        PointToPoint::new(
            Profile::Quintic,
            Vector2::new(0.35, -0.3),
            Vector2::new(0.1, -0.5),
            1.0,
        )
        .unwrap(),
    );
    let plan = HandPlan::new(
        arm,
        DlsIk::new(arm).unwrap(),
        path.clone(),
        Vector3::repeat(0.5),
    )
    .unwrap();
    let reference = Reference::Hand(Box::new(plan));
    assert!(reference.hand_path().is_some());
    assert_eq!(reference.duration(), 1.0);
    let hand = HandOf::new(arm, &reference);
    for k in 0..=50 {
        let t = k as f64 / 50.0;
        let (got, want) = (hand.try_sample(t).unwrap(), path.sample(t));
        assert!((got.position - want.position).norm() < 1e-9, "t = {t}");
        assert!((got.velocity - want.velocity).norm() < 1e-6, "t = {t}");
        assert!(
            (got.acceleration - want.acceleration).norm() < 1e-5,
            "t = {t}"
        );
    }
    let joint = Reference::<Rnea<f64, 3>, 3>::Joint(Path::from(
        PointToPoint::new(Profile::Cubic, Vector3::zeros(), Vector3::repeat(1.0), 2.0).unwrap(),
    ));
    assert!(joint.hand_path().is_none());
    assert_eq!(joint.sample(1.0).position, Vector3::repeat(0.5));
}
