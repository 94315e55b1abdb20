//! A small generic ODE core: `ẋ = f(t, x)` for a fixed-size state `x ∈ ℝ^{R×C}` (an nalgebra
//! [`SMatrix`], stored inline), integrated by classical RK4 or by the Dormand–Prince 5(4) pair.
//!
//! Nothing here knows about arms: the arm simulator ([`crate::simulate`]) is one
//! [`OdeSystem`] among others, and the integrators are tested on scalar ODEs with known
//! solutions. No function here allocates on the heap; outputs go to an [`Observer`].

use core::convert::Infallible;
use core::fmt;

use armdyn_runtime::nalgebra::SMatrix;

use crate::driver::{self, Attempt, Dense, End, PiController, Stepper};
use crate::options::OptionsError;

/// A right-hand side `ẋ = f(t, x)` with state `x ∈ ℝ^{R×C}`.
pub trait OdeSystem<const R: usize, const C: usize> {
    /// Why `f` could not be evaluated.
    type Error;
    /// The derivative `f(t, x)`.
    fn rhs(&self, t: f64, x: &SMatrix<f64, R, C>) -> Result<SMatrix<f64, R, C>, Self::Error>;
}

/// A closure `f(t, x)` that cannot fail, as an [`OdeSystem`].
#[derive(Clone, Copy, Debug)]
pub struct FnSystem<F>(pub F);

impl<F, const R: usize, const C: usize> OdeSystem<R, C> for FnSystem<F>
where
    F: Fn(f64, &SMatrix<f64, R, C>) -> SMatrix<f64, R, C>,
{
    type Error = Infallible;
    fn rhs(&self, t: f64, x: &SMatrix<f64, R, C>) -> Result<SMatrix<f64, R, C>, Infallible> {
        Ok((self.0)(t, x))
    }
}

/// Work done by an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps accepted (for fixed-step methods: every step taken).
    pub accepted: u64,
    /// Steps rejected by the error control (always 0 for fixed-step methods).
    pub rejected: u64,
    /// Evaluations of the right-hand side `f`, including those of the initial step-size guess
    /// and of finite-difference Jacobians.
    pub rhs_evaluations: u64,
    /// Jacobians `∂f/∂x` computed (implicit methods only).
    pub jacobian_evaluations: u64,
    /// Factorizations of the implicit method's iteration matrices (one real and one complex
    /// system each).
    pub decompositions: u64,
}

/// Sorted output times, by index: a list, or a grid computed on demand (so that a run with
/// many outputs does not hold them all).
pub(crate) trait OutputTimes {
    /// The `i`-th output time, `None` past the last.
    fn time(&self, i: usize) -> Option<f64>;

    /// Checks that the times are sorted and within `[t0, t_end]`.
    fn check(&self, t0: f64, t_end: f64) -> Result<(), OptionsError> {
        let mut previous = t0;
        let mut index = 0;
        while let Some(t) = self.time(index) {
            if !(t >= previous && t <= t_end) {
                return Err(OptionsError::OutputTime {
                    index,
                    t,
                    t0,
                    t_end,
                });
            }
            previous = t;
            index += 1;
        }
        Ok(())
    }
}

impl OutputTimes for [f64] {
    fn time(&self, i: usize) -> Option<f64> {
        self.get(i).copied()
    }
}

/// Receives the solution at the requested output times, and the progress of the integration.
pub trait Observer<const R: usize, const C: usize, E> {
    /// The solution `x(t)` at an output time `t`. An error stops the integration.
    fn output(&mut self, t: f64, x: &SMatrix<f64, R, C>) -> Result<(), E>;
    /// Called after every accepted step ending at `t`. Does nothing by default.
    fn step_done(&mut self, _t: f64) {}
}

/// Collects the output into a vector of `(t, x)` pairs.
impl<const R: usize, const C: usize, E> Observer<R, C, E> for Vec<(f64, SMatrix<f64, R, C>)> {
    fn output(&mut self, t: f64, x: &SMatrix<f64, R, C>) -> Result<(), E> {
        self.push((t, *x));
        Ok(())
    }
}

/// Why an integration stopped early. `t` and `x` say where: the time and state at which the
/// right-hand side failed, or the last accepted point.
#[derive(Clone, Debug, PartialEq)]
pub enum OdeError<E, const R: usize, const C: usize> {
    /// Invalid arguments (step, tolerances, interval, output times, initial state).
    Options(OptionsError),
    /// The right-hand side (or the observer) failed at `(t, x)`.
    Rhs {
        /// The time of the failed evaluation.
        t: f64,
        /// The state of the failed evaluation.
        x: SMatrix<f64, R, C>,
        /// The reason given by the system.
        source: E,
    },
    /// A step produced a NaN or infinite state; `x` is that state, reached at `t`.
    NonFiniteState {
        /// The time of the non-finite state.
        t: f64,
        /// The non-finite state.
        x: SMatrix<f64, R, C>,
    },
    /// The adaptive step size fell below the resolution of `t` (`0.1 |h| ≤ ε |t|`): the
    /// solution is singular or the problem too stiff. `(t, x)` is the last accepted point.
    StepSizeUnderflow {
        /// The last accepted time.
        t: f64,
        /// The last accepted state.
        x: SMatrix<f64, R, C>,
        /// The step size that underflowed.
        h: f64,
    },
    /// More than `max` steps (accepted and rejected) were needed. `(t, x)` is the last
    /// accepted point.
    TooManySteps {
        /// The last accepted time.
        t: f64,
        /// The last accepted state.
        x: SMatrix<f64, R, C>,
        /// The step limit.
        max: u64,
    },
}

/// A time for a message ([`armdyn_model::seconds`]).
fn time(t: f64) -> String {
    armdyn_model::seconds(t, armdyn_model::TIME_DIGITS)
}

impl<E: fmt::Display, const R: usize, const C: usize> fmt::Display for OdeError<E, R, C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::Options(e) => write!(f, "{e}"),
            OdeError::Rhs { t, source, .. } => write!(f, "at t = {}: {source}", time(*t)),
            OdeError::NonFiniteState { t, .. } => {
                write!(f, "at t = {}: the state is not finite", time(*t))
            }
            OdeError::StepSizeUnderflow { t, h, .. } => {
                write!(f, "at t = {}: step size {h:e} underflowed", time(*t))
            }
            OdeError::TooManySteps { t, max, .. } => {
                write!(f, "at t = {}: more than {max} steps", time(*t))
            }
        }
    }
}

impl<E: fmt::Debug + fmt::Display, const R: usize, const C: usize> std::error::Error
    for OdeError<E, R, C>
{
}

pub(crate) fn eval<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t: f64,
    x: &SMatrix<f64, R, C>,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>> {
    stats.rhs_evaluations += 1;
    sys.rhs(t, x)
        .map_err(|source| OdeError::Rhs { t, x: *x, source })
}

pub(crate) fn all_finite<const R: usize, const C: usize>(x: &SMatrix<f64, R, C>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// One classical Runge–Kutta step of size `h` (order 4):
/// `k₁ = f(t, x)`, `k₂ = f(t + h/2, x + h/2 k₁)`, `k₃ = f(t + h/2, x + h/2 k₂)`,
/// `k₄ = f(t + h, x + h k₃)`, `x₁ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`.
///
/// # Errors
///
/// [`OdeError::Rhs`] if `f` fails at a stage.
pub fn rk4_step<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t: f64,
    x: &SMatrix<f64, R, C>,
    h: f64,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>> {
    let half = 0.5 * h;
    let k1 = eval(sys, t, x, stats)?;
    let k2 = eval(sys, t + half, &(x + k1 * half), stats)?;
    let k3 = eval(sys, t + half, &(x + k2 * half), stats)?;
    let k4 = eval(sys, t + h, &(x + k3 * h), stats)?;
    Ok(x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
}

// Dormand–Prince 5(4) coefficients (Hairer, Nørsett & Wanner, Solving ODEs I, table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// e = b − b̂ (5th minus 4th order weights).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's DOPRI5 continuous extension of order 4).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The result of one Dormand–Prince step from `(t, x)` to `t + h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Step<const R: usize, const C: usize> {
    /// The 5th-order solution `x₁ = x + h Σ bᵢ kᵢ`.
    pub x_new: SMatrix<f64, R, C>,
    /// `k₇ = f(t + h, x₁)`, the first stage of the next step (FSAL).
    pub k_new: SMatrix<f64, R, C>,
    /// The local error estimate `h Σ (bᵢ − b̂ᵢ) kᵢ`, the difference of the 5th- and 4th-order
    /// solutions.
    pub error: SMatrix<f64, R, C>,
    /// Hairer's stiffness estimate `h |λ| ≈ h ‖k₇ − k₆‖ / ‖x₁ − x₆‖` (`k₆` and `k₇` are both
    /// evaluated at `t + h`, at the stage state `x₆` and at `x₁`): beyond about 3.25 the step
    /// is at the edge of the method's stability region, limited by stability, not accuracy.
    pub stiffness: f64,
    /// The continuous extension on `[t, t + h]`.
    pub dense: DenseOutput<R, C>,
}

/// Hairer's 4th-order continuous extension of a Dormand–Prince step on `[t, t + h]`:
/// `x(t + θh) ≈ r₁ + θ (r₂ + (1 − θ) (r₃ + θ (r₄ + (1 − θ) r₅)))` with `r₁ = x₀`,
/// `r₂ = x₁ − x₀`, `r₃ = h k₁ − r₂`, `r₄ = r₂ − h k₇ − r₃`, `r₅ = h Σ dᵢ kᵢ`.
///
/// It matches `x₀` and `x₁` and the derivatives `k₁`, `k₇` at both ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseOutput<const R: usize, const C: usize> {
    t: f64,
    h: f64,
    r: [SMatrix<f64, R, C>; 5],
}

impl<const R: usize, const C: usize> DenseOutput<R, C> {
    /// The interval `[t, t + h]` the extension covers, as `(t, h)`.
    pub fn interval(&self) -> (f64, f64) {
        (self.t, self.h)
    }

    /// The interpolated state at time `s` (meant for `s ∈ [t, t + h]`; outside, it
    /// extrapolates the polynomial).
    pub fn eval(&self, s: f64) -> SMatrix<f64, R, C> {
        let theta = (s - self.t) / self.h;
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.r;
        r1 + (r2 + (r3 + (r4 + r5 * theta1) * theta) * theta1) * theta
    }
}

/// One Dormand–Prince 5(4) step of size `h` from `(t, x)` with `k1 = f(t, x)` already known
/// (FSAL): six new evaluations of `f`.
///
/// # Errors
///
/// [`OdeError::Rhs`] if `f` fails at a stage.
pub fn dopri5_step<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t: f64,
    x: &SMatrix<f64, R, C>,
    k1: &SMatrix<f64, R, C>,
    h: f64,
    stats: &mut Stats,
) -> Result<Dopri5Step<R, C>, OdeError<S::Error, R, C>> {
    let k1 = *k1;
    let k2 = eval(sys, t + C2 * h, &(x + k1 * (h * A21)), stats)?;
    let k3 = eval(sys, t + C3 * h, &(x + (k1 * A31 + k2 * A32) * h), stats)?;
    let k4 = eval(
        sys,
        t + C4 * h,
        &(x + (k1 * A41 + k2 * A42 + k3 * A43) * h),
        stats,
    )?;
    let k5 = eval(
        sys,
        t + C5 * h,
        &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
        stats,
    )?;
    let x6 = x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h;
    let k6 = eval(sys, t + h, &x6, stats)?;
    let x_new = x + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
    let k7 = eval(sys, t + h, &x_new, stats)?;
    let error = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    let r2 = x_new - x;
    let r3 = k1 * h - r2;
    let r4 = r2 - k7 * h - r3;
    let r5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
    let den = (x_new - x6).norm_squared();
    let stiffness = if den > 0.0 {
        h * ((k7 - k6).norm_squared() / den).sqrt()
    } else {
        0.0
    };
    Ok(Dopri5Step {
        x_new,
        k_new: k7,
        error,
        stiffness,
        dense: DenseOutput {
            t,
            h,
            r: [*x, r2, r3, r4, r5],
        },
    })
}

/// A fixed-step scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixedScheme {
    /// Classical RK4, order 4.
    Rk4,
    /// The 5th-order solution of the Dormand–Prince pair without error control, order 5.
    Dopri5,
}

/// The smallest relative tolerance the adaptive integrators ([`integrate_dopri5`],
/// [`integrate_dop853`](crate::dop853::integrate_dop853),
/// [`integrate_radau5`](crate::radau::integrate_radau5)) work to: `100 ε ≈ 2.2·10⁻¹⁴`, with
/// `ε = 2⁻⁵²` the spacing of doubles at 1.
///
/// Every stage of a step rounds its values by about `ε` relative, so an error estimate below a
/// few `ε |x|` measures rounding, not truncation: a step control asked for less follows noise
/// (the steps shrink without end, or, in RADAU5's mapping `atol' = 0.1 rtol^{2/3} · atol/rtol`,
/// the absolute tolerance grows without bound and the steps grow with it). A smaller `rtol` is
/// therefore raised to this floor, as SciPy's solvers raise it to `100 ε` (Hairer's RADAU5
/// refuses `rtol ≤ 10 ε`); [`Dopri5Params::effective`] and
/// [`Radau5Params::effective`](crate::radau::Radau5Params::effective) give the tolerances used.
pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;

/// `rtol` raised to [`MIN_RTOL`] when it is positive and below it (an invalid value — zero,
/// negative, NaN — is kept, for validation to name).
pub(crate) fn rtol_floor(rtol: f64) -> f64 {
    if rtol > 0.0 && rtol < MIN_RTOL {
        MIN_RTOL
    } else {
        rtol
    }
}

/// The smallest absolute tolerance the adaptive integrators work to: `ε = 2⁻⁵² ≈ 2.2·10⁻¹⁶`
/// in the state's own units (rad, m, rad/s, m/s), one rounding unit of a component of
/// magnitude 1, so that every component's scale `scᵢ = atol + rtol·|xᵢ|` is at least
/// `ε + 100 ε |xᵢ|`.
///
/// With `atol = 0` (or an `atol` far below a rounding unit of the state), a component passing
/// through zero asks for an error below the rounding of its own increments: the step control
/// follows that noise and the step size shrinks towards underflow (or a step limit) at every
/// zero crossing. A smaller `atol` is therefore raised to this floor ([`Dopri5Params::effective`],
/// [`Radau5Params::effective`](crate::radau::Radau5Params::effective),
/// [`Method::effective`](crate::Method::effective)); a negative, infinite or NaN `atol` is
/// refused by validation.
pub const MIN_ATOL: f64 = f64::EPSILON;

/// `atol` raised to [`MIN_ATOL`] when it is `≥ 0` and below it (an invalid value — negative,
/// NaN — is kept, for validation to name).
pub(crate) fn atol_floor(atol: f64) -> f64 {
    if (0.0..MIN_ATOL).contains(&atol) {
        MIN_ATOL
    } else {
        atol
    }
}

/// Settings of the adaptive Dormand–Prince integrator.
///
/// The error of a step is the RMS norm
/// `err = √(1/n Σᵢ (eᵢ / scᵢ)²)`, `scᵢ = atol + rtol · max(|xᵢ|, |x₁ᵢ|)`, of the error
/// estimate `e`; a step is accepted when `err ≤ 1`. The next step is `h · fac` with the PI
/// controller `fac = safety · err^(−(1/5 − 0.75 β)) · err_prev^β`, clamped to
/// `[min_factor, max_factor]` (β = 0 gives the classical controller). A rejected step is
/// retried with `h · max(min_factor, safety · err^(−(1/5 − 0.75 β)))` (with `min_factor` for a
/// NaN or infinite `err`), and the step after a rejection does not grow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Params {
    /// Relative tolerance, `> 0`; below [`MIN_RTOL`] it is raised to [`MIN_RTOL`].
    pub rtol: f64,
    /// Absolute tolerance, `≥ 0`; below [`MIN_ATOL`] it is raised to [`MIN_ATOL`].
    pub atol: f64,
    /// Largest step, `> 0` (may be `f64::INFINITY`).
    pub max_step: f64,
    /// First step; `None` for Hairer's automatic guess.
    pub initial_step: Option<f64>,
    /// Safety factor of the controller, in `(0, 1)`; Hairer uses 0.9.
    pub safety: f64,
    /// Smallest step-size ratio `h_new / h`, in `(0, 1)`; Hairer uses 0.2.
    pub min_factor: f64,
    /// Largest step-size ratio `h_new / h`, `> 1`; Hairer uses 10.
    pub max_factor: f64,
    /// The PI controller's β, in `[0, 0.2]`; Hairer uses 0.04.
    pub beta: f64,
    /// The largest number of steps (accepted and rejected).
    pub max_steps: u64,
}

impl Dopri5Params {
    /// Hairer's defaults with the given tolerances: no maximum step, automatic first step,
    /// safety 0.9, factors in `[0.2, 10]`, β = 0.04, at most 10⁷ steps.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Dopri5Params {
            rtol,
            atol,
            max_step: f64::INFINITY,
            initial_step: None,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            beta: 0.04,
            max_steps: 10_000_000,
        }
    }

    /// The settings the integrator runs with: these, with `rtol` raised to [`MIN_RTOL`] and
    /// `atol` to [`MIN_ATOL`].
    pub fn effective(&self) -> Self {
        Dopri5Params {
            rtol: rtol_floor(self.rtol),
            atol: atol_floor(self.atol),
            ..*self
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`OptionsError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), OptionsError> {
        let checks = driver::step_control_checks(
            self.rtol,
            self.rtol > 0.0 && self.rtol.is_finite(),
            self.atol,
            self.max_step,
            self.initial_step,
            self.safety,
            self.min_factor,
            self.max_factor,
        );
        let beta = ("beta", self.beta, (0.0..=0.2).contains(&self.beta));
        driver::first_invalid(checks.into_iter().chain([beta]))
    }
}

/// Checks the interval, the initial state and the output times.
pub(crate) fn validate_interval<T: OutputTimes + ?Sized, const R: usize, const C: usize>(
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
) -> Result<(), OptionsError> {
    if !t0.is_finite() {
        return Err(OptionsError::InvalidValue {
            name: "t0",
            value: t0,
        });
    }
    if !(t_end.is_finite() && t_end >= t0) {
        return Err(OptionsError::EndBeforeStart { t0, t_end });
    }
    if let Some(index) = x0.iter().position(|v| !v.is_finite()) {
        return Err(OptionsError::NonFiniteInitialState {
            index,
            value: x0[index],
        });
    }
    output_times.check(t0, t_end)
}

/// Emits the output times in `times[*next..]` that are `≤ t_hi` (all of them when `last`),
/// evaluating the state with `at`.
pub(crate) fn emit<T, O, E, const R: usize, const C: usize>(
    times: &T,
    next: &mut usize,
    t_hi: f64,
    observer: &mut O,
    mut at: impl FnMut(f64) -> SMatrix<f64, R, C>,
) -> Result<(), OdeError<E, R, C>>
where
    T: OutputTimes + ?Sized,
    O: Observer<R, C, E> + ?Sized,
{
    while let Some(t) = times.time(*next) {
        if t > t_hi {
            break;
        }
        let x = at(t);
        observer
            .output(t, &x)
            .map_err(|source| OdeError::Rhs { t, x, source })?;
        *next += 1;
    }
    Ok(())
}

/// Integrates `ẋ = f(t, x)` from `(t0, x0)` to `t_end` with steps of size `dt` on the grid
/// `t0 + k dt`, and reports `x` at each of the sorted `output_times` (within `[t0, t_end]`).
///
/// Output times are hit exactly: a grid step that contains one is split there into two steps
/// (an output time within `10⁻⁹ dt` of a grid point replaces it), and the last step is
/// shortened to end at `t_end`. Returns the state at `t_end`.
///
/// # Errors
///
/// [`OdeError::Options`] for invalid arguments; [`OdeError::Rhs`] when `f` or the observer
/// fails; [`OdeError::NonFiniteState`]; [`OdeError::TooManySteps`] beyond `max_steps`.
#[allow(clippy::too_many_arguments)]
pub fn integrate_fixed<S, O, const R: usize, const C: usize>(
    sys: &S,
    scheme: FixedScheme,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    dt: f64,
    output_times: &[f64],
    max_steps: u64,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    O: Observer<R, C, S::Error> + ?Sized,
{
    integrate_fixed_at(
        sys,
        scheme,
        t0,
        x0,
        t_end,
        dt,
        output_times,
        max_steps,
        observer,
        stats,
    )
}

/// [`integrate_fixed`] with any [`OutputTimes`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_fixed_at<S, T, O, const R: usize, const C: usize>(
    sys: &S,
    scheme: FixedScheme,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    dt: f64,
    output_times: &T,
    max_steps: u64,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(OdeError::Options(OptionsError::InvalidValue {
            name: "dt",
            value: dt,
        }));
    }
    validate_interval(t0, x0, t_end, output_times).map_err(OdeError::Options)?;
    let snap = 1e-9 * dt;
    let mut t = t0;
    let mut x = *x0;
    let mut k: u64 = 0;
    let mut next = 0;
    let mut steps: u64 = 0;
    let mut k1 = None;
    emit(output_times, &mut next, t, observer, |_| x)?;
    while t < t_end {
        if steps >= max_steps {
            return Err(OdeError::TooManySteps {
                t,
                x,
                max: max_steps,
            });
        }
        let mut grid = t0 + (k + 1) as f64 * dt;
        if grid >= t_end - snap {
            grid = t_end;
        }
        let target = match output_times.time(next) {
            Some(out) if out < grid - snap => out,
            Some(out) if out <= grid + snap => {
                k += 1;
                out
            }
            _ => {
                k += 1;
                grid
            }
        };
        let h = target - t;
        let x_new = match scheme {
            FixedScheme::Rk4 => rk4_step(sys, t, &x, h, stats)?,
            FixedScheme::Dopri5 => {
                let f0 = match k1 {
                    Some(f) => f,
                    None => eval(sys, t, &x, stats)?,
                };
                let step = dopri5_step(sys, t, &x, &f0, h, stats)?;
                k1 = Some(step.k_new);
                step.x_new
            }
        };
        steps += 1;
        stats.accepted += 1;
        if !all_finite(&x_new) {
            return Err(OdeError::NonFiniteState {
                t: target,
                x: x_new,
            });
        }
        t = target;
        x = x_new;
        observer.step_done(t);
        emit(output_times, &mut next, t, observer, |_| x)?;
    }
    Ok(x)
}

/// The RMS error norm `√(1/n Σᵢ (eᵢ / scᵢ)²)` with `scᵢ = atol + rtol · max(|aᵢ|, |bᵢ|)`.
fn error_norm<const R: usize, const C: usize>(
    e: &SMatrix<f64, R, C>,
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..R * C {
        let sc = atol + rtol * a[i].abs().max(b[i].abs());
        // With atol = 0 a zero component has sc = 0; its exact zero error counts as zero.
        let r = if e[i] == 0.0 { 0.0 } else { e[i] / sc };
        sum += r * r;
    }
    (sum / (R * C) as f64).sqrt()
}

/// Hairer's initial step guess (Solving ODEs I, II.4): with the weighted norms
/// `d₀ = ‖x₀‖`, `d₁ = ‖f₀‖`, `h₀ = 0.01 d₀/d₁`, one explicit Euler step to get
/// `d₂ = ‖f(t₀ + h₀, x₀ + h₀ f₀) − f₀‖ / h₀`, then `h₁ = (0.01 / max(d₁, d₂))^{1/5}` and
/// `h = min(100 h₀, h₁, max_step)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn initial_step<S: OdeSystem<R, C>, const R: usize, const C: usize>(
    sys: &S,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    f0: &SMatrix<f64, R, C>,
    params: (f64, f64, f64),
    span: f64,
    stats: &mut Stats,
) -> Result<f64, OdeError<S::Error, R, C>> {
    let (rtol, atol, max_step) = params;
    let d0 = error_norm(x0, x0, x0, rtol, atol);
    let d1 = error_norm(f0, x0, x0, rtol, atol);
    let mut h0 = if d0 <= 1e-10 || d1 <= 1e-10 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(max_step).min(span);
    let x1 = x0 + f0 * h0;
    let f1 = eval(sys, t0 + h0, &x1, stats)?;
    let d2 = error_norm(&(f1 - f0), x0, x0, rtol, atol) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(0.2)
    };
    let h = (100.0 * h0).min(h1).min(max_step).min(span);
    Ok(if h.is_finite() && h > 0.0 { h } else { 1e-6 })
}

/// Integrates `ẋ = f(t, x)` from `(t0, x0)` to `t_end` with the adaptive Dormand–Prince 5(4)
/// pair (ode45's method, FSAL: six evaluations per step) and reports `x` at each of the
/// sorted `output_times` (within `[t0, t_end]`) from the continuous extension
/// ([`DenseOutput`]) of the step that contains it; steps are not shortened for outputs. The
/// last step ends at `t_end` exactly. Returns the state at `t_end`.
///
/// # Errors
///
/// [`OdeError::Options`] for invalid arguments; [`OdeError::Rhs`] when `f` or the observer
/// fails; [`OdeError::NonFiniteState`]; [`OdeError::StepSizeUnderflow`];
/// [`OdeError::TooManySteps`].
#[allow(clippy::too_many_arguments)]
pub fn integrate_dopri5<S, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Dopri5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &[f64],
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    O: Observer<R, C, S::Error> + ?Sized,
{
    integrate_dopri5_at(sys, params, t0, x0, t_end, output_times, observer, stats)
}

/// [`integrate_dopri5`] with any [`OutputTimes`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_dopri5_at<S, T, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Dopri5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<SMatrix<f64, R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    match dopri5_until_stiff(
        sys,
        params,
        t0,
        x0,
        t_end,
        output_times,
        observer,
        stats,
        false,
    )? {
        End::Done(x) | End::Stopped { x, .. } => Ok(x),
    }
}

/// The number of accepted steps with `h |λ| > 3.25` (without 6 in a row below it in between)
/// after which Hairer's DOPRI5 declares the problem stiff.
pub const STIFF_STEPS: u32 = 15;

/// [`integrate_dopri5_at`]; with `detect`, it stops where Hairer's stiffness test fires: the
/// estimate `h |λ|` ([`Dopri5Step::stiffness`]) above 3.25 on [`STIFF_STEPS`] accepted steps,
/// the count reset by 6 consecutive steps below it ([`End::Stopped`] there: the outputs up to
/// that point were emitted, and `h` is the step the explicit method would try next).
#[allow(clippy::too_many_arguments)]
pub(crate) fn dopri5_until_stiff<S, T, O, const R: usize, const C: usize>(
    sys: &S,
    params: &Dopri5Params,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
    observer: &mut O,
    stats: &mut Stats,
    detect: bool,
) -> Result<End<R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    params.validate().map_err(OdeError::Options)?;
    let mut stepper = Dopri5Stepper::new(&params.effective(), detect);
    driver::drive(
        sys,
        &mut stepper,
        t0,
        x0,
        t_end,
        output_times,
        None,
        observer,
        stats,
    )
}

/// The Dormand–Prince 5(4) pair as a [`Stepper`]: FSAL, the mixed error norm and the PI
/// controller of [`Dopri5Params`], with Hairer's stiffness detection when `detect`.
struct Dopri5Stepper<const R: usize, const C: usize> {
    params: Dopri5Params,
    control: PiController,
    detect: bool,
    stiff_count: u32,
    nonstiff_count: u32,
    /// `f(t, x)` at the current point.
    k1: SMatrix<f64, R, C>,
    /// The step last tried, with its error norm.
    step: Option<(Dopri5Step<R, C>, f64)>,
}

impl<const R: usize, const C: usize> Dopri5Stepper<R, C> {
    fn new(params: &Dopri5Params, detect: bool) -> Self {
        Dopri5Stepper {
            params: *params,
            control: PiController::new(
                (
                    params.safety,
                    params.min_factor,
                    params.max_factor,
                    params.beta,
                ),
                0.2 - 0.75 * params.beta,
                params.max_step,
            ),
            detect,
            stiff_count: 0,
            nonstiff_count: 0,
            k1: SMatrix::zeros(),
            step: None,
        }
    }
}

impl<const R: usize, const C: usize> Dense<R, C> for DenseOutput<R, C> {
    fn at(&self, s: f64) -> SMatrix<f64, R, C> {
        self.eval(s)
    }
}

impl<S: OdeSystem<R, C>, const R: usize, const C: usize> Stepper<S, R, C> for Dopri5Stepper<R, C> {
    type Dense = DenseOutput<R, C>;

    fn max_steps(&self) -> u64 {
        self.params.max_steps
    }

    fn start(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SMatrix<f64, R, C>,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<f64, OdeError<S::Error, R, C>> {
        let p = &self.params;
        self.k1 = eval(sys, t0, x0, stats)?;
        match p.initial_step {
            Some(h) => Ok(h.min(p.max_step)),
            None => initial_step(
                sys,
                t0,
                x0,
                &self.k1,
                (p.rtol, p.atol, p.max_step),
                t_end - t0,
                stats,
            ),
        }
    }

    fn attempt(
        &mut self,
        sys: &S,
        t: f64,
        x: &SMatrix<f64, R, C>,
        h: &mut f64,
        last: bool,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<Attempt<S::Error, R, C>, OdeError<S::Error, R, C>> {
        let step = match dopri5_step(sys, t, x, &self.k1, *h, stats) {
            Ok(step) => step,
            Err(error) => {
                // A failure at a trial stage beyond the current state rejects the step, as a
                // non-finite error estimate does: the step shrinks towards the failure.
                stats.rejected += 1;
                self.control.failed(h);
                return Ok(Attempt::Rejected(Some(error)));
            }
        };
        let err = error_norm(
            &step.error,
            x,
            &step.x_new,
            self.params.rtol,
            self.params.atol,
        );
        if err <= 1.0 {
            stats.accepted += 1;
            if !all_finite(&step.x_new) {
                return Err(OdeError::NonFiniteState {
                    t: t + *h,
                    x: step.x_new,
                });
            }
            let t_new = if last { t_end } else { t + *h };
            self.k1 = step.k_new;
            self.step = Some((step, err));
            Ok(Attempt::Accepted {
                t_new,
                x_new: step.x_new,
            })
        } else {
            // Rejected (also when the error estimate is NaN or infinite).
            stats.rejected += 1;
            self.control.rejected(h, err);
            Ok(Attempt::Rejected(None))
        }
    }

    fn dense(
        &mut self,
        _sys: &S,
        _stats: &mut Stats,
    ) -> Result<DenseOutput<R, C>, OdeError<S::Error, R, C>> {
        let (step, _) = self
            .step
            .as_ref()
            .expect("dense output of an accepted step");
        Ok(step.dense)
    }

    fn advance(
        &mut self,
        _sys: &S,
        _t: f64,
        _x: &SMatrix<f64, R, C>,
        h: &mut f64,
        _stats: &mut Stats,
    ) -> Result<bool, OdeError<S::Error, R, C>> {
        let (step, err) = self.step.as_ref().expect("an accepted step");
        *h = self.control.accepted(*h, *err);
        if self.detect {
            if step.stiffness > 3.25 {
                self.nonstiff_count = 0;
                self.stiff_count += 1;
                if self.stiff_count >= STIFF_STEPS {
                    return Ok(true);
                }
            } else {
                self.nonstiff_count += 1;
                if self.nonstiff_count >= 6 {
                    self.stiff_count = 0;
                }
            }
        }
        Ok(false)
    }
}
