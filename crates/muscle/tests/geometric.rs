//! Geometric muscle paths against independent oracles: the law of cosines for a one-joint
//! muscle, central differences and dual numbers of the length for the moment arms, and the
//! power balance `F·l̇ = −τ·q̇` with `l̇` from differences of the length along the motion.

use armdyn_model::{AngleConvention, PathPoint, PointFrame};
use armdyn_muscle::{
    GeometricPath, Muscle, MuscleArmError, MuscleDrivenArm, MusclePath, MusculotendonDeGroote2016,
    MusculotendonParams, PathError,
};
use nalgebra::{SVector, Vector2, Vector3};
use num_dual::Dual64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LENGTHS: [f64; 3] = [0.309, 0.333, 0.2];

fn point(frame: PointFrame, x: f64, y: f64) -> PathPoint {
    PathPoint { frame, at: [x, y] }
}

/// Paths with ground, via and cross-link points, over three joints.
fn paths(convention: AngleConvention) -> Vec<GeometricPath<3>> {
    use PointFrame::{Ground, Link};
    [
        vec![point(Link(0), 0.05, 0.02), point(Link(1), 0.04, 0.01)],
        vec![
            point(Ground, -0.03, 0.05),
            point(Link(0), 0.1, 0.025),
            point(Link(0), 0.28, 0.02),
            point(Link(1), 0.06, 0.015),
        ],
        vec![
            point(Ground, 0.02, -0.04),
            point(Link(0), 0.2, -0.03),
            point(Link(1), 0.2, -0.02),
            point(Link(2), 0.05, 0.01),
        ],
    ]
    .into_iter()
    .map(|pts| GeometricPath::new(LENGTHS, convention, pts).unwrap())
    .collect()
}

fn random_q(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.random_range(-2.5..2.5))
}

#[test]
fn moment_arms_are_minus_the_derivative_of_the_length() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for convention in [AngleConvention::Relative, AngleConvention::Absolute] {
        for path in paths(convention) {
            for _ in 0..200 {
                let q = random_q(&mut rng);
                let Ok((l, r)) = path.try_length_and_moment_arms(&q) else {
                    continue;
                };
                assert!((l - path.length(&q)).abs() < 1e-15);
                for j in 0..3 {
                    // Central differences, error O(h²) ≈ 1e-10.
                    let h = 1e-5;
                    let (mut qp, mut qm) = (q, q);
                    qp[j] += h;
                    qm[j] -= h;
                    let fd = -(path.length(&qp) - path.length(&qm)) / (2.0 * h);
                    assert!(
                        (r[j] - fd).abs() < 1e-8,
                        "{convention:?} joint {j} at {q:?}: r {} vs differences {fd}",
                        r[j]
                    );
                    // Forward-mode dual numbers through the length alone: exact.
                    let mut qd = q.map(Dual64::from_re);
                    qd[j] = qd[j].derivative();
                    let dl = path.length(&qd).eps;
                    assert!((r[j] + dl).abs() < 1e-14, "dual: {} vs {}", r[j], -dl);
                }
            }
        }
    }
}

/// Origin on the upper arm at distance `a` from the elbow, insertion on the forearm at `b`
/// from it: the elbow's interior angle is `π − q₂`, so `l² = a² + b² − 2ab cos(π − q₂)`, and
/// the moment arm is the distance from the elbow to the line of action, `ab sin q₂ / l`
/// (twice the triangle's area over its base). The shoulder's moment arm is zero: the
/// shoulder turns both points together.
#[test]
fn a_one_joint_muscle_follows_the_law_of_cosines() {
    let (a, b) = (0.12, 0.05);
    for convention in [AngleConvention::Relative, AngleConvention::Absolute] {
        let path = GeometricPath::new(
            [LENGTHS[0], LENGTHS[1]],
            convention,
            vec![
                point(PointFrame::Link(0), LENGTHS[0] - a, 0.0),
                point(PointFrame::Link(1), b, 0.0),
            ],
        )
        .unwrap();
        for k in 0..=60 {
            let q1 = -1.3 + 0.05 * k as f64;
            let q2 = -3.0 + 0.1 * k as f64;
            // The elbow angle relative to the upper arm.
            let q = match convention {
                AngleConvention::Relative => Vector2::new(q1, q2),
                AngleConvention::Absolute => Vector2::new(q1, q1 + q2),
            };
            let (l, r) = path.try_length_and_moment_arms(&q).unwrap();
            let want = (a * a + b * b - 2.0 * a * b * (std::f64::consts::PI - q2).cos()).sqrt();
            assert!((l - want).abs() < 1e-15, "l {l} vs {want} at q2 = {q2}");
            let arm = a * b * q2.sin() / want;
            match convention {
                AngleConvention::Relative => {
                    assert!(r[0].abs() < 1e-15, "shoulder arm {}", r[0]);
                    assert!((r[1] - arm).abs() < 1e-14, "r {} vs {arm}", r[1]);
                }
                // The absolute forearm angle turns only the insertion; the upper arm's turns
                // the origin about the shoulder and the insertion with the elbow, whose
                // moment arms cancel to minus the elbow's.
                AngleConvention::Absolute => {
                    assert!((r[1] - arm).abs() < 1e-14, "r {} vs {arm}", r[1]);
                    assert!((r[0] + arm).abs() < 1e-14, "r {} vs {}", r[0], -arm);
                }
            }
        }
    }
}

#[test]
fn a_segment_of_length_zero_is_an_error_at_that_posture() {
    // Folded back (q₂ = π), the forearm point at a lies on the upper arm point at l₁ − a.
    let a = 0.1;
    let path = GeometricPath::new(
        [LENGTHS[0], LENGTHS[1]],
        AngleConvention::Relative,
        vec![
            point(PointFrame::Ground, 0.0, 0.1),
            point(PointFrame::Link(0), LENGTHS[0] - a, 0.0),
            point(PointFrame::Link(1), a, 0.0),
        ],
    )
    .unwrap();
    let folded = Vector2::new(0.4, std::f64::consts::PI);
    assert_eq!(
        path.check(&folded),
        Err(PathError::ZeroSegment { segment: 1 })
    );
    assert!(path.check(&Vector2::new(0.4, 3.0)).is_ok());
    let arm = MuscleDrivenArm {
        skeleton: (),
        muscles: [Muscle {
            name: "flexor".into(),
            model: muscle(),
            path,
        }],
        activation: Default::default(),
    };
    let err = arm
        .rigid_tendon_forces(&folded, &Vector2::zeros(), &SVector::<f64, 1>::repeat(0.5))
        .unwrap_err();
    assert_eq!(
        err,
        MuscleArmError::Path {
            index: 0,
            name: "flexor".into(),
            source: PathError::ZeroSegment { segment: 1 }
        }
    );
    assert_eq!(
        err.to_string(),
        "muscle 0 (flexor): its segment from point 2 to point 3 has length zero at this posture \
         (moment arm undefined)"
    );
}

fn muscle() -> armdyn_muscle::Musculotendon {
    MusculotendonDeGroote2016::new(MusculotendonParams::new(500.0, 0.08, 0.05)).into()
}

/// The muscles' joint power `τ·q̇` is minus their power along the paths `Σ Fᵢ l̇ᵢ`, with `l̇`
/// from central differences of `l` along the motion `q + t q̇` (not from the moment arms).
#[test]
fn muscle_power_equals_joint_power() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for convention in [AngleConvention::Relative, AngleConvention::Absolute] {
        let ps = paths(convention);
        let arm = MuscleDrivenArm {
            skeleton: (),
            muscles: [0, 1, 2].map(|i| Muscle {
                name: format!("m{i}"),
                model: muscle(),
                path: ps[i].clone(),
            }),
            activation: Default::default(),
        };
        let mut checked = 0;
        for _ in 0..300 {
            let q = random_q(&mut rng);
            let qd = Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let a = Vector3::from_fn(|_, _| rng.random_range(0.0..1.0));
            let Ok(m) = arm.rigid_tendon_forces(&q, &qd, &a) else {
                continue;
            };
            let h = 1e-6;
            let path_power: f64 = ps
                .iter()
                .zip(m.forces.iter())
                .map(|(p, f)| f * (p.length(&(q + qd * h)) - p.length(&(q - qd * h))) / (2.0 * h))
                .sum();
            let joint_power = m.torque.dot(&qd);
            let scale = m.forces.abs().sum() * qd.abs().sum() * 0.5;
            assert!(
                (joint_power + path_power).abs() <= 1e-7 * scale.max(1.0),
                "τ·q̇ {joint_power} vs −ΣF l̇ {}",
                -path_power
            );
            checked += 1;
        }
        assert!(checked > 100, "only {checked} states had muscle forces");
    }
}
