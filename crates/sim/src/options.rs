//! Simulation options: the integration method, the interval and the output times.

use core::fmt;

use thiserror::Error;

use crate::ode::OutputTimes;

/// The most rows a list of output times ([`SimOptions::output_times`]) or a collected
/// trajectory ([`simulate`](crate::simulate)) may have: 10⁸ (11 GB of two-link samples).
/// Streamed runs ([`simulate_into`](crate::simulate_into)) are not bounded by it.
pub const MAX_COLLECTED_ROWS: u64 = 100_000_000;

/// The most grid rows of a streamed run: 2⁵³, beyond which the grid index `k` of
/// `t0 + k · dt` is not exact in `f64`.
const MAX_GRID_ROWS: f64 = 9_007_199_254_740_992.0;

/// An invalid option or argument, named.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum OptionsError {
    /// A numeric option is out of its range (non-positive step or tolerance, NaN, …).
    #[error("invalid option `{name}` = {}", ::armdyn_model::human(*value))]
    InvalidValue {
        /// The option's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The end time is before the start time (or not finite).
    #[error("t_end = {} is not a finite time at or after t0 = {}", ::armdyn_model::human(*t_end), ::armdyn_model::human(*t0))]
    EndBeforeStart {
        /// The start time.
        t0: f64,
        /// The end time.
        t_end: f64,
    },
    /// An entry of the initial state is NaN or infinite (0-based index into the state; for
    /// an arm, indices `0..N` are `q` and `N..2N` are `q̇`).
    #[error("initial state entry {index} = {} is not finite", ::armdyn_model::human(*value))]
    NonFiniteInitialState {
        /// The entry's 0-based index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// An output time is out of order or outside `[t0, t_end]`.
    #[error("output time #{index} = {} is not sorted or not within [t0, t_end] = [{}, {}]", ::armdyn_model::human(*t), ::armdyn_model::human(*t0), ::armdyn_model::human(*t_end))]
    OutputTime {
        /// Its 0-based index in the list.
        index: usize,
        /// Its value.
        t: f64,
        /// The start time.
        t0: f64,
        /// The end time.
        t_end: f64,
    },
    /// Output every `output_dt` would give too many rows: [`MAX_COLLECTED_ROWS`] or more for
    /// a list of times or a collected trajectory, 2⁵³ or more for a streamed run.
    #[error("output every {} s over [{}, {}] gives too many rows", ::armdyn_model::human(*output_dt), ::armdyn_model::human(*t0), ::armdyn_model::human(*t_end))]
    TooManyOutputs {
        /// The output interval.
        output_dt: f64,
        /// The start time.
        t0: f64,
        /// The end time.
        t_end: f64,
    },
}

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical fixed-step RK4 on the grid `t0 + k dt` (steps are split at output times).
    Rk4 {
        /// The step, `> 0`.
        dt: f64,
    },
    /// Adaptive Dormand–Prince 5(4) (ode45's pair) with dense output.
    Dopri5 {
        /// Relative tolerance, `> 0`.
        rtol: f64,
        /// Absolute tolerance, `≥ 0`.
        atol: f64,
        /// Largest step, `> 0` (`f64::INFINITY` for none).
        max_step: f64,
        /// First step; `None` for the automatic guess.
        initial_step: Option<f64>,
    },
    /// The 5th-order Dormand–Prince solution with a fixed step and no error control (for
    /// measuring its order, or for reproducible step sequences).
    Dopri5Fixed {
        /// The step, `> 0`.
        dt: f64,
    },
    /// Implicit Radau IIA of order 5 (Hairer's RADAU5) with error control and dense output,
    /// for stiff arms (high-gain control, heavy damping); see [`radau`](crate::radau).
    Radau5 {
        /// Relative tolerance, in `(0, 1)`.
        rtol: f64,
        /// Absolute tolerance, `≥ 0`.
        atol: f64,
        /// Largest step, `> 0` (`f64::INFINITY` for none).
        max_step: f64,
        /// First step; `None` for the automatic guess.
        initial_step: Option<f64>,
    },
    /// [`Method::Dopri5`] with Hairer's stiffness detection (the estimate `h |λ|` of the step's
    /// stability above 3.25 on 15 accepted steps): where it fires, the run continues with
    /// [`Method::Radau5`] at the same tolerances.
    Auto {
        /// Relative tolerance, in `(0, 1)`.
        rtol: f64,
        /// Absolute tolerance, `≥ 0`.
        atol: f64,
        /// Largest step, `> 0` (`f64::INFINITY` for none).
        max_step: f64,
    },
    /// Adaptive DOP853 (Dormand–Prince of order 8, error estimators of orders 5 and 3) with
    /// its 7th-order dense output: far fewer steps than [`Method::Dopri5`] at tight
    /// tolerances. Its controller is Hairer's for DOP853
    /// ([`Dopri5Params::dop853`](crate::ode::Dopri5Params::dop853): step ratios in
    /// `[1/3, 6]`, β = 0), not [`SimOptions::controller`]; on the lecture's chaotic run it ends 4× closer to the
    /// reference than with DOPRI5's controller at the same cost.
    Dop853 {
        /// Relative tolerance, `> 0`.
        rtol: f64,
        /// Absolute tolerance, `≥ 0`.
        atol: f64,
        /// Largest step, `> 0` (`f64::INFINITY` for none).
        max_step: f64,
        /// First step; `None` for the automatic guess.
        initial_step: Option<f64>,
    },
}

impl Method {
    /// The relative tolerance of an adaptive method as given (`None` for [`Method::Rk4`] and
    /// [`Method::Dopri5Fixed`], which take no tolerance).
    pub fn rtol(&self) -> Option<f64> {
        match *self {
            Method::Rk4 { .. } | Method::Dopri5Fixed { .. } => None,
            Method::Dopri5 { rtol, .. }
            | Method::Radau5 { rtol, .. }
            | Method::Auto { rtol, .. }
            | Method::Dop853 { rtol, .. } => Some(rtol),
        }
    }

    /// The absolute tolerance of an adaptive method as given (`None` for [`Method::Rk4`] and
    /// [`Method::Dopri5Fixed`]).
    pub fn atol(&self) -> Option<f64> {
        match *self {
            Method::Rk4 { .. } | Method::Dopri5Fixed { .. } => None,
            Method::Dopri5 { atol, .. }
            | Method::Radau5 { atol, .. }
            | Method::Auto { atol, .. }
            | Method::Dop853 { atol, .. } => Some(atol),
        }
    }

    /// The method as it runs: an adaptive method's `rtol` raised to
    /// [`MIN_RTOL`](crate::ode::MIN_RTOL) and its `atol` to
    /// [`MIN_ATOL`](crate::ode::MIN_ATOL), below which double precision cannot meet them (the
    /// integrators apply these floors themselves; this tells a caller what they ran with).
    pub fn effective(self) -> Self {
        let floor = crate::ode::rtol_floor;
        let afloor = crate::ode::atol_floor;
        match self {
            Method::Dopri5 {
                rtol,
                atol,
                max_step,
                initial_step,
            } => Method::Dopri5 {
                rtol: floor(rtol),
                atol: afloor(atol),
                max_step,
                initial_step,
            },
            Method::Radau5 {
                rtol,
                atol,
                max_step,
                initial_step,
            } => Method::Radau5 {
                rtol: floor(rtol),
                atol: afloor(atol),
                max_step,
                initial_step,
            },
            Method::Dop853 {
                rtol,
                atol,
                max_step,
                initial_step,
            } => Method::Dop853 {
                rtol: floor(rtol),
                atol: afloor(atol),
                max_step,
                initial_step,
            },
            Method::Auto {
                rtol,
                atol,
                max_step,
            } => Method::Auto {
                rtol: floor(rtol),
                atol: afloor(atol),
                max_step,
            },
            fixed @ (Method::Rk4 { .. } | Method::Dopri5Fixed { .. }) => fixed,
        }
    }

    /// Adaptive Dormand–Prince with the given tolerances, no maximum step and the automatic
    /// first step.
    pub fn dopri5(rtol: f64, atol: f64) -> Self {
        Method::Dopri5 {
            rtol,
            atol,
            max_step: f64::INFINITY,
            initial_step: None,
        }
    }

    /// Radau IIA of order 5 with the given tolerances, no maximum step and the automatic
    /// first step.
    pub fn radau5(rtol: f64, atol: f64) -> Self {
        Method::Radau5 {
            rtol,
            atol,
            max_step: f64::INFINITY,
            initial_step: None,
        }
    }

    /// Dopri5 switching to Radau5 where the problem turns stiff, with the given tolerances.
    pub fn auto(rtol: f64, atol: f64) -> Self {
        Method::Auto {
            rtol,
            atol,
            max_step: f64::INFINITY,
        }
    }

    /// Adaptive DOP853 with the given tolerances, no maximum step and the automatic first
    /// step.
    pub fn dop853(rtol: f64, atol: f64) -> Self {
        Method::Dop853 {
            rtol,
            atol,
            max_step: f64::INFINITY,
            initial_step: None,
        }
    }
}

/// When to record a [`Sample`](crate::Sample).
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// At `t0 + k · dt` for `k = 0, 1, …` up to `t_end` (a time within `10⁻⁹ dt` of `t_end`
    /// is taken as `t_end`), and at `t_end` if that is not on the grid.
    Every(f64),
    /// At these times: sorted (non-decreasing), within `[t0, t_end]`.
    At(Vec<f64>),
}

/// The step-size controller of [`Method::Dopri5`]; see [`Dopri5Params`](crate::ode::Dopri5Params).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// Safety factor, in `(0, 1)`.
    pub safety: f64,
    /// Smallest step-size ratio, in `(0, 1)`.
    pub min_factor: f64,
    /// Largest step-size ratio, `> 1`.
    pub max_factor: f64,
    /// PI controller β, in `[0, 0.2]` (0: classical controller).
    pub beta: f64,
}

impl Default for Controller {
    /// Hairer's DOPRI5 values: safety 0.9, factors in `[0.2, 10]`, β = 0.04.
    fn default() -> Self {
        Controller {
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            beta: 0.04,
        }
    }
}

/// Options of [`simulate`](crate::simulate).
#[derive(Clone)]
pub struct SimOptions<'a> {
    /// The integration method.
    pub method: Method,
    /// The start time (default 0).
    pub t0: f64,
    /// The end time, `≥ t0`.
    pub t_end: f64,
    /// When to record rows.
    pub output: Output,
    /// The step-size controller of [`Method::Dopri5`].
    pub controller: Controller,
    /// The largest number of steps, accepted and rejected (default 10⁷).
    pub max_steps: u64,
    /// Called with the fraction of `[t0, t_end]` done, non-decreasing in `[0, 1]`: after
    /// steps that advance it by at least 0.001, and with 1 at the end of a successful run.
    /// `Fn`, not `FnMut`: a progress bar's `&self` update fits, a counter needs a `Cell`.
    pub progress: Option<&'a dyn Fn(f64)>,
}

impl<'a> SimOptions<'a> {
    /// Options for `[0, t_end]` with output every `output_dt`, the default controller, at
    /// most 10⁷ steps, no progress callback.
    pub fn new(method: Method, t_end: f64, output_dt: f64) -> Self {
        SimOptions {
            method,
            t0: 0.0,
            t_end,
            output: Output::Every(output_dt),
            controller: Controller::default(),
            max_steps: 10_000_000,
            progress: None,
        }
    }

    /// The same options with output at the given sorted times.
    pub fn with_output_times(mut self, times: Vec<f64>) -> Self {
        self.output = Output::At(times);
        self
    }

    /// The same options with start time `t0`.
    pub fn with_t0(mut self, t0: f64) -> Self {
        self.t0 = t0;
        self
    }

    /// The same options with a progress callback.
    pub fn with_progress(mut self, progress: &'a dyn Fn(f64)) -> Self {
        self.progress = Some(progress);
        self
    }

    /// The output times these options ask for, as a list.
    ///
    /// # Errors
    ///
    /// [`OptionsError`] for an invalid interval or output interval, unsorted or
    /// out-of-range times, or [`MAX_COLLECTED_ROWS`] or more grid rows.
    pub fn output_times(&self) -> Result<Vec<f64>, OptionsError> {
        let times = self.times()?;
        self.check_collected(&times)?;
        Ok((0..).map_while(|i| times.time(i)).collect())
    }

    /// The output times one by one, computed on demand (a grid may have up to 2⁵³ of them).
    ///
    /// # Errors
    ///
    /// As [`SimOptions::output_count`].
    pub fn output_time_iter(&self) -> Result<impl Iterator<Item = f64> + '_, OptionsError> {
        let times = self.times()?;
        Ok((0..).map_while(move |i| times.time(i)))
    }

    /// The number of rows these options ask for, without listing their times.
    ///
    /// # Errors
    ///
    /// As [`SimOptions::output_times`], but a grid may have up to 2⁵³ rows.
    pub fn output_count(&self) -> Result<u64, OptionsError> {
        Ok(self.times()?.len())
    }

    /// [`OptionsError::TooManyOutputs`] when `times` has [`MAX_COLLECTED_ROWS`] or more grid
    /// rows.
    pub(crate) fn check_collected(&self, times: &Times<'_>) -> Result<(), OptionsError> {
        match (times, &self.output) {
            (Times::Grid { count, .. }, Output::Every(dt)) if *count >= MAX_COLLECTED_ROWS => {
                Err(OptionsError::TooManyOutputs {
                    output_dt: *dt,
                    t0: self.t0,
                    t_end: self.t_end,
                })
            }
            _ => Ok(()),
        }
    }

    /// The output times, computed on demand.
    pub(crate) fn times(&self) -> Result<Times<'_>, OptionsError> {
        let (t0, t_end) = (self.t0, self.t_end);
        if !t0.is_finite() {
            return Err(OptionsError::InvalidValue {
                name: "t0",
                value: t0,
            });
        }
        if !(t_end.is_finite() && t_end >= t0) {
            return Err(OptionsError::EndBeforeStart { t0, t_end });
        }
        match &self.output {
            Output::Every(dt) => {
                let dt = *dt;
                if !(dt > 0.0 && dt.is_finite()) {
                    return Err(OptionsError::InvalidValue {
                        name: "output_dt",
                        value: dt,
                    });
                }
                let count = ((t_end - t0) / dt + 1e-9).floor();
                if count.is_nan() || count >= MAX_GRID_ROWS {
                    return Err(OptionsError::TooManyOutputs {
                        output_dt: dt,
                        t0,
                        t_end,
                    });
                }
                let count = count as u64;
                let last = (t0 + count as f64 * dt).min(t_end);
                Ok(Times::Grid {
                    t0,
                    dt,
                    t_end,
                    count,
                    end_on_grid: t_end - last <= 1e-9 * dt,
                })
            }
            Output::At(times) => {
                times.check(t0, t_end)?;
                Ok(Times::At(times))
            }
        }
    }
}

/// The output times of [`SimOptions`]: a list, or the grid `t0 + k · dt` computed on demand.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Times<'a> {
    /// `min(t0 + k · dt, t_end)` for `k = 0..=count`, the last replaced by `t_end` when
    /// `end_on_grid`, else followed by `t_end`.
    Grid {
        t0: f64,
        dt: f64,
        t_end: f64,
        count: u64,
        end_on_grid: bool,
    },
    /// Checked, sorted times.
    At(&'a [f64]),
}

impl Times<'_> {
    /// The number of times.
    pub(crate) fn len(&self) -> u64 {
        match self {
            Times::Grid {
                count, end_on_grid, ..
            } => count + if *end_on_grid { 1 } else { 2 },
            Times::At(times) => times.len() as u64,
        }
    }
}

impl OutputTimes for Times<'_> {
    fn time(&self, i: usize) -> Option<f64> {
        match *self {
            Times::Grid {
                t0,
                dt,
                t_end,
                count,
                end_on_grid,
            } => {
                let k = i as u64;
                if k < count || (k == count && !end_on_grid) {
                    Some((t0 + k as f64 * dt).min(t_end))
                } else if k == count || k == count + 1 && !end_on_grid {
                    Some(t_end)
                } else {
                    None
                }
            }
            Times::At(times) => times.get(i).copied(),
        }
    }

    fn check(&self, t0: f64, t_end: f64) -> Result<(), OptionsError> {
        match self {
            // Sorted and within [t0, t_end] by construction.
            Times::Grid { .. } => Ok(()),
            Times::At(times) => times.check(t0, t_end),
        }
    }
}

impl fmt::Debug for SimOptions<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SimOptions")
            .field("method", &self.method)
            .field("t0", &self.t0)
            .field("t_end", &self.t_end)
            .field("output", &self.output)
            .field("controller", &self.controller)
            .field("max_steps", &self.max_steps)
            .field("progress", &self.progress.map(|_| "Fn(f64)"))
            .finish()
    }
}
