//! Optimal reaching for any arm with analytic derivatives: direct collocation on a clamped
//! quintic B-spline joint path, weighted sums of criteria, torque bounds by an augmented
//! Lagrangian, solved by Levenberg–Marquardt (a generalized Gauss–Newton method).

use std::time::{Duration, Instant};

use armdyn_plan::{Sample, Trajectory};
use armdyn_runtime::nalgebra::{DMatrix, DVector, SMatrix, SVector};
use armdyn_runtime::{ArmDerivatives, HandKinematics, InverseDerivatives};

use crate::ReachError;
use crate::cost::{Cost, Criterion};
use crate::muscle::{Actuation, MusclePoint};
use crate::spline::{
    DEGREE, QuinticSpline, basis_at, clamped_knots, least_squares, uniform_breaks,
};

/// The largest dense Jacobian [`optimize`] builds (rows × parameters).
const MAX_JACOBIAN_ENTRIES: f64 = 2e7;

/// Settings of [`optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// `M`: the torques are evaluated at `tₖ = kT/M`, `k = 0 … M`.
    pub collocation_intervals: usize,
    /// `K`: uniform intervals of the joint-path spline. At most `M/2`, so that there are more
    /// torque samples than free parameters (with `K = M` the optimizer could make the sampled
    /// torques nearly constant while the path wiggles between the samples).
    pub spline_intervals: usize,
    /// Give up after this many Levenberg–Marquardt iterations (over all rounds).
    pub max_iterations: usize,
    /// Converged when `‖∇f‖ ≤ gradient_tolerance · ‖∇f₀‖` (relative to the starting guess) …
    pub gradient_tolerance: f64,
    /// … or when `‖∇f‖ ≤ absolute_gradient_tolerance` (for a starting guess that is already
    /// optimal).
    pub absolute_gradient_tolerance: f64,
    /// When no step can be shown to reduce the cost any more (the decrease is below the
    /// round-off of the residuals, which happens for fine splines, whose conditioning grows
    /// like `K⁶`), the solve counts as converged ([`Stop::RoundOff`]) if
    /// `‖∇f‖ ≤ stall_tolerance · ‖∇f₀‖`, and fails otherwise.
    pub stall_tolerance: f64,
    /// `δ` of the smoothed `|p| ≈ √(p² + δ²) − δ` of [`Criterion::Energy`], in W.
    pub energy_smoothing: f64,
    /// Bounds `|τᵢ| ≤ bᵢ` on the joint torques at the collocation points, N·m (N for
    /// prismatic joints): empty for none, one value for every joint, or one per joint
    /// (`f64::INFINITY` for an unbounded joint).
    pub torque_bounds: Vec<f64>,
    /// The largest bound excess (N·m) that counts as met.
    pub bound_tolerance: f64,
    /// Position limits `loᵢ ≤ qᵢ ≤ hiᵢ` of the joints at every collocation point (rad, m for
    /// prismatic joints): empty for none, or one `(lo, hi)` per joint (`±∞` for an open side).
    pub joint_limits: Vec<(f64, f64)>,
    /// The largest excess of a joint limit (rad or m) that counts as met.
    pub limit_tolerance: f64,
    /// Points the hand passes through at given times, `0 < t < T`.
    pub via_points: Vec<ViaPoint>,
    /// The largest distance (m) of the hand from a via point that counts as passing it.
    pub via_tolerance: f64,
}

/// A point `x` the hand passes through at time `t` (an equality constraint `H(q(t)) = x`).
#[derive(Debug, Clone, PartialEq)]
pub struct ViaPoint {
    /// `t` in s.
    pub time: f64,
    /// `x` in m, `D` coordinates (2 for planar arms, 3 for spatial ones).
    pub hand: Vec<f64>,
}

/// Why the optimizer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stop {
    /// `‖∇f‖` met the gradient tolerance.
    Gradient,
    /// No step reduced the cost measurably, with `‖∇f‖` within the stall tolerance.
    RoundOff,
}

impl Default for OptimizeOptions {
    /// `M = 100`, `K = 25`, 200 iterations, relative tolerance `10⁻⁹`, absolute `10⁻¹²`,
    /// stall tolerance `10⁻⁶`, energy smoothing `δ = 10⁻² W`, no torque bounds (tolerance
    /// `10⁻⁶` N·m), no joint limits (tolerance `10⁻⁸`), no via points (tolerance `10⁻⁸` m).
    fn default() -> Self {
        OptimizeOptions {
            collocation_intervals: 100,
            spline_intervals: 25,
            max_iterations: 200,
            gradient_tolerance: 1e-9,
            absolute_gradient_tolerance: 1e-12,
            stall_tolerance: 1e-6,
            energy_smoothing: 1e-2,
            torque_bounds: Vec::new(),
            bound_tolerance: 1e-6,
            joint_limits: Vec::new(),
            limit_tolerance: 1e-8,
            via_points: Vec::new(),
            via_tolerance: 1e-8,
        }
    }
}

impl OptimizeOptions {
    /// `M` collocation intervals and `K = max(2, M/4)` spline intervals, other settings the
    /// defaults.
    pub fn with_intervals(collocation_intervals: usize) -> Self {
        OptimizeOptions {
            collocation_intervals,
            spline_intervals: (collocation_intervals / 4).max(2),
            ..OptimizeOptions::default()
        }
    }

    fn check(&self, joints: usize) -> Result<(), ReachError> {
        if self.spline_intervals < 2 {
            return Err(ReachError::InvalidSetting {
                setting: "spline intervals",
                value: self.spline_intervals as f64,
                requirement: "must be at least 2",
            });
        }
        if self.collocation_intervals < 2 * self.spline_intervals {
            return Err(ReachError::InvalidSetting {
                setting: "collocation intervals",
                value: self.collocation_intervals as f64,
                requirement: "must be at least twice the spline intervals",
            });
        }
        if self.collocation_intervals > 100_000 {
            return Err(ReachError::InvalidSetting {
                setting: "collocation intervals",
                value: self.collocation_intervals as f64,
                requirement: "must be at most 100 000",
            });
        }
        if self.max_iterations == 0 {
            return Err(ReachError::InvalidSetting {
                setting: "max_iterations",
                value: 0.0,
                requirement: "must be at least 1",
            });
        }
        for (setting, value) in [
            ("gradient_tolerance", self.gradient_tolerance),
            (
                "absolute_gradient_tolerance",
                self.absolute_gradient_tolerance,
            ),
            ("stall_tolerance", self.stall_tolerance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ReachError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be finite and non-negative",
                });
            }
        }
        if !(self.energy_smoothing.is_finite() && self.energy_smoothing > 0.0) {
            return Err(ReachError::InvalidSetting {
                setting: "energy smoothing",
                value: self.energy_smoothing,
                requirement: "must be positive and finite",
            });
        }
        if !(self.bound_tolerance.is_finite() && self.bound_tolerance > 0.0) {
            return Err(ReachError::InvalidSetting {
                setting: "bound tolerance",
                value: self.bound_tolerance,
                requirement: "must be positive and finite",
            });
        }
        if !(self.torque_bounds.len() <= 1 || self.torque_bounds.len() == joints) {
            return Err(ReachError::InvalidSetting {
                setting: "number of torque bounds",
                value: self.torque_bounds.len() as f64,
                requirement: "must be 0, 1 or the number of joints",
            });
        }
        if let Some(b) = self.torque_bounds.iter().find(|b| b.is_nan() || **b <= 0.0) {
            return Err(ReachError::InvalidSetting {
                setting: "torque bound",
                value: *b,
                requirement: "must be positive",
            });
        }
        if !(self.joint_limits.is_empty() || self.joint_limits.len() == joints) {
            return Err(ReachError::InvalidSetting {
                setting: "number of joint limits",
                value: self.joint_limits.len() as f64,
                requirement: "must be 0 or the number of joints",
            });
        }
        for (j, &(lo, hi)) in self.joint_limits.iter().enumerate() {
            if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == -f64::INFINITY
            {
                return Err(ReachError::InvalidLimits {
                    joint: j + 1,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        for (setting, value) in [
            ("limit tolerance", self.limit_tolerance),
            ("via tolerance", self.via_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ReachError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be positive and finite",
                });
            }
        }
        Ok(())
    }

    /// The via points checked against the movement: `D` finite coordinates at distinct times
    /// strictly inside `(0, T)`.
    fn checked_via<const D: usize>(
        &self,
        duration: f64,
    ) -> Result<Vec<(f64, SVector<f64, D>)>, ReachError> {
        let mut out: Vec<(f64, SVector<f64, D>)> = Vec::with_capacity(self.via_points.len());
        for (i, v) in self.via_points.iter().enumerate() {
            let index = i + 1;
            if !(v.time.is_finite() && v.time > 0.0 && v.time < duration) {
                return Err(ReachError::InvalidViaPoint {
                    index,
                    problem: format!(
                        "its time {} s is not strictly between 0 and the duration {} s",
                        armdyn_model::human(v.time),
                        armdyn_model::human(duration)
                    ),
                });
            }
            if v.hand.len() != D {
                return Err(ReachError::InvalidViaPoint {
                    index,
                    problem: format!(
                        "it has {} coordinate(s); the hand of this arm has {D}",
                        v.hand.len()
                    ),
                });
            }
            if let Some(x) = v.hand.iter().find(|x| !x.is_finite()) {
                return Err(ReachError::InvalidViaPoint {
                    index,
                    problem: format!("its coordinate {x} is not finite"),
                });
            }
            if out.iter().any(|(t, _)| *t == v.time) {
                return Err(ReachError::InvalidViaPoint {
                    index,
                    problem: format!(
                        "another via point has the same time {} s",
                        armdyn_model::human(v.time)
                    ),
                });
            }
            out.push((v.time, SVector::from_column_slice(&v.hand)));
        }
        Ok(out)
    }

    /// The bound of every joint (`∞` where there is none).
    fn bounds<const N: usize>(&self) -> Option<SVector<f64, N>> {
        match self.torque_bounds.as_slice() {
            [] => None,
            [b] => Some(SVector::repeat(*b)),
            all => Some(SVector::from_fn(|i, _| all[i])),
        }
        .filter(|b: &SVector<f64, N>| b.iter().any(|v| v.is_finite()))
    }
}

/// What the optimizer did and how good its answer is.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// The cost minimized.
    pub cost_terms: Cost,
    /// Levenberg–Marquardt iterations (each one Jacobian and at least one linear solve),
    /// over all rounds.
    pub iterations: usize,
    /// Augmented-Lagrangian rounds (1 without torque bounds).
    pub rounds: usize,
    /// Evaluations of the residuals and their Jacobian (refused steps included).
    pub evaluations: usize,
    /// Collocation intervals `M`.
    pub collocation_intervals: usize,
    /// Spline intervals `K`.
    pub spline_intervals: usize,
    /// Free parameters (`N` times the free control points).
    pub parameters: usize,
    /// The discretized cost of the starting guess (the spline fitted to it).
    pub initial_cost: f64,
    /// The discretized cost at the solution (the weighted sum, without the bound terms).
    pub cost: f64,
    /// Each term's discretized criterion at the solution (unweighted), in the order of
    /// [`Cost::terms`].
    pub term_costs: Vec<(Criterion, f64)>,
    /// `‖∇f‖` (the gradient of the cost) at the starting guess.
    pub initial_gradient_norm: f64,
    /// `‖∇f‖` at the solution, `f` the cost with the bound terms of the last round (the
    /// stationarity of the Lagrangian): the first-order optimality measure.
    pub gradient_norm: f64,
    /// `gradient_norm / initial_gradient_norm`.
    pub relative_gradient: f64,
    /// Why the iteration stopped.
    pub stop: Stop,
    /// Largest violation of the boundary conditions at the solution: `|q(0) − q₀|`,
    /// `|q(T) − q_T|`, `|q̇|` at both ends and, when three control points are fixed, `|q̈|` at
    /// both ends (infinity norms, in the joints' units per second to the power of the
    /// derivative order).
    pub boundary_residual: f64,
    /// Largest excess `|τᵢ| − bᵢ` of a torque bound over the collocation points (0 without
    /// bounds or when all are met), N·m.
    pub bound_violation: f64,
    /// Largest excess of a joint limit over the collocation points (0 without limits or when
    /// all are met), rad (m for prismatic joints).
    pub limit_violation: f64,
    /// Largest distance of the hand from a via point at its time (0 without via points), m.
    pub via_distance: f64,
    /// Largest `|FD(q, q̇, τ) − q̈|∞` over the collocation points, with `τ` the optimizer's
    /// torques: the motion parametrization makes `τ = ID(q, q̇, q̈)` hold by construction, so
    /// this measures round-off in the torques the cost is built from.
    pub dynamics_residual: f64,
    /// Muscle-driven arms with reserve actuators: their cost `(1/p) ∫ Σ |τᵣ/ρ|ᵖ dt` at the
    /// solution (0 otherwise), part of the objective but not of [`cost`](Self::cost).
    pub reserve_cost: f64,
    /// Muscle-driven arms without reserves: the largest `|τ − Σ r F|` over the collocation
    /// points, N·m (0 otherwise): how well the muscles produce the torques.
    pub torque_balance: f64,
    /// Wall time of [`optimize`] (fit of the starting guess and iterations).
    pub wall_time: Duration,
    /// Part of `wall_time` spent in `inverse_dynamics_derivatives`, timed around the loop
    /// that evaluates it at all collocation points of one evaluation.
    pub derivative_time: Duration,
    /// Calls of `inverse_dynamics_derivatives`.
    pub derivative_evaluations: usize,
}

impl SolveReport {
    /// The single criterion of a one-term cost of weight 1.
    pub fn criterion(&self) -> Option<Criterion> {
        self.cost_terms.single()
    }

    /// The largest constraint violation: boundary conditions, torque bounds and (muscles
    /// without reserves) the torque balance.
    pub fn constraint_violation(&self) -> f64 {
        self.boundary_residual
            .max(self.bound_violation)
            .max(self.torque_balance)
            .max(self.limit_violation)
            .max(self.via_distance)
    }
}

/// An optimal movement: the joint path as a clamped quintic spline and the report of its
/// solve. It is a [`Trajectory`], so [`sample_motion`](crate::sample_motion) and controllers
/// take it directly.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimalMotion<const N: usize> {
    spline: QuinticSpline<N>,
    report: SolveReport,
}

impl<const N: usize> OptimalMotion<N> {
    /// The joint path.
    pub fn spline(&self) -> &QuinticSpline<N> {
        &self.spline
    }

    /// The solve's figures.
    pub fn report(&self) -> &SolveReport {
        &self.report
    }
}

impl<const N: usize> Trajectory<N> for OptimalMotion<N> {
    fn duration(&self) -> f64 {
        self.spline.duration()
    }

    fn sample(&self, t: f64) -> Sample<N> {
        self.spline.sample(t)
    }
}

/// What a residual block is built from at each of its collocation points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    /// `τ` (`N` rows).
    Torque,
    /// The joint powers `τᵢ q̇ᵢ` (`N` rows).
    Power,
    /// The hand position `H(q)` (`D` rows).
    Hand,
    /// The muscles' activations (`K` rows).
    Activation,
    /// The muscles' tendon forces (`K` rows).
    Force,
    /// The torque the muscles leave over, `τ − Σ r F` (`N` rows).
    Gap,
    /// The joint positions `q` (`N` rows).
    Position,
}

impl Quantity {
    fn muscular(self) -> bool {
        matches!(self, Quantity::Activation | Quantity::Force | Quantity::Gap)
    }
}

/// How a residual row enters the cost.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Penalty {
    /// `½ r²`.
    Square,
    /// `s (√(r² + δ²) − δ)`.
    SmoothAbs { scale: f64, delta: f64 },
    /// The augmented-Lagrangian term of `r − b ≤ 0` and `−r − b ≤ 0` with multipliers
    /// `λ⁺`, `λ⁻` and penalty `ρ`:
    /// `(max(0, λ⁺ + ρ(r − b))² − λ⁺² + max(0, λ⁻ − ρ(r + b))² − λ⁻²) / 2ρ`.
    Bound {
        bound: f64,
        upper: f64,
        lower: f64,
        rho: f64,
    },
    /// The augmented-Lagrangian term of `lo ≤ r ≤ hi` with multipliers `λ⁺` (of `r − hi ≤ 0`),
    /// `λ⁻` (of `lo − r ≤ 0`) and penalty `ρ`.
    Rate {
        lo: f64,
        hi: f64,
        upper: f64,
        lower: f64,
        rho: f64,
    },
    /// The augmented-Lagrangian term of the joint limits `lo ≤ r ≤ hi`, as [`Penalty::Rate`].
    Limit {
        lo: f64,
        hi: f64,
        upper: f64,
        lower: f64,
        rho: f64,
    },
    /// The augmented-Lagrangian term of a via point's `r = x` with multiplier `λ` and penalty
    /// `ρ`: `λ (r − x) + ρ (r − x)² / 2`.
    Via {
        target: f64,
        multiplier: f64,
        rho: f64,
    },
    /// `s |r|ᵖ / p` (`p ≥ 2`).
    Power { scale: f64, p: f64 },
    /// The augmented-Lagrangian term of `r = 0` with multiplier `λ` and penalty `ρ`, weighted
    /// by `s`: `s (λ r + ρ r² / 2)`.
    Equality {
        multiplier: f64,
        rho: f64,
        scale: f64,
    },
}

impl Penalty {
    /// `(φ(r), φ′(r), φ″(r))`.
    fn eval(self, r: f64) -> (f64, f64, f64) {
        match self {
            Penalty::Square => (0.5 * r * r, r, 1.0),
            Penalty::SmoothAbs { scale, delta } => {
                let s = r.hypot(delta);
                (
                    scale * (s - delta),
                    scale * r / s,
                    scale * delta * delta / (s * s * s),
                )
            }
            Penalty::Bound {
                bound,
                upper,
                lower,
                rho,
            } => {
                let a = (upper + rho * (r - bound)).max(0.0);
                let b = (lower - rho * (r + bound)).max(0.0);
                let value = (a * a - upper * upper + b * b - lower * lower) / (2.0 * rho);
                let curvature = if a > 0.0 { rho } else { 0.0 } + if b > 0.0 { rho } else { 0.0 };
                (value, a - b, curvature)
            }
            Penalty::Rate {
                lo,
                hi,
                upper,
                lower,
                rho,
            }
            | Penalty::Limit {
                lo,
                hi,
                upper,
                lower,
                rho,
            } => {
                let a = (upper + rho * (r - hi)).max(0.0);
                let b = (lower + rho * (lo - r)).max(0.0);
                let value = (a * a - upper * upper + b * b - lower * lower) / (2.0 * rho);
                let curvature = if a > 0.0 { rho } else { 0.0 } + if b > 0.0 { rho } else { 0.0 };
                (value, a - b, curvature)
            }
            Penalty::Via {
                target,
                multiplier,
                rho,
            } => {
                let e = r - target;
                (e * (multiplier + 0.5 * rho * e), multiplier + rho * e, rho)
            }
            Penalty::Power { scale, p } => {
                let m = r.abs();
                let low = m.powf(p - 2.0);
                (
                    scale * low * m * m / p,
                    scale * low * r,
                    scale * (p - 1.0) * low,
                )
            }
            Penalty::Equality {
                multiplier,
                rho,
                scale,
            } => (
                scale * (multiplier * r + 0.5 * rho * r * r),
                scale * (multiplier + rho * r),
                scale * rho,
            ),
        }
    }

    /// `φ(r) − φ(r_t)`, without the cancellation of the difference of two large values where
    /// the form allows.
    fn decrease(self, r: f64, rt: f64) -> f64 {
        match self {
            Penalty::Square => -0.5 * (rt - r) * (rt + r),
            Penalty::SmoothAbs { scale, delta } => {
                scale * (r - rt) * (r + rt) / (r.hypot(delta) + rt.hypot(delta))
            }
            Penalty::Equality {
                multiplier,
                rho,
                scale,
            } => scale * (r - rt) * (multiplier + 0.5 * rho * (r + rt)),
            Penalty::Via {
                target,
                multiplier,
                rho,
            } => (r - rt) * (multiplier + 0.5 * rho * (r + rt - 2.0 * target)),
            Penalty::Bound { .. }
            | Penalty::Power { .. }
            | Penalty::Rate { .. }
            | Penalty::Limit { .. } => self.eval(r).0 - self.eval(rt).0,
        }
    }
}

/// A block of residual rows: `r = Σ wₜ y(pointₜ)` of one quantity, each row penalized alike
/// (the bound rows each have their own multipliers, so they are blocks of one row).
#[derive(Debug, Clone)]
struct Block {
    quantity: Quantity,
    /// First and (for one-row blocks) only row of the quantity in this block.
    component: Option<usize>,
    terms: Vec<(usize, f64)>,
    penalty: Penalty,
    /// The criterion the block belongs to (`None` for the bound terms).
    criterion: Option<Criterion>,
    /// Weight of the criterion in the cost (the block's value is weight × criterion).
    weight: f64,
    /// A block of the reserve actuators' cost.
    reserve: bool,
}

/// One collocation point's quantities and their derivatives in `(q, q̇, q̈)`.
struct Point<const N: usize, const D: usize> {
    d: InverseDerivatives<f64, N>,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    hand: SVector<f64, D>,
    hand_jacobian: SMatrix<f64, D, N>,
    /// The activations at the point and the muscles there (muscle-driven arms).
    activations: Vec<f64>,
    muscle: Option<MusclePoint<N>>,
}

impl<const N: usize, const D: usize> Point<N, D> {
    fn value(&self, quantity: Quantity, a: usize) -> f64 {
        match quantity {
            Quantity::Torque => self.d.tau[a],
            Quantity::Power => self.d.tau[a] * self.qd[a],
            Quantity::Hand => self.hand[a],
            Quantity::Activation => self.activations[a],
            Quantity::Force => self.muscle.as_ref().map_or(0.0, |m| m.forces[a]),
            Quantity::Gap => self.d.tau[a] - self.muscle.as_ref().map_or(0.0, |m| m.torque[a]),
            Quantity::Position => self.q[a],
        }
    }

    /// `∂y_a/∂aᵢ`, the activation `i` of the same point.
    fn activation_partial(&self, quantity: Quantity, a: usize, i: usize) -> f64 {
        match (quantity, &self.muscle) {
            (Quantity::Activation, _) => f64::from(u8::from(a == i)),
            (Quantity::Force, Some(m)) if a == i => m.dforce_da[i],
            (Quantity::Gap, Some(m)) => -m.dtorque_da[(a, i)],
            _ => 0.0,
        }
    }

    /// `∂y_a/∂(q_j, q̇_j, q̈_j)`.
    fn partials(&self, quantity: Quantity, a: usize, j: usize) -> [f64; 3] {
        let d = &self.d;
        match quantity {
            Quantity::Torque => [d.dtau_dq[(a, j)], d.dtau_dqd[(a, j)], d.mass_matrix[(a, j)]],
            Quantity::Power => {
                let v = self.qd[a];
                [
                    v * d.dtau_dq[(a, j)],
                    v * d.dtau_dqd[(a, j)] + if a == j { d.tau[a] } else { 0.0 },
                    v * d.mass_matrix[(a, j)],
                ]
            }
            Quantity::Hand => [self.hand_jacobian[(a, j)], 0.0, 0.0],
            Quantity::Position => [f64::from(u8::from(a == j)), 0.0, 0.0],
            Quantity::Activation => [0.0; 3],
            Quantity::Force => match &self.muscle {
                Some(m) => [m.dforce_dq[(a, j)], m.dforce_dqd[(a, j)], 0.0],
                None => [0.0; 3],
            },
            Quantity::Gap => {
                let (tq, tqd) = match &self.muscle {
                    Some(m) => (m.dtorque_dq[(a, j)], m.dtorque_dqd[(a, j)]),
                    None => (0.0, 0.0),
                };
                [
                    d.dtau_dq[(a, j)] - tq,
                    d.dtau_dqd[(a, j)] - tqd,
                    d.mass_matrix[(a, j)],
                ]
            }
        }
    }
}

fn rows_of<const N: usize, const D: usize>(block: &Block, muscles: usize) -> usize {
    match (block.component, block.quantity) {
        (Some(_), _) => 1,
        (None, Quantity::Hand) => D,
        (None, Quantity::Activation | Quantity::Force) => muscles,
        (None, _) => N,
    }
}

/// What the collocation needs of a muscle-driven arm.
pub(crate) struct MuscleSetup<'a, const N: usize> {
    /// The muscles.
    pub actuation: &'a dyn Actuation<N>,
    /// `p` of the activation criterion and the reserves.
    pub exponent: f64,
    /// The reserves' optimal torque ρ (none: the torques are balanced exactly).
    pub reserve: Option<f64>,
    /// Without reserves, the largest imbalance that counts as met, N·m.
    pub torque_tolerance: f64,
    /// The activation law whose rates bound the activations' (`f(a, 0) ≤ ȧ ≤ f(a, 1)`), if
    /// the excitations are to stay in `[0, 1]`.
    pub law: Option<armdyn_muscle::Activation>,
    /// The starting activations, `K` per collocation point.
    pub initial: Vec<f64>,
}

/// The collocation problem: the joint path `q(t) = Σᵢ Nᵢ(t) cᵢ` on `K` uniform spline
/// intervals, its first `f` and last `f` control points fixed (`f` from
/// [`Cost::fixed_ends`]), the others the parameters `θ`.
struct Collocation<'a, const N: usize, const D: usize> {
    /// The muscles of a muscle-driven arm, and their number `K` (0 without).
    actuation: Option<&'a dyn Actuation<N>>,
    /// The activation law that bounds the activations' rates.
    law: Option<armdyn_muscle::Activation>,
    muscles: usize,
    fixed: usize,
    free: usize,
    intervals: usize,
    spline_intervals: usize,
    duration: f64,
    /// Per collocation point: first control index and `[N, N′, N″]` of the six non-zero
    /// basis functions.
    basis: Vec<(usize, [[f64; DEGREE + 1]; 3])>,
    /// The same at the via points' times: points `M + 1, M + 2, …` (after the collocation
    /// points).
    via_basis: Vec<(usize, [[f64; DEGREE + 1]; 3])>,
    /// The via points' times.
    via_times: Vec<f64>,
    template: Vec<SVector<f64, N>>,
    blocks: Vec<Block>,
    /// First row of every block, and the total.
    offsets: Vec<usize>,
    rows: usize,
    needs_hand: bool,
}

/// Residuals, Jacobian and penalty derivatives of one evaluation.
struct Evaluation<const N: usize> {
    r: DVector<f64>,
    jac: DMatrix<f64>,
    /// `φ′(r)` and `φ″(r)` per row.
    first: DVector<f64>,
    second: DVector<f64>,
    value: f64,
    derivatives: Vec<InverseDerivatives<f64, N>>,
    /// Per block, the ranges of Jacobian columns that can be non-zero: the spline's and the
    /// activations'.
    bands: Vec<[(usize, usize); 2]>,
}

impl<const N: usize> Evaluation<N> {
    /// The generalized Gauss–Newton matrix `Jᵀ diag(φ″) J`, summed block by block over the band
    /// of each block (each block touches at most a few neighbouring control points).
    fn normal_matrix(&self, offsets: &[usize], total: usize) -> DMatrix<f64> {
        let p = self.jac.ncols();
        let mut normal = DMatrix::zeros(p, p);
        for (block, &[(lo, hi), (alo, ahi)]) in self.bands.iter().enumerate() {
            let (r0, r1) = (
                offsets[block],
                offsets.get(block + 1).copied().unwrap_or(total),
            );
            if ahi > alo {
                // Two ranges of columns: gathered, multiplied, scattered.
                let cols: Vec<usize> = (lo..hi.max(lo)).chain(alo..ahi).collect();
                let jb = DMatrix::from_fn(r1 - r0, cols.len(), |i, c| {
                    self.jac[(r0 + i, cols[c])] * self.second[r0 + i].sqrt()
                });
                let small = jb.tr_mul(&jb);
                for (x, &cx) in cols.iter().enumerate() {
                    for (y, &cy) in cols.iter().enumerate() {
                        normal[(cx, cy)] += small[(x, y)];
                    }
                }
                continue;
            }
            if hi <= lo {
                continue;
            }
            let w = hi - lo;
            let mut jb = self.jac.view((r0, lo), (r1 - r0, w)).into_owned();
            for (i, mut row) in jb.row_iter_mut().enumerate() {
                row *= self.second[r0 + i].sqrt();
            }
            normal
                .view_mut((lo, lo), (w, w))
                .gemm_tr(1.0, &jb, &jb, 1.0);
        }
        normal
    }

    /// `∇f = Jᵀ φ′(r)`.
    fn gradient(&self) -> DVector<f64> {
        self.jac.tr_mul(&self.first)
    }
}

impl<'a, const N: usize, const D: usize> Collocation<'a, N, D> {
    fn new(
        cost: &Cost,
        options: &OptimizeOptions,
        duration: f64,
        q0: SVector<f64, N>,
        qt: SVector<f64, N>,
        muscles: Option<&MuscleSetup<'a, N>>,
    ) -> Self {
        let k = options.spline_intervals;
        let m = options.collocation_intervals;
        let fixed = cost.fixed_ends();
        let count = k + DEGREE;
        let mut template = vec![q0; count];
        for c in template.iter_mut().skip(count - fixed) {
            *c = qt;
        }
        let breaks = uniform_breaks(duration, k);
        let knots = clamped_knots(&breaks);
        let basis = uniform_breaks(duration, m)
            .iter()
            .map(|&t| {
                let (first, d) = basis_at(&knots, &breaks, t);
                (first, [d[0], d[1], d[2]])
            })
            .collect();
        let dt = duration / m as f64;
        let trapezoid = |k: usize| if k == 0 || k == m { 0.5 * dt } else { dt };
        let mut blocks = Vec::new();
        for &(criterion, weight) in cost.terms() {
            let block = |quantity, terms, penalty| Block {
                quantity,
                component: None,
                terms,
                penalty,
                criterion: Some(criterion),
                weight,
                reserve: false,
            };
            let exponent = muscles.map_or(2.0, |m| m.exponent);
            match criterion {
                Criterion::TorqueChange => {
                    let w = (weight / dt).sqrt();
                    for k in 0..m {
                        blocks.push(block(
                            Quantity::Torque,
                            vec![(k + 1, w), (k, -w)],
                            Penalty::Square,
                        ));
                    }
                }
                Criterion::Torque => {
                    for k in 0..=m {
                        let w = (weight * trapezoid(k)).sqrt();
                        blocks.push(block(Quantity::Torque, vec![(k, w)], Penalty::Square));
                    }
                }
                Criterion::Energy => {
                    for k in 0..=m {
                        blocks.push(block(
                            Quantity::Power,
                            vec![(k, 1.0)],
                            Penalty::SmoothAbs {
                                scale: weight * trapezoid(k),
                                delta: options.energy_smoothing,
                            },
                        ));
                    }
                }
                Criterion::HandJerk => {
                    let w = (weight * dt).sqrt() / (dt * dt * dt);
                    for k in 0..m.saturating_sub(2) {
                        blocks.push(block(
                            Quantity::Hand,
                            vec![(k + 3, w), (k + 2, -3.0 * w), (k + 1, 3.0 * w), (k, -w)],
                            Penalty::Square,
                        ));
                    }
                }
                Criterion::Activation => {
                    for k in 0..=m {
                        let scale = weight * trapezoid(k);
                        blocks.push(if exponent == 2.0 {
                            block(
                                Quantity::Activation,
                                vec![(k, scale.sqrt())],
                                Penalty::Square,
                            )
                        } else {
                            block(
                                Quantity::Activation,
                                vec![(k, 1.0)],
                                Penalty::Power { scale, p: exponent },
                            )
                        });
                    }
                }
                Criterion::MuscleForce => {
                    for k in 0..=m {
                        let w = (weight * trapezoid(k)).sqrt();
                        blocks.push(block(Quantity::Force, vec![(k, w)], Penalty::Square));
                    }
                }
                Criterion::ActivationChange => {
                    let w = (weight / dt).sqrt();
                    for k in 0..m {
                        blocks.push(block(
                            Quantity::Activation,
                            vec![(k + 1, w), (k, -w)],
                            Penalty::Square,
                        ));
                    }
                }
            }
        }
        // The torque balance of muscle-driven arms: the reserves' cost, or the exact balance
        // by an augmented Lagrangian (one row per point and joint, each with its multiplier).
        if let Some(setup) = muscles {
            for k in 0..=m {
                match setup.reserve {
                    Some(rho) => blocks.push(Block {
                        quantity: Quantity::Gap,
                        component: None,
                        terms: vec![(k, 1.0 / rho)],
                        penalty: Penalty::Power {
                            scale: trapezoid(k),
                            p: setup.exponent,
                        },
                        criterion: None,
                        weight: 0.0,
                        reserve: true,
                    }),
                    None => {
                        for a in 0..N {
                            blocks.push(Block {
                                quantity: Quantity::Gap,
                                component: Some(a),
                                terms: vec![(k, 1.0)],
                                penalty: Penalty::Equality {
                                    multiplier: 0.0,
                                    rho: 1.0,
                                    scale: trapezoid(k),
                                },
                                criterion: None,
                                weight: 0.0,
                                reserve: false,
                            });
                        }
                    }
                }
            }
        }
        let needs_hand = cost.weight(Criterion::HandJerk) > 0.0;
        let mut problem = Collocation {
            actuation: muscles.map(|m| m.actuation),
            law: muscles.and_then(|m| m.law),
            muscles: muscles.map_or(0, |m| m.actuation.count()),
            fixed,
            free: count - 2 * fixed,
            intervals: m,
            spline_intervals: k,
            duration,
            basis,
            via_basis: Vec::new(),
            via_times: Vec::new(),
            template,
            blocks,
            offsets: Vec::new(),
            rows: 0,
            needs_hand,
        };
        problem.layout();
        problem
    }

    fn layout(&mut self) {
        self.offsets.clear();
        let mut row = 0;
        for b in &self.blocks {
            self.offsets.push(row);
            row += rows_of::<N, D>(b, self.muscles);
        }
        self.rows = row;
    }

    /// Adds the bound rows (one per collocation point and bounded joint) with multipliers 0.
    fn add_bounds(&mut self, bounds: &SVector<f64, N>, rho: f64) {
        for k in 0..=self.intervals {
            for a in 0..N {
                if bounds[a].is_finite() {
                    self.blocks.push(Block {
                        quantity: Quantity::Torque,
                        component: Some(a),
                        terms: vec![(k, 1.0)],
                        penalty: Penalty::Bound {
                            bound: bounds[a],
                            upper: 0.0,
                            lower: 0.0,
                            rho,
                        },
                        criterion: None,
                        weight: 0.0,
                        reserve: false,
                    });
                }
            }
        }
        self.layout();
    }

    /// Adds the rows of the joint limits (one per collocation point and limited joint) and of
    /// the via points (one per coordinate, at a point appended at the via point's time), with
    /// multipliers 0 and penalty `rho`.
    fn add_constraints(&mut self, limits: &[(f64, f64)], via: &[(f64, SVector<f64, D>)], rho: f64) {
        for k in 0..=self.intervals {
            for (a, &(lo, hi)) in limits.iter().enumerate() {
                if lo.is_finite() || hi.is_finite() {
                    self.blocks.push(Block {
                        quantity: Quantity::Position,
                        component: Some(a),
                        terms: vec![(k, 1.0)],
                        penalty: Penalty::Limit {
                            lo,
                            hi,
                            upper: 0.0,
                            lower: 0.0,
                            rho,
                        },
                        criterion: None,
                        weight: 0.0,
                        reserve: false,
                    });
                }
            }
        }
        if !via.is_empty() {
            let breaks = uniform_breaks(self.duration, self.spline_intervals);
            let knots = clamped_knots(&breaks);
            for (v, (t, x)) in via.iter().enumerate() {
                let (first, d) = basis_at(&knots, &breaks, *t);
                self.via_basis.push((first, [d[0], d[1], d[2]]));
                self.via_times.push(*t);
                for a in 0..D {
                    self.blocks.push(Block {
                        quantity: Quantity::Hand,
                        component: Some(a),
                        terms: vec![(self.intervals + 1 + v, 1.0)],
                        penalty: Penalty::Via {
                            target: x[a],
                            multiplier: 0.0,
                            rho,
                        },
                        criterion: None,
                        weight: 0.0,
                        reserve: false,
                    });
                }
            }
            self.needs_hand = true;
        }
        self.layout();
    }

    /// Multiplies the penalty `ρ` of the joint limits and via points by `factor`.
    fn scale_constraint_penalty(&mut self, factor: f64) {
        for b in &mut self.blocks {
            if let Penalty::Limit { rho, .. } | Penalty::Via { rho, .. } = &mut b.penalty {
                *rho *= factor;
            }
        }
    }

    /// The multiplier updates of the joint limits and via points at the residuals `r`, then
    /// `ρ ← growth · ρ`.
    fn update_constraint_multipliers(&mut self, r: &DVector<f64>, growth: f64) {
        for (b, &row) in self.blocks.iter_mut().zip(&self.offsets) {
            let v = r[row];
            match &mut b.penalty {
                Penalty::Limit {
                    lo,
                    hi,
                    upper,
                    lower,
                    rho,
                } => {
                    *upper = (*upper + *rho * (v - *hi)).max(0.0);
                    *lower = (*lower + *rho * (*lo - v)).max(0.0);
                    *rho *= growth;
                }
                Penalty::Via {
                    target,
                    multiplier,
                    rho,
                } => {
                    *multiplier += *rho * (v - *target);
                    *rho *= growth;
                }
                _ => {}
            }
        }
    }

    /// The largest excess of a joint limit at the residuals `r`, with its joint (1-based) and
    /// point.
    fn limit_violation(&self, r: &DVector<f64>) -> (f64, usize, usize) {
        let mut worst = (0.0, 0, 0);
        for (b, &row) in self.blocks.iter().zip(&self.offsets) {
            if let (Penalty::Limit { lo, hi, .. }, Some(a)) = (b.penalty, b.component) {
                let excess = (lo - r[row]).max(r[row] - hi);
                if excess > worst.0 {
                    worst = (excess, a + 1, b.terms[0].0);
                }
            }
        }
        worst
    }

    /// The largest distance of the hand from a via point at the residuals `r`, with the via
    /// point (1-based).
    fn via_violation(&self, r: &DVector<f64>) -> (f64, usize) {
        let mut distance = vec![0.0; self.via_times.len()];
        for (b, &row) in self.blocks.iter().zip(&self.offsets) {
            if let Penalty::Via { target, .. } = b.penalty {
                let e = r[row] - target;
                distance[b.terms[0].0 - self.intervals - 1] += e * e;
            }
        }
        distance
            .iter()
            .enumerate()
            .fold((0.0, 0), |(d, i), (j, e)| {
                if e.sqrt() > d {
                    (e.sqrt(), j + 1)
                } else {
                    (d, i)
                }
            })
    }

    /// Adds the rate rows `f(ā, 0) ≤ (aₖ₊₁ − aₖ)/Δt ≤ f(ā, 1)` of every muscle and interval
    /// (`ā` the interval's mean activation, frozen at `θ` until [`refresh_rates`]), multipliers 0.
    fn add_rates(&mut self, theta: &DVector<f64>) {
        if self.law.is_none() {
            return;
        }
        let dt = self.duration / self.intervals as f64;
        for p in 0..self.intervals {
            for i in 0..self.muscles {
                self.blocks.push(Block {
                    quantity: Quantity::Activation,
                    component: Some(i),
                    terms: vec![(p + 1, 1.0 / dt), (p, -1.0 / dt)],
                    penalty: Penalty::Rate {
                        lo: 0.0,
                        hi: 0.0,
                        upper: 0.0,
                        lower: 0.0,
                        rho: dt,
                    },
                    criterion: None,
                    weight: 0.0,
                    reserve: false,
                });
            }
        }
        self.layout();
        self.refresh_rates(theta);
    }

    /// The rate rows' bounds `f(ā, 0)`, `f(ā, 1)` at the activations of `θ`.
    fn refresh_rates(&mut self, theta: &DVector<f64>) {
        let Some(law) = self.law else {
            return;
        };
        let (sp, k) = (self.spline_parameters(), self.muscles);
        for b in &mut self.blocks {
            if let (Penalty::Rate { lo, hi, .. }, Some(i)) = (&mut b.penalty, b.component) {
                let p = b.terms[1].0;
                let a = 0.5 * (theta[sp + p * k + i] + theta[sp + (p + 1) * k + i]);
                *lo = law.rate(a, 0.0);
                *hi = law.rate(a, 1.0);
            }
        }
    }

    /// The largest excess of a rate row over its bounds at the residuals `r`, with its muscle
    /// (0-based) and interval.
    fn rate_violation(&self, r: &DVector<f64>) -> (f64, usize, usize) {
        let mut worst = (0.0, 0, 0);
        for (b, &row) in self.blocks.iter().zip(&self.offsets) {
            if let (Penalty::Rate { lo, hi, .. }, Some(i)) = (b.penalty, b.component) {
                let excess = (lo - r[row]).max(r[row] - hi);
                if excess > worst.0 {
                    worst = (excess, i, b.terms[1].0);
                }
            }
        }
        worst
    }

    /// The rate rows' multiplier update, then `ρ ← growth · ρ`.
    fn update_rate_multipliers(&mut self, r: &DVector<f64>, growth: f64) {
        for (b, &row) in self.blocks.iter_mut().zip(&self.offsets) {
            if let Penalty::Rate {
                lo,
                hi,
                upper,
                lower,
                rho,
            } = &mut b.penalty
            {
                let v = r[row];
                *upper = (*upper + *rho * (v - *hi)).max(0.0);
                *lower = (*lower + *rho * (*lo - v)).max(0.0);
                *rho *= growth;
            }
        }
    }

    /// The multiplier update of the torque balance, `λ ← λ + ρ r`, then `ρ ← growth · ρ`.
    fn update_balance_multipliers(&mut self, r: &DVector<f64>, growth: f64) {
        for (b, &row) in self.blocks.iter_mut().zip(&self.offsets) {
            if let Penalty::Equality {
                multiplier, rho, ..
            } = &mut b.penalty
            {
                *multiplier += *rho * r[row];
                *rho *= growth;
            }
        }
    }

    /// Whether the torques are balanced exactly (muscles without reserves).
    fn balances(&self) -> bool {
        self.blocks
            .iter()
            .any(|b| matches!(b.penalty, Penalty::Equality { .. }))
    }

    /// The largest `|τ − Σ r F|` of the balance rows, with its joint (1-based) and point.
    fn balance_violation(&self, r: &DVector<f64>) -> (f64, usize, usize) {
        let mut worst = (0.0, 0, 0);
        for (b, &row) in self.blocks.iter().zip(&self.offsets) {
            if let (Penalty::Equality { .. }, Some(a)) = (b.penalty, b.component) {
                let v = r[row].abs();
                if v > worst.0 {
                    worst = (v, a + 1, b.terms[0].0);
                }
            }
        }
        worst
    }

    /// The half-bandwidth of the activations' block of the normal matrix: the widest range of
    /// activation columns of one block of rows.
    fn activation_band(&self) -> usize {
        let k = self.muscles;
        let mut width = k;
        for b in &self.blocks {
            if b.quantity.muscular() {
                let (lo, hi) = b
                    .terms
                    .iter()
                    .fold((usize::MAX, 0), |(lo, hi), &(p, _)| (lo.min(p), hi.max(p)));
                width = width.max((hi - lo + 1) * k);
            }
        }
        width
    }

    /// Parameters of the spline (the activations follow).
    fn spline_parameters(&self) -> usize {
        self.free * N
    }

    /// The gradient with the components of activations held at a bound zeroed (those at 0
    /// with a positive component, at 1 with a negative one): the first-order optimality
    /// measure of the box-constrained problem (the gradient itself without muscles).
    fn kkt_gradient(&self, theta: &DVector<f64>, g: &DVector<f64>) -> DVector<f64> {
        let mut out = g.clone();
        for i in self.spline_parameters()..theta.len() {
            if self.held(theta, g, i) {
                out[i] = 0.0;
            }
        }
        out
    }

    fn held(&self, theta: &DVector<f64>, g: &DVector<f64>, i: usize) -> bool {
        self.near_bound(theta, g, i, 0.0)
    }

    /// An activation within `ε` of a bound with the gradient pushing it there.
    fn near_bound(&self, theta: &DVector<f64>, g: &DVector<f64>, i: usize, epsilon: f64) -> bool {
        i >= self.spline_parameters()
            && ((theta[i] <= epsilon && g[i] > 0.0) || (theta[i] >= 1.0 - epsilon && g[i] < 0.0))
    }

    /// `θ` with the activations clamped to `[0, 1]`.
    fn project(&self, theta: &mut DVector<f64>) {
        for i in self.spline_parameters()..theta.len() {
            theta[i] = theta[i].clamp(0.0, 1.0);
        }
    }

    /// The multiplier update `λ⁺ ← max(0, λ⁺ + ρ(τ − b))`, `λ⁻ ← max(0, λ⁻ − ρ(τ + b))` at
    /// the residuals `r`, then `ρ ← growth · ρ`.
    fn update_multipliers(&mut self, r: &DVector<f64>, growth: f64) {
        for (b, &row) in self.blocks.iter_mut().zip(&self.offsets) {
            if let Penalty::Bound {
                bound,
                upper,
                lower,
                rho,
            } = &mut b.penalty
            {
                let v = r[row];
                *upper = (*upper + *rho * (v - *bound)).max(0.0);
                *lower = (*lower - *rho * (v + *bound)).max(0.0);
                *rho *= growth;
            }
        }
    }

    /// The largest excess `|τ| − b` of the bound rows at the residuals `r`, with its joint.
    fn bound_violation(&self, r: &DVector<f64>) -> (f64, usize) {
        let mut worst = (0.0, 0);
        for (b, &row) in self.blocks.iter().zip(&self.offsets) {
            if let (Penalty::Bound { bound, .. }, Some(a)) = (b.penalty, b.component) {
                let excess = r[row].abs() - bound;
                if excess > worst.0 {
                    worst = (excess, a + 1);
                }
            }
        }
        worst
    }

    fn parameters(&self) -> usize {
        self.free * N + (self.intervals + 1) * self.muscles
    }

    fn control(&self, theta: &DVector<f64>) -> Vec<SVector<f64, N>> {
        let mut c = self.template.clone();
        for i in 0..self.free {
            for j in 0..N {
                c[self.fixed + i][j] = theta[i * N + j];
            }
        }
        c
    }

    /// `(q, q̇, q̈)` at every collocation point.
    fn states(&self, control: &[SVector<f64, N>]) -> Vec<[SVector<f64, N>; 3]> {
        self.basis
            .iter()
            .chain(&self.via_basis)
            .map(|(first, b)| {
                // Relative to the first control point (the basis sums to 1, its derivatives to
                // 0), which avoids the cancellation of large terms in q̇ and q̈.
                let reference = control[*first];
                let mut s = [reference, SVector::zeros(), SVector::zeros()];
                for (order, row) in b.iter().enumerate() {
                    for (l, v) in row.iter().enumerate().skip(1) {
                        s[order] += (control[first + l] - reference) * *v;
                    }
                }
                s
            })
            .collect()
    }

    /// The least-squares fit of the free control points to the motion's positions at the
    /// collocation points.
    fn fit<P: Trajectory<N> + ?Sized>(&self, motion: &P) -> Option<DVector<f64>> {
        let points = self.basis.len();
        let mut a = DMatrix::<f64>::zeros(points, self.free);
        let mut b = DMatrix::<f64>::zeros(points, N);
        for (k, ((first, basis), t)) in self
            .basis
            .iter()
            .zip(uniform_breaks(self.duration, self.intervals))
            .enumerate()
        {
            let mut target = motion.sample(t).position;
            for (l, v) in basis[0].iter().enumerate() {
                let c = first + l;
                if (self.fixed..self.fixed + self.free).contains(&c) {
                    a[(k, c - self.fixed)] += v;
                } else {
                    target -= self.template[c] * *v;
                }
            }
            for j in 0..N {
                b[(k, j)] = target[j];
            }
        }
        let mut theta = DVector::zeros(self.parameters());
        for j in 0..N {
            let x = least_squares(&a, &b.column(j).into_owned())?;
            for i in 0..self.free {
                theta[i * N + j] = x[i];
            }
        }
        Some(theta)
    }

    /// The quantities at the collocation points of the states, with the activations `θ_a`
    /// (`K` per point) of a muscle-driven arm.
    fn points<A>(
        &self,
        arm: &A,
        states: &[[SVector<f64, N>; 3]],
        activations: &[f64],
        derivative_time: &mut Duration,
    ) -> Result<Vec<Point<N, D>>, ReachError>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    {
        let start = Instant::now();
        let derivatives: Vec<InverseDerivatives<f64, N>> = states
            .iter()
            .map(|[q, qd, qdd]| arm.inverse_dynamics_derivatives(q, qd, qdd))
            .collect();
        *derivative_time += start.elapsed();
        let k = self.muscles;
        let dt = self.duration / self.intervals as f64;
        states
            .iter()
            .zip(derivatives)
            .enumerate()
            .map(|(point, ([q, qd, _], d))| {
                let (hand, hand_jacobian) = if self.needs_hand {
                    (arm.hand_position(q), arm.hand_jacobian(q))
                } else {
                    (SVector::zeros(), SMatrix::zeros())
                };
                let a = activations
                    .get(point * k..(point + 1) * k)
                    .unwrap_or(&[])
                    .to_vec();
                // The via points' states, after the collocation points', have no activations.
                let muscle = match self.actuation {
                    Some(m) if point <= self.intervals => {
                        Some(m.at(q, qd, &a).map_err(|source| ReachError::Muscles {
                            time: point as f64 * dt,
                            source,
                        })?)
                    }
                    _ => None,
                };
                Ok(Point {
                    d,
                    q: *q,
                    qd: *qd,
                    hand,
                    hand_jacobian,
                    activations: a,
                    muscle,
                })
            })
            .collect()
    }

    /// Residuals `r(θ)`, the exact Jacobian `∂r/∂θ` by the chain rule
    /// (`∂y/∂cᵢ = ∂y/∂q Nᵢ(tₖ) + ∂y/∂q̇ Nᵢ′(tₖ) + ∂y/∂q̈ Nᵢ″(tₖ)` per joint column, with
    /// `∂τ/∂q`, `∂τ/∂q̇` and `M` from [`ArmDerivatives`] and the hand Jacobian), and the
    /// penalties' derivatives.
    fn evaluate<A>(
        &self,
        arm: &A,
        theta: &DVector<f64>,
        derivative_time: &mut Duration,
    ) -> Result<Evaluation<N>, ReachError>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    {
        let control = self.control(theta);
        let states = self.states(&control);
        let sp = self.spline_parameters();
        let points = self.points(arm, &states, &theta.as_slice()[sp..], derivative_time)?;
        let k_muscles = self.muscles;
        let rows = self.rows;
        let mut r = DVector::zeros(rows);
        let mut jac = DMatrix::zeros(rows, self.parameters());
        let mut bands = Vec::with_capacity(self.blocks.len());
        let free = self.fixed..self.fixed + self.free;
        for (block, &row0) in self.blocks.iter().zip(&self.offsets) {
            let (mut lo, mut hi) = (usize::MAX, 0);
            let (mut alo, mut ahi) = (usize::MAX, 0);
            let components = match block.component {
                Some(a) => a..a + 1,
                None => 0..rows_of::<N, D>(block, k_muscles),
            };
            for &(k, w) in &block.terms {
                let p = &points[k];
                for (i, a) in components.clone().enumerate() {
                    r[row0 + i] += w * p.value(block.quantity, a);
                }
                if block.quantity.muscular() && k_muscles > 0 {
                    let col0 = sp + k * k_muscles;
                    alo = alo.min(col0);
                    ahi = ahi.max(col0 + k_muscles);
                    for i in 0..k_muscles {
                        for (ri, a) in components.clone().enumerate() {
                            jac[(row0 + ri, col0 + i)] +=
                                w * p.activation_partial(block.quantity, a, i);
                        }
                    }
                }
                let (first, basis) = self
                    .basis
                    .get(k)
                    .unwrap_or_else(|| &self.via_basis[k - self.basis.len()]);
                let c_lo = (*first).clamp(free.start, free.end) - self.fixed;
                let c_hi = (first + DEGREE + 1).clamp(free.start, free.end) - self.fixed;
                lo = lo.min(c_lo * N);
                hi = hi.max(c_hi * N);
                let [n0, n1, n2] = basis;
                for (l, ((b0, b1), b2)) in n0.iter().zip(n1).zip(n2).enumerate() {
                    let c = first + l;
                    if !free.contains(&c) {
                        continue;
                    }
                    let (b0, b1, b2) = (w * b0, w * b1, w * b2);
                    let col0 = (c - self.fixed) * N;
                    for j in 0..N {
                        for (i, a) in components.clone().enumerate() {
                            let [y0, y1, y2] = p.partials(block.quantity, a, j);
                            jac[(row0 + i, col0 + j)] += y0 * b0 + y1 * b1 + y2 * b2;
                        }
                    }
                }
            }
            bands.push([(lo.min(hi), hi), (alo.min(ahi), ahi)]);
        }
        let mut first = DVector::zeros(rows);
        let mut second = DVector::zeros(rows);
        let mut value = 0.0;
        for (block, &row0) in self.blocks.iter().zip(&self.offsets) {
            for i in 0..rows_of::<N, D>(block, k_muscles) {
                let (v, d1, d2) = block.penalty.eval(r[row0 + i]);
                value += v;
                first[row0 + i] = d1;
                second[row0 + i] = d2;
            }
        }
        Ok(Evaluation {
            r,
            jac,
            first,
            second,
            value,
            derivatives: points.into_iter().map(|p| p.d).collect(),
            bands,
        })
    }

    /// `f(θ) − f(θ_t)` from the two evaluations' residuals.
    fn decrease(&self, current: &Evaluation<N>, trial: &Evaluation<N>) -> f64 {
        let mut total = 0.0;
        for (block, &row0) in self.blocks.iter().zip(&self.offsets) {
            for i in 0..rows_of::<N, D>(block, self.muscles) {
                total += block
                    .penalty
                    .decrease(current.r[row0 + i], trial.r[row0 + i]);
            }
        }
        total
    }

    /// The reserves' cost at the residuals `r`.
    fn reserve_cost(&self, r: &DVector<f64>) -> f64 {
        let mut v = 0.0;
        for (block, &row0) in self.blocks.iter().zip(&self.offsets) {
            if block.reserve {
                for i in 0..rows_of::<N, D>(block, self.muscles) {
                    v += block.penalty.eval(r[row0 + i]).0;
                }
            }
        }
        v
    }

    /// Each criterion's (unweighted) value and the weighted sum, without the bound terms.
    fn criteria(&self, e: &Evaluation<N>, cost: &Cost) -> (Vec<(Criterion, f64)>, f64) {
        let mut values: Vec<(Criterion, f64)> =
            cost.terms().iter().map(|(c, _)| (*c, 0.0)).collect();
        let mut total = 0.0;
        for (block, &row0) in self.blocks.iter().zip(&self.offsets) {
            let Some(criterion) = block.criterion else {
                continue;
            };
            let mut v = 0.0;
            for i in 0..rows_of::<N, D>(block, self.muscles) {
                v += block.penalty.eval(e.r[row0 + i]).0;
            }
            total += v;
            if let Some(slot) = values.iter_mut().find(|(c, _)| *c == criterion) {
                slot.1 += v / block.weight;
            }
        }
        (values, total)
    }
}

/// The Cholesky factor `L` (`A = L Lᵀ`, in the lower triangle of `a`) of a symmetric positive
/// definite matrix whose entries vanish beyond `width − 1` off the diagonal, in
/// `O(n width²)`; false if it is not positive definite.
fn banded_cholesky(a: &mut DMatrix<f64>, width: usize) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let start = j.saturating_sub(width);
        let mut d = a[(j, j)];
        for k in start..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..(j + width + 1).min(n) {
            let mut v = a[(i, j)];
            for k in i.saturating_sub(width).max(start)..j {
                v -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = v / d;
        }
    }
    true
}

/// `A⁻¹ b` from the banded factor of [`banded_cholesky`].
fn banded_solve(l: &DMatrix<f64>, width: usize, mut b: DVector<f64>) -> DVector<f64> {
    let n = l.nrows();
    for i in 0..n {
        let mut v = b[i];
        for k in i.saturating_sub(width)..i {
            v -= l[(i, k)] * b[k];
        }
        b[i] = v / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..(i + width + 1).min(n) {
            v -= l[(k, i)] * b[k];
        }
        b[i] = v / l[(i, i)];
    }
    b
}

/// `−H⁻¹ g` for the normal matrix of a muscle-driven problem, `H = [[H_ss, H_sa], [H_as,
/// H_aa]]` with the spline's `s` parameters first and the activations' block `H_aa` banded:
/// by the Schur complement `S = H_ss − H_sa H_aa⁻¹ H_as` (dense, small), in
/// `O(n_a w² + s n_a w + s³)` instead of `O((s + n_a)³)`.
fn schur_solve(h: DMatrix<f64>, g: &DVector<f64>, s: usize, width: usize) -> Option<DVector<f64>> {
    let n = h.nrows() - s;
    let mut haa = h.view((s, s), (n, n)).into_owned();
    if !banded_cholesky(&mut haa, width) {
        return None;
    }
    let has = h.view((s, 0), (n, s)).into_owned();
    // X = H_aa⁻¹ H_as, column by column.
    let mut x = DMatrix::zeros(n, s);
    for c in 0..s {
        x.set_column(c, &banded_solve(&haa, width, has.column(c).into_owned()));
    }
    let ga = g.rows(s, n).into_owned();
    let ya = banded_solve(&haa, width, ga.clone());
    let schur = h.view((0, 0), (s, s)) - has.tr_mul(&x);
    let rs = g.rows(0, s) - has.tr_mul(&ya);
    let ds = if s > 0 {
        -schur.cholesky()?.solve(&rs)
    } else {
        DVector::zeros(0)
    };
    let da = -(ya + &x * &ds);
    let mut out = DVector::zeros(s + n);
    out.rows_mut(0, s).copy_from(&ds);
    out.rows_mut(s, n).copy_from(&da);
    Some(out)
}

/// An empty evaluation, to move one out of a `&mut`.
fn placeholder<const N: usize>() -> Evaluation<N> {
    Evaluation {
        r: DVector::zeros(0),
        jac: DMatrix::zeros(0, 0),
        first: DVector::zeros(0),
        second: DVector::zeros(0),
        value: 0.0,
        derivatives: Vec::new(),
        bands: Vec::new(),
    }
}

/// The result of one Levenberg–Marquardt solve.
struct Inner {
    stop: Stop,
}

/// Settings and counters shared by the rounds of [`optimize`].
struct Solver {
    max_iterations: usize,
    iterations: usize,
    evaluations: usize,
    tolerance: f64,
    stall_tolerance: f64,
    initial_gradient_norm: f64,
    derivative_time: Duration,
}

impl Solver {
    fn relative(&self, g: f64) -> f64 {
        if self.initial_gradient_norm > 0.0 {
            g / self.initial_gradient_norm
        } else {
            0.0
        }
    }

    /// With the joint path held, the activations that minimize the objective (a bounded
    /// least-squares problem, linear for De Groote muscles with `p = 2`): projected Newton steps
    /// on the free activations with a backtracking search, until their projected gradient is
    /// below a tenth of the tolerance or no step lowers the cost. Levenberg–Marquardt on the
    /// path then sees the activations at their optimum, as in variable projection (Golub &
    /// Pereyra 1973; with Kaufman's Jacobian, the joint Gauss–Newton step from such a point is
    /// the reduced one): the valley along which the muscles' torques follow the path's is
    /// followed exactly instead of by linearization.
    fn relax<A, const N: usize, const D: usize>(
        &mut self,
        problem: &Collocation<'_, N, D>,
        arm: &A,
        theta: &mut DVector<f64>,
        mut current: Evaluation<N>,
    ) -> Result<Evaluation<N>, ReachError>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    {
        let sp = problem.spline_parameters();
        let n = theta.len() - sp;
        for _ in 0..50 {
            let gradient = current.gradient();
            let kkt = problem.kkt_gradient(theta, &gradient);
            let ga = kkt.rows(sp, n);
            if ga.norm() <= 0.1 * self.tolerance {
                break;
            }
            let normal = current.normal_matrix(&problem.offsets, problem.rows);
            let free: Vec<usize> = (sp..theta.len())
                .filter(|&i| !problem.held(theta, &gradient, i))
                .collect();
            if free.is_empty() {
                break;
            }
            let top = free.iter().map(|&i| normal[(i, i)]).fold(0.0, f64::max);
            // The activations' block of the normal matrix is banded (a point's activations
            // couple with their neighbours' at most): the held ones leave it as unit rows.
            let mut h = normal.view((sp, sp), (n, n)).into_owned();
            let mut g = gradient.rows(sp, n).into_owned();
            for i in 0..n {
                if problem.held(theta, &gradient, sp + i) {
                    h.row_mut(i).fill(0.0);
                    h.column_mut(i).fill(0.0);
                    h[(i, i)] = 1.0;
                    g[i] = 0.0;
                } else {
                    h[(i, i)] += 1e-12 * top;
                }
            }
            let width = problem.activation_band();
            if !banded_cholesky(&mut h, width) {
                break;
            }
            let step = -banded_solve(&h, width, g.clone());
            // The model's decrease `½ gᵀ H⁻¹ g`: below the round-off of the cost, stop.
            let predicted = -0.5 * step.dot(&g);
            if predicted <= 1e-14 * current.value.abs() {
                break;
            }
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let mut trial_theta = theta.clone();
                trial_theta.rows_mut(sp, n).axpy(t, &step, 1.0);
                problem.project(&mut trial_theta);
                if let Ok(trial) = problem.evaluate(arm, &trial_theta, &mut self.derivative_time) {
                    self.evaluations += 1;
                    if trial.value.is_finite() && problem.decrease(&current, &trial) > 0.0 {
                        *theta = trial_theta;
                        current = trial;
                        accepted = true;
                        break;
                    }
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        Ok(current)
    }

    /// Levenberg–Marquardt from `theta` (updated in place) on the problem as it stands; with
    /// muscles projected onto the activations' bounds `[0, 1]`, the activations relaxed to
    /// their optimum for every path (see [`relax`](Self::relax)).
    fn solve<A, const N: usize, const D: usize>(
        &mut self,
        problem: &Collocation<'_, N, D>,
        arm: &A,
        theta: &mut DVector<f64>,
        current: &mut Evaluation<N>,
    ) -> Result<Inner, ReachError>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    {
        let finite = |e: &Evaluation<N>| {
            e.r.iter().all(|v| v.is_finite())
                && e.jac.iter().all(|v| v.is_finite())
                && e.value.is_finite()
        };
        let bounded = problem.muscles > 0;
        if bounded {
            let start = std::mem::replace(current, placeholder());
            *current = self.relax(problem, arm, theta, start)?;
        }
        let mut gradient = current.gradient();
        let mut kkt = problem.kkt_gradient(theta, &gradient);
        let mut normal = current.normal_matrix(&problem.offsets, problem.rows);
        // Marquardt's scaling: the damping is μ diag(H) (floored at 10⁻¹² of its largest
        // entry), so that parameters of very different curvature (a light wrist beside a
        // shoulder) are damped alike.
        let scaling = |normal: &DMatrix<f64>| {
            let top = normal.diagonal().max().max(f64::MIN_POSITIVE);
            normal.diagonal().map(|d| d.max(1e-12 * top))
        };
        let mut scale = scaling(&normal);
        // The half-bandwidth of the normal matrix: the widest range of columns of a row block.
        let band = current
            .bands
            .iter()
            .map(|[(lo, hi), _]| hi.saturating_sub(*lo))
            .max()
            .unwrap_or(0)
            .saturating_sub(1);
        let mut mu = 1e-8;
        let mut nu = 2.0;
        let mut stop = Stop::Gradient;
        'outer: while kkt.norm() > self.tolerance {
            if self.iterations == self.max_iterations {
                return Err(ReachError::NotConverged {
                    gradient_norm: kkt.norm(),
                    relative: self.relative(kkt.norm()),
                    iterations: self.iterations,
                    reason: "the iteration limit",
                });
            }
            self.iterations += 1;
            loop {
                let mut damped = normal.clone();
                for i in 0..damped.nrows() {
                    damped[(i, i)] += mu * scale[i];
                }
                let rhs = gradient.clone();
                // Bertsekas's two-metric projection: the activations within ε of a bound that
                // the gradient pushes against it leave the coupled system and take the diagonal
                // step `−gᵢ / (Hᵢᵢ + μ dᵢ)`, then the step is projected onto the box.
                let epsilon = kkt.norm().min(1e-3);
                let near: Vec<usize> = if bounded {
                    (problem.spline_parameters()..theta.len())
                        .filter(|&i| problem.near_bound(theta, &gradient, i, epsilon))
                        .collect()
                } else {
                    Vec::new()
                };
                if bounded {
                    for &i in &near {
                        let diagonal = damped[(i, i)];
                        damped.row_mut(i).fill(0.0);
                        damped.column_mut(i).fill(0.0);
                        damped[(i, i)] = diagonal;
                    }
                }
                // Checked before the factorization: a non-finite entry would give a garbage
                // factor.
                if !(damped.iter().all(|v| v.is_finite()) && gradient.iter().all(|v| v.is_finite()))
                {
                    return Err(ReachError::NonFinite {
                        what: "normal matrix JᵀJ or gradient",
                        iteration: self.iterations,
                    });
                }
                let step = if bounded {
                    schur_solve(
                        damped,
                        &rhs,
                        problem.spline_parameters(),
                        problem.activation_band(),
                    )
                } else if 2 * band < damped.nrows() {
                    // The normal matrix is banded (each row block touches a few neighbouring
                    // control points): the banded factorization costs `O(n w²)`, not `O(n³)`.
                    let mut l = damped;
                    banded_cholesky(&mut l, band).then(|| -banded_solve(&l, band, rhs))
                } else {
                    damped.cholesky().map(|c| -c.solve(&rhs))
                }
                .filter(|s| s.iter().all(|v| v.is_finite()));
                // With bounds: the trial point projected onto the box, the step what remains.
                let (step, trial_theta) = match step {
                    Some(step) if bounded => {
                        let mut t = &*theta + &step;
                        problem.project(&mut t);
                        (Some(&t - &*theta), Some(t))
                    }
                    Some(step) => {
                        let t = &*theta + &step;
                        (Some(step), Some(t))
                    }
                    None => (None, None),
                };
                let stalled = match &step {
                    None => mu > 1e30,
                    Some(step) => step.norm() <= 1e-15 * (theta.norm() + 1e-15) || mu > 1e30,
                };
                if stalled {
                    // No step can be shown to reduce the cost: the decrease is below the
                    // round-off of the residuals. Converged if the gradient is small enough.
                    if self.relative(kkt.norm()) <= self.stall_tolerance {
                        stop = Stop::RoundOff;
                        break 'outer;
                    }
                    return Err(ReachError::NotConverged {
                        gradient_norm: kkt.norm(),
                        relative: self.relative(kkt.norm()),
                        iterations: self.iterations,
                        reason: "no step reduces the cost",
                    });
                }
                let (Some(_), Some(trial_theta)) = (step, trial_theta) else {
                    mu *= nu;
                    nu *= 2.0;
                    continue;
                };
                let mut trial_theta = trial_theta;
                let trial = problem
                    .evaluate(arm, &trial_theta, &mut self.derivative_time)
                    .and_then(|trial| {
                        if bounded && trial.value.is_finite() {
                            self.relax(problem, arm, &mut trial_theta, trial)
                        } else {
                            Ok(trial)
                        }
                    });
                self.evaluations += 1;
                // A trial where the muscles are undefined is refused like a rise of the cost.
                let Ok(trial) = trial else {
                    mu *= nu;
                    nu *= 2.0;
                    continue;
                };
                let step = &trial_theta - &*theta;
                let predicted = if bounded {
                    // The Gauss–Newton model's decrease along the projected step.
                    -(step.dot(&gradient) + 0.5 * step.dot(&(&normal * &step)))
                } else {
                    0.5 * (mu * step.dot(&step.component_mul(&scale)) - step.dot(&gradient))
                };
                let decrease = problem.decrease(current, &trial);
                let rho = decrease / predicted;
                // Near the optimum the predicted decrease falls below the round-off of the cost
                // and `ρ` is noise; there a step is judged by the gradient it leads to.
                let trial_gradient = trial.gradient();
                let trial_kkt = problem.kkt_gradient(&trial_theta, &trial_gradient);
                let cost = current.value;
                let round_off = predicted <= 1e-12 * cost.abs()
                    && trial_kkt.norm() < kkt.norm()
                    && decrease >= -1e-12 * cost.abs();
                let gain = rho > 0.0 && (!bounded || predicted > 0.0);
                if finite(&trial) && (gain || round_off) {
                    *theta = trial_theta;
                    *current = trial;
                    gradient = trial_gradient;
                    kkt = trial_kkt;
                    normal = current.normal_matrix(&problem.offsets, problem.rows);
                    scale = scaling(&normal);
                    mu *= (1.0 - (2.0 * rho.min(1.0) - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                    break;
                }
                mu *= nu;
                nu *= 2.0;
            }
        }
        Ok(Inner { stop })
    }
}

/// Minimizes the discretized `cost` (a [`Criterion`] or a weighted sum, [`Cost`]) over joint
/// paths of duration `T` with the boundary conditions of `initial` (its positions at `0` and
/// `T`, at rest), within the torque bounds of `options`, starting from `initial` (typically the
/// minimum-jerk motion, or a quintic in joint space).
///
/// Any arm with [`ArmDerivatives`] (generated code for planar arms and spatial chains of up to
/// six joints; [`DualDerivatives`](armdyn_runtime::DualDerivatives) for the others) and hand
/// kinematics in `D` = 2 or 3 dimensions works.
///
/// # Formulation
///
/// The joint path is parametrized directly (no state equation is integrated): a clamped
/// quintic B-spline on `K` uniform intervals ([`QuinticSpline`]) whose first and last three
/// control points equal `q(0)` and `q(T)` (two when no term needs `q̈ = 0` at the ends, see
/// [`Criterion`]), so `q̇ = 0` (and `q̈ = 0`) at both ends holds by construction and every
/// parameter is free. The torques follow from inverse dynamics
/// `τₖ = ID(q(tₖ), q̇(tₖ), q̈(tₖ))` at `M + 1` uniform collocation points, and the cost is a sum
/// `f(θ) = Σ φᵣ(rᵣ(θ))` over residual rows — linear combinations of `τ`, the joint powers
/// `τᵢq̇ᵢ` or the hand position at the collocation points — of convex penalties `φ`: `½r²` for
/// the squared criteria, the smoothed absolute value for energy, the augmented-Lagrangian
/// term for bounds. Because `q, q̇, q̈` are linear in the control points, the residual
/// Jacobian is exact from `∂τ/∂q`, `∂τ/∂q̇` and `M`
/// ([`ArmDerivatives::inverse_dynamics_derivatives`]) and the hand Jacobian by the chain rule.
/// Compared with shooting on the forward dynamics (torques as unknowns, as iLQR does), this
/// needs no integration and no sensitivity equations, the rest-to-rest end conditions are exact
/// instead of penalized or constrained, and the Jacobian is banded: each torque sample depends
/// on six control points.
///
/// The discretization converges as the grid is refined: for the documented movement
/// ([`lecture`](crate::lecture)) the torque-change cost is 1761.38, 1762.18, 1762.38 and
/// 1762.43 (N·m)²/s for `M` = 100, 200, 400, 800 (`K = M/4`), differences falling by four
/// (second order). Take `M ≥ 4K`: with about as many torque samples as parameters the
/// sampled torques could be made smooth while the path wiggles between them.
///
/// Minimum torque fixes two control points per end (`q` and `q̇ = 0`) and leaves `q̈`, hence
/// `τ`, free at the ends: with `q̈ = 0` imposed too, the infimum of `∫ |τ|²` would not be
/// attained (the optimum would approach a torque jump at each end through ever thinner
/// boundary layers as the grid is refined).
///
/// # Torque bounds
///
/// `|τᵢ(tₖ)| ≤ bᵢ` at the collocation points, by the augmented Lagrangian of the inequality
/// constraints (Rockafellar's form, Nocedal & Wright §17.4): each round minimizes the cost
/// plus `Σ (max(0, λ + ρ c)² − λ²)/2ρ` for every constraint `c ≤ 0`, then updates
/// `λ ← max(0, λ + ρ c)` and `ρ ← 10 ρ` (from `ρ = 1`), until the largest excess is within
/// `bound_tolerance` (at most 30 rounds). The reported gradient is that of the last round's
/// objective, the stationarity of the Lagrangian.
///
/// # Solver
///
/// Levenberg–Marquardt with Nielsen's damping update on dense nalgebra matrices, generalized
/// to the convex penalties (the generalized Gauss–Newton method): with
/// `H = Jᵀ diag(φ″) J` the step solves `(H + μ diag(H)) δ = −Jᵀ φ′` by Cholesky (for squares
/// `φ′ = r`, `φ″ = 1`, the classical method; Marquardt's scaling `diag(H)`, floored at `10⁻¹²`
/// of its largest entry, damps the light distal joints of a 6- or 7-joint arm like the
/// shoulder: with `μI` the UR5's reach crawled along the flat directions of its wrist); a step
/// is taken when the cost falls (`ρ = Δf / Δf_pred > 0`), then
/// `μ ← μ·max(⅓, 1 − (2ρ − 1)³)`, else `μ ← μν`, `ν ← 2ν`. It starts at `μ = 10⁻⁸`, nearly a
/// Gauss–Newton step. The actual decrease is computed per
/// row without the cancellation of `f − f_t` (for squares `−½ (r_t − r)(r_t + r)`); where the
/// predicted decrease is below `10⁻¹²` of the cost, so that `ρ` is round-off noise, a step is
/// taken if it lowers `‖∇f‖`. `JᵀJ` is summed over the band of each block of rows.
///
/// The solve stops when `‖∇f‖` meets the gradient tolerance ([`Stop::Gradient`]), or when
/// no step can be shown to lower the cost any more and `‖∇f‖` is within the stall
/// tolerance ([`Stop::RoundOff`]; the conditioning of `JᵀJ` grows like `K⁶`, so fine splines
/// reach that floor first).
///
/// The loop is written here rather than taken from a crate: `levenberg-marquardt` 0.15 is
/// built on nalgebra 0.34 (this workspace uses 0.35) and stops on MINPACK's scaled criteria,
/// and `argmin` would add a generic framework, with a math backend matched to the nalgebra
/// version, for one short loop; here the stopping test is the reported first-order measure
/// `‖∇f‖` itself, and the band structure of `J` is used for `JᵀJ`.
///
/// # Errors
/// [`ReachError::InvalidSetting`] for bad options; [`ReachError::InvalidDuration`] for a
/// motion of non-positive or non-finite duration; [`ReachError::NonFinite`] if the residuals
/// are not finite; [`ReachError::NotConverged`] after `max_iterations`, or when no step
/// reduces the cost before `‖∇f‖` meets the tolerance; [`ReachError::BoundsNotMet`] when the
/// torque bounds are still exceeded after the last round.
pub fn optimize<A, P, const N: usize, const D: usize>(
    arm: &A,
    initial: &P,
    cost: impl Into<Cost>,
    options: &OptimizeOptions,
) -> Result<OptimalMotion<N>, ReachError>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    P: Trajectory<N> + ?Sized,
{
    let cost = cost.into();
    if let Some((c, _)) = cost.terms().iter().find(|(c, _)| c.is_muscle()) {
        return Err(ReachError::InvalidCost(format!(
            "`{c}` is a criterion of muscle-driven arms (optimize_muscles)"
        )));
    }
    solve_collocation::<A, P, N, D>(arm, initial, cost, options, None).map(|(m, _)| m)
}

/// [`optimize`], and with `muscles` the muscle-driven problem of
/// [`optimize_muscles`](crate::optimize_muscles); also returns the activations (`K` per
/// collocation point, empty without muscles).
pub(crate) fn solve_collocation<A, P, const N: usize, const D: usize>(
    arm: &A,
    initial: &P,
    cost: Cost,
    options: &OptimizeOptions,
    muscles: Option<MuscleSetup<'_, N>>,
) -> Result<(OptimalMotion<N>, Vec<f64>), ReachError>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    P: Trajectory<N> + ?Sized,
{
    let clock = Instant::now();
    options.check(N)?;
    let duration = initial.duration();
    if !(duration.is_finite() && duration > 0.0) {
        return Err(ReachError::InvalidDuration(duration));
    }
    let q0 = initial.sample(0.0).position;
    let qt = initial.sample(duration).position;
    if !(q0.iter().chain(qt.iter()).all(|v| v.is_finite())) {
        return Err(ReachError::NonFinite {
            what: "boundary joint position",
            iteration: 0,
        });
    }
    let mut problem = Collocation::<N, D>::new(&cost, options, duration, q0, qt, muscles.as_ref());
    let via = options.checked_via::<D>(duration)?;
    let limited = options
        .joint_limits
        .iter()
        .any(|(lo, hi)| lo.is_finite() || hi.is_finite());
    let constrained = limited || !via.is_empty();
    for (j, &(lo, hi)) in options.joint_limits.iter().enumerate() {
        for (end, q) in [("start", q0[j]), ("end", qt[j])] {
            if q < lo - options.limit_tolerance || q > hi + options.limit_tolerance {
                return Err(ReachError::EndOutsideLimits {
                    end,
                    joint: j + 1,
                    value: q,
                    lower: lo,
                    upper: hi,
                });
            }
        }
    }
    if constrained {
        problem.add_constraints(&options.joint_limits, &via, 1.0);
    }
    let bounds = options.bounds::<N>();
    let bound_rows = bounds.map_or(0, |b| b.iter().filter(|v| v.is_finite()).count())
        * (options.collocation_intervals + 1);
    let entries = (problem.rows + bound_rows) as f64 * problem.parameters() as f64;
    if entries > MAX_JACOBIAN_ENTRIES {
        return Err(ReachError::InvalidSetting {
            setting: "collocation intervals",
            value: options.collocation_intervals as f64,
            requirement: "makes the dense Jacobian larger than 2·10⁷ entries (160 MB)",
        });
    }
    let mut theta = problem.fit(initial).ok_or(ReachError::NonFinite {
        what: "fit of the starting guess",
        iteration: 0,
    })?;
    let torque_tolerance = muscles
        .as_ref()
        .map_or(f64::INFINITY, |m| m.torque_tolerance);
    if let Some(setup) = &muscles {
        let sp = problem.spline_parameters();
        if setup.initial.len() != theta.len() - sp {
            return Err(ReachError::InvalidSetting {
                setting: "starting activations",
                value: setup.initial.len() as f64,
                requirement: "must be K per collocation point",
            });
        }
        for (slot, a) in theta.as_mut_slice()[sp..].iter_mut().zip(&setup.initial) {
            *slot = if a.is_finite() {
                a.clamp(0.0, 1.0)
            } else {
                0.0
            };
        }
    }
    let mut solver = Solver {
        max_iterations: options.max_iterations,
        iterations: 0,
        evaluations: 1,
        tolerance: 0.0,
        stall_tolerance: options.stall_tolerance,
        initial_gradient_norm: 0.0,
        derivative_time: Duration::ZERO,
    };
    let mut current = problem.evaluate(arm, &theta, &mut solver.derivative_time)?;
    if !(current.r.iter().all(|v| v.is_finite())
        && current.jac.iter().all(|v| v.is_finite())
        && current.value.is_finite())
    {
        return Err(ReachError::NonFinite {
            what: "residual or Jacobian of the starting guess",
            iteration: 0,
        });
    }
    if constrained {
        // The constraints' penalty on the scale of the cost, `ρ = |f₀|` per m² or rad²: soft in
        // the first round (the multipliers and, where the excess falls slowly, `ρ` grow in the
        // next). Stiffer starts (`ρ = 10² |f₀|`, `10⁴ |f₀|`) stalled the UR5's first round on
        // limits its early iterates touch.
        let factor = current.value.abs().max(1e-3);
        problem.scale_constraint_penalty(factor);
        current = problem.evaluate(arm, &theta, &mut solver.derivative_time)?;
        solver.evaluations += 1;
    }
    let initial_cost = current.value;
    solver.initial_gradient_norm = problem.kkt_gradient(&theta, &current.gradient()).norm();
    solver.tolerance = (options.gradient_tolerance * solver.initial_gradient_norm)
        .max(options.absolute_gradient_tolerance);
    let mut inner = solver.solve(&problem, arm, &mut theta, &mut current)?;
    // Rounds: solves of the problem, the first one without the bound terms (and with the
    // torque balance of muscles without reserves as a plain penalty).
    let mut rounds = 1;
    let mut violation = 0.0;
    let mut balance = 0.0;
    let balances = problem.balances();
    let rates = problem.law.is_some();
    // The rates' bounds in 1/s.
    const RATE_TOLERANCE: f64 = 1e-6;
    let (mut limit_excess, mut via_distance) = (0.0, 0.0);
    if bounds.is_some() || balances || rates || constrained {
        if let Some(bounds) = bounds {
            problem.add_bounds(&bounds, 1.0);
        }
        problem.add_rates(&theta);
        const ROUNDS: usize = 30;
        let (mut previous, mut previous_balance) = (f64::INFINITY, f64::INFINITY);
        let mut previous_rate = f64::INFINITY;
        let (mut previous_limit, mut previous_via) = (f64::INFINITY, f64::INFINITY);
        loop {
            problem.refresh_rates(&theta);
            current = problem.evaluate(arm, &theta, &mut solver.derivative_time)?;
            solver.evaluations += 1;
            let (excess, joint) = problem.bound_violation(&current.r);
            let (gap, gap_joint, gap_point) = problem.balance_violation(&current.r);
            let (rate, rate_muscle, rate_interval) = problem.rate_violation(&current.r);
            let (limit, limit_joint, limit_point) = problem.limit_violation(&current.r);
            let (missed, via_index) = problem.via_violation(&current.r);
            violation = excess;
            balance = gap;
            (limit_excess, via_distance) = (limit, missed);
            if excess <= options.bound_tolerance
                && gap <= torque_tolerance
                && rate <= RATE_TOLERANCE
                && limit <= options.limit_tolerance
                && missed <= options.via_tolerance
            {
                break;
            }
            if rounds > ROUNDS && missed > options.via_tolerance {
                return Err(ReachError::ViaPointMissed {
                    index: via_index,
                    time: via[via_index - 1].0,
                    distance: missed,
                    rounds: rounds - 1,
                });
            }
            if rounds > ROUNDS && limit > options.limit_tolerance {
                return Err(ReachError::LimitsNotMet {
                    joint: limit_joint,
                    time: duration * limit_point as f64 / problem.intervals as f64,
                    excess: limit,
                    rounds: rounds - 1,
                });
            }
            if rounds > ROUNDS && rate > RATE_TOLERANCE {
                return Err(ReachError::ExcitationBounds {
                    muscle: rate_muscle + 1,
                    time: duration * (rate_interval as f64 + 0.5) / problem.intervals as f64,
                    excess: rate,
                    rounds: rounds - 1,
                });
            }
            if rounds > ROUNDS {
                if excess > options.bound_tolerance {
                    return Err(ReachError::BoundsNotMet {
                        violation: excess,
                        joint,
                        rounds: rounds - 1,
                    });
                }
                return Err(ReachError::MusclesShort {
                    joint: gap_joint,
                    time: duration * gap_point as f64 / problem.intervals as f64,
                    shortfall: gap,
                    rounds: rounds - 1,
                });
            }
            let mut updated = false;
            if rounds > 1 && bounds.is_some() {
                // ρ grows only while the excess does not fall fast enough.
                let growth = if excess > 0.25 * previous { 10.0 } else { 1.0 };
                problem.update_multipliers(&current.r, growth);
                updated = true;
            }
            if rates {
                let growth = if rate > 0.25 * previous_rate {
                    10.0
                } else {
                    1.0
                };
                problem.update_rate_multipliers(&current.r, growth);
                updated = true;
            }
            if balances {
                let growth = if gap > 0.25 * previous_balance {
                    10.0
                } else {
                    1.0
                };
                problem.update_balance_multipliers(&current.r, growth);
                updated = true;
            }
            if constrained {
                let grows = limit > 0.25 * previous_limit || missed > 0.25 * previous_via;
                problem.update_constraint_multipliers(&current.r, if grows { 10.0 } else { 1.0 });
                updated = true;
            }
            if updated {
                current = problem.evaluate(arm, &theta, &mut solver.derivative_time)?;
                solver.evaluations += 1;
            }
            previous = excess;
            previous_balance = gap;
            previous_rate = rate;
            (previous_limit, previous_via) = (limit, missed);
            inner = solver.solve(&problem, arm, &mut theta, &mut current)?;
            rounds += 1;
        }
    }
    let control = problem.control(&theta);
    let spline = QuinticSpline::uniform(duration, problem.spline_intervals, control);
    let boundary_residual = boundary_residual(&spline, &q0, &qt, problem.fixed);
    let states = problem.states(spline.control_points());
    let dynamics_residual = states
        .iter()
        .zip(&current.derivatives)
        .map(|([q, qd, qdd], d)| (arm.forward_dynamics(q, qd, &d.tau) - qdd).amax())
        .fold(0.0, f64::max);
    let gradient_norm = problem.kkt_gradient(&theta, &current.gradient()).norm();
    let (term_costs, total) = problem.criteria(&current, &cost);
    let report = SolveReport {
        cost_terms: cost,
        iterations: solver.iterations,
        rounds,
        evaluations: solver.evaluations,
        collocation_intervals: problem.intervals,
        spline_intervals: problem.spline_intervals,
        parameters: problem.parameters(),
        initial_cost,
        cost: total,
        term_costs,
        initial_gradient_norm: solver.initial_gradient_norm,
        gradient_norm,
        relative_gradient: solver.relative(gradient_norm),
        stop: inner.stop,
        boundary_residual,
        bound_violation: violation.max(0.0),
        limit_violation: limit_excess.max(0.0),
        via_distance,
        reserve_cost: problem.reserve_cost(&current.r),
        torque_balance: balance,
        dynamics_residual,
        wall_time: clock.elapsed(),
        derivative_time: solver.derivative_time,
        derivative_evaluations: solver.evaluations
            * (problem.intervals + 1 + problem.via_times.len()),
    };
    let activations = theta.as_slice()[problem.spline_parameters()..].to_vec();
    Ok((OptimalMotion { spline, report }, activations))
}

/// The discretized `cost` of any motion, with its torques from inverse dynamics at the
/// `M + 1` uniform points `tₖ = kT/M` (the discretization that [`optimize`] minimizes, so
/// costs of different motions compare on equal terms), and each term's unweighted value.
///
/// # Errors
/// [`ReachError::InvalidSetting`] for `M = 0` or an energy smoothing that is not positive.
pub fn discrete_costs<A, P, const N: usize, const D: usize>(
    arm: &A,
    motion: &P,
    cost: impl Into<Cost>,
    intervals: usize,
    energy_smoothing: f64,
) -> Result<(f64, Vec<(Criterion, f64)>), ReachError>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
    P: Trajectory<N> + ?Sized,
{
    if intervals == 0 {
        return Err(ReachError::InvalidSetting {
            setting: "collocation intervals",
            value: 0.0,
            requirement: "must be at least 1",
        });
    }
    let cost = cost.into();
    let options = OptimizeOptions {
        collocation_intervals: intervals,
        spline_intervals: 2,
        energy_smoothing,
        ..OptimizeOptions::default()
    };
    if !(energy_smoothing.is_finite() && energy_smoothing > 0.0) {
        return Err(ReachError::InvalidSetting {
            setting: "energy smoothing",
            value: energy_smoothing,
            requirement: "must be positive and finite",
        });
    }
    let duration = motion.duration();
    let q0 = motion.sample(0.0).position;
    if let Some((c, _)) = cost.terms().iter().find(|(c, _)| c.is_muscle()) {
        return Err(ReachError::InvalidCost(format!(
            "`{c}` is a criterion of muscle-driven arms; its cost comes with their optimum"
        )));
    }
    let problem = Collocation::<N, D>::new(&cost, &options, duration, q0, q0, None);
    let states: Vec<[SVector<f64, N>; 3]> = uniform_breaks(duration, intervals)
        .iter()
        .map(|&t| {
            let s = motion.sample(t);
            [s.position, s.velocity, s.acceleration]
        })
        .collect();
    let mut time = Duration::ZERO;
    let points = problem.points(arm, &states, &[], &mut time)?;
    let mut values: Vec<(Criterion, f64)> = cost.terms().iter().map(|(c, _)| (*c, 0.0)).collect();
    let mut total = 0.0;
    let components = |b: &Block| rows_of::<N, D>(b, 0);
    for block in &problem.blocks {
        let mut v = 0.0;
        for a in 0..components(block) {
            let r: f64 = block
                .terms
                .iter()
                .map(|&(k, w)| w * points[k].value(block.quantity, a))
                .sum();
            v += block.penalty.eval(r).0;
        }
        total += v;
        if let Some(slot) = values.iter_mut().find(|(c, _)| Some(*c) == block.criterion) {
            slot.1 += v / block.weight;
        }
    }
    Ok((total, values))
}

/// The largest boundary-condition violation of the spline (see
/// [`SolveReport::boundary_residual`]).
fn boundary_residual<const N: usize>(
    spline: &QuinticSpline<N>,
    q0: &SVector<f64, N>,
    qt: &SVector<f64, N>,
    fixed: usize,
) -> f64 {
    let (a, b) = (
        spline.derivatives(0.0),
        spline.derivatives(spline.duration()),
    );
    let mut worst = (a[0] - q0).amax().max((b[0] - qt).amax());
    worst = worst.max(a[1].amax()).max(b[1].amax());
    if fixed >= 3 {
        worst = worst.max(a[2].amax()).max(b[2].amax());
    }
    worst
}

#[cfg(test)]
pub(crate) mod probe {
    //! Access to the collocation's residuals for the tests of the muscle criteria.
    use super::*;

    /// The objective and its residual Jacobian at `θ`, and the solution's `θ`, of the problem
    /// that `solve_collocation` sets up.
    pub(crate) struct Probe<'a, const N: usize, const D: usize> {
        problem: Collocation<'a, N, D>,
    }

    impl<'a, const N: usize, const D: usize> Probe<'a, N, D> {
        pub(crate) fn new<P: Trajectory<N> + ?Sized>(
            cost: &Cost,
            options: &OptimizeOptions,
            initial: &P,
            muscles: &MuscleSetup<'a, N>,
        ) -> (Self, DVector<f64>) {
            let duration = initial.duration();
            let q0 = initial.sample(0.0).position;
            let qt = initial.sample(duration).position;
            let problem = Collocation::<N, D>::new(cost, options, duration, q0, qt, Some(muscles));
            let mut theta = problem.fit(initial).unwrap();
            let sp = problem.spline_parameters();
            theta.as_mut_slice()[sp..].copy_from_slice(&muscles.initial);
            (Probe { problem }, theta)
        }

        /// `(f(θ), ∇f(θ), r(θ), J(θ))`.
        pub(crate) fn eval<A>(
            &self,
            arm: &A,
            theta: &DVector<f64>,
        ) -> (f64, DVector<f64>, DVector<f64>, DMatrix<f64>)
        where
            A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + ?Sized,
        {
            let e = self
                .problem
                .evaluate(arm, theta, &mut Duration::default())
                .unwrap();
            let g = e.gradient();
            (e.value, g, e.r, e.jac)
        }

        pub(crate) fn spline_parameters(&self) -> usize {
            self.problem.spline_parameters()
        }
    }
}
