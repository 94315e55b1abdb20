//! The generated spatial musculoskeletal arm (`models/human_arm.toml`: four joints, six
//! rigid-tendon De Groote muscles on 3-D geometric paths, Thelen activation) against
//! independent oracles:
//!
//! * `armdyn-muscle`'s numeric `MuscleDrivenArm` with its numeric `SpatialGeometricPath`s over
//!   the runtime's hand-written `SpatialChain` (RNEA, dual-number derivatives), as `armdyn
//!   simulate` builds it: `f(x, e)`, lengths, moment arms, forces and torques at random states,
//!   and its dual-number `∂f/∂x`;
//! * central differences of the generated `f` for `∂f/∂x` and `∂f/∂e`, of `l(q)` for the
//!   moment arms and of `r(q)` for `∂r/∂q`;
//! * physics: the muscles' power `Σ F·l̇` equals minus their joint power `τ_muscles·q̇`
//!   (`r = −∂l/∂q`, so `l̇ = −rᵀq̇`);
//! * four states per call on SIMD lanes equal the scalar code.

use armdyn_generated::spatial::HumanArm;
use armdyn_model::SpatialMuscleModel;
use armdyn_muscle::{Tendon, spatial_model_muscles};
use armdyn_runtime::dual::DualDerivatives;
use armdyn_runtime::lanes::{WideF64x4, lane_of, mask_lanes, pack};
use armdyn_runtime::nalgebra::{SMatrix, SVector};
use armdyn_runtime::reference::spatial::SpatialChain;
use armdyn_runtime::{IntoLanes, Musculoskeletal, SimdMusculoskeletal, TendonCompliance};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::muscles::close;

type Numeric = armdyn_muscle::MuscleDrivenArm<
    DualDerivatives<SpatialChain<f64, 4>, SpatialChain<armdyn_runtime::dual::Dual64, 4>>,
    armdyn_muscle::Path<4>,
    4,
    6,
>;

fn model() -> SpatialMuscleModel {
    let path = format!("{}/../models/human_arm.toml", env!("CARGO_MANIFEST_DIR"));
    SpatialMuscleModel::from_file(std::path::Path::new(&path)).unwrap()
}

/// The numeric model on the reference chain, as the CLI builds it.
fn numeric() -> Numeric {
    let m = model();
    let chain = SpatialChain::<f64, 4>::from_model(&m.model).unwrap();
    spatial_model_muscles::<4, 6>(&m.model, &m.muscles)
        .unwrap()
        .on(DualDerivatives::spatial(chain))
}

/// A random state `x = (q, q̇, a)` in the arm's working range and excitations in [0, 1].
fn draw(rng: &mut ChaCha8Rng) -> (SVector<f64, 14>, SVector<f64, 6>) {
    let ranges = [(-0.5, 1.5), (-0.3, 0.9), (-0.6, 0.6), (0.2, 2.2)];
    let x = SVector::<f64, 14>::from_fn(|i, _| match i {
        0..4 => rng.random_range(ranges[i].0..ranges[i].1),
        4..8 => rng.random_range(-2.0..2.0),
        _ => rng.random_range(0.0..1.0),
    });
    (x, SVector::from_fn(|_, _| rng.random_range(0.0..1.0)))
}

fn split(x: &SVector<f64, 14>) -> (SVector<f64, 4>, SVector<f64, 4>, SVector<f64, 6>) {
    (
        x.fixed_rows::<4>(0).into(),
        x.fixed_rows::<4>(4).into(),
        x.fixed_rows::<6>(8).into(),
    )
}

#[test]
fn the_generated_arm_has_the_models_muscles() {
    let m = model();
    let names: Vec<&str> = m.muscles.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        <HumanArm as Musculoskeletal<f64, 4, 6, 14>>::MUSCLE_NAMES.to_vec(),
        names
    );
    assert_eq!(HumanArm::<f64>::MUSCLES, 6);
    assert_eq!(HumanArm::<f64>::STATE, 14);
    assert_eq!(
        <HumanArm as Musculoskeletal<f64, 4, 6, 14>>::TENDON,
        TendonCompliance::Rigid
    );
    let slack = HumanArm::default().tendon_slack_lengths();
    for (i, s) in m.muscles.iter().enumerate() {
        assert_eq!(slack[i], s.tendon_slack_length);
    }
}

#[test]
fn state_derivative_paths_and_forces_equal_the_numeric_model_on_the_reference_chain() {
    let arm = HumanArm::default();
    let numeric = numeric();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut checked = 0;
    for _ in 0..200 {
        let (x, e) = draw(&mut rng);
        let (q, qd, a) = split(&x);
        let Ok(want) = numeric.rigid_tendon_rate(&q, &qd, &a, &e, &SVector::zeros()) else {
            // A muscle shorter than its tendon: the generated arm refuses it too.
            assert!(arm.try_state_derivative(&x, &e).is_err());
            continue;
        };
        checked += 1;
        let paths = arm.muscle_paths(&q);
        close("lengths", &paths.lengths, &want.muscles.lengths, 1e-12);
        close(
            "moment arms",
            &paths.moment_arms,
            &want.muscles.moment_arms,
            1e-12,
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
        let f = arm.try_state_derivative(&x, &e).unwrap();
        let want_f = SVector::<f64, 14>::from_fn(|i, _| match i {
            0..4 => qd[i],
            4..8 => want.qdd[i - 4],
            _ => want.activation_rate[i - 8],
        });
        close("f", &f, &want_f, 1e-12);
        close("unchecked f", &arm.state_derivative(&x, &e), &f, 0.0);
    }
    assert!(checked > 100, "only {checked} valid states");
}

#[test]
fn moment_arms_and_their_derivatives_equal_central_differences() {
    let arm = HumanArm::default();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let h = 1e-6;
    for _ in 0..20 {
        let (x, _) = draw(&mut rng);
        let q: SVector<f64, 4> = x.fixed_rows::<4>(0).into();
        let (paths, darms) = arm.muscle_path_derivatives(&q);
        close("paths", &paths.lengths, &arm.muscle_lengths(&q), 0.0);
        close("arms", &paths.moment_arms, &arm.moment_arms(&q), 0.0);
        for j in 0..4 {
            let (mut up, mut down) = (q, q);
            up[j] += h;
            down[j] -= h;
            // r = −∂l/∂q.
            let dl = (arm.muscle_lengths(&up) - arm.muscle_lengths(&down)) / (2.0 * h);
            let dr = (arm.moment_arms(&up) - arm.moment_arms(&down)) / (2.0 * h);
            for i in 0..6 {
                let r = paths.moment_arms[(j, i)];
                assert!(
                    (r + dl[i]).abs() < 1e-8,
                    "r{i}{j} = {r}, −∂l/∂q = {}",
                    -dl[i]
                );
                for k in 0..4 {
                    let (got, fd) = (darms[i][(k, j)], dr[(k, i)]);
                    assert!((got - fd).abs() < 1e-7, "∂r{i}{k}/∂q{j}: {got} vs {fd}");
                }
            }
        }
        for d in &darms {
            close("∂r/∂q symmetric", d, &d.transpose(), 1e-13);
        }
    }
}

#[test]
fn jacobians_equal_dual_numbers_and_central_differences() {
    let arm = HumanArm::default();
    let numeric = numeric();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut checked = 0;
    while checked < 12 {
        let (x, _) = draw(&mut rng);
        // Away from e = a, where the Thelen activation law switches its time constant.
        let e = SVector::<f64, 6>::from_fn(|i, _| (x[8 + i] + rng.random_range(0.1..0.4)).min(1.0));
        let Ok((_, dual)) = numeric.state_jacobian(Tendon::Rigid, &x, &e) else {
            continue;
        };
        if e.iter().zip(x.rows(8, 6).iter()).any(|(e, a)| e <= a) {
            continue;
        }
        checked += 1;
        let j = arm.state_jacobian(&x, &e).unwrap();
        close("f", &j.rate, &arm.state_derivative(&x, &e), 1e-13);
        close("∂f/∂x vs dual numbers", &j.dfdx, &dual, 1e-9);
        let h = 1e-6;
        let f = |x: &SVector<f64, 14>, e: &SVector<f64, 6>| arm.state_derivative(x, e);
        let fd_x = SMatrix::<f64, 14, 14>::from_fn(|r, c| {
            let step = h * x[c].abs().max(1e-2);
            let (mut up, mut down) = (x, x);
            up[c] += step;
            down[c] -= step;
            (f(&up, &e)[r] - f(&down, &e)[r]) / (2.0 * step)
        });
        let scale = j.dfdx.abs().max().max(1.0);
        for r in 0..14 {
            for c in 0..14 {
                let (a, b) = (j.dfdx[(r, c)], fd_x[(r, c)]);
                assert!((a - b).abs() <= 1e-6 * scale, "∂f{r}/∂x{c}: {a} vs {b}");
            }
        }
        let fd_e = SMatrix::<f64, 14, 6>::from_fn(|r, c| {
            let (mut up, mut down) = (e, e);
            up[c] += h;
            down[c] -= h;
            (f(&x, &up)[r] - f(&x, &down)[r]) / (2.0 * h)
        });
        let scale = j.dfde.abs().max().max(1.0);
        for r in 0..14 {
            for c in 0..6 {
                let (a, b) = (j.dfde[(r, c)], fd_e[(r, c)]);
                assert!((a - b).abs() <= 1e-6 * scale, "∂f{r}/∂e{c}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn muscle_power_is_minus_the_joint_power() {
    // τ_muscles·q̇ = Σᵢ Fᵢ rᵢ·q̇ = −Σᵢ Fᵢ l̇ᵢ with l̇ from differences of l(q(t)) along q̇,
    // independent of the moment arms.
    let arm = HumanArm::default();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut checked = 0;
    for _ in 0..100 {
        let (x, _) = draw(&mut rng);
        if arm.check_state(&x, &SVector::zeros()).is_err() {
            continue;
        }
        checked += 1;
        let (q, qd, _) = split(&x);
        let h = 1e-6;
        let ldot =
            (arm.muscle_lengths(&(q + qd * h)) - arm.muscle_lengths(&(q - qd * h))) / (2.0 * h);
        let joint = arm.muscle_torques(&x).dot(&qd);
        let muscle = -arm.muscle_forces(&x).dot(&ldot);
        assert!(
            (joint - muscle).abs() < 1e-6 * joint.abs().max(1.0),
            "τ·q̇ = {joint}, −ΣF·l̇ = {muscle}"
        );
    }
    assert!(checked > 50, "only {checked} valid states");
}

#[test]
fn lanes_equal_the_scalar_code_and_mask_a_bad_state_alone() {
    let arm = HumanArm::default();
    let lanes = HumanArm::into_lanes([&arm; 4]);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut worst = 0.0f64;
    for _ in 0..10 {
        let states: [(SVector<f64, 14>, SVector<f64, 6>); 4] = core::array::from_fn(|_| {
            loop {
                let (x, e) = draw(&mut rng);
                if arm.try_state_derivative(&x, &e).is_ok() {
                    break (x, e);
                }
            }
        });
        let x = pack(states.each_ref().map(|s| &s.0));
        let mut e = pack(states.each_ref().map(|s| &s.1));
        let (rate, ok) = lanes.simd_state_derivative(&x, &e);
        assert_eq!(mask_lanes(ok), [true; 4]);
        for (k, (xs, es)) in states.iter().enumerate() {
            let scalar = arm.try_state_derivative(xs, es).unwrap();
            worst = worst.max((lane_of(&rate, k) - scalar).amax() / scalar.amax().max(1.0));
        }
        // An excitation above 1 in lane 2 only.
        let mut bad = states[2].1;
        bad[3] = 1.5;
        e[3] = WideF64x4::from([states[0].1[3], states[1].1[3], bad[3], states[3].1[3]]);
        let (again, ok) = lanes.simd_state_derivative(&x, &e);
        assert_eq!(mask_lanes(ok), [true, true, false, true]);
        for k in [0, 1, 3] {
            assert_eq!(lane_of(&again, k), lane_of(&rate, k));
        }
    }
    assert!(
        worst <= 1e-12,
        "lanes differ from the scalar code by {worst:e}"
    );
}
