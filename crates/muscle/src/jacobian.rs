//! The Jacobian `∂f/∂x` of a muscle-driven arm's state derivative, exactly: the muscles by
//! forward-mode dual numbers (one pass with a vector of `M` derivative directions), the
//! skeleton by its analytic [`ArmDerivatives`] (forward dynamics by implicit differentiation).
//!
//! For `x = (q, q̇, a[, l̃ᴹ])` and `q̈ = FD(q, q̇, τ_m(x))`:
//! `∂q̈/∂x = [∂FD/∂q, ∂FD/∂q̇, 0…] + M⁻¹ ∂τ_m/∂x`; `∂ȧᵢ/∂aᵢ` from the activation law;
//! `∂(dl̃ᴹᵢ/dt)/∂x` through `lᵢ(q)`, `aᵢ` and `l̃ᴹᵢ`; `∂q/∂q̇ = I`.

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::DualSVec64;

use armdyn_runtime::ArmDerivatives;

use crate::arm::{
    MuscleArmError, MuscleArmRate, MuscleDrivenArm, StateSizeError, Tendon, split_state,
};
use crate::paths::MusclePath;

/// Why the Jacobian could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JacobianError {
    /// `M` is not `2N + K` (rigid) or `2N + 2K` (elastic).
    #[error(transparent)]
    StateSize(#[from] StateSizeError),
    /// The state derivative itself failed.
    #[error(transparent)]
    State(#[from] MuscleArmError),
}

fn seeded<const M: usize>(value: f64, index: usize) -> DualSVec64<M> {
    DualSVec64::from_re(value).derivative(index)
}

fn gradient<const M: usize>(x: &DualSVec64<M>) -> SVector<f64, M> {
    x.eps.unwrap_generic(Const::<M>, U1)
}

impl<A, P, const N: usize, const K: usize> MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
    A: ArmDerivatives<f64, N>,
{
    /// The state derivative at `x` (stacked as in [`crate::simulate`]) under excitations `e`
    /// and its Jacobian `∂f/∂x` (`M × M`).
    ///
    /// # Errors
    ///
    /// A state size that does not fit, or the errors of the state derivative.
    pub fn state_jacobian<const M: usize>(
        &self,
        tendon: Tendon,
        x: &SVector<f64, M>,
        e: &SVector<f64, K>,
    ) -> Result<(MuscleArmRate<f64, N, K>, SMatrix<f64, M, M>), JacobianError> {
        tendon.check_state_size(N, K, M)?;
        Ok(self.checked_state_jacobian(tendon, x, e)?)
    }

    /// [`state_jacobian`](Self::state_jacobian) for a state whose size has been checked.
    pub(crate) fn checked_state_jacobian<const M: usize>(
        &self,
        tendon: Tendon,
        x: &SVector<f64, M>,
        e: &SVector<f64, K>,
    ) -> Result<(MuscleArmRate<f64, N, K>, SMatrix<f64, M, M>), MuscleArmError> {
        let (q, qd, a, fiber) = split_state::<N, K, M>(tendon, x);
        let rate = self.tendon_rate(tendon, &q, &qd, &a, &fiber, e, &SVector::zeros())?;

        // The muscles with every state entry as a derivative direction.
        let qv = SVector::<DualSVec64<M>, N>::from_fn(|i, _| seeded(q[i], i));
        let qdv = SVector::<DualSVec64<M>, N>::from_fn(|i, _| seeded(qd[i], N + i));
        let av = SVector::<DualSVec64<M>, K>::from_fn(|i, _| seeded(a[i], 2 * N + i));
        // (Fibre lengths are states, and derivative directions, with elastic tendons only.)
        let fv = SVector::<DualSVec64<M>, K>::from_fn(|i, _| match tendon {
            Tendon::Rigid => DualSVec64::from_re(0.0),
            Tendon::Elastic => seeded(fiber[i], 2 * N + K + i),
        });
        let (muscles, fiber_rates) = self.tendon_forces(tendon, &qv, &qdv, &av, &fv)?;
        let torque = muscles.torque;
        let fd = self
            .skeleton
            .forward_dynamics_derivatives(&q, &qd, &rate.muscles.torque)?;

        let mut jac = SMatrix::<f64, M, M>::zeros();
        for j in 0..N {
            jac[(j, N + j)] = 1.0;
        }
        // ∂q̈/∂x = M⁻¹ ∂τ_m/∂x + the skeleton's own ∂FD/∂q, ∂FD/∂q̇.
        let dtau = SMatrix::<f64, N, M>::from_fn(|j, c| gradient(&torque[j])[c]);
        let dqdd = fd.dqdd_dtau * dtau;
        for j in 0..N {
            for c in 0..M {
                jac[(N + j, c)] = dqdd[(j, c)];
            }
            for c in 0..N {
                jac[(N + j, c)] += fd.dqdd_dq[(j, c)];
                jac[(N + j, N + c)] += fd.dqdd_dqd[(j, c)];
            }
        }
        for i in 0..K {
            let d = self.activation.rate(
                DualSVec64::<1>::from_re(a[i]).derivative(0),
                DualSVec64::from_re(e[i]),
            );
            jac[(2 * N + i, 2 * N + i)] = gradient(&d)[0];
        }
        if tendon == Tendon::Elastic {
            for i in 0..K {
                let g = gradient(&fiber_rates[i]);
                for c in 0..M {
                    jac[(2 * N + K + i, c)] = g[c];
                }
            }
        }
        Ok((rate, jac))
    }
}
