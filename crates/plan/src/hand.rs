//! Hand-space plans mapped to joint space by inverse kinematics.

use armdyn_runtime::HandKinematics;
use armdyn_runtime::nalgebra::{SMatrix, SVector};

use crate::{InverseKinematics, PlanError, Sample, Trajectory};

/// The damped pseudo-inverse `J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹` of a D × N hand Jacobian.
///
/// For `λ = 0` and full row rank it is the Moore–Penrose pseudo-inverse (the inverse for a
/// square `J`), giving the minimum-norm `q̇` with `J q̇ = Ḣ`. Returns `None` if `J Jᵀ + λ² I`
/// is singular (only possible for `λ = 0`).
pub fn damped_pseudo_inverse<const N: usize, const D: usize>(
    j: &SMatrix<f64, D, N>,
    lambda: f64,
) -> Option<SMatrix<f64, N, D>> {
    let a = j * j.transpose() + SMatrix::<f64, D, D>::identity() * (lambda * lambda);
    a.try_inverse().map(|inv| j.transpose() * inv)
}

/// Settings of a [`HandPlan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPlanOptions {
    /// Spacing (seconds) of the table of IK solutions that seeds each sample; at most
    /// 100 000 intervals are made (the spacing grows for very long plans).
    pub seed_step: f64,
    /// Damping `λ` (metres) of the pseudo-inverse that maps hand velocities and
    /// accelerations to joints; its relative effect is `λ²/σ²` for a Jacobian singular value
    /// `σ`.
    pub velocity_damping: f64,
}

impl Default for HandPlanOptions {
    /// Seeds every 5 ms, `λ = 10⁻⁶ m`.
    fn default() -> Self {
        HandPlanOptions {
            seed_step: 5e-3,
            velocity_damping: 1e-6,
        }
    }
}

/// A hand-space path `x_d(t)` (any `Trajectory<D>`, `D` = 2 for planar arms, 3 for spatial
/// ones: a straight-line
/// [`PointToPoint`](crate::PointToPoint), [`ViaPoints`](crate::ViaPoints), …) as a joint-space
/// reference for an `N`-link arm, through the damped pseudo-inverse `J⁺ = Jᵀ A⁻¹`,
/// `A = J Jᵀ + λ² I` ([`damped_pseudo_inverse`]) at `J = J(q_d)`:
///
/// * `q̇_d = J⁺ ẋ_d`, the minimum-norm joint velocity (resolved rate);
/// * `q̈_d = d/dt (J⁺ ẋ_d) = J⁺ (ẍ_d − J̇ q̇_d − J J̇ᵀ w) + J̇ᵀ w` with `w = A⁻¹ ẋ_d`.
///   For a square invertible `J` (two links, `λ = 0`) the `w` terms cancel and this is
///   `J⁻¹ (ẍ_d − J̇ q̇_d)`; for a redundant arm they add the null-space part that makes `q̈_d`
///   the derivative of `q̇_d` (the minimum-norm acceleration `J⁺ (ẍ_d − J̇ q̇_d)` alone is not);
/// * `q_d(t)`: the motion `q̇ = J⁺(q) ẋ_d(t)` from the inverse kinematics of `x_d(0)` seeded
///   with `q_start`, integrated by classical Runge–Kutta between table nodes `0, Δ, 2Δ, …, T`
///   and projected back onto `H(q) = x_d(t)` by the IK solver seeded with the integrated value
///   (which removes integration drift without changing the branch or the posture).
///
/// The table is built once: node `k + 1` is one Runge–Kutta step from node `k` followed by
/// the projection. `sample(t)` repeats that from the node at or before `t` with the step
/// `t − tₖ`, so `q_d` is a continuous function of `t` alone, follows one elbow branch (for
/// two links the closed-form solution on the seed's branch) and has `q̇_d` as its derivative
/// up to the Runge–Kutta error `O(Δ⁴)`.
#[derive(Debug, Clone)]
pub struct HandPlan<A, S, P, const N: usize, const D: usize = 2> {
    arm: A,
    solver: S,
    path: P,
    seeds: Vec<SVector<f64, N>>,
    step: f64,
    lambda: f64,
}

impl<A, S, P, const N: usize, const D: usize> HandPlan<A, S, P, N, D>
where
    A: HandKinematics<f64, N, D>,
    S: InverseKinematics<N, D>,
    P: Trajectory<D>,
{
    /// The plan with [`HandPlanOptions::default`]; `q_start` seeds the first solve and so picks
    /// the branch.
    ///
    /// # Errors
    /// [`PlanError::Ik`] with the time of the first point of the path that cannot be solved.
    pub fn new(arm: A, solver: S, path: P, q_start: SVector<f64, N>) -> Result<Self, PlanError> {
        HandPlan::with_options(arm, solver, path, q_start, HandPlanOptions::default())
    }

    /// The plan with the given options.
    ///
    /// # Errors
    /// [`PlanError::InvalidSetting`] for a seed step that is not positive and finite or a
    /// negative damping; [`PlanError::Ik`] as in [`new`](Self::new).
    pub fn with_options(
        arm: A,
        solver: S,
        path: P,
        q_start: SVector<f64, N>,
        options: HandPlanOptions,
    ) -> Result<Self, PlanError> {
        if !(options.seed_step.is_finite() && options.seed_step > 0.0) {
            return Err(PlanError::InvalidSetting {
                setting: "seed_step",
                value: options.seed_step,
                requirement: "must be positive and finite",
            });
        }
        if !(options.velocity_damping.is_finite() && options.velocity_damping >= 0.0) {
            return Err(PlanError::InvalidSetting {
                setting: "velocity_damping",
                value: options.velocity_damping,
                requirement: "must be finite and non-negative",
            });
        }
        let duration = path.duration();
        let step = options.seed_step.max(duration / 100_000.0);
        let intervals = (duration / step).ceil() as usize;
        let mut plan = HandPlan {
            arm,
            solver,
            path,
            seeds: Vec::with_capacity(intervals + 1),
            step,
            lambda: options.velocity_damping,
        };
        let start = plan.path.sample(0.0).position;
        let mut q = plan
            .solver
            .solve(&start, &q_start)
            .map_err(|source| PlanError::Ik { time: 0.0, source })?;
        plan.seeds.push(q);
        for k in 1..=intervals {
            let t0 = (k - 1) as f64 * step;
            let time = (k as f64 * step).min(duration);
            q = plan.advance(t0, &q, time)?;
            plan.seeds.push(q);
        }
        Ok(plan)
    }

    /// The hand path.
    pub fn path(&self) -> &P {
        &self.path
    }

    /// The arm.
    pub fn arm(&self) -> &A {
        &self.arm
    }

    /// The joint angles at the start and end of the plan.
    pub fn joint_ends(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        (self.seeds[0], self.seeds[self.seeds.len() - 1])
    }

    /// The resolved-rate velocity `J⁺(q) ẋ_d(t)`.
    fn rate(&self, t: f64, q: &SVector<f64, N>) -> SVector<f64, N> {
        let j = self.arm.hand_jacobian(q);
        match damped_pseudo_inverse(&j, self.lambda) {
            Some(pinv) => pinv * self.path.sample(t).velocity,
            None => SVector::zeros(),
        }
    }

    /// One classical Runge–Kutta step of `q̇ = J⁺ ẋ_d` from `(t0, q0)` to `t1`, then the
    /// projection onto `H(q) = x_d(t1)` by the solver.
    fn advance(
        &self,
        t0: f64,
        q0: &SVector<f64, N>,
        t1: f64,
    ) -> Result<SVector<f64, N>, PlanError> {
        let h = t1 - t0;
        let predicted = if h > 0.0 {
            let k1 = self.rate(t0, q0);
            let k2 = self.rate(t0 + 0.5 * h, &(q0 + k1 * (0.5 * h)));
            let k3 = self.rate(t0 + 0.5 * h, &(q0 + k2 * (0.5 * h)));
            let k4 = self.rate(t1, &(q0 + k3 * h));
            q0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
        } else {
            *q0
        };
        let target = self.path.sample(t1).position;
        self.solver
            .solve(&target, &predicted)
            .map_err(|source| PlanError::Ik { time: t1, source })
    }

    /// `(q, J⁺ẋ, d/dt(J⁺ẋ))` at the joint angles `q`.
    fn joint_sample(&self, q: SVector<f64, N>, hand: &Sample<D>) -> Sample<N> {
        let j = self.arm.hand_jacobian(&q);
        let a = j * j.transpose() + SMatrix::<f64, D, D>::identity() * (self.lambda * self.lambda);
        let Some(a_inv) = a.try_inverse() else {
            return Sample::at_rest(q);
        };
        let pinv = j.transpose() * a_inv;
        let w = a_inv * hand.velocity;
        let qd = j.transpose() * w;
        let jdot = self.arm.hand_jacobian_dot(&q, &qd);
        let jdot_t_w = jdot.transpose() * w;
        let qdd = pinv * (hand.acceleration - jdot * qd - j * jdot_t_w) + jdot_t_w;
        Sample {
            position: q,
            velocity: qd,
            acceleration: qdd,
        }
    }
}

impl<A, S, P, const N: usize, const D: usize> Trajectory<N> for HandPlan<A, S, P, N, D>
where
    A: HandKinematics<f64, N, D>,
    S: InverseKinematics<N, D>,
    P: Trajectory<D>,
{
    /// The joint-space sample at `t`, or the IK error there.
    ///
    /// # Errors
    /// [`PlanError::Ik`] if the solver fails at `t` (the path leaves the workspace between two
    /// seeds), or if `J Jᵀ` is singular with zero damping.
    fn try_sample(&self, t: f64) -> Result<Sample<N>, PlanError> {
        let duration = self.path.duration();
        let time = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, duration)
        };
        // The path at `t` itself: at rest outside [0, T], one-sided at 0 and T.
        let hand = self.path.sample(t);
        let k = ((time / self.step).floor() as usize).min(self.seeds.len() - 1);
        let q = self.advance(k as f64 * self.step, &self.seeds[k], time)?;
        Ok(self.joint_sample(q, &hand))
    }

    fn duration(&self) -> f64 {
        self.path.duration()
    }

    /// As [`try_sample`](Self::try_sample); where that fails, the table entry at or before
    /// `t` with the hand's velocity and acceleration mapped there.
    fn sample(&self, t: f64) -> Sample<N> {
        match self.try_sample(t) {
            Ok(s) => s,
            Err(_) => {
                let duration = self.path.duration();
                let time = if t.is_nan() {
                    0.0
                } else {
                    t.clamp(0.0, duration)
                };
                let k = ((time / self.step).floor() as usize).min(self.seeds.len() - 1);
                self.joint_sample(self.seeds[k], &self.path.sample(t))
            }
        }
    }
}
