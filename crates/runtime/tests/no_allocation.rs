//! Every method of `ArmDynamics`, on both reference arms, runs without a heap allocation.
//!
//! A counting global allocator counts the allocations of the calling thread only, so the test
//! harness's own threads do not disturb the count.

use std::hint::black_box;

use armdyn_test_support::{ThreadCounting, allocations_during};

use armdyn_runtime::linalg::solve_spd;
use armdyn_runtime::nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use armdyn_runtime::nalgebra::{SMatrix, SVector};
use armdyn_runtime::reference::spatial::origin_xyz_rpy;
use armdyn_runtime::reference::{
    JointKind, Rnea, SpatialChain, SpatialJoint, SpatialLink, TwoLinkClosedForm,
};
use armdyn_runtime::{ArmDynamics, PlanarArm};

#[global_allocator]
static GLOBAL: ThreadCounting = ThreadCounting;

/// Calls every method once, good and bad inputs, and keeps the results alive.
fn exercise<A: PlanarArm<f64, N>, const N: usize>(arm: &A) {
    let q = SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
    let qd = SVector::<f64, N>::from_fn(|i, _| 1.0 - 0.2 * i as f64);
    let qdd = SVector::<f64, N>::from_fn(|i, _| -0.5 + 0.3 * i as f64);
    let (q, qd, qdd) = (black_box(q), black_box(qd), black_box(qdd));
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
    black_box(arm.joint_positions(&q));
    black_box(arm.bias_forces(&q, &qd));
    let tau = black_box(arm.inverse_dynamics(&q, &qd, &qdd));
    black_box(arm.forward_dynamics(&q, &qd, &tau));
    black_box(arm.try_forward_dynamics(&q, &qd, &tau)).unwrap();
    let mut nan = q;
    nan[0] = f64::NAN;
    black_box(arm.forward_dynamics(&nan, &qd, &tau));
    assert!(black_box(arm.try_forward_dynamics(&nan, &qd, &tau)).is_err());
    // A simulation loop: 100 semi-implicit Euler steps.
    let (mut q, mut qd) = (q, qd);
    for _ in 0..100 {
        qd += arm.forward_dynamics(&q, &qd, &tau) * 1e-3;
        q += qd * 1e-3;
    }
    black_box((q, qd));
}

/// Calls every method of the spatial reference chain once.
fn exercise_spatial<const N: usize>(chain: &SpatialChain<f64, N>) {
    let q = black_box(SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.1 * i as f64));
    let qd = black_box(SVector::<f64, N>::from_fn(|i, _| 1.0 - 0.2 * i as f64));
    let qdd = black_box(SVector::<f64, N>::from_fn(|i, _| -0.5 + 0.3 * i as f64));
    black_box(chain.frames(&q));
    black_box(chain.tip_pose(&q));
    black_box(chain.com_positions(&q));
    black_box(chain.tip_jacobian(&q));
    black_box(chain.tip_jacobian_dot(&q, &qd));
    black_box(chain.point_jacobian(&q, N - 1, &Vector3::x()));
    black_box(chain.point_jacobian_dot(&q, &qd, 0, &Vector3::x()));
    black_box(chain.mass_matrix(&q));
    black_box(chain.mass_matrix_partials(&q));
    black_box(chain.mass_matrix_dot(&q, &qd));
    black_box(chain.coriolis(&q, &qd));
    black_box(chain.coriolis_matrix(&q, &qd));
    black_box(chain.gravity(&q));
    black_box(chain.damping(&qd));
    black_box(chain.bias_forces(&q, &qd));
    black_box(chain.kinetic_energy(&q, &qd));
    black_box(chain.potential_energy(&q));
    black_box(chain.total_energy(&q, &qd));
    let tau = black_box(chain.inverse_dynamics(&q, &qd, &qdd));
    black_box(chain.forward_dynamics(&q, &qd, &tau));
    black_box(chain.forward_dynamics_aba(&q, &qd, &tau));
    black_box(chain.try_forward_dynamics(&q, &qd, &tau)).unwrap();
}

fn spatial_chain<const N: usize>() -> SpatialChain<f64, N> {
    let joints = std::array::from_fn(|i| SpatialJoint {
        kind: if i % 3 == 2 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        },
        origin: origin_xyz_rpy(
            Vector3::new(0.1, -0.3, 0.05 * i as f64),
            Vector3::new(0.2, -0.4, 0.3 * i as f64),
        ),
        axis: Vector3::new(1.0, 2.0, 2.0) / 3.0,
        damping: 0.1,
    });
    let links = [SpatialLink {
        mass: 1.5,
        com: Vector3::new(0.02, -0.15, 0.01),
        inertia: Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.025),
    }; N];
    let tip = IsometryMatrix3::translation(0.0, -0.3, 0.0);
    let chain = SpatialChain::new(joints, links, Vector3::new(0.0, 0.0, -9.81), tip);
    chain.expect("a valid chain")
}

#[test]
fn no_method_allocates() {
    // The counter itself works.
    assert!(allocations_during(|| drop(black_box(vec![1u8; 16]))) >= 1);

    let two = TwoLinkClosedForm::<f64>::default();
    assert_eq!(
        allocations_during(|| exercise(&two)),
        0,
        "TwoLinkClosedForm allocated"
    );
    let rnea2 = Rnea::<f64, 2>::from(two.params);
    assert_eq!(
        allocations_during(|| exercise(&rnea2)),
        0,
        "Rnea<2> allocated"
    );
    let rnea6 = Rnea::<f64, 6>::new([1.0; 6], [0.4; 6], [0.2; 6], [0.01; 6], [0.1; 6], 9.81);
    assert_eq!(
        allocations_during(|| exercise(&rnea6)),
        0,
        "Rnea<6> allocated"
    );
    let rnea10 = Rnea::<f32, 10>::new([1.0; 10], [0.4; 10], [0.2; 10], [0.01; 10], [0.1; 10], 9.81);
    let allocated = allocations_during(|| {
        let q = SVector::<f32, 10>::repeat(0.2);
        black_box(rnea10.forward_dynamics(&q, &q, &q));
        black_box(rnea10.coriolis_matrix(&q, &q));
    });
    assert_eq!(allocated, 0, "Rnea<f32, 10> allocated");

    let spatial = spatial_chain::<6>();
    assert_eq!(
        allocations_during(|| exercise_spatial(&spatial)),
        0,
        "SpatialChain<6> allocated"
    );

    let m = SMatrix::<f64, 3, 3>::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
    let b = SMatrix::<f64, 3, 2>::new(1.0, 0.0, 0.0, 1.0, 2.0, -1.0);
    assert_eq!(
        allocations_during(|| {
            black_box(solve_spd(&m, &b)).unwrap();
        }),
        0
    );
}
