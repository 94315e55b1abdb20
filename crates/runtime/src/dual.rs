//! [`ArmDerivatives`] for any arm whose dynamics are generic over the scalar: `∂τ/∂q` and
//! `∂τ/∂q̇` of inverse dynamics by forward-mode dual numbers.
//!
//! With `qₖ ↦ qₖ + ε` (`ε² = 0`) every quantity computed from `q` carries its derivative in
//! `qₖ` exactly, so one evaluation of `τ = ID(q + eₖ ε, q̇, q̈)` in [`Dual64`] gives column
//! `k` of `∂τ/∂q` as the `ε` parts (no truncation error, unlike differences); likewise with
//! `q̇ₖ + ε` for `∂τ/∂q̇`. That is `2N` evaluations of inverse dynamics in dual arithmetic per
//! state. Arms whose derivatives are generated in closed form (planar arms and spatial chains
//! of up to six joints) implement [`ArmDerivatives`] themselves and need none of this; it is
//! for the others (the runtime's [`SpatialChain`], chains longer than the generated
//! derivatives, hand-written arms).

use nalgebra::{IsometryMatrix3, SMatrix, SVector};
pub use num_dual::Dual64;

use crate::derivatives::{ArmDerivatives, InverseDerivatives};
use crate::dynamics::ArmDynamics;
use crate::kinematics::{HandKinematics, TipPose};
use crate::reference::spatial::SpatialChain;

/// An arm in `f64` with the same arm in [`Dual64`] beside it: the `f64` arm answers every
/// dynamics and kinematics query, the dual one gives the derivatives
/// ([`ArmDerivatives::inverse_dynamics_derivatives`], see the [module docs](self)).
///
/// The two must describe the same arm (the same parameters in two scalar types); the
/// constructors that build the dual arm themselves ([`DualDerivatives::spatial`]) guarantee
/// it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualDerivatives<A, B> {
    arm: A,
    dual: B,
}

impl<A, B> DualDerivatives<A, B> {
    /// `arm` with `dual`, the same arm over [`Dual64`].
    pub fn new(arm: A, dual: B) -> Self {
        DualDerivatives { arm, dual }
    }

    /// The `f64` arm.
    pub fn arm(&self) -> &A {
        &self.arm
    }

    /// The dual-number arm.
    pub fn dual(&self) -> &B {
        &self.dual
    }
}

impl<const N: usize> DualDerivatives<SpatialChain<f64, N>, SpatialChain<Dual64, N>> {
    /// A spatial chain with its derivatives through its RNEA in dual numbers.
    pub fn spatial(chain: SpatialChain<f64, N>) -> Self {
        let dual = chain.cast::<Dual64>();
        DualDerivatives { arm: chain, dual }
    }
}

/// `∂τ/∂q` and `∂τ/∂q̇` of `arm`'s inverse dynamics at `(q, q̇, q̈)`: `2N` forward-mode passes,
/// column `k` of each from the `ε` parts of `ID` with `qₖ + ε` (or `q̇ₖ + ε`).
pub fn inverse_dynamics_partials<B: ArmDynamics<Dual64, N> + ?Sized, const N: usize>(
    arm: &B,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let lift = |v: &SVector<f64, N>, seed: Option<usize>| {
        SVector::<Dual64, N>::from_fn(|i, _| {
            Dual64::new(v[i], if seed == Some(i) { 1.0 } else { 0.0 })
        })
    };
    let (q0, qd0, qdd0) = (lift(q, None), lift(qd, None), lift(qdd, None));
    let mut by_q = SMatrix::<f64, N, N>::zeros();
    let mut by_qd = SMatrix::<f64, N, N>::zeros();
    for k in 0..N {
        let tau = arm.inverse_dynamics(&lift(q, Some(k)), &qd0, &qdd0);
        for j in 0..N {
            by_q[(j, k)] = tau[j].eps;
        }
        let tau = arm.inverse_dynamics(&q0, &lift(qd, Some(k)), &qdd0);
        for j in 0..N {
            by_qd[(j, k)] = tau[j].eps;
        }
    }
    (by_q, by_qd)
}

impl<A, B, const N: usize> ArmDynamics<f64, N> for DualDerivatives<A, B>
where
    A: ArmDynamics<f64, N>,
{
    crate::forward_arm_dynamics!(f64, N, |d| &d.arm);
}

impl<A, B, const N: usize> ArmDerivatives<f64, N> for DualDerivatives<A, B>
where
    A: ArmDynamics<f64, N>,
    B: ArmDynamics<Dual64, N>,
{
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> InverseDerivatives<f64, N> {
        let (dtau_dq, dtau_dqd) = inverse_dynamics_partials(&self.dual, q, qd, qdd);
        InverseDerivatives {
            tau: self.arm.inverse_dynamics(q, qd, qdd),
            dtau_dq,
            dtau_dqd,
            mass_matrix: self.arm.mass_matrix(q),
        }
    }
}

impl<A, B, const N: usize, const D: usize> HandKinematics<f64, N, D> for DualDerivatives<A, B>
where
    A: HandKinematics<f64, N, D>,
{
    fn hand_position(&self, q: &SVector<f64, N>) -> SVector<f64, D> {
        self.arm.hand_position(q)
    }
    fn hand_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, D, N> {
        self.arm.hand_jacobian(q)
    }
    fn hand_jacobian_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, D, N> {
        self.arm.hand_jacobian_dot(q, qd)
    }
    fn com_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, D>; N] {
        self.arm.com_positions(q)
    }
    fn joint_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, D>; N] {
        self.arm.joint_positions(q)
    }
}

impl<A, B, const N: usize> TipPose<f64, N> for DualDerivatives<A, B>
where
    A: TipPose<f64, N>,
{
    fn tip_pose(&self, q: &SVector<f64, N>) -> IsometryMatrix3<f64> {
        self.arm.tip_pose(q)
    }
    fn tip_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        self.arm.tip_jacobian(q)
    }
    fn tip_jacobian_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        self.arm.tip_jacobian_dot(q, qd)
    }
}
