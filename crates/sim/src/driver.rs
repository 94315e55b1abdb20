//! The adaptive ODE driver shared by DOPRI5 ([`integrate_dopri5`](crate::ode::integrate_dopri5)),
//! DOP853 ([`integrate_dop853`](crate::dop853::integrate_dop853)) and RADAU5
//! ([`integrate_radau5`](crate::radau::integrate_radau5)).
//!
//! The driver owns what the three have in common: the checks of the interval, the outputs at
//! `t0`, the step limit, the underflow test `0.1 |h| ≤ ε |t|` (reported as the last failure of
//! the right-hand side at a trial stage when there was one), the last step shortened to end at
//! `t_end` exactly (taken when `t + 1.01 h ≥ t_end`), the outputs of an accepted step from its
//! continuous extension, and the observer's `step_done`. A [`Stepper`] owns the method: its
//! first step, one trial step with its error control, its dense output and its step-size
//! controller.

use armdyn_runtime::nalgebra::SMatrix;

use crate::ode::{Observer, OdeError, OdeSystem, OutputTimes, Stats, emit, validate_interval};
use crate::options::OptionsError;

/// How a trial step ended.
pub(crate) enum Attempt<E, const R: usize, const C: usize> {
    /// Accepted: the solution is `x_new` at `t_new` (`t_end` exactly on the last step).
    Accepted {
        t_new: f64,
        x_new: SMatrix<f64, R, C>,
    },
    /// Rejected, the step size already reduced; with the failure of the right-hand side at a
    /// trial stage when that was the reason (reported if the step then underflows).
    Rejected(Option<OdeError<E, R, C>>),
}

/// A continuous extension of an accepted step.
pub(crate) trait Dense<const R: usize, const C: usize> {
    /// The interpolated state at `s` within the step.
    fn at(&self, s: f64) -> SMatrix<f64, R, C>;
}

/// One adaptive method, driven by [`drive`].
pub(crate) trait Stepper<S: OdeSystem<R, C>, const R: usize, const C: usize> {
    /// The continuous extension of an accepted step.
    type Dense: Dense<R, C>;

    /// The largest number of trial steps (accepted and rejected).
    fn max_steps(&self) -> u64;

    /// Evaluates what the first step needs at `(t0, x0)` and returns its size.
    fn start(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SMatrix<f64, R, C>,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<f64, OdeError<S::Error, R, C>>;

    /// Tries a step of size `h` from `(t, x)` (`last`: it ends at `t_end`); a rejection
    /// reduces `h`. An error stops the integration.
    #[allow(clippy::too_many_arguments)]
    fn attempt(
        &mut self,
        sys: &S,
        t: f64,
        x: &SMatrix<f64, R, C>,
        h: &mut f64,
        last: bool,
        t_end: f64,
        stats: &mut Stats,
    ) -> Result<Attempt<S::Error, R, C>, OdeError<S::Error, R, C>>;

    /// The continuous extension of the step just accepted; asked for only when an output time
    /// lies strictly inside it.
    fn dense(
        &mut self,
        sys: &S,
        stats: &mut Stats,
    ) -> Result<Self::Dense, OdeError<S::Error, R, C>>;

    /// After the step just accepted, to `(t, x)` (not the last one): sets the next step size
    /// `h`; `true` stops the integration there (stiffness detected).
    fn advance(
        &mut self,
        sys: &S,
        t: f64,
        x: &SMatrix<f64, R, C>,
        h: &mut f64,
        stats: &mut Stats,
    ) -> Result<bool, OdeError<S::Error, R, C>>;
}

/// How [`drive`] ended.
pub(crate) enum End<const R: usize, const C: usize> {
    /// At `t_end` with this state.
    Done(SMatrix<f64, R, C>),
    /// Stopped by the stepper at the accepted point `(t, x)`: the outputs up to `t` were
    /// emitted, `next` is the index of the first one not yet emitted, `h` the step the method
    /// would try next.
    Stopped {
        t: f64,
        x: SMatrix<f64, R, C>,
        h: f64,
        next: usize,
    },
}

/// Integrates from `(t0, x0)` to `t_end` with `stepper`, reporting `x` at the sorted
/// `output_times`. With `resume = Some(next)` it continues a run whose outputs up to `t0` were
/// emitted (and checked) by the caller, from index `next`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn drive<S, P, T, O, const R: usize, const C: usize>(
    sys: &S,
    stepper: &mut P,
    t0: f64,
    x0: &SMatrix<f64, R, C>,
    t_end: f64,
    output_times: &T,
    resume: Option<usize>,
    observer: &mut O,
    stats: &mut Stats,
) -> Result<End<R, C>, OdeError<S::Error, R, C>>
where
    S: OdeSystem<R, C>,
    P: Stepper<S, R, C>,
    T: OutputTimes + ?Sized,
    O: Observer<R, C, S::Error> + ?Sized,
{
    if resume.is_none() {
        validate_interval(t0, x0, t_end, output_times).map_err(OdeError::Options)?;
    }
    let mut next = resume.unwrap_or(0);
    let mut t = t0;
    let mut x = *x0;
    emit(output_times, &mut next, t, observer, |_| x)?;
    if t_end == t0 {
        return Ok(End::Done(x));
    }
    let mut h = stepper.start(sys, t, &x, t_end, stats)?;
    let max_steps = stepper.max_steps();
    let mut failed_stage = None;
    let mut steps: u64 = 0;
    loop {
        if steps >= max_steps {
            return Err(OdeError::TooManySteps {
                t,
                x,
                max: max_steps,
            });
        }
        if 0.1 * h.abs() <= t.abs() * f64::EPSILON || h.is_nan() || h <= 0.0 {
            // A right-hand side that kept failing at trial stages, however short the step, is
            // the better explanation: it names the time and state where it failed.
            return Err(failed_stage
                .take()
                .unwrap_or(OdeError::StepSizeUnderflow { t, x, h }));
        }
        let last = t + 1.01 * h >= t_end;
        if last {
            h = t_end - t;
        }
        steps += 1;
        let (t_new, x_new) = match stepper.attempt(sys, t, &x, &mut h, last, t_end, stats)? {
            Attempt::Rejected(failure) => {
                if failure.is_some() {
                    failed_stage = failure;
                }
                continue;
            }
            Attempt::Accepted { t_new, x_new } => (t_new, x_new),
        };
        if output_times.time(next).is_some_and(|s| s < t_new) {
            let dense = stepper.dense(sys, stats)?;
            emit(output_times, &mut next, t_new, observer, |s| {
                if s == t_new { x_new } else { dense.at(s) }
            })?;
        } else {
            emit(output_times, &mut next, t_new, observer, |_| x_new)?;
        }
        t = t_new;
        x = x_new;
        failed_stage = None;
        observer.step_done(t);
        if last {
            return Ok(End::Done(x));
        }
        if stepper.advance(sys, t, &x, &mut h, stats)? {
            return Ok(End::Stopped { t, x, h, next });
        }
    }
}

/// The settings every adaptive method checks, in the order an invalid one is reported:
/// `rtol` (valid when `rtol_ok`), `atol ≥ 0`, `max_step > 0`, `initial_step > 0` when given,
/// `safety ∈ (0, 1)`, `min_factor ∈ (0, 1)`, `max_factor ∈ (1, ∞)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_control_checks(
    rtol: f64,
    rtol_ok: bool,
    atol: f64,
    max_step: f64,
    initial_step: Option<f64>,
    safety: f64,
    min_factor: f64,
    max_factor: f64,
) -> [(&'static str, f64, bool); 7] {
    [
        ("rtol", rtol, rtol_ok),
        ("atol", atol, atol >= 0.0 && atol.is_finite()),
        ("max_step", max_step, max_step > 0.0),
        (
            "initial_step",
            initial_step.unwrap_or(1.0),
            initial_step.is_none_or(|h| h > 0.0 && h.is_finite()),
        ),
        ("safety", safety, safety > 0.0 && safety < 1.0),
        (
            "min_factor",
            min_factor,
            min_factor > 0.0 && min_factor < 1.0,
        ),
        (
            "max_factor",
            max_factor,
            max_factor > 1.0 && max_factor.is_finite(),
        ),
    ]
}

/// The first failed check, as [`OptionsError::InvalidValue`].
pub(crate) fn first_invalid(
    checks: impl IntoIterator<Item = (&'static str, f64, bool)>,
) -> Result<(), OptionsError> {
    for (name, value, ok) in checks {
        if !ok {
            return Err(OptionsError::InvalidValue { name, value });
        }
    }
    Ok(())
}

/// The PI step-size controller of the explicit pairs (Hairer's DOPRI5 and DOP853): after an
/// accepted step of error `err`, `h ← min(h · fac, max_step)` with `fac = safety ·
/// err_oldᵝ / err^expo` clamped to `[min_factor, max_factor]` (and at most 1 right after a
/// rejection); a rejected step is retried with `h · max(min_factor, safety / err^expo)`
/// (`min_factor` for a NaN or infinite `err`, or a failed stage).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PiController {
    pub safety: f64,
    pub min_factor: f64,
    pub max_factor: f64,
    pub beta: f64,
    pub expo: f64,
    pub max_step: f64,
    err_old: f64,
    rejected_last: bool,
}

impl PiController {
    /// A controller with `err_old = 10⁻⁴`, as Hairer starts it.
    pub fn new(
        (safety, min_factor, max_factor, beta): (f64, f64, f64, f64),
        expo: f64,
        max_step: f64,
    ) -> Self {
        PiController {
            safety,
            min_factor,
            max_factor,
            beta,
            expo,
            max_step,
            err_old: 1e-4,
            rejected_last: false,
        }
    }

    /// The step after an accepted step of size `h` with error `err`.
    pub fn accepted(&mut self, h: f64, err: f64) -> f64 {
        let fac = (self.safety * self.err_old.powf(self.beta) / err.powf(self.expo))
            .clamp(self.min_factor, self.max_factor);
        let fac = if self.rejected_last {
            fac.min(1.0)
        } else {
            fac
        };
        self.err_old = err.max(1e-4);
        self.rejected_last = false;
        (h * fac).min(self.max_step)
    }

    /// Reduces `h` after a step rejected with error `err`.
    pub fn rejected(&mut self, h: &mut f64, err: f64) {
        let fac = if err.is_finite() {
            (self.safety / err.powf(self.expo)).max(self.min_factor)
        } else {
            self.min_factor
        };
        *h *= fac.min(1.0);
        self.rejected_last = true;
    }

    /// Reduces `h` after a step whose right-hand side failed at a trial stage.
    pub fn failed(&mut self, h: &mut f64) {
        *h *= self.min_factor;
        self.rejected_last = true;
    }
}
