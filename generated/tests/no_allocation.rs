//! Every method of `ArmDynamics` (and of `ArmDerivatives` where generated: up to six joints) on
//! every generated arm — the shipped models and the chains of 2 to 10 links, and the spatial
//! arms with their `HandKinematics<…, 3>` and `TipPose` — and every method of the generated
//! regressors (`ArmRegressor`) runs without a heap allocation, and so
//! does a simulation loop on each.
//!
//! A counting global allocator counts the allocations of the calling thread only, so the test
//! harness's own threads do not disturb the count.

use std::hint::black_box;

use armdyn_test_support::{ThreadCounting, allocations_during};

use armdyn_generated::chains::*;
use armdyn_generated::spatial::{HumanArm, Panda, Puma560, Scara, Spatial3, Spatial5, Ur5};
use armdyn_generated::{
    Arm26, Arm26Paths, DoublePendulum, OneLinkArm, ThreeLinkArm, TwoLinkArm, Uno1989,
};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDerivatives, PlanarArm, SpatialArm};

#[global_allocator]
static GLOBAL: ThreadCounting = ThreadCounting;

/// A state away from every symmetry (distinct angles and rates).
fn state<const N: usize>() -> [SVector<f64, N>; 3] {
    [
        SVector::from_fn(|i, _| 0.3 + 0.1 * i as f64),
        SVector::from_fn(|i, _| 1.0 - 0.2 * i as f64),
        SVector::from_fn(|i, _| -0.5 + 0.3 * i as f64),
    ]
}

/// Calls every method of `ArmDynamics` once, on good and bad (NaN) input, then runs 100
/// semi-implicit Euler steps, keeping every result alive.
fn exercise<A: PlanarArm<f64, N>, const N: usize>(arm: &A) {
    let [q, qd, qdd] = state::<N>().map(black_box);
    black_box(arm.mass_matrix(&q));
    black_box(arm.coriolis(&q, &qd));
    black_box(arm.coriolis_matrix(&q, &qd));
    black_box(arm.gravity(&q));
    black_box(arm.damping(&qd));
    black_box(arm.kinetic_energy(&q, &qd));
    black_box(arm.potential_energy(&q));
    black_box(arm.total_energy(&q, &qd));
    black_box(arm.hand_position(&q));
    black_box(arm.hand_jacobian(&q));
    black_box(arm.hand_jacobian_dot(&q, &qd));
    black_box(arm.com_positions(&q));
    black_box(arm.joint_positions(&q));
    black_box(arm.bias_forces(&q, &qd));
    let tau = black_box(arm.inverse_dynamics(&q, &qd, &qdd));
    black_box(arm.forward_dynamics(&q, &qd, &tau));
    black_box(arm.try_forward_dynamics(&q, &qd, &tau)).expect("a regular state");
    let mut nan = q;
    nan[0] = f64::NAN;
    black_box(arm.forward_dynamics(&nan, &qd, &tau));
    assert!(black_box(arm.try_forward_dynamics(&nan, &qd, &tau)).is_err());
    let (mut q, mut qd) = (q, qd);
    for _ in 0..100 {
        qd += arm.forward_dynamics(&q, &qd, &tau) * 1e-3;
        q += qd * 1e-3;
    }
    black_box((q, qd));
}

/// Every method of a spatial arm (dynamics, 3-D kinematics, tip pose) once, on good and bad
/// (NaN) input, then 100 semi-implicit Euler steps.
fn exercise_spatial<A: SpatialArm<f64, N>, const N: usize>(arm: &A) {
    let [q, qd, qdd] = state::<N>().map(black_box);
    black_box(arm.mass_matrix(&q));
    black_box(arm.coriolis(&q, &qd));
    black_box(arm.coriolis_matrix(&q, &qd));
    black_box(arm.gravity(&q));
    black_box(arm.damping(&qd));
    black_box(arm.kinetic_energy(&q, &qd));
    black_box(arm.potential_energy(&q));
    black_box(arm.total_energy(&q, &qd));
    black_box(arm.hand_position(&q));
    black_box(arm.hand_jacobian(&q));
    black_box(arm.hand_jacobian_dot(&q, &qd));
    black_box(arm.com_positions(&q));
    black_box(arm.joint_positions(&q));
    black_box(arm.tip_pose(&q));
    black_box(arm.tip_jacobian(&q));
    black_box(arm.tip_jacobian_dot(&q, &qd));
    black_box(arm.bias_forces(&q, &qd));
    let tau = black_box(arm.inverse_dynamics(&q, &qd, &qdd));
    black_box(arm.forward_dynamics(&q, &qd, &tau));
    black_box(arm.try_forward_dynamics(&q, &qd, &tau)).expect("a regular state");
    let mut nan = q;
    nan[0] = f64::NAN;
    black_box(arm.forward_dynamics(&nan, &qd, &tau));
    assert!(black_box(arm.try_forward_dynamics(&nan, &qd, &tau)).is_err());
    let (mut q, mut qd) = (q, qd);
    for _ in 0..100 {
        qd += arm.forward_dynamics(&q, &qd, &tau) * 1e-3;
        q += qd * 1e-3;
    }
    black_box((q, qd));
}

/// Both methods of `ArmDerivatives`, on good and bad (NaN) input.
fn exercise_derivatives<A: ArmDerivatives<f64, N>, const N: usize>(arm: &A) {
    let [q, qd, qdd] = state::<N>().map(black_box);
    let d = black_box(arm.inverse_dynamics_derivatives(&q, &qd, &qdd));
    black_box(arm.forward_dynamics_derivatives(&q, &qd, &d.tau)).expect("a regular state");
    let mut nan = q;
    nan[0] = f64::NAN;
    assert!(black_box(arm.forward_dynamics_derivatives(&nan, &qd, &d.tau)).is_err());
}

fn assert_no_allocation(name: &str, f: impl FnOnce()) {
    assert_eq!(allocations_during(f), 0, "{name} allocated");
}

#[test]
fn no_generated_method_allocates() {
    // The counter itself works.
    assert!(allocations_during(|| drop(black_box(vec![1u8; 16]))) >= 1);

    macro_rules! dynamics {
        ($($arm:ident),*) => {
            $(assert_no_allocation(stringify!($arm), || exercise(&$arm::default()));)*
        };
    }
    macro_rules! derivatives {
        ($($arm:ident),*) => {
            $(assert_no_allocation(
                concat!(stringify!($arm), " derivatives"),
                || exercise_derivatives(&$arm::default()),
            );)*
        };
    }
    dynamics!(
        OneLinkArm,
        TwoLinkArm,
        ThreeLinkArm,
        DoublePendulum,
        Uno1989,
        Arm26,
        Arm26Paths,
        Arm26Elastic,
        Muscle1
    );
    dynamics!(
        Chain2, Chain3, Chain4, Chain5, Chain6, Chain7, Chain8, Chain9, Chain10
    );
    // Derivatives are generated up to six joints: every such model is exercised.
    derivatives!(
        OneLinkArm,
        TwoLinkArm,
        ThreeLinkArm,
        DoublePendulum,
        Uno1989,
        Arm26,
        Arm26Paths,
        Arm26Elastic,
        Muscle1
    );
    derivatives!(Chain2, Chain3, Chain4, Chain5, Chain6);
    macro_rules! spatial {
        ($($arm:ident),*) => {
            $(assert_no_allocation(stringify!($arm), || exercise_spatial(&$arm::default()));)*
        };
    }
    spatial!(HumanArm, Scara, Puma560, Ur5, Panda, Spatial3, Spatial5);
    // Spatial arms up to six joints have derivatives too.
    derivatives!(HumanArm, Scara, Puma560, Ur5, Spatial3, Spatial5);
    let with = models_with_derivatives();
    assert_eq!(
        with.len(),
        14,
        "models with generated derivatives: {with:?}"
    );
}

/// The models (shipped and chains) whose generated code has `inverse_dynamics_derivatives`,
/// read from the operation counts (a model without them shows `—` in that column).
fn models_with_derivatives() -> Vec<String> {
    let table = armdyn_generated::OP_COUNTS;
    let header: Vec<&str> = table.lines().next().expect("a header").split('|').collect();
    let column = header
        .iter()
        .position(|c| c.trim() == "inverse_dynamics_derivatives")
        .expect("a derivatives column");
    table
        .lines()
        .skip(2)
        .filter_map(|row| {
            let cells: Vec<&str> = row.split('|').collect();
            (cells.get(column)?.trim() != "—").then(|| cells[1].trim().to_string())
        })
        .collect()
}

/// The musculoskeletal methods of a generated arm with muscles at a valid state `x` under
/// excitations `e`: lengths, moment arms, forces, torques, `f(x, e)` checked and unchecked, and
/// the Jacobians (an undefined state's error message is the one thing that allocates).
fn exercise_muscles<A, const N: usize, const K: usize, const X: usize>(
    arm: &A,
    x: SVector<f64, X>,
    e: SVector<f64, K>,
) where
    A: armdyn_runtime::Musculoskeletal<f64, N, K, X>,
{
    let (x, e) = (black_box(x), black_box(e));
    let q = SVector::<f64, N>::from_fn(|i, _| x[i]);
    black_box(arm.muscle_lengths(&q));
    black_box(arm.moment_arms(&q));
    black_box(arm.muscle_path_derivatives(&q));
    black_box(arm.muscle_forces(&x));
    black_box(arm.muscle_torques(&x));
    black_box(arm.state_derivative(&x, &e));
    black_box(arm.try_state_derivative(&x, &e)).expect("a valid state");
    black_box(arm.state_jacobian(&x, &e)).expect("a valid state");
}

#[test]
fn no_musculoskeletal_method_allocates() {
    let rigid = |q1: f64, q2: f64| {
        SVector::<f64, 10>::from_fn(|i, _| [q1, q2, 0.3, -0.2, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6][i])
    };
    let e = SVector::<f64, 6>::repeat(0.4);
    let (arm26, paths, elastic) = (
        Arm26::default(),
        Arm26Paths::default(),
        Arm26Elastic::default(),
    );
    // Elastic fibres at a tendon length just above slack.
    let mut x = SVector::<f64, 16>::zeros();
    x[0] = 2.4;
    x[1] = 1.6;
    let lengths = armdyn_runtime::Musculoskeletal::<f64, 2, 6, 16>::muscle_lengths(
        &elastic,
        &SVector::<f64, 2>::new(2.4, 1.6),
    );
    let slack = [0.039, 0.066, 0.172, 0.187, 0.204, 0.217];
    let optimal = [0.134, 0.140, 0.092, 0.093, 0.137, 0.127];
    for i in 0..6 {
        x[4 + i] = 0.3;
        x[10 + i] = (lengths[i] - 1.002 * slack[i]) / optimal[i];
    }
    assert_no_allocation("Arm26 muscles", || {
        exercise_muscles(&arm26, rigid(2.4, 1.6), e)
    });
    assert_no_allocation("Arm26Paths muscles", || {
        exercise_muscles(&paths, rigid(0.5, 1.2), e)
    });
    assert_no_allocation("Arm26Elastic muscles", || exercise_muscles(&elastic, x, e));
    // The spatial human arm: q = (0.3, 0.2, 0.1, 1.2), where every muscle is longer than its
    // tendon.
    let human = armdyn_generated::spatial::HumanArm::default();
    let hx = SVector::<f64, 14>::from_fn(|i, _| {
        [
            0.3, 0.2, 0.1, 1.2, 0.5, -0.4, 0.3, -0.2, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6,
        ][i]
    });
    assert_no_allocation("HumanArm muscles", || exercise_muscles(&human, hx, e));
    // Four states per call on lanes.
    use armdyn_runtime::lanes::pack;
    use armdyn_runtime::{IntoLanes, SimdMusculoskeletal};
    let lanes = Arm26::into_lanes([&arm26; 4]);
    let xs = [
        rigid(2.4, 1.6),
        rigid(2.2, 1.4),
        rigid(2.6, 1.8),
        rigid(2.0, 1.2),
    ];
    let (lx, le) = (pack(xs.each_ref()), pack([&e; 4]));
    assert_no_allocation("Arm26 muscles on lanes", || {
        black_box(lanes.simd_state_derivative(black_box(&lx), black_box(&le)));
    });
}

/// Every method of `ArmRegressor`, once.
fn exercise_regressor<R, const N: usize, const P: usize, const B: usize>(r: &R)
where
    R: armdyn_runtime::ArmRegressor<f64, N, P, B>,
{
    let [q, qd, qdd] = state::<N>().map(black_box);
    black_box(r.regressor(&q, &qd, &qdd));
    black_box(r.base_regressor(&q, &qd, &qdd));
    let pi = black_box(r.standard_parameters());
    black_box(r.base_parameters_of(&pi));
    black_box(r.base_parameters());
    black_box(r.regressor_torques(&q, &qd, &qdd));
    black_box(&R::STANDARD);
    black_box(&R::BASE);
}

#[test]
fn no_regressor_method_allocates() {
    use armdyn_generated::regressors::{PandaRegressor, TwoLinkArmRegressor, Ur5Regressor};
    assert_no_allocation("TwoLinkArmRegressor", || {
        exercise_regressor(&TwoLinkArmRegressor::new())
    });
    assert_no_allocation("Ur5Regressor", || exercise_regressor(&Ur5Regressor::new()));
    assert_no_allocation("PandaRegressor", || {
        exercise_regressor(&PandaRegressor::new())
    });
}
