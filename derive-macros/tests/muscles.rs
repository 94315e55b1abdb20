//! `arm_dynamics!` with muscles: the inline `muscles` keys mean what a model file's
//! `[[muscles]]` tables mean, and both forms implement `Musculoskeletal`. The oracle is
//! `armdyn-muscle`'s numeric model of the same TOML (lengths, moment arms, forces, `f(x, e)`).

use armdyn::prelude::*;
use armdyn::runtime::Musculoskeletal;
use armdyn::runtime::nalgebra::{SVector, Vector2};
use armdyn_model::MuscleModel;
use armdyn_muscle::model_muscles;

arm_dynamics! {
    /// Two links, a polynomial flexor, a geometric biarticular muscle, Thelen activation.
    pub struct TwoMuscleArm {
        gravity: 9.81,
        links: [
            { name: upper_arm, mass: 1.8, length: 0.3, com: 0.15, inertia: 0.05 },
            { name: forearm, mass: 1.4, length: 0.33, com: 0.16, inertia: 0.06, damping: 0.1 },
        ],
        muscles: [
            {
                name: flexor,
                max_isometric_force: 500.0,
                optimal_fiber_length: 0.1,
                tendon_slack_length: 0.15,
                activation: thelen2003,
                path: polynomial { a0: 0.3, a1: [0.0, -0.02], a2: [0.0, -0.004], a3: [0.0, 0.0] },
            },
            {
                name: biarticular,
                max_isometric_force: 800.0,
                optimal_fiber_length: 0.12,
                tendon_slack_length: 0.2,
                optimal_pennation_angle: 0.2,
                fiber_damping: 0.05,
                activation: thelen2003,
                path: points [
                    { link: ground, at: [0.03, 0.02] },
                    { link: upper_arm, at: [0.2, 0.03] },
                    { link: forearm, at: [0.04, 0.02] },
                ],
            },
        ],
    }
}

/// The same model as a file.
const TOML: &str = r#"
gravity = 9.81
[[links]]
name = "upper_arm"
mass = 1.8
length = 0.3
com = 0.15
inertia = 0.05
[[links]]
name = "forearm"
mass = 1.4
length = 0.33
com = 0.16
inertia = 0.06
damping = 0.1
[[muscles]]
name = "flexor"
max_isometric_force = 500.0
optimal_fiber_length = 0.1
tendon_slack_length = 0.15
activation = "thelen2003"
path = { polynomial = { a0 = 0.3, a1 = [0.0, -0.02], a2 = [0.0, -0.004], a3 = [0.0, 0.0] } }
[[muscles]]
name = "biarticular"
max_isometric_force = 800.0
optimal_fiber_length = 0.12
tendon_slack_length = 0.2
optimal_pennation_angle = 0.2
fiber_damping = 0.05
activation = "thelen2003"
path = { points = [ { link = "ground", at = [0.03, 0.02] }, { link = "upper_arm", at = [0.2, 0.03] }, { link = "forearm", at = [0.04, 0.02] } ] }
"#;

#[test]
fn inline_muscles_equal_the_model_files_numeric_model() {
    let arm = TwoMuscleArm::default();
    assert_eq!(TwoMuscleArm::<f64>::STATE, 6);
    assert_eq!(
        <TwoMuscleArm as Musculoskeletal<f64, 2, 2, 6>>::MUSCLE_NAMES,
        ["flexor", "biarticular"]
    );
    let m = MuscleModel::from_toml_str(TOML, "two_muscle.toml").unwrap();
    let numeric = model_muscles::<2, 2>(&m.model, &m.muscles)
        .unwrap()
        .on(TwoMuscleArm::default());
    let mut checked = 0;
    for i in 0..60 {
        let t = i as f64 / 60.0;
        let q = Vector2::new(-0.4 + 1.2 * t, 0.3 + 1.8 * (1.0 - t));
        let qd = Vector2::new((7.0 * t).sin(), (5.0 * t).cos());
        let a = SVector::<f64, 2>::new(0.2 + 0.7 * t, 0.9 - 0.6 * t);
        let e = SVector::<f64, 2>::new(t, 1.0 - t);
        let Ok(want) = numeric.rigid_tendon_rate(&q, &qd, &a, &e, &Vector2::zeros()) else {
            continue;
        };
        checked += 1;
        let x = SVector::<f64, 6>::new(q[0], q[1], qd[0], qd[1], a[0], a[1]);
        let f = arm.try_state_derivative(&x, &e).unwrap();
        let paths = arm.muscle_paths(&q);
        assert!((paths.lengths - want.muscles.lengths).norm() < 1e-14);
        assert!((paths.moment_arms - want.muscles.moment_arms).norm() < 1e-14);
        assert!((arm.muscle_forces(&x) - want.muscles.forces).norm() < 1e-10);
        assert!((f.fixed_rows::<2>(2) - want.qdd).norm() < 1e-9 * want.qdd.norm().max(1.0));
        assert!((f.fixed_rows::<2>(4) - want.activation_rate).norm() < 1e-10);
    }
    assert!(checked > 40, "{checked}");
}

arm_dynamics! {
    /// A spatial shoulder–elbow chain with a biarticular and an elbow muscle on 3-D points,
    /// rigid tendons, De Groote activation.
    pub struct SpatialMuscleArm {
        gravity: [0, 0, -9.81],
        joints: [
            { name: shoulder, type: revolute, axis: [0, -1, 0],
              link: { name: upper_arm, mass: 2.0, com: [0, 0, -0.15],
                      inertia: { ixx: 0.012, iyy: 0.011, izz: 0.002 } } },
            { name: elbow, type: revolute, axis: [0, -1, 0], origin: { xyz: [0, 0, -0.3] },
              link: { name: forearm, mass: 1.2, com: [0, 0, -0.12],
                      inertia: { ixx: 0.006, iyy: 0.006, izz: 0.001 } } },
        ],
        muscles: [
            {
                name: biceps,
                max_isometric_force: 600.0,
                optimal_fiber_length: 0.12,
                tendon_slack_length: 0.22,
                path: points [
                    { link: ground, at: [0.02, 0.01, 0.02] },
                    { link: upper_arm, at: [0.03, 0.0, -0.2] },
                    { link: forearm, at: [0.015, 0.0, -0.05] },
                ],
            },
            {
                name: brachialis,
                max_isometric_force: 400.0,
                optimal_fiber_length: 0.09,
                tendon_slack_length: 0.06,
                optimal_pennation_angle: 0.1,
                path: points [
                    { link: upper_arm, at: [0.01, 0.0, -0.15] },
                    { link: forearm, at: [0.01, -0.005, -0.03] },
                ],
            },
        ],
    }
}

/// The same chain as a file.
const SPATIAL_TOML: &str = r#"
gravity = [0.0, 0.0, -9.81]
[[joints]]
name = "shoulder"
type = "revolute"
axis = [0, -1, 0]
[joints.link]
name = "upper_arm"
mass = 2.0
com = [0.0, 0.0, -0.15]
inertia = { ixx = 0.012, iyy = 0.011, izz = 0.002 }
[[joints]]
name = "elbow"
type = "revolute"
axis = [0, -1, 0]
origin = { xyz = [0.0, 0.0, -0.3] }
[joints.link]
name = "forearm"
mass = 1.2
com = [0.0, 0.0, -0.12]
inertia = { ixx = 0.006, iyy = 0.006, izz = 0.001 }
[[muscles]]
name = "biceps"
max_isometric_force = 600.0
optimal_fiber_length = 0.12
tendon_slack_length = 0.22
path = { points = [ { link = "ground", at = [0.02, 0.01, 0.02] }, { link = "upper_arm", at = [0.03, 0.0, -0.2] }, { link = "forearm", at = [0.015, 0.0, -0.05] } ] }
[[muscles]]
name = "brachialis"
max_isometric_force = 400.0
optimal_fiber_length = 0.09
tendon_slack_length = 0.06
optimal_pennation_angle = 0.1
path = { points = [ { link = "upper_arm", at = [0.01, 0.0, -0.15] }, { link = "forearm", at = [0.01, -0.005, -0.03] } ] }
"#;

// The shipped human arm's file: four joints, six muscles.
arm_dynamics!(pub struct MacroHumanArm = "../models/human_arm.toml");

/// `f(x, e)`, paths and forces of a generated spatial musculoskeletal arm against the numeric
/// model of `toml` on the runtime's reference chain, at states `x = (q, q̇, a)` along a curve.
fn spatial_against_numeric<A, const N: usize, const K: usize, const X: usize>(
    arm: &A,
    toml: &str,
) -> usize
where
    A: Musculoskeletal<f64, N, K, X>,
{
    use armdyn::runtime::reference::spatial::SpatialChain;
    let m = armdyn_model::SpatialMuscleModel::from_toml_str(toml, "spatial.toml").unwrap();
    let chain = SpatialChain::<f64, N>::from_model(&m.model).unwrap();
    let numeric = armdyn_muscle::spatial_model_muscles::<N, K>(&m.model, &m.muscles)
        .unwrap()
        .on(chain);
    let mut checked = 0;
    for i in 0..40 {
        let t = i as f64 / 40.0;
        let x = SVector::<f64, X>::from_fn(|r, _| match r {
            r if r < N => 0.2 + 0.9 * (t * (r + 2) as f64).sin(),
            r if r < 2 * N => (3.0 * t + r as f64).cos(),
            r => 0.1 + 0.8 * (t + 0.1 * r as f64).fract(),
        });
        let e = SVector::<f64, K>::from_fn(|r, _| (0.3 + t + 0.2 * r as f64).fract());
        let (q, qd, a) = (
            SVector::<f64, N>::from_fn(|r, _| x[r]),
            SVector::<f64, N>::from_fn(|r, _| x[N + r]),
            SVector::<f64, K>::from_fn(|r, _| x[2 * N + r]),
        );
        let Ok(want) = numeric.rigid_tendon_rate(&q, &qd, &a, &e, &SVector::zeros()) else {
            assert!(arm.try_state_derivative(&x, &e).is_err());
            continue;
        };
        checked += 1;
        let f = arm.try_state_derivative(&x, &e).unwrap();
        let paths = arm.muscle_paths(&q);
        assert!((paths.lengths - want.muscles.lengths).amax() < 1e-12);
        assert!((paths.moment_arms - want.muscles.moment_arms).amax() < 1e-12);
        assert!((arm.muscle_forces(&x) - want.muscles.forces).amax() < 1e-9);
        for j in 0..N {
            assert!((f[N + j] - want.qdd[j]).abs() < 1e-9 * want.qdd[j].abs().max(1.0));
        }
        for k in 0..K {
            assert!((f[2 * N + k] - want.activation_rate[k]).abs() < 1e-10);
        }
    }
    checked
}

#[test]
fn inline_spatial_muscles_equal_the_numeric_model_on_the_reference_chain() {
    assert_eq!(SpatialMuscleArm::<f64>::STATE, 6);
    assert_eq!(
        <SpatialMuscleArm as Musculoskeletal<f64, 2, 2, 6>>::MUSCLE_NAMES,
        ["biceps", "brachialis"]
    );
    let checked = spatial_against_numeric(&SpatialMuscleArm::default(), SPATIAL_TOML);
    assert!(checked > 30, "{checked}");
}

#[test]
fn a_spatial_model_files_muscles_are_generated() {
    let toml = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/human_arm.toml"
    ))
    .unwrap();
    assert_eq!(MacroHumanArm::<f64>::STATE, 14);
    let checked = spatial_against_numeric(&MacroHumanArm::default(), &toml);
    assert!(checked > 10, "{checked}");
}
