//! Minimum torque change and minimum torque: direct collocation on a clamped quintic B-spline,
//! solved by Levenberg–Marquardt.

use std::time::{Duration, Instant};

use armdyn_plan::{Sample, Trajectory};
use armdyn_runtime::nalgebra::{DMatrix, DVector, SVector};
use armdyn_runtime::{ArmDerivatives, InverseDerivatives};

use crate::ReachError;
use crate::motion::Criterion;
use crate::spline::{
    DEGREE, QuinticSpline, basis_at, clamped_knots, least_squares, uniform_breaks,
};

/// The largest dense Jacobian [`optimize`] builds (rows × parameters).
const MAX_JACOBIAN_ENTRIES: f64 = 2e7;

/// Settings of [`optimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimizeOptions {
    /// `M`: the torques are evaluated at `tₖ = kT/M`, `k = 0 … M`.
    pub collocation_intervals: usize,
    /// `K`: uniform intervals of the joint-path spline. At most `M/2`, so that there are more
    /// torque samples than free parameters (with `K = M` the optimizer could make the sampled
    /// torques nearly constant while the path wiggles between the samples).
    pub spline_intervals: usize,
    /// Give up after this many Levenberg–Marquardt iterations.
    pub max_iterations: usize,
    /// Converged when `‖Jᵀr‖ ≤ gradient_tolerance · ‖Jᵀr₀‖` (relative to the starting guess) …
    pub gradient_tolerance: f64,
    /// … or when `‖Jᵀr‖ ≤ absolute_gradient_tolerance` (for a starting guess that is already
    /// optimal).
    pub absolute_gradient_tolerance: f64,
    /// When no step can be shown to reduce the cost any more (the decrease is below the
    /// round-off of the residuals, which happens for fine splines, whose conditioning grows
    /// like `K⁶`), the solve counts as converged ([`Stop::RoundOff`]) if
    /// `‖Jᵀr‖ ≤ stall_tolerance · ‖Jᵀr₀‖`, and fails otherwise.
    pub stall_tolerance: f64,
}

/// Why the optimizer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stop {
    /// `‖Jᵀr‖` met the gradient tolerance.
    Gradient,
    /// No step reduced the cost measurably, with `‖Jᵀr‖` within the stall tolerance.
    RoundOff,
}

impl Default for OptimizeOptions {
    /// `M = 100`, `K = 25`, 200 iterations, relative tolerance `10⁻⁹`, absolute `10⁻¹²`,
    /// stall tolerance `10⁻⁶`.
    fn default() -> Self {
        OptimizeOptions {
            collocation_intervals: 100,
            spline_intervals: 25,
            max_iterations: 200,
            gradient_tolerance: 1e-9,
            absolute_gradient_tolerance: 1e-12,
            stall_tolerance: 1e-6,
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

    fn check(&self) -> Result<(), ReachError> {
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
        Ok(())
    }
}

/// What the optimizer did and how good its answer is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    /// The criterion minimized.
    pub criterion: Criterion,
    /// Levenberg–Marquardt iterations (each one Jacobian and at least one linear solve).
    pub iterations: usize,
    /// Evaluations of the residuals and their Jacobian (refused steps included).
    pub evaluations: usize,
    /// Collocation intervals `M`.
    pub collocation_intervals: usize,
    /// Spline intervals `K`.
    pub spline_intervals: usize,
    /// Free parameters (`N` times the free control points).
    pub parameters: usize,
    /// The discretized cost `½ rᵀr` of the starting guess (the spline fitted to it).
    pub initial_cost: f64,
    /// The discretized cost at the solution.
    pub cost: f64,
    /// `‖Jᵀr‖` (the gradient of the cost) at the starting guess.
    pub initial_gradient_norm: f64,
    /// `‖Jᵀr‖` at the solution: the first-order optimality measure.
    pub gradient_norm: f64,
    /// `gradient_norm / initial_gradient_norm`.
    pub relative_gradient: f64,
    /// Why the iteration stopped.
    pub stop: Stop,
    /// Largest violation of the boundary conditions at the solution: `|q(0) − q₀|`,
    /// `|q(T) − q_T|`, `|q̇|` at both ends and, for minimum torque change, `|q̈|` at both ends
    /// (infinity norms, radians per second to the power of the derivative order).
    pub boundary_residual: f64,
    /// Largest `|FD(q, q̇, τ) − q̈|∞` over the collocation points (rad/s²), with `τ` the
    /// optimizer's torques: the motion parametrization makes `τ = ID(q, q̇, q̈)` hold by
    /// construction, so this measures round-off in the torques the cost is built from.
    pub dynamics_residual: f64,
    /// Wall time of [`optimize`] (fit of the starting guess and iterations).
    pub wall_time: Duration,
    /// Part of `wall_time` spent in `inverse_dynamics_derivatives`, timed around the loop
    /// that evaluates it at all collocation points of one evaluation.
    pub derivative_time: Duration,
    /// Calls of `inverse_dynamics_derivatives`.
    pub derivative_evaluations: usize,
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

/// The collocation problem: the joint path `q(t) = Σᵢ Nᵢ(t) cᵢ` on `K` uniform spline
/// intervals, its first `f` and last `f` control points fixed (`f = 3` for minimum torque
/// change: `q`, `q̇ = 0`, `q̈ = 0` at both ends; `f = 2` for minimum torque: `q`, `q̇ = 0`),
/// the others the parameters `θ`.
struct Collocation<const N: usize> {
    criterion: Criterion,
    fixed: usize,
    free: usize,
    intervals: usize,
    spline_intervals: usize,
    dt: f64,
    duration: f64,
    /// Per collocation point: first control index and `[N, N′, N″]` of the six non-zero
    /// basis functions.
    basis: Vec<(usize, [[f64; DEGREE + 1]; 3])>,
    template: Vec<SVector<f64, N>>,
}

/// Residuals, Jacobian and the derivative timing of one evaluation.
struct Evaluation<const N: usize> {
    r: DVector<f64>,
    jac: DMatrix<f64>,
    derivatives: Vec<InverseDerivatives<f64, N>>,
    /// Per residual block, the range of Jacobian columns that can be non-zero.
    bands: Vec<(usize, usize)>,
}

impl<const N: usize> Evaluation<N> {
    /// `JᵀJ`, summed block by block over the band of each residual block (each block of `N`
    /// rows touches at most seven control points).
    fn normal_matrix(&self) -> DMatrix<f64> {
        let p = self.jac.ncols();
        let mut normal = DMatrix::zeros(p, p);
        for (block, &(lo, hi)) in self.bands.iter().enumerate() {
            if hi <= lo {
                continue;
            }
            let w = hi - lo;
            let jb = self.jac.view((block * N, lo), (N, w));
            normal
                .view_mut((lo, lo), (w, w))
                .gemm_tr(1.0, &jb, &jb, 1.0);
        }
        normal
    }

    /// `Jᵀr`.
    fn gradient(&self) -> DVector<f64> {
        self.jac.tr_mul(&self.r)
    }
}

impl<const N: usize> Collocation<N> {
    fn new(
        criterion: Criterion,
        options: &OptimizeOptions,
        duration: f64,
        q0: SVector<f64, N>,
        qt: SVector<f64, N>,
    ) -> Self {
        let k = options.spline_intervals;
        let m = options.collocation_intervals;
        let fixed = match criterion {
            Criterion::TorqueChange => 3,
            Criterion::Torque => 2,
        };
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
        Collocation {
            criterion,
            fixed,
            free: count - 2 * fixed,
            intervals: m,
            spline_intervals: k,
            dt: duration / m as f64,
            duration,
            basis,
            template,
        }
    }

    fn parameters(&self) -> usize {
        self.free * N
    }

    fn rows(&self) -> usize {
        self.criterion.blocks(self.intervals) * N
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

    /// Residuals `r(θ)` and the exact Jacobian `∂r/∂θ` by the chain rule:
    /// `∂τₖ/∂cᵢ = ∂τ/∂q Nᵢ(tₖ) + ∂τ/∂q̇ Nᵢ′(tₖ) + M Nᵢ″(tₖ)` (per joint column).
    fn evaluate<A: ArmDerivatives<f64, N> + ?Sized>(
        &self,
        arm: &A,
        theta: &DVector<f64>,
        derivative_time: &mut Duration,
    ) -> Evaluation<N> {
        let control = self.control(theta);
        let states = self.states(&control);
        let start = Instant::now();
        let derivatives: Vec<InverseDerivatives<f64, N>> = states
            .iter()
            .map(|[q, qd, qdd]| arm.inverse_dynamics_derivatives(q, qd, qdd))
            .collect();
        *derivative_time += start.elapsed();
        let rows = self.rows();
        let mut r = DVector::zeros(rows);
        let mut jac = DMatrix::zeros(rows, self.parameters());
        let blocks = self.criterion.blocks(self.intervals);
        let mut bands = Vec::with_capacity(blocks);
        let free = self.fixed..self.fixed + self.free;
        for block in 0..blocks {
            let row0 = block * N;
            let (mut lo, mut hi) = (usize::MAX, 0);
            for (k, w) in self
                .criterion
                .residual_terms(block, self.intervals, self.dt)
            {
                if w == 0.0 {
                    continue;
                }
                let d = &derivatives[k];
                for a in 0..N {
                    r[row0 + a] += w * d.tau[a];
                }
                let (first, basis) = &self.basis[k];
                let c_lo = (*first).clamp(self.fixed, self.fixed + self.free) - self.fixed;
                let c_hi =
                    (first + DEGREE + 1).clamp(self.fixed, self.fixed + self.free) - self.fixed;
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
                        for a in 0..N {
                            jac[(row0 + a, col0 + j)] += d.dtau_dq[(a, j)] * b0
                                + d.dtau_dqd[(a, j)] * b1
                                + d.mass_matrix[(a, j)] * b2;
                        }
                    }
                }
            }
            bands.push((lo.min(hi), hi));
        }
        Evaluation {
            r,
            jac,
            derivatives,
            bands,
        }
    }
}

/// Minimizes the discretized `criterion` over joint paths of duration `T` with the boundary
/// conditions of `initial` (its positions at `0` and `T`, at rest), starting from `initial`
/// (typically the minimum-jerk motion).
///
/// # Formulation
///
/// The joint path is parametrized directly (no state equation is integrated): a clamped
/// quintic B-spline on `K` uniform intervals ([`QuinticSpline`]) whose first and last three
/// control points equal `q(0)` and `q(T)` (two for minimum torque), so `q̇ = q̈ = 0` at both
/// ends holds by construction and every parameter is free. The torques follow from inverse
/// dynamics `τₖ = ID(q(tₖ), q̇(tₖ), q̈(tₖ))` at `M + 1` uniform collocation points, and the cost
/// ([`Criterion`]) is the sum of squares `½ r(θ)ᵀ r(θ)`. Because `q, q̇, q̈` are linear in the
/// control points, the residual Jacobian is exact from `∂τ/∂q`, `∂τ/∂q̇` and `M`
/// ([`ArmDerivatives::inverse_dynamics_derivatives`]) by the chain rule. Compared with
/// shooting on the forward dynamics (torques as unknowns), this needs no integration and no
/// sensitivity equations, the rest-to-rest end conditions are exact instead of penalized or
/// constrained, and the Jacobian is banded: each torque sample depends on six control points.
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
/// # Solver
///
/// Levenberg–Marquardt with Nielsen's damping update on dense nalgebra matrices: the step
/// solves `(JᵀJ + μI) δ = −Jᵀr` by Cholesky; a step is taken when the cost falls
/// (`ρ = Δf / Δf_pred > 0`), then `μ ← μ·max(⅓, 1 − (2ρ − 1)³)`, else `μ ← μν`, `ν ← 2ν`.
/// With `μ → 0` it is the Gauss–Newton method; it starts at `μ = 10⁻⁸ max diag(JᵀJ)`, nearly
/// a Gauss–Newton step. The actual decrease is computed as `−½ (r_t − r)·(r_t + r)`, which
/// avoids the cancellation of `f − f_t`; where the predicted decrease is below `10⁻¹²` of the
/// cost, so that `ρ` is round-off noise, a step is taken if it lowers `‖Jᵀr‖`. The Jacobian
/// is `N·M` rows by `N·(K − 1)` parameters (200 × 48 for the defaults), so dense linear algebra
/// is fast; `JᵀJ` is summed over the band of each block of rows.
///
/// The solve stops when `‖Jᵀr‖` meets the gradient tolerance ([`Stop::Gradient`]), or when
/// no step can be shown to lower the cost any more and `‖Jᵀr‖` is within the stall
/// tolerance ([`Stop::RoundOff`]; the conditioning of `JᵀJ` grows like `K⁶`, so fine splines
/// reach that floor first).
///
/// The loop is written here rather than taken from a crate: `levenberg-marquardt` 0.15 is
/// built on nalgebra 0.34 (this workspace uses 0.35) and stops on MINPACK's scaled criteria,
/// and `argmin` would add a generic framework, with a math backend matched to the nalgebra
/// version, for one short loop; here the stopping test is the reported first-order measure
/// `‖Jᵀr‖` itself, and the band structure of `J` is used for `JᵀJ`.
///
/// # Errors
/// [`ReachError::InvalidSetting`] for bad options; [`ReachError::InvalidDuration`] for a
/// motion of non-positive or non-finite duration; [`ReachError::NonFinite`] if the residuals
/// are not finite; [`ReachError::NotConverged`] after `max_iterations`, or when no step
/// reduces the cost before `‖Jᵀr‖` meets the tolerance.
pub fn optimize<A, P, const N: usize>(
    arm: &A,
    initial: &P,
    criterion: Criterion,
    options: &OptimizeOptions,
) -> Result<OptimalMotion<N>, ReachError>
where
    A: ArmDerivatives<f64, N> + ?Sized,
    P: Trajectory<N> + ?Sized,
{
    let clock = Instant::now();
    options.check()?;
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
    let problem = Collocation::new(criterion, options, duration, q0, qt);
    let entries = problem.rows() as f64 * problem.parameters() as f64;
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
    let mut derivative_time = Duration::ZERO;
    let mut evaluations = 1;
    let mut current = problem.evaluate(arm, &theta, &mut derivative_time);
    let finite = |e: &Evaluation<N>| {
        e.r.iter().all(|v| v.is_finite()) && e.jac.iter().all(|v| v.is_finite())
    };
    if !finite(&current) {
        return Err(ReachError::NonFinite {
            what: "residual or Jacobian of the starting guess",
            iteration: 0,
        });
    }
    let mut cost = 0.5 * current.r.norm_squared();
    let initial_cost = cost;
    let mut gradient = current.gradient();
    let initial_gradient_norm = gradient.norm();
    let tolerance = (options.gradient_tolerance * initial_gradient_norm)
        .max(options.absolute_gradient_tolerance);
    let mut normal = current.normal_matrix();
    let mut mu = 1e-8 * normal.diagonal().max();
    let mut nu = 2.0;
    let mut iterations = 0;
    let relative = |g: f64| {
        if initial_gradient_norm > 0.0 {
            g / initial_gradient_norm
        } else {
            0.0
        }
    };
    let mut stop = Stop::Gradient;
    'outer: while gradient.norm() > tolerance {
        if iterations == options.max_iterations {
            return Err(ReachError::NotConverged {
                gradient_norm: gradient.norm(),
                relative: relative(gradient.norm()),
                iterations,
                reason: "the iteration limit",
            });
        }
        iterations += 1;
        loop {
            let mut damped = normal.clone();
            for i in 0..damped.nrows() {
                damped[(i, i)] += mu;
            }
            // Checked before the factorization: a non-finite entry would give a garbage factor.
            if !(damped.iter().all(|v| v.is_finite()) && gradient.iter().all(|v| v.is_finite())) {
                return Err(ReachError::NonFinite {
                    what: "normal matrix JᵀJ or gradient Jᵀr",
                    iteration: iterations,
                });
            }
            let step = damped
                .cholesky()
                .map(|c| -c.solve(&gradient))
                .filter(|s| s.iter().all(|v| v.is_finite()));
            let stalled = match &step {
                None => mu > 1e30,
                Some(step) => step.norm() <= 1e-15 * (theta.norm() + 1e-15) || mu > 1e30,
            };
            if stalled {
                // No step can be shown to reduce the cost: the decrease is below the round-off
                // of the residuals. Converged if the gradient is small enough by then.
                if relative(gradient.norm()) <= options.stall_tolerance {
                    stop = Stop::RoundOff;
                    break 'outer;
                }
                return Err(ReachError::NotConverged {
                    gradient_norm: gradient.norm(),
                    relative: relative(gradient.norm()),
                    iterations,
                    reason: "no step reduces the cost",
                });
            }
            let Some(step) = step else {
                mu *= nu;
                nu *= 2.0;
                continue;
            };
            let trial_theta = &theta + &step;
            let trial = problem.evaluate(arm, &trial_theta, &mut derivative_time);
            evaluations += 1;
            let trial_cost = 0.5 * trial.r.norm_squared();
            let predicted = 0.5 * step.dot(&(&step * mu - &gradient));
            // f − f_t = −½ (r_t − r)·(r_t + r), without the cancellation of f − f_t.
            let decrease = -0.5 * (&trial.r - &current.r).dot(&(&trial.r + &current.r));
            let rho = decrease / predicted;
            // Near the optimum the predicted decrease falls below the round-off of the cost
            // and `ρ` is noise; there a step is judged by the gradient it leads to.
            let trial_gradient = trial.gradient();
            let round_off = predicted <= 1e-12 * cost.abs()
                && trial_gradient.norm() < gradient.norm()
                && trial_cost <= cost + 1e-12 * cost.abs();
            if finite(&trial) && trial_cost.is_finite() && (rho > 0.0 || round_off) {
                theta = trial_theta;
                current = trial;
                cost = trial_cost;
                gradient = trial_gradient;
                normal = current.normal_matrix();
                mu *= (1.0 - (2.0 * rho.min(1.0) - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                break;
            }
            mu *= nu;
            nu *= 2.0;
        }
    }
    let control = problem.control(&theta);
    let spline = QuinticSpline::uniform(duration, problem.spline_intervals, control);
    let boundary_residual = boundary_residual(&spline, &q0, &qt, criterion);
    let states = problem.states(spline.control_points());
    let dynamics_residual = states
        .iter()
        .zip(&current.derivatives)
        .map(|([q, qd, qdd], d)| (arm.forward_dynamics(q, qd, &d.tau) - qdd).amax())
        .fold(0.0, f64::max);
    let gradient_norm = gradient.norm();
    let report = SolveReport {
        criterion,
        iterations,
        evaluations,
        collocation_intervals: problem.intervals,
        spline_intervals: problem.spline_intervals,
        parameters: problem.parameters(),
        initial_cost,
        cost,
        initial_gradient_norm,
        gradient_norm,
        relative_gradient: relative(gradient_norm),
        stop,
        boundary_residual,
        dynamics_residual,
        wall_time: clock.elapsed(),
        derivative_time,
        derivative_evaluations: evaluations * (problem.intervals + 1),
    };
    Ok(OptimalMotion { spline, report })
}

/// The largest boundary-condition violation of the spline (see
/// [`SolveReport::boundary_residual`]).
fn boundary_residual<const N: usize>(
    spline: &QuinticSpline<N>,
    q0: &SVector<f64, N>,
    qt: &SVector<f64, N>,
    criterion: Criterion,
) -> f64 {
    let (a, b) = (
        spline.derivatives(0.0),
        spline.derivatives(spline.duration()),
    );
    let mut worst = (a[0] - q0).amax().max((b[0] - qt).amax());
    worst = worst.max(a[1].amax()).max(b[1].amax());
    if criterion == Criterion::TorqueChange {
        worst = worst.max(a[2].amax()).max(b[2].amax());
    }
    worst
}
