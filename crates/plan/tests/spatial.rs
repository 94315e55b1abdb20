//! Damped least squares on spatial chains (3-D hand position) within joint limits, hand plans
//! in 3-D, and the joint-limit check of plans.

use armdyn_plan::{
    DlsIk, DlsOptions, HandPlan, IkError, InverseKinematics, JointLimits, PlanError, PointToPoint,
    Profile, Trajectory, ViaPoints,
};
use armdyn_runtime::HandKinematics;
use armdyn_runtime::nalgebra::{
    IsometryMatrix3, Matrix3, SVector, Translation3, UnitQuaternion, Vector3,
};
use armdyn_runtime::reference::spatial::{JointKind, SpatialChain, SpatialJoint, SpatialLink};

fn joint(axis: [f64; 3], offset: [f64; 3]) -> SpatialJoint<f64> {
    SpatialJoint {
        kind: JointKind::Revolute,
        origin: IsometryMatrix3::from_parts(
            Translation3::new(offset[0], offset[1], offset[2]),
            UnitQuaternion::identity().to_rotation_matrix(),
        ),
        axis: Vector3::from(axis),
        damping: 0.0,
    }
}

fn link() -> SpatialLink<f64> {
    SpatialLink {
        mass: 1.0,
        com: Vector3::new(0.0, 0.0, 0.1),
        inertia: Matrix3::from_diagonal_element(0.01),
    }
}

fn tip(z: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(0.0, 0.0, z),
        UnitQuaternion::identity().to_rotation_matrix(),
    )
}

/// An anthropomorphic arm: yaw about z at height 0.3, then two pitch joints about y with
/// links of 0.4 and 0.35 along z. The hand reaches the sphere of radius 0.75 about the
/// shoulder (0, 0, 0.3).
fn elbow_arm() -> SpatialChain<f64, 3> {
    SpatialChain::new(
        [
            joint([0.0, 0.0, 1.0], [0.0, 0.0, 0.3]),
            joint([0.0, 1.0, 0.0], [0.0, 0.0, 0.0]),
            joint([0.0, 1.0, 0.0], [0.0, 0.0, 0.4]),
        ],
        [link(); 3],
        Vector3::new(0.0, 0.0, -9.81),
        tip(0.35),
    )
    .unwrap()
}

/// A redundant 7-joint chain (axes alternating z, y), links of 0.2 m along z.
fn seven() -> SpatialChain<f64, 7> {
    let axes = [
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let joints =
        std::array::from_fn(|i| joint(axes[i], [0.0, 0.0, if i == 0 { 0.0 } else { 0.2 }]));
    SpatialChain::new(joints, [link(); 7], Vector3::new(0.0, 0.0, -9.81), tip(0.1)).unwrap()
}

fn round_trip<const N: usize>(arm: &SpatialChain<f64, N>, limits: JointLimits<N>) -> f64 {
    let ik = DlsIk::general(*arm, DlsOptions::default(), limits).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..40 {
        let x = k as f64;
        let q_true = limits.clamp(&SVector::<f64, N>::from_fn(|i, _| {
            (x * 1.3 + i as f64 * 0.7).sin() * 1.4
        }));
        let target = arm.hand_position(&q_true);
        let seed = q_true.map(|v| v + 0.25);
        let q = ik
            .solve(&target, &seed)
            .unwrap_or_else(|e| panic!("case {k}: {e}"));
        assert!(limits.worst(&q).is_none(), "{q} leaves the limits");
        worst = worst.max((arm.hand_position(&q) - target).norm());
    }
    worst
}

#[test]
fn dls_reaches_3d_targets_on_spatial_and_redundant_chains() {
    let r3 = round_trip(&elbow_arm(), JointLimits::none());
    let r7 = round_trip(&seven(), JointLimits::none());
    assert!(r3 <= 1e-12, "3 joints: {r3:e} m");
    assert!(r7 <= 1e-12, "7 joints: {r7:e} m");
    // Within limits: the solutions stay inside them.
    let limits = JointLimits::new(
        [Some(-2.0), Some(-1.5), Some(-2.5)],
        [Some(2.0), Some(1.5), Some(2.5)],
    )
    .unwrap();
    let r = round_trip(&elbow_arm(), limits);
    assert!(r <= 1e-12, "limited: {r:e} m");
}

#[test]
fn an_unreachable_3d_target_reports_the_remaining_distance() {
    let arm = elbow_arm();
    let ik = DlsIk::general(arm, DlsOptions::default(), JointLimits::none()).unwrap();
    // 1.2 m from the shoulder: the closest the hand gets is the sphere of radius 0.75.
    let direction = Vector3::new(0.6, -0.3, 0.5).normalize();
    let target = Vector3::new(0.0, 0.0, 0.3) + direction * 1.2;
    let e = ik
        .solve(&target, &SVector::from([0.2, 0.3, 0.4]))
        .unwrap_err();
    let IkError::Unreachable {
        distance, limited, ..
    } = e
    else {
        panic!("{e:?}")
    };
    assert!((distance - 0.45).abs() < 1e-6, "{distance}");
    assert!(!limited);
    let text = e.to_string();
    assert!(
        text.contains("is out of reach: the hand gets no closer than 0.450 m"),
        "{text}"
    );
    // With the elbow held straight by its limits the reach is the same, but a target that
    // needs the elbow bent is out of reach within the limits.
    let straight = JointLimits::new([None, None, Some(0.0)], [None, None, Some(0.0)]).unwrap();
    let ik = DlsIk::general(arm, DlsOptions::default(), straight).unwrap();
    let near = Vector3::new(0.2, 0.0, 0.5);
    let e = ik
        .solve(&near, &SVector::from([0.2, 0.3, 0.0]))
        .unwrap_err();
    let IkError::Unreachable {
        distance, limited, ..
    } = e
    else {
        panic!("{e:?}")
    };
    assert!(limited);
    // Closest point of the sphere of radius 0.75 about the shoulder.
    let want = 0.75 - (near - Vector3::new(0.0, 0.0, 0.3)).norm();
    assert!((distance - want).abs() < 1e-6, "{distance} vs {want}");
    assert!(e.to_string().contains("within the joint limits"));
}

#[test]
fn a_3d_hand_plan_follows_the_line_and_its_rates_are_the_derivatives() {
    let arm = seven();
    let ik = DlsIk::general(arm, DlsOptions::default(), JointLimits::none()).unwrap();
    let a = Vector3::new(0.3, 0.2, 0.9);
    let b = Vector3::new(-0.1, 0.4, 0.7);
    let line = PointToPoint::new(Profile::Quintic, a, b, 1.0).unwrap();
    let plan = HandPlan::new(arm, ik, line, SVector::repeat(0.3)).unwrap();
    let h = 1e-5;
    for k in 1..20 {
        let t = k as f64 / 20.0;
        let s = plan.try_sample(t).unwrap();
        let want = line.sample(t);
        assert!((arm.hand_position(&s.position) - want.position).norm() < 1e-10);
        // J q̇ = ẋ_d.
        let v = arm.hand_jacobian(&s.position) * s.velocity;
        assert!((v - want.velocity).norm() < 1e-8, "t = {t}");
        // q̈ is the derivative of q̇ (central difference).
        let (before, after) = (
            plan.try_sample(t - h).unwrap(),
            plan.try_sample(t + h).unwrap(),
        );
        let qdd = (after.velocity - before.velocity) / (2.0 * h);
        assert!(
            (qdd - s.acceleration).norm() < 1e-4 * (1.0 + qdd.norm()),
            "t = {t}: {qdd} vs {}",
            s.acceleration
        );
    }
}

#[test]
fn plans_are_checked_against_the_joint_limits() {
    let limits = JointLimits::new([Some(-1.0), None], [Some(1.0), Some(0.5)]).unwrap();
    // A point-to-point plan within the limits passes.
    let inside = PointToPoint::new(
        Profile::Quintic,
        SVector::from([-0.5, 0.0]),
        SVector::from([0.9, 0.4]),
        1.0,
    )
    .unwrap();
    assert_eq!(limits.check(&inside, 1e-3), Ok(()));
    // A spline whose knots are inside but which overshoots between them fails, naming the
    // joint, the time and the value where it is farthest beyond.
    let knots = [
        (0.0, SVector::from([0.0, 0.0])),
        (0.4, SVector::from([0.99, 0.0])),
        (0.5, SVector::from([0.99, 0.0])),
        (1.0, SVector::from([0.0, 0.0])),
    ];
    let spline = ViaPoints::new(&knots).unwrap();
    let e = limits.check(&spline, 1e-3).unwrap_err();
    let PlanError::JointLimit {
        joint,
        time,
        value,
        upper,
        ..
    } = e
    else {
        panic!("{e:?}")
    };
    assert_eq!(joint, 0);
    assert!(value > 1.0 && upper == 1.0);
    // The sample found is the largest value on the grid.
    let peak = (0..=1000)
        .map(|k| spline.sample(k as f64 * 1e-3).position[0])
        .fold(f64::MIN, f64::max);
    assert_eq!(value, peak);
    assert!((spline.sample(time).position[0] - value).abs() < 1e-15);
    assert!(e.to_string().starts_with("q1 = "), "{e}");
    assert!(e.to_string().contains("beyond its upper limit 1.00"), "{e}");
    // Invalid limits are refused.
    assert!(JointLimits::<1>::new([Some(1.0)], [Some(0.0)]).is_err());
    assert!(JointLimits::<1>::new([Some(f64::NAN)], [None]).is_err());
}
