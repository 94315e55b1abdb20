//! Static optimization (as OpenSim's `StaticOptimization` tool): at one state of a motion, the
//! activations that produce the joint torques the motion needs while minimizing `Σᵢ aᵢ²`.
//!
//! With rigid tendons the tendon force is affine in the activation at a given `(q, q̇)`:
//! `Fᵢ(aᵢ) = Pᵢ + Aᵢ aᵢ` with the passive and damping part `Pᵢ = Fᵢ(0)` and the active part
//! `Aᵢ = Fᵢ(1) − Fᵢ(0) = Fᴹ_max f̃ᴹ_act f̃ᴹ_v cos α_opt`. One reserve actuator per joint adds
//! `ρ uⱼ` (`ρ` its optimal torque, N·m) where the muscles fall short. The problem is the
//! quadratic programme
//!
//! `min ½ (Σᵢ aᵢ² + Σⱼ uⱼ²)` subject to `Σᵢ rᵢ (Pᵢ + Aᵢ aᵢ) + ρ u = τ`, `0 ≤ aᵢ ≤ 1`,
//!
//! that is `min ½ |z|²` subject to `B z = b` with `z = (a, u)`, `B = [R diag(A) | ρ I]` and
//! `b = τ − R P`. It is solved exactly through its dual: for multipliers `λ ∈ ℝᴺ` the minimizer
//! is `z = clamp(Bᵀλ)` (reserves unclamped), and `λ` maximizes the concave, piecewise
//! quadratic `D(λ) = bᵀλ − Σₖ (sₖ zₖ − ½ zₖ²)`, `s = Bᵀλ`, whose gradient is `b − B z`. A
//! Newton step on the free variables' `B_F B_Fᵀ` (positive definite: the reserves are always
//! free) with backtracking on `D` converges in a finite number of active-set changes.

use nalgebra::{SMatrix, SVector};

use armdyn_runtime::ArmDynamics;

use crate::arm::{MuscleArmError, MuscleDrivenArm};
use crate::paths::MusclePath;

/// Options of [`MuscleDrivenArm::static_optimization`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticOptimization {
    /// The reserve actuators' optimal torque ρ, N·m (> 0; 1 by default, so a reserve torque of
    /// 1 N·m costs as much as one fully active muscle).
    pub reserve_optimal_torque: f64,
    /// The largest number of Newton iterations (100 by default; a few are typical).
    pub max_iterations: usize,
}

impl Default for StaticOptimization {
    fn default() -> Self {
        StaticOptimization {
            reserve_optimal_torque: 1.0,
            max_iterations: 100,
        }
    }
}

/// The solution at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticSolution<const N: usize, const K: usize> {
    /// Activations `aᵢ ∈ [0, 1]`.
    pub activations: SVector<f64, K>,
    /// Tendon forces `Fᵢ(aᵢ)`, N.
    pub forces: SVector<f64, K>,
    /// The muscles' joint torques `Σᵢ rᵢ Fᵢ`, N·m.
    pub muscle_torque: SVector<f64, N>,
    /// The reserve torques `ρ uⱼ`, N·m: what the muscles could not produce.
    pub reserve_torque: SVector<f64, N>,
    /// The objective `Σᵢ aᵢ² + Σⱼ uⱼ²`.
    pub cost: f64,
    /// Newton iterations taken.
    pub iterations: usize,
}

/// Why static optimization failed at a state.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticOptimizationError {
    /// The muscles' forces are undefined at the state.
    #[error(transparent)]
    Muscles(#[from] MuscleArmError),
    /// An invalid option.
    #[error("the reserve optimal torque {0} N·m is not positive and finite")]
    Reserve(f64),
    /// A required torque that is not a finite number.
    #[error("the required torque of joint {joint} is not finite ({value})")]
    Torque {
        /// 0-based joint index.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// The Newton matrix `ρ² I + Σ B_F B_Fᵀ` could not be factored (moment arms or forces so
    /// large that it overflows).
    #[error(
        "static optimization: the moment arms and forces are too large to solve for (the Newton matrix is not positive definite in double precision)"
    )]
    IllConditioned,
    /// The iteration limit was reached (not expected for a well-scaled problem).
    #[error("static optimization did not converge in {0} iterations")]
    NoConvergence(usize),
}

impl<A, P, const N: usize, const K: usize> MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
{
    /// The activations that produce `τ` at `(q, q̇)` with the least `Σ a²` (see the module
    /// docs), rigid tendons.
    ///
    /// # Errors
    ///
    /// Muscles without force at the state, a non-finite `τ`, a bad option, or no convergence.
    pub fn static_optimization(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        options: &StaticOptimization,
    ) -> Result<StaticSolution<N, K>, StaticOptimizationError> {
        let rho = options.reserve_optimal_torque;
        if !(rho.is_finite() && rho > 0.0) {
            return Err(StaticOptimizationError::Reserve(rho));
        }
        if let Some(joint) = tau.iter().position(|t| !t.is_finite()) {
            return Err(StaticOptimizationError::Torque {
                joint,
                value: tau[joint],
            });
        }
        let passive = self.rigid_tendon_forces(q, qd, &SVector::zeros())?;
        let full = self.rigid_tendon_forces(q, qd, &SVector::repeat(1.0))?;
        let gain = full.forces - passive.forces;
        // B = [R diag(A) | ρ I]; b = τ − R P.
        let muscles_b: SMatrix<f64, N, K> =
            SMatrix::from_fn(|j, i| passive.moment_arms[(j, i)] * gain[i]);
        let b = tau - passive.torque;
        let scale = 1.0 + b.amax() + muscles_b.amax() + rho;

        let solve = |lambda: &SVector<f64, N>| -> (SVector<f64, K>, SVector<f64, N>) {
            let a = (muscles_b.transpose() * lambda).map(|s| s.clamp(0.0, 1.0));
            (a, lambda * rho)
        };
        // D(λ) = bᵀλ − Σ (s z − ½ z²).
        let dual = |lambda: &SVector<f64, N>| -> f64 {
            let s = muscles_b.transpose() * lambda;
            let (a, u) = solve(lambda);
            let muscles: f64 = s
                .iter()
                .zip(a.iter())
                .map(|(s, z)| s * z - 0.5 * z * z)
                .sum();
            b.dot(lambda) - muscles - 0.5 * u.norm_squared()
        };
        let mut lambda = SVector::<f64, N>::zeros();
        for iteration in 0..options.max_iterations {
            let (a, u) = solve(&lambda);
            let residual = b - muscles_b * a - u * rho;
            if residual.amax() <= 1e-12 * scale {
                let forces = passive.forces + gain.component_mul(&a);
                let muscle_torque = passive.moment_arms * forces;
                return Ok(StaticSolution {
                    activations: a,
                    forces,
                    muscle_torque,
                    reserve_torque: u * rho,
                    cost: a.norm_squared() + u.norm_squared(),
                    iterations: iteration,
                });
            }
            // J = Σ_free Bₖ Bₖᵀ over the muscles strictly inside (0, 1), plus ρ² I.
            let s = muscles_b.transpose() * lambda;
            let mut jac = SMatrix::<f64, N, N>::identity() * (rho * rho);
            for i in 0..K {
                if s[i] > 0.0 && s[i] < 1.0 {
                    let col = muscles_b.column(i);
                    jac += col * col.transpose();
                }
            }
            let Some(factor) = jac.cholesky() else {
                return Err(StaticOptimizationError::IllConditioned);
            };
            let step = factor.solve(&residual);
            let (d0, slope) = (dual(&lambda), residual.dot(&step));
            let mut t = 1.0;
            while t > 1e-12 && dual(&(lambda + step * t)) < d0 + 1e-4 * t * slope {
                t *= 0.5;
            }
            lambda += step * t;
        }
        Err(StaticOptimizationError::NoConvergence(
            options.max_iterations,
        ))
    }

    /// [`static_optimization`](Self::static_optimization) for the torque that the motion
    /// `(q, q̇, q̈)` needs: `τ = M q̈ + C + G + D − τ_ext`.
    ///
    /// # Errors
    ///
    /// As [`static_optimization`](Self::static_optimization).
    pub fn static_optimization_of_motion(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
        external: &SVector<f64, N>,
        options: &StaticOptimization,
    ) -> Result<StaticSolution<N, K>, StaticOptimizationError>
    where
        A: ArmDynamics<f64, N>,
    {
        let tau = self.skeleton.inverse_dynamics(q, qd, qdd) - external;
        self.static_optimization(q, qd, &tau, options)
    }
}
