//! RADAU5's structured Jacobian of an arm, `J = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`
//! ([`SecondOrderJacobian`], from the arm's closed-form derivatives), against the dense
//! `2N × 2N` Jacobian of the right-hand side `ẋ = (q̇, q̈)` by central differences; and its
//! reduced `N × N` shifted solves against LU solves of the dense `σ I − J`.
//!
//! Oracles: central differences `(f(x + δeₖ) − f(x − δeₖ)) / 2δ` of the arm's own forward
//! dynamics (error `O(δ²)`), and LU with partial pivoting of the full matrix.

use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector2};
use armdyn_runtime::reference::TwoLinkClosedForm;
use armdyn_runtime::{ConstantTorque, TorqueInput};
use armdyn_sim::ode::OdeSystem;
use armdyn_sim::radau::{DenseJacobian, SecondOrderJacobian, ShiftedSystems};
use armdyn_sim::{ArmSystem, JacobianSource, arm_jacobian};

/// The dense Jacobian `∂f/∂x` of the arm's right-hand side at `(t, q, q̇)`, the state
/// flattened as `[q; q̇]`, by central differences with `δ = 10⁻⁵ max(1, |xₖ|)`.
fn dense_by_differences<I: TorqueInput<f64, 2>>(
    arm: &TwoLinkClosedForm<f64>,
    input: &I,
    t: f64,
    x: &SMatrix<f64, 2, 2>,
) -> SMatrix<f64, 4, 4> {
    let system = ArmSystem { arm, input };
    let mut j = SMatrix::<f64, 4, 4>::zeros();
    for k in 0..4 {
        let delta = 1e-5 * x[k].abs().max(1.0);
        let (mut plus, mut minus) = (*x, *x);
        plus[k] += delta;
        minus[k] -= delta;
        let df = (system.rhs(t, &plus).unwrap() - system.rhs(t, &minus).unwrap()) / (2.0 * delta);
        for i in 0..4 {
            j[(i, k)] = df[i];
        }
    }
    j
}

/// `[[0, I], [A, B]]`.
fn full(j: &SecondOrderJacobian<2>) -> SMatrix<f64, 4, 4> {
    let mut m = SMatrix::<f64, 4, 4>::zeros();
    for i in 0..2 {
        m[(i, 2 + i)] = 1.0;
        for k in 0..2 {
            m[(2 + i, k)] = j.dqdd_dq[(i, k)];
            m[(2 + i, 2 + k)] = j.dqdd_dqd[(i, k)];
        }
    }
    m
}

/// States away from any symmetry: both joints bent, both moving.
const STATES: [([f64; 2], [f64; 2]); 3] = [
    ([0.3, 1.1], [0.7, -1.3]),
    ([2.5, -0.4], [-2.0, 0.5]),
    ([-1.2, 2.9], [0.1, 3.0]),
];

fn check_against_differences<I: TorqueInput<f64, 2>>(input: &I, source: JacobianSource) {
    let arm = TwoLinkClosedForm::<f64>::default();
    for (k, (q, qd)) in STATES.iter().enumerate() {
        let (q, qd) = (Vector2::from(*q), Vector2::from(*qd));
        let t = 0.4;
        let (structured, used) = arm_jacobian(&arm, input, t, &q, &qd).unwrap();
        assert_eq!(used, source);
        let x = SMatrix::<f64, 2, 2>::from_columns(&[q, qd]);
        let dense = dense_by_differences(&arm, input, t, &x);
        let scale = dense.amax().max(1.0);
        let error = (full(&structured) - dense).amax() / scale;
        println!("state {k}: |J_structured − J_differences| / |J| = {error:.2e}");
        // Central differences at δ = 1e-5 are good to about δ² |f'''| ≈ 1e-9.
        assert!(
            error < 1e-7,
            "state {k}: structured\n{}\ndense\n{dense}",
            full(&structured)
        );
        // The top rows are exactly [0, I].
        assert_eq!(
            dense.fixed_view::<2, 2>(0, 0),
            SMatrix::<f64, 2, 2>::zeros()
        );
    }
}

#[test]
fn the_structured_jacobian_equals_central_differences_under_a_constant_torque() {
    check_against_differences(
        &ConstantTorque(Vector2::new(0.5, -0.3)),
        JacobianSource::Analytic,
    );
}

#[test]
fn the_structured_jacobian_equals_central_differences_under_a_state_feedback() {
    // A PD-like feedback with time dependence, which has no closed-form derivatives: ∂τ/∂(q, q̇)
    // by forward differences of τ, the arm's part in closed form.
    let feedback = |t: f64, q: &SVector<f64, 2>, qd: &SVector<f64, 2>| {
        Vector2::new(
            -40.0 * (q[0] - 1.0) - 5.0 * qd[0] + t.sin(),
            -25.0 * q[1].sin() - 3.0 * qd[1] * qd[1].abs(),
        )
    };
    check_against_differences(&feedback, JacobianSource::AnalyticArm);
}

#[test]
fn the_reduced_shifted_solves_equal_dense_lu_solves() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let input = ConstantTorque(Vector2::new(0.5, -0.3));
    // RADAU5's shifts γ/h, (α ± iβ)/h for steps from 1 s to 1 µs.
    let (gamma, alpha, beta) = (
        3.637_834_252_744_496,
        2.681_082_873_627_752,
        3.050_430_199_247_411,
    );
    for (q, qd) in STATES {
        let (q, qd) = (Vector2::from(q), Vector2::from(qd));
        let (structured, _) = arm_jacobian(&arm, &input, 0.0, &q, &qd).unwrap();
        let dense = DenseJacobian(full(&structured));
        for h in [1.0, 1e-2, 1e-4, 1e-6] {
            let (g, a, b) = (gamma / h, alpha / h, beta / h);
            let reduced = structured.factor(g, a, b).unwrap();
            let lu = dense.factor(g, a, b).unwrap();
            let r = SMatrix::<f64, 2, 2>::new(0.3, -1.0, 2.0, 0.7);
            let i = SMatrix::<f64, 2, 2>::new(-0.4, 1.5, 0.2, -2.2);
            let flat =
                |m: &SMatrix<f64, 2, 2>| SMatrix::<f64, 4, 1>::from_column_slice(m.as_slice());
            let real = SecondOrderJacobian::solve_real(&reduced, &r);
            let real_dense = DenseJacobian::solve_real(&lu, &flat(&r));
            let (re, im) = SecondOrderJacobian::solve_complex(&reduced, &r, &i);
            let (re_dense, im_dense) = DenseJacobian::solve_complex(&lu, &flat(&r), &flat(&i));
            // Both solve to rounding: relative to the solution, and, where a short step makes
            // σ large, to ε relative to `r` (the reduction's `v = σ u − r` cancels there).
            let size = real_dense.amax().max(re_dense.amax()).max(im_dense.amax());
            let allowed = 1e-12 * size + 1e-15 * r.amax().max(i.amax());
            for (name, a, b) in [
                ("real", flat(&real), real_dense),
                ("complex, real part", flat(&re), re_dense),
                ("complex, imaginary part", flat(&im), im_dense),
            ] {
                let error = (a - b).amax();
                assert!(
                    error <= allowed,
                    "h = {h:e}, {name}: {a} vs {b} ({error:e} > {allowed:e})"
                );
            }
            // The dense solve is the oracle: it solves (γ I − J) w = r.
            let m = SMatrix::<f64, 4, 4>::identity() * g - dense.0;
            let residual = (m * real_dense - flat(&r)).amax();
            assert!(
                residual < 1e-14 * g * real_dense.amax() + 1e-15,
                "h = {h:e}: {residual:e}"
            );
        }
    }
}
