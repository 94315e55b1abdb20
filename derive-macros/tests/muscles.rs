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
