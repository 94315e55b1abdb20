//! Optimal reaching of muscle-driven arms: minimum activation, muscle force and activation
//! change, alone or in weighted sums with the joint-torque criteria.
//!
//! # Formulation
//!
//! The joint path is the clamped quintic spline of [`optimize`](crate::optimize); the
//! activations `aₖ ∈ [0, 1]ᴷ` at the `M + 1` collocation points `tₖ` are parameters too. Each
//! collocation point must balance the inverse-dynamics torque with the muscles' (rigid
//! tendons):
//!
//! `τ(qₖ, q̇ₖ, q̈ₖ) = Σᵢ rᵢ(qₖ) Fᵢ(aₖᵢ, lᵢ(qₖ), l̇ᵢ(qₖ, q̇ₖ)) [+ ρ uₖ]`,
//!
//! either exactly (the default, as OpenSim's static optimization and Moco's inverse problem
//! without reserves: an augmented Lagrangian drives the imbalance below
//! [`MuscleOptions::torque_tolerance`], and the solve fails naming the joint and time where
//! the muscles fall short) or with one reserve actuator per joint ([`MuscleOptions::reserve`],
//! optimal torque `ρ`, as static optimization adds them), whose excitations
//! `uₖ = (τ − Σ r F)/ρ` cost `(1/p) ∫ Σ |u|ᵖ dt` beside the criteria. With the exponent
//! `p` of the activation criterion (2 by default) and reserves, the problem at one collocation
//! point with the path held fixed is exactly static optimization's
//! ([`MuscleDrivenArm::static_optimization`]): `min (1/p)(Σ aᵖ + Σ |u|ᵖ)` subject to the
//! torque balance and `0 ≤ a ≤ 1`. Static optimization's answer along the starting guess is
//! the starting guess of the activations.
//!
//! Derivatives are exact: `∂τ/∂(q, q̇, q̈)` from [`ArmDerivatives`], the muscles' forces and
//! torques by forward-mode dual numbers through the muscle crate's closed forms (one pass per
//! joint coordinate and rate, one for the activations). The bounds `0 ≤ a ≤ 1` are kept by
//! a projected Levenberg–Marquardt step (the bound variables whose gradient points outward are
//! held, the step is projected onto the box), and first-order optimality is the norm of the
//! projected gradient (zero on the held variables).
//!
//! The excitations that activation dynamics need can be kept in `[0, 1]`
//! ([`MuscleOptions::excitation_bounds`], off by default: the rounds converge slowly, a
//! 16-interval arm26 reach takes about a second unoptimized but 40 intervals take minutes):
//! on every interval
//! `f(ā, 0) ≤ (aₖ₊₁ − aₖ)/Δt ≤ f(ā, 1)` with `ā` the interval's mean activation and `f` the
//! activation law, by the augmented Lagrangian of the torque bounds (`ā` frozen within a
//! round, refreshed between rounds, the rounds ending when the rates are within `10⁻⁶`/s of
//! the bounds at the final activations). Without it a muscle whose optimal activation falls
//! to zero in finite time would need `e < 0`, since deactivation is exponential
//! (`ȧ = −a (½ + 1.5a)/τ_d` at `e = 0`): the pointwise optima of minimum activation and force
//! do that wherever a muscle switches off. The excitations `e` with `ȧ = f(ā, e)` on each
//! interval are reported ([`MuscleMotion::excitations`], [`MuscleMotion::excitation_range`]).

use armdyn_muscle::{
    Activation, MuscleArmError, MuscleDrivenArm, MusclePath, StaticOptimization,
    StaticOptimizationError,
};
use armdyn_plan::Trajectory;
use armdyn_runtime::dual::Dual64;
use armdyn_runtime::nalgebra::{DMatrix, DVector, SMatrix, SVector};
use armdyn_runtime::{ArmDerivatives, HandKinematics};

use crate::optimal::{MuscleSetup, solve_collocation};
use crate::spline::uniform_breaks;
use crate::{Cost, OptimalMotion, OptimizeOptions, ReachError};

/// Settings of the muscle criteria ([`optimize_muscles`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleOptions {
    /// `p` of the activation criterion `(1/p) ∫ Σ aᵖ` (and of the reserves' cost), in
    /// `[2, 10]`: 2 by default, OpenSim's `activation_exponent`. (Below 2 the cost has no
    /// finite curvature at `a = 0`; above 10 it is too flat for a Newton-type method.)
    pub exponent: f64,
    /// Reserve actuators' optimal torque `ρ`, N·m (`None`: none, the muscles alone must
    /// produce the torques). Their cost `(1/p) ∫ Σ |τᵣ/ρ|ᵖ` is in activations beside
    /// [`Criterion::Activation`](crate::Criterion::Activation) (static optimization's), but
    /// beside [`Criterion::MuscleForce`](crate::Criterion::MuscleForce) `τᵣ/ρ` counts as a
    /// force in N: `ρ` of the size of a moment arm (m) prices a reserve like a muscle.
    pub reserve: Option<f64>,
    /// Without reserves: the largest `|τ − Σ r F|` that counts as balanced, N·m.
    pub torque_tolerance: f64,
    /// Keep the excitations that the activation law needs within `[0, 1]` (see the module
    /// docs; off by default, when they are only reported); off, each collocation point's
    /// activations are static optimization's.
    pub excitation_bounds: bool,
}

impl Default for MuscleOptions {
    /// `p = 2`, no reserves, tolerance `10⁻⁶` N·m, excitations reported, not bounded.
    fn default() -> Self {
        MuscleOptions {
            exponent: 2.0,
            reserve: None,
            torque_tolerance: 1e-6,
            excitation_bounds: false,
        }
    }
}

impl MuscleOptions {
    fn check(&self) -> Result<(), ReachError> {
        if !(self.exponent.is_finite() && (2.0..=10.0).contains(&self.exponent)) {
            return Err(ReachError::InvalidSetting {
                setting: "activation exponent",
                value: self.exponent,
                requirement: "must be in [2, 10]",
            });
        }
        if let Some(rho) = self.reserve
            && !(rho.is_finite() && rho > 0.0)
        {
            return Err(ReachError::InvalidSetting {
                setting: "reserve optimal torque",
                value: rho,
                requirement: "must be positive and finite",
            });
        }
        if !(self.torque_tolerance.is_finite() && self.torque_tolerance > 0.0) {
            return Err(ReachError::InvalidSetting {
                setting: "torque tolerance",
                value: self.torque_tolerance,
                requirement: "must be positive and finite",
            });
        }
        Ok(())
    }
}

/// The muscles at one collocation point and their derivatives (`K` muscles, dynamic).
pub(crate) struct MusclePoint<const N: usize> {
    /// Tendon forces `Fᵢ`, N.
    pub forces: DVector<f64>,
    /// `∂F/∂q`, `∂F/∂q̇` (`K × N`) and `∂Fᵢ/∂aᵢ` (`K`).
    pub dforce_dq: DMatrix<f64>,
    pub dforce_dqd: DMatrix<f64>,
    pub dforce_da: DVector<f64>,
    /// The muscles' joint torque `Σ r F` and its derivatives (`∂/∂a` is `N × K`).
    pub torque: SVector<f64, N>,
    pub dtorque_dq: SMatrix<f64, N, N>,
    pub dtorque_dqd: SMatrix<f64, N, N>,
    pub dtorque_da: DMatrix<f64>,
}

/// A set of muscles on a skeleton of `N` joints, as the collocation sees it.
pub(crate) trait Actuation<const N: usize> {
    /// The number of muscles `K`.
    fn count(&self) -> usize;
    /// Forces, torques and derivatives at `(q, q̇, a)` (rigid tendons).
    fn at(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        a: &[f64],
    ) -> Result<MusclePoint<N>, MuscleArmError>;
}

impl<A, P, const N: usize, const K: usize> Actuation<N> for MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
{
    fn count(&self) -> usize {
        K
    }

    fn at(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        a: &[f64],
    ) -> Result<MusclePoint<N>, MuscleArmError> {
        let constant = |v: &SVector<f64, N>| v.map(Dual64::from);
        let fixed_a = SVector::<Dual64, K>::from_fn(|i, _| Dual64::from(a[i]));
        // ∂/∂a: every activation seeded at once (Fᵢ depends on aᵢ alone).
        let seeded_a = SVector::<Dual64, K>::from_fn(|i, _| Dual64::new(a[i], 1.0));
        let base = self.rigid_tendon_forces(&constant(q), &constant(qd), &seeded_a)?;
        let forces = DVector::from_fn(K, |i, _| base.forces[i].re);
        let dforce_da = DVector::from_fn(K, |i, _| base.forces[i].eps);
        let torque = base.torque.map(|t| t.re);
        let dtorque_da = DMatrix::from_fn(N, K, |j, i| base.moment_arms[(j, i)].re * dforce_da[i]);
        let mut dforce_dq = DMatrix::zeros(K, N);
        let mut dforce_dqd = DMatrix::zeros(K, N);
        let mut dtorque_dq = SMatrix::<f64, N, N>::zeros();
        let mut dtorque_dqd = SMatrix::<f64, N, N>::zeros();
        for d in 0..2 * N {
            let seed = |v: &SVector<f64, N>, offset: usize| {
                SVector::<Dual64, N>::from_fn(|j, _| {
                    Dual64::new(v[j], if j + offset == d { 1.0 } else { 0.0 })
                })
            };
            let m = self.rigid_tendon_forces(&seed(q, 0), &seed(qd, N), &fixed_a)?;
            let (forces_d, torque_d) = if d < N {
                (&mut dforce_dq, &mut dtorque_dq)
            } else {
                (&mut dforce_dqd, &mut dtorque_dqd)
            };
            let col = d % N;
            for i in 0..K {
                forces_d[(i, col)] = m.forces[i].eps;
            }
            for j in 0..N {
                torque_d[(j, col)] = m.torque[j].eps;
            }
        }
        Ok(MusclePoint {
            forces,
            dforce_dq,
            dforce_dqd,
            dforce_da,
            torque,
            dtorque_dq,
            dtorque_dqd,
            dtorque_da,
        })
    }
}

/// A muscle-driven optimal movement: the joint path with its solve report, and the muscles'
/// activations, forces, torques and needed excitations at the collocation points.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleMotion<const N: usize, const K: usize> {
    motion: OptimalMotion<N>,
    names: Vec<String>,
    times: Vec<f64>,
    activations: Vec<SVector<f64, K>>,
    forces: Vec<SVector<f64, K>>,
    muscle_torques: Vec<SVector<f64, N>>,
    reserve_torques: Vec<SVector<f64, N>>,
    excitations: Vec<SVector<f64, K>>,
    excitation_times: Vec<f64>,
}

/// An extreme value over the collocation points, where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    /// The value.
    pub value: f64,
    /// The index (0-based) of the muscle or joint.
    pub index: usize,
    /// The time, s.
    pub time: f64,
}

impl<const N: usize, const K: usize> MuscleMotion<N, K> {
    /// The joint path and its solve report.
    pub fn motion(&self) -> &OptimalMotion<N> {
        &self.motion
    }

    /// The muscles' names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The collocation times `tₖ = kT/M`.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The activations at the collocation points.
    pub fn activations(&self) -> &[SVector<f64, K>] {
        &self.activations
    }

    /// The tendon forces at the collocation points, N.
    pub fn forces(&self) -> &[SVector<f64, K>] {
        &self.forces
    }

    /// The muscles' joint torques `Σ r F` at the collocation points, N·m.
    pub fn muscle_torques(&self) -> &[SVector<f64, N>] {
        &self.muscle_torques
    }

    /// What is left of the inverse-dynamics torque, `τ − Σ r F`: the reserve torques with
    /// reserves, the imbalance (within the torque tolerance) without, N·m.
    pub fn reserve_torques(&self) -> &[SVector<f64, N>] {
        &self.reserve_torques
    }

    /// The excitations that activation dynamics need on each interval `[tₖ, tₖ₊₁]`,
    /// `(aₖ₊₁ − aₖ)/Δt = f(ā, e)` with `ā = (aₖ + aₖ₊₁)/2` (`M` of them).
    pub fn excitations(&self) -> &[SVector<f64, K>] {
        &self.excitations
    }

    /// The middles of the intervals of [`excitations`](Self::excitations).
    pub fn excitation_times(&self) -> &[f64] {
        &self.excitation_times
    }

    /// Whether every excitation lies in `[0, 1]` (to `10⁻⁶`): activation dynamics can follow
    /// the activations.
    pub fn realizable(&self) -> bool {
        let (low, high) = self.excitation_range();
        low.value >= -1e-6 && high.value <= 1.0 + 1e-6
    }

    /// The largest `|τ − Σ r F|` (joint index).
    pub fn largest_reserve(&self) -> Extreme {
        extreme(&self.times, &self.reserve_torques, |v| v.abs())
    }

    /// The largest activation (muscle index).
    pub fn peak_activation(&self) -> Extreme {
        extreme(&self.times, &self.activations, |v| v)
    }

    /// The smallest and the largest excitation (muscle index).
    pub fn excitation_range(&self) -> (Extreme, Extreme) {
        let low = extreme(&self.excitation_times, &self.excitations, |v| -v);
        (
            Extreme {
                value: -low.value,
                ..low
            },
            extreme(&self.excitation_times, &self.excitations, |v| v),
        )
    }
}

fn extreme<const R: usize>(
    times: &[f64],
    rows: &[SVector<f64, R>],
    key: impl Fn(f64) -> f64,
) -> Extreme {
    let mut best = Extreme {
        value: f64::NEG_INFINITY,
        index: 0,
        time: 0.0,
    };
    for (t, row) in times.iter().zip(rows) {
        for (i, v) in row.iter().enumerate() {
            if key(*v) > best.value {
                best = Extreme {
                    value: key(*v),
                    index: i,
                    time: *t,
                };
            }
        }
    }
    best
}

/// The excitation `e` with `ȧ = f(a, e)`: every root of `f(a, ·) − ȧ` on `[−1, 2]` (the De
/// Groote law is not monotone in `e` in a narrow band near `e = a`), the one in `[0, 1]` if
/// there is one, else the one nearest to it.
pub(crate) fn excitation_for(law: &Activation, a: f64, rate: f64) -> f64 {
    let g = |e: f64| law.rate(a, e) - rate;
    const STEPS: usize = 300;
    let (lo, hi) = (-1.0, 2.0);
    let mut best: Option<f64> = None;
    let distance = |e: f64| (-e).max(e - 1.0).max(0.0);
    let mut x0 = lo;
    let mut g0 = g(x0);
    for s in 1..=STEPS {
        let x1 = lo + (hi - lo) * s as f64 / STEPS as f64;
        let g1 = g(x1);
        if g0 == 0.0 || g0.signum() != g1.signum() {
            let (mut a0, mut a1, mut f0) = (x0, x1, g0);
            for _ in 0..60 {
                let mid = 0.5 * (a0 + a1);
                let fm = g(mid);
                if fm == 0.0 {
                    a0 = mid;
                    a1 = mid;
                    break;
                }
                if fm.signum() == f0.signum() {
                    a0 = mid;
                    f0 = fm;
                } else {
                    a1 = mid;
                }
            }
            let root = 0.5 * (a0 + a1);
            if best.is_none_or(|b| distance(root) < distance(b)) {
                best = Some(root);
            }
        }
        x0 = x1;
        g0 = g1;
    }
    // No root on [−1, 2]: the rate is beyond what any excitation there gives.
    best.unwrap_or(if rate > 0.0 { hi } else { lo })
}

/// Minimizes `cost` — with at least one muscle criterion ([`Criterion::MUSCLE`](crate::Criterion::MUSCLE)),
/// optionally weighted with the joint-torque ones — over joint paths with the boundary
/// conditions of `initial` and the muscles' activations (see the [module docs](self)), starting
/// from `initial` and static optimization's activations along it. `arm.skeleton` gives the
/// inverse dynamics and the hand (an arm in a force field works: the torques are then the
/// actuators'), planar or spatial (`D` = 2 or 3; the muscles' paths any [`MusclePath`]).
/// The joint limits and via points of `options` are kept as [`optimize`](crate::optimize)
/// keeps them (augmented Lagrangian rounds, alongside the torque balance's).
///
/// # Errors
/// As [`optimize`](crate::optimize); [`ReachError::InvalidCost`] for a cost without a muscle
/// criterion; [`ReachError::InvalidSetting`] for bad muscle options;
/// [`ReachError::Muscles`] where a muscle's force is undefined along the starting guess;
/// [`ReachError::MusclesShort`] without reserves where the muscles cannot produce a torque.
pub fn optimize_muscles<A, P, T, const N: usize, const K: usize, const D: usize>(
    arm: &MuscleDrivenArm<A, P, N, K>,
    initial: &T,
    cost: impl Into<Cost>,
    options: &OptimizeOptions,
    muscle: &MuscleOptions,
) -> Result<MuscleMotion<N, K>, ReachError>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
    P: MusclePath<N>,
    T: Trajectory<N> + ?Sized,
{
    let cost = cost.into();
    muscle.check()?;
    if !cost.needs_muscles() {
        return Err(ReachError::InvalidCost(format!(
            "`{cost}` has no muscle criterion (activation, muscle-force, activation-change)"
        )));
    }
    if K == 0 {
        return Err(ReachError::InvalidCost("the arm has no muscles".into()));
    }
    let duration = initial.duration();
    if !(duration.is_finite() && duration > 0.0) {
        return Err(ReachError::InvalidDuration(duration));
    }
    let m = options.collocation_intervals;
    if m == 0 || m > 100_000 {
        return Err(ReachError::InvalidSetting {
            setting: "collocation intervals",
            value: m as f64,
            requirement: "must be between 1 and 100 000",
        });
    }
    // Static optimization along the starting guess: the activations' starting values.
    let so = StaticOptimization {
        reserve_optimal_torque: muscle.reserve.unwrap_or(1.0),
        exponent: muscle.exponent,
        ..StaticOptimization::default()
    };
    let times = uniform_breaks(duration, m);
    let mut start = Vec::with_capacity((m + 1) * K);
    for &t in &times {
        let s = initial.sample(t);
        let tau = arm
            .skeleton
            .inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
        match arm.static_optimization(&s.position, &s.velocity, &tau, &so) {
            Ok(sol) => start.extend(sol.activations.iter()),
            Err(StaticOptimizationError::Muscles(source)) => {
                return Err(ReachError::Muscles { time: t, source });
            }
            // Forces not affine in the activation (Thelen 2003), or no convergence: a low
            // uniform start; the optimizer balances the torques itself.
            Err(_) => start.extend(std::iter::repeat_n(0.05, K)),
        }
    }
    let setup = MuscleSetup {
        actuation: arm,
        exponent: muscle.exponent,
        reserve: muscle.reserve,
        torque_tolerance: muscle.torque_tolerance,
        law: muscle.excitation_bounds.then_some(arm.activation),
        initial: start,
    };
    let (motion, activations) =
        solve_collocation::<_, _, N, D>(&arm.skeleton, initial, cost, options, Some(setup))?;
    let activations: Vec<SVector<f64, K>> = activations
        .chunks(K)
        .map(SVector::from_column_slice)
        .collect();
    let mut forces = Vec::with_capacity(times.len());
    let mut muscle_torques = Vec::with_capacity(times.len());
    let mut reserve_torques = Vec::with_capacity(times.len());
    for (t, a) in times.iter().zip(&activations) {
        let s = motion.sample(*t);
        let f = arm
            .rigid_tendon_forces(&s.position, &s.velocity, a)
            .map_err(|source| ReachError::Muscles { time: *t, source })?;
        let tau = arm
            .skeleton
            .inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
        forces.push(f.forces);
        muscle_torques.push(f.torque);
        reserve_torques.push(tau - f.torque);
    }
    let dt = duration / m as f64;
    // Per interval, at its mean activation, as the bounds are imposed.
    let excitations: Vec<SVector<f64, K>> = activations
        .windows(2)
        .map(|w| {
            SVector::from_fn(|i, _| {
                let (a, rate) = (0.5 * (w[0][i] + w[1][i]), (w[1][i] - w[0][i]) / dt);
                excitation_for(&arm.activation, a, rate)
            })
        })
        .collect();
    let excitation_times: Vec<f64> = times.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let names: Vec<String> = arm.muscles.iter().map(|m| m.name.clone()).collect();
    let result = MuscleMotion {
        motion,
        names,
        times,
        activations,
        forces,
        muscle_torques,
        reserve_torques,
        excitations,
        excitation_times,
    };
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Criterion;
    use crate::optimal::probe::Probe;
    use armdyn_muscle::arm26::arm26;
    use armdyn_plan::{PointToPoint, Profile};
    use armdyn_runtime::nalgebra::Vector2;

    #[test]
    fn jacobian_matches_differences() {
        let arm = arm26();
        let reach = PointToPoint::new(
            Profile::Quintic,
            Vector2::new(2.0, 1.4),
            Vector2::new(2.6, 1.9),
            0.6,
        )
        .unwrap();
        let options = OptimizeOptions::with_intervals(20);
        let initial: Vec<f64> = (0..21 * 6).map(|i| 0.05 + 0.01 * (i % 7) as f64).collect();
        let setup = MuscleSetup {
            actuation: &arm,
            exponent: 2.0,
            reserve: Some(1.0),
            torque_tolerance: 1e-6,
            law: None,
            initial,
        };
        let cost = Cost::from(Criterion::Activation);
        let (probe, theta) = Probe::<2, 2>::new(&cost, &options, &reach, &setup);
        let (_, _, r, jac) = probe.eval(&arm.skeleton, &theta);
        let mut worst: f64 = 0.0;
        for c in 0..theta.len() {
            let h = 1e-6;
            let mut tp = theta.clone();
            tp[c] += h;
            let mut tm = theta.clone();
            tm[c] -= h;
            let (_, _, rp, _) = probe.eval(&arm.skeleton, &tp);
            let (_, _, rm, _) = probe.eval(&arm.skeleton, &tm);
            let fd = (rp - rm) / (2.0 * h);
            let diff = (&fd - jac.column(c)).amax();
            if diff > 1e-5 * (1.0 + fd.amax()) {
                eprintln!(
                    "column {c} (spline {}): {diff} of {}",
                    probe.spline_parameters(),
                    fd.amax()
                );
            }
            worst = worst.max(diff);
        }
        let _ = r;
        assert!(worst < 1e-4, "{worst}");
    }

    /// The optimum (reserves, p = 2) rises along every direction of a random orthonormal basis
    /// of 40 directions (kept feasible: activations at a bound move inwards): an independent check of
    /// first- and second-order optimality, by cost values alone.
    #[test]
    fn perturbing_the_optimum_raises_the_cost() {
        let reach = PointToPoint::new(
            Profile::Quintic,
            Vector2::new(2.0, 1.4),
            Vector2::new(2.6, 1.9),
            0.6,
        )
        .unwrap();
        optimum_rises::<_, _, _, 2, 6, 2>(&arm26(), &reach, 16);
    }

    /// The same on a spatial muscle model: the shipped human_arm (its paths straight segments
    /// between 3-D points of the links) with the shoulder's abduction and rotation locked,
    /// three of its muscles (triceps and biceps long heads, brachialis).
    #[test]
    fn perturbing_the_spatial_optimum_raises_the_cost() {
        let text = armdyn_test_support::human_arm_with_locked_shoulder();
        let m = armdyn_model::SpatialMuscleModel::from_toml_str(&text, "human_arm.toml").unwrap();
        assert_eq!(m.model.dof(), 2);
        let chain =
            armdyn_runtime::reference::spatial::SpatialChain::<f64, 2>::from_model(&m.model)
                .unwrap();
        let all = armdyn_muscle::spatial_model_muscles::<2, 6>(&m.model, &m.muscles)
            .unwrap()
            .on(armdyn_runtime::DualDerivatives::spatial(chain));
        let [tri, _, _, bic, _, bra] = all.muscles;
        let arm = MuscleDrivenArm {
            skeleton: all.skeleton,
            muscles: [tri, bic, bra],
            activation: all.activation,
        };
        let reach = PointToPoint::new(
            Profile::Quintic,
            Vector2::new(0.2, 0.6),
            Vector2::new(0.7, 1.3),
            0.5,
        )
        .unwrap();
        optimum_rises::<_, _, _, 2, 3, 3>(&arm, &reach, 8);
    }

    fn optimum_rises<A, P, T, const N: usize, const K: usize, const D: usize>(
        arm: &MuscleDrivenArm<A, P, N, K>,
        reach: &T,
        intervals: usize,
    ) where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
        P: MusclePath<N>,
        T: Trajectory<N>,
    {
        let options = OptimizeOptions::with_intervals(intervals);
        let muscle = MuscleOptions {
            reserve: Some(1.0),
            excitation_bounds: false,
            ..MuscleOptions::default()
        };
        let cost = Cost::from(Criterion::Activation);
        let m = optimize_muscles::<_, _, _, N, K, D>(arm, reach, cost.clone(), &options, &muscle)
            .unwrap();
        let flat: Vec<f64> = m
            .activations()
            .iter()
            .flat_map(|a| a.iter().copied())
            .collect();
        let setup = MuscleSetup {
            actuation: arm,
            exponent: 2.0,
            reserve: Some(1.0),
            torque_tolerance: 1e-6,
            law: None,
            initial: flat,
        };
        let (probe, mut theta) = Probe::<N, D>::new(&cost, &options, reach, &setup);
        let sp = probe.spline_parameters();
        // The optimum's free control points (two fixed at each end).
        let control = m.motion().spline().control_points();
        for i in 0..sp / N {
            for j in 0..N {
                theta[i * N + j] = control[2 + i][j];
            }
        }
        let (best, ..) = probe.eval(&arm.skeleton, &theta);
        assert!((best - m.motion().report().cost - m.motion().report().reserve_cost).abs() < 1e-12);
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut random = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = theta.len();
        let directions = 40.min(n);
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut rises = 0;
        while basis.len() < directions {
            let mut d = DVector::from_fn(n, |_, _| random());
            for b in &basis {
                d -= b * b.dot(&d);
            }
            if d.norm() < 1e-6 {
                continue;
            }
            d /= d.norm();
            basis.push(d.clone());
            for eps in [1e-3, -1e-3] {
                // Feasible: an activation that the step would take out of [0, 1] moves
                // inwards instead.
                let mut step = &d * eps;
                for i in sp..n {
                    if theta[i] + step[i] < 0.0 {
                        step[i] = step[i].abs();
                    } else if theta[i] + step[i] > 1.0 {
                        step[i] = -step[i].abs();
                    }
                }
                let trial = &theta + &step;
                let (f, ..) = probe.eval(&arm.skeleton, &trial);
                assert!(f > best, "direction {}: {f} ≤ {best}", basis.len());
                rises += 1;
            }
        }
        assert_eq!(rises, 2 * directions);
    }
}
