//! The generated musculoskeletal arms (`Musculoskeletal`) against independent oracles:
//!
//! * the numeric muscle models of `armdyn-muscle` (validated against
//!   `sympy.physics.biomechanics` in that crate), at many random states: `f(x, e)`, lengths,
//!   moment arms, forces; for arm26 on the hand-written closed-form skeleton;
//! * `∂f/∂x` against the numeric model's exact Jacobian (forward-mode dual numbers) and
//!   against central differences of the generated `f`; `∂f/∂e` against central differences;
//! * physics: the muscles' power `Σ F·l̇` equals minus the joint power `τ·q̇`; with zero
//!   excitation and activation at optimal fibre length nothing moves;
//! * undefined states are errors that name the muscle, never a silent NaN.

use armdyn_generated::chains::{Arm26Elastic, Muscle1};
use armdyn_generated::{Arm26, Arm26Paths};
use armdyn_model::MuscleModel;
use armdyn_muscle::{MusclePath, Tendon, model_muscles};
use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector1, Vector2};
use armdyn_runtime::{Musculoskeletal, MusculoskeletalError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn model(path: &str) -> MuscleModel {
    let path = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    MuscleModel::from_file(std::path::Path::new(&path)).unwrap()
}

/// `|a − b| ≤ tol · max(1, |b|)`, entry by entry.
pub(crate) fn close<const R: usize, const C: usize>(
    what: &str,
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    tol: f64,
) {
    for i in 0..R {
        for j in 0..C {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            assert!(
                (x - y).abs() <= tol * y.abs().max(1.0),
                "{what} ({i}, {j}): {x} vs {y}\n{a}\n{b}"
            );
        }
    }
}

/// A random arm26 state where every muscle is longer than its tendon.
fn arm26_state(
    rng: &mut ChaCha8Rng,
    elastic: bool,
) -> (SVector<f64, 2>, SVector<f64, 2>, SVector<f64, 6>) {
    let q = Vector2::new(rng.random_range(1.6..3.0), rng.random_range(0.6..2.2));
    let qd = Vector2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
    let lo = if elastic { 0.05 } else { 0.0 };
    let a = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(lo..1.0));
    (q, qd, a)
}

#[test]
fn arm26_state_derivative_equals_the_numeric_model_on_the_closed_form_skeleton() {
    let numeric = armdyn_muscle::arm26::arm26();
    let arm = Arm26::default();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..300 {
        let (q, qd, a) = arm26_state(&mut rng, false);
        let e = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(0.0..1.0));
        let want = numeric
            .rigid_tendon_rate(&q, &qd, &a, &e, &Vector2::zeros())
            .unwrap();
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => qd[i - 2],
            _ => a[i - 4],
        });
        let f = arm.try_state_derivative(&x, &e).unwrap();
        let paths = arm.muscle_paths(&q);
        close("lengths", &paths.lengths, &want.muscles.lengths, 1e-14);
        close(
            "moment arms",
            &paths.moment_arms,
            &want.muscles.moment_arms,
            1e-14,
        );
        close(
            "forces",
            &arm.muscle_forces(&x),
            &want.muscles.forces,
            1e-12,
        );
        close(
            "torques",
            &arm.muscle_torques(&x),
            &want.muscles.torque,
            1e-12,
        );
        let want_f = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => qd[i],
            2..4 => want.qdd[i - 2],
            _ => want.activation_rate[i - 4],
        });
        close("f", &f, &want_f, 1e-10);
    }
}

#[test]
fn arm26_paths_geometry_and_forces_equal_the_numeric_geometric_model() {
    // OpenSim's Arm26 points, Thelen activation, pennate fibres: the numeric GeometricPath on
    // the generated skeleton.
    let m = model("../models/arm26_paths.toml");
    let set = model_muscles::<2, 6>(&m.model, &m.muscles).unwrap();
    let arm = Arm26Paths::default();
    let numeric = set.clone().on(Arm26Paths::default());
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut checked = 0;
    for _ in 0..200 {
        let q = Vector2::new(rng.random_range(-0.5..1.5), rng.random_range(0.2..2.4));
        let qd = Vector2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let a = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(0.0..1.0));
        let e = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(0.0..1.0));
        let Ok(want) = numeric.rigid_tendon_rate(&q, &qd, &a, &e, &Vector2::zeros()) else {
            continue;
        };
        checked += 1;
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => qd[i - 2],
            _ => a[i - 4],
        });
        let paths = arm.muscle_paths(&q);
        for (i, muscle) in set.muscles.iter().enumerate() {
            assert!((paths.lengths[i] - muscle.path.length(&q)).abs() < 1e-14);
        }
        close("lengths", &paths.lengths, &want.muscles.lengths, 1e-13);
        close(
            "moment arms",
            &paths.moment_arms,
            &want.muscles.moment_arms,
            1e-13,
        );
        close(
            "forces",
            &arm.muscle_forces(&x),
            &want.muscles.forces,
            1e-11,
        );
        let f = arm.try_state_derivative(&x, &e).unwrap();
        for j in 0..2 {
            assert!((f[2 + j] - want.qdd[j]).abs() < 1e-9 * want.qdd[j].abs().max(1.0));
        }
        for i in 0..6 {
            let (x, y) = (f[4 + i], want.activation_rate[i]);
            assert!((x - y).abs() < 1e-11 * y.abs().max(1.0), "ȧ{i}: {x} vs {y}");
        }
    }
    assert!(checked > 150, "only {checked} valid states");
}

/// `∂f/∂x` and `∂f/∂e` of a generated arm at `(x, e)` against central differences of its `f`.
fn against_central_differences<A, const N: usize, const K: usize, const X: usize>(
    arm: &A,
    x: &SVector<f64, X>,
    e: &SVector<f64, K>,
    tol: f64,
) where
    A: Musculoskeletal<f64, N, K, X>,
{
    let j = arm.state_jacobian(x, e).unwrap();
    close("f", &j.rate, &arm.state_derivative(x, e), 1e-12);
    let h = 1e-6;
    let fd_x = SMatrix::<f64, X, X>::from_fn(|r, c| {
        let step = h * x[c].abs().max(1e-2);
        let (mut up, mut down) = (*x, *x);
        up[c] += step;
        down[c] -= step;
        (arm.state_derivative(&up, e)[r] - arm.state_derivative(&down, e)[r]) / (2.0 * step)
    });
    let scale = j.dfdx.abs().max().max(1.0);
    for r in 0..X {
        for c in 0..X {
            let (a, b) = (j.dfdx[(r, c)], fd_x[(r, c)]);
            assert!(
                (a - b).abs() <= tol * scale,
                "∂f{r}/∂x{c}: {a} vs {b} (scale {scale})"
            );
        }
    }
    let fd_e = SMatrix::<f64, X, K>::from_fn(|r, c| {
        let (mut up, mut down) = (*e, *e);
        up[c] += h;
        down[c] -= h;
        (arm.state_derivative(x, &up)[r] - arm.state_derivative(x, &down)[r]) / (2.0 * h)
    });
    let scale = j.dfde.abs().max().max(1.0);
    for r in 0..X {
        for c in 0..K {
            let (a, b) = (j.dfde[(r, c)], fd_e[(r, c)]);
            assert!((a - b).abs() <= tol * scale, "∂f{r}/∂e{c}: {a} vs {b}");
        }
    }
}

#[test]
fn rigid_jacobians_equal_dual_numbers_and_central_differences() {
    let arm = Arm26::default();
    let numeric = armdyn_muscle::arm26::arm26();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..25 {
        let (q, qd, a) = arm26_state(&mut rng, false);
        // Away from e = a, where the activation law switches steeply.
        let e = SVector::<f64, 6>::from_fn(|i, _| (a[i] + rng.random_range(0.1..0.4)).min(1.0));
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => qd[i - 2],
            _ => a[i - 4],
        });
        let j = arm.state_jacobian(&x, &e).unwrap();
        let (_, dual) = numeric.state_jacobian(Tendon::Rigid, &x, &e).unwrap();
        close("∂f/∂x vs dual numbers", &j.dfdx, &dual, 1e-9);
        against_central_differences(&arm, &x, &e, 1e-6);
    }
    // The geometric paths (second derivatives of l(q)), Thelen activation and pennation.
    let arm = Arm26Paths::default();
    let m = model("../models/arm26_paths.toml");
    let numeric = model_muscles::<2, 6>(&m.model, &m.muscles)
        .unwrap()
        .on(Arm26Paths::default());
    let mut checked = 0;
    while checked < 20 {
        let q = Vector2::new(rng.random_range(-0.5..1.5), rng.random_range(0.2..2.4));
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => rng.random_range(-1.0..1.0),
            _ => rng.random_range(0.0..0.5),
        });
        let e = SVector::<f64, 6>::from_fn(|i, _| x[4 + i] + rng.random_range(0.05..0.5));
        let Ok((_, dual)) = numeric.state_jacobian(Tendon::Rigid, &x, &e) else {
            continue;
        };
        checked += 1;
        let j = arm.state_jacobian(&x, &e).unwrap();
        close("geometric ∂f/∂x vs dual numbers", &j.dfdx, &dual, 1e-8);
        against_central_differences(&arm, &x, &e, 1e-6);
    }
}

#[test]
fn elastic_tendons_equal_the_numeric_model_with_their_jacobians() {
    let arm = Arm26Elastic::default();
    // Fibre lengths that put every tendon near its slack length, and random ones.
    let numeric = armdyn_muscle::arm26::arm26();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (mut checked, mut differenced) = (0, 0);
    while checked < 40 {
        let (q, qd, a) = arm26_state(&mut rng, true);
        let lengths = arm.muscle_lengths(&q);
        let near = checked % 2 == 0;
        let fiber = SVector::<f64, 6>::from_fn(|i, _| {
            let p = &numeric.muscles[i].model.params();
            if near {
                // The tendon within a few per mille of its slack length.
                (lengths[i] - p.tendon_slack_length * (1.0 + rng.random_range(0.0..0.004)))
                    / p.optimal_fiber_length
            } else {
                rng.random_range(0.6..1.4)
            }
        });
        let e = SVector::<f64, 6>::from_fn(|i, _| (a[i] + rng.random_range(0.1..0.4)).min(1.0));
        let Ok(want) = numeric.elastic_tendon_rate(&q, &qd, &a, &fiber, &e, &Vector2::zeros())
        else {
            continue;
        };
        checked += 1;
        let x = SVector::<f64, 16>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => qd[i - 2],
            4..10 => a[i - 4],
            _ => fiber[i - 10],
        });
        let f = arm.try_state_derivative(&x, &e).unwrap();
        close(
            "forces",
            &arm.muscle_forces(&x),
            &want.muscles.forces,
            1e-11,
        );
        for i in 0..6 {
            let (x, y) = (f[10 + i], want.fiber_length_rate[i]);
            assert!((x - y).abs() < 1e-9 * y.abs().max(1.0), "l̃ᴹ{i}: {x} vs {y}");
        }
        let (_, dual) = numeric.state_jacobian(Tendon::Elastic, &x, &e).unwrap();
        let j = arm.state_jacobian(&x, &e).unwrap();
        close("elastic ∂f/∂x vs dual numbers", &j.dfdx, &dual, 1e-8);
        // Central differences where the stiff fibre dynamics are moderate (far from the
        // tendon's equilibrium sinh(·) grows beyond 10⁴⁰ and the differences lose digits).
        if f.abs().max() < 1e4 {
            differenced += 1;
            against_central_differences(&arm, &x, &e, 1e-5);
        }
    }
    assert!(differenced >= 6, "{differenced} states near equilibrium");
}

#[test]
fn muscle_power_is_minus_the_joint_power() {
    // τ·q̇ = Σ (rᵢ Fᵢ)·q̇ = −Σ Fᵢ l̇ᵢ (l̇ᵢ = −rᵢ·q̇): the muscles' work on the skeleton.
    let arm = Arm26Paths::default();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..200 {
        let q = Vector2::new(rng.random_range(-0.5..1.5), rng.random_range(0.2..2.4));
        let qd = Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0..2 => q[i],
            2..4 => qd[i - 2],
            _ => rng.random_range(0.0..1.0),
        });
        if arm.check_state(&x, &SVector::zeros()).is_err() {
            continue;
        }
        // l̇ by central differences of l(q(t)) along q̇: independent of the moment arms.
        let h = 1e-6;
        let ldot =
            (arm.muscle_lengths(&(q + qd * h)) - arm.muscle_lengths(&(q - qd * h))) / (2.0 * h);
        let forces = arm.muscle_forces(&x);
        let joint = arm.muscle_torques(&x).dot(&qd);
        let muscle = -forces.dot(&ldot);
        assert!(
            (joint - muscle).abs() < 1e-6 * joint.abs().max(1.0),
            "τ·q̇ = {joint}, −ΣF·l̇ = {muscle}"
        );
    }
}

#[test]
fn zero_excitation_at_optimal_fibre_length_stays_at_rest() {
    // l(0) = slack + optimal length: no active force (a = 0), no passive force (f̃ᴾᴱ(1) = 0),
    // no damping (l̇ = 0), no gravity torque at q = 0.
    let arm = Muscle1::default();
    let x = SVector::<f64, 3>::zeros();
    let f = arm.try_state_derivative(&x, &Vector1::new(0.0)).unwrap();
    assert_eq!(f, SVector::<f64, 3>::zeros());
    assert_eq!(arm.muscle_forces(&x)[0], 0.0);
    // A small excitation pulls: the activation rises and then the flexor's torque.
    let f = arm.try_state_derivative(&x, &Vector1::new(0.2)).unwrap();
    assert!(f[2] > 0.0 && f[1] == 0.0);
    let j = arm.state_jacobian(&x, &Vector1::new(0.2)).unwrap();
    // ∂q̈/∂a = r Fmax f̃ᴸ(1) f̃ⱽ(0) / I_joint (M = I + m r² at the joint).
    let lever = 0.02 * 400.0 * 1.0;
    let inertia = 0.01 + 1.2 * 0.15 * 0.15;
    assert!(
        (j.dfdx[(1, 2)] / (lever / inertia) - 1.0).abs() < 0.02,
        "{}",
        j.dfdx[(1, 2)]
    );
}

#[test]
fn undefined_states_are_errors_naming_the_muscle() {
    let arm = Arm26::default();
    // q = 0: triceps_long is shorter than its tendon.
    let x = SVector::<f64, 10>::zeros();
    let err = arm.try_state_derivative(&x, &SVector::zeros()).unwrap_err();
    assert!(
        matches!(
            err,
            MusculoskeletalError::ShorterThanTendon {
                name: "triceps_long",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("triceps_long"), "{err}");
    let mut x = SVector::<f64, 10>::zeros();
    x[0] = 2.4;
    x[1] = 1.6;
    let mut e = SVector::<f64, 6>::repeat(0.1);
    e[3] = 1.5;
    let err = arm.try_state_derivative(&x, &e).unwrap_err();
    assert!(
        err.to_string().contains("triceps_lateral") && err.to_string().contains("1.5"),
        "{err}"
    );
    x[7] = f64::NAN;
    assert!(matches!(
        arm.state_jacobian(&x, &SVector::zeros()),
        Err(MusculoskeletalError::NotFinite { index: 7, .. })
    ));
    // Elastic tendons with zero activation: the fibre velocity is undefined.
    let arm = Arm26Elastic::default();
    let mut x = SVector::<f64, 16>::repeat(1.0);
    x[0] = 2.4;
    x[1] = 1.6;
    for i in 4..10 {
        x[i] = 0.0;
    }
    let err = arm.try_state_derivative(&x, &SVector::zeros()).unwrap_err();
    assert!(
        matches!(err, MusculoskeletalError::Undefined { index: 0, .. }),
        "{err}"
    );
}
