//! Batch runs: many independent simulations (parameter studies over anthropometric variants,
//! initial postures, inputs) run in parallel on a rayon thread pool.
//!
//! Run `i` of `0..count` is described by `runs(i)` (a [`BatchRun`]: the arm with its
//! parameters, the input, `q(t0)`, `q̇(t0)` and the [`SimOptions`]) and streams its rows into
//! its own sink ([`BatchSinks::open`]), closed when the run ends ([`BatchSinks::close`]).
//! Each run is [`simulate_into`] on one thread, so its rows are bit for bit those of a single
//! run with the same inputs, whatever the number of threads, and the reports come back in run
//! order. A run that cannot start (bad parameters, invalid options), blows up, is refused by
//! its sink or panics is reported with its reason ([`RunStatus`]); it never stops the others.
//!
//! The batch itself allocates the report vector once; a run allocates only what its sink and
//! its description allocate (and the failure record of a blow-up), so memory per run does not
//! grow with the number of runs.

use core::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};

use armdyn_model::FieldError;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDynamics, HandKinematics, ParamsError, TorqueInput};
use rayon::prelude::*;
use thiserror::Error;

use crate::energy::EnergyBalance;
use crate::ode::Stats;
use crate::options::{OptionsError, SimOptions};
use crate::simulate::{FailureReason, Sample, SampleSink, SimError, StreamError, simulate_into};

/// One run of a batch.
#[derive(Clone, Debug)]
pub struct BatchRun<A, I, const N: usize> {
    /// The arm, with this run's parameters.
    pub arm: A,
    /// The torque input.
    pub input: I,
    /// `q(t0)`.
    pub q0: SVector<f64, N>,
    /// `q̇(t0)`.
    pub qd0: SVector<f64, N>,
    /// The interval, method and output times (a progress callback here is called as in a
    /// single run; batches report progress per run through [`BatchOptions::progress`]).
    pub options: SimOptions<'static>,
}

/// Where the runs of a batch put their rows: one sink per run, opened before the run and
/// closed after it (from the thread that ran it). `D` is the hand's dimension: 2 for planar
/// arms, 3 for spatial chains.
pub trait BatchSinks<const N: usize, const D: usize = 2>: Sync {
    /// The sink of one run.
    type Sink: SampleSink<N, D>;
    /// What a closed sink leaves (a file's path, the collected rows, nothing).
    type Output: Send;
    /// Why a sink could not be opened, took no more rows or could not be closed.
    type Error: From<<Self::Sink as SampleSink<N, D>>::Error> + Send;
    /// The sink of run `run`.
    ///
    /// # Errors
    ///
    /// Any `Self::Error`: the run is not simulated and is reported as [`RunStatus::Sink`].
    fn open(&self, run: usize) -> Result<Self::Sink, Self::Error>;
    /// Ends run `run`'s sink; `completed` says whether the run simulated to its end (a failed
    /// run's sink holds the rows before the failure).
    ///
    /// # Errors
    ///
    /// Any `Self::Error`: reported as [`RunStatus::Sink`] if the run had completed.
    fn close(
        &self,
        run: usize,
        sink: Self::Sink,
        completed: bool,
    ) -> Result<Self::Output, Self::Error>;
}

/// Collects every run's rows in memory (`Vec<Sample<N, D>>` per run).
#[derive(Clone, Copy, Debug, Default)]
pub struct Collect;

impl<const N: usize, const D: usize> BatchSinks<N, D> for Collect {
    type Sink = Vec<Sample<N, D>>;
    type Output = Vec<Sample<N, D>>;
    type Error = core::convert::Infallible;
    fn open(&self, _: usize) -> Result<Vec<Sample<N, D>>, Self::Error> {
        Ok(Vec::new())
    }
    fn close(
        &self,
        _: usize,
        sink: Vec<Sample<N, D>>,
        _: bool,
    ) -> Result<Vec<Sample<N, D>>, Self::Error> {
        Ok(sink)
    }
}

/// Keeps no rows: only each run's [`RunSummary`] (first and last rows, energy drift).
#[derive(Clone, Copy, Debug, Default)]
pub struct SummaryOnly;

/// The sink of [`SummaryOnly`]: takes every row and keeps none.
#[derive(Clone, Copy, Debug, Default)]
pub struct Discard;

impl<const N: usize, const D: usize> SampleSink<N, D> for Discard {
    type Error = core::convert::Infallible;
    fn push(&mut self, _: &Sample<N, D>) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl<const N: usize, const D: usize> BatchSinks<N, D> for SummaryOnly {
    type Sink = Discard;
    type Output = ();
    type Error = core::convert::Infallible;
    fn open(&self, _: usize) -> Result<Discard, Self::Error> {
        Ok(Discard)
    }
    fn close(&self, _: usize, _: Discard, _: bool) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus<const N: usize, E> {
    /// Simulated to `t_end`; every row went to the sink, which was closed.
    Completed,
    /// The run's description could not be made (`runs(i)` failed: bad parameters, say); nothing
    /// was simulated.
    Rejected(Rejection),
    /// Invalid options or initial state; nothing was simulated.
    Options(OptionsError),
    /// The simulation stopped at `t` with state `(q, q̇)`: forward dynamics failed, the
    /// state became non-finite, the step size underflowed or the step limit was reached. The
    /// rows before went to the sink.
    Failed {
        /// The time of the failure.
        t: f64,
        /// The joint angles there.
        q: SVector<f64, N>,
        /// The joint rates there.
        qd: SVector<f64, N>,
        /// Why.
        reason: FailureReason,
    },
    /// The sink could not be opened, refused a row (at time `t`), or could not be closed.
    Sink {
        /// The time of the refused row (`None` when opening or closing failed).
        t: Option<f64>,
        /// The sink's error.
        error: E,
    },
    /// The run panicked (a bug in the arm, input or sink); the message, if it had one.
    Panicked(String),
}

/// Why a run's description could not be made ([`RunStatus::Rejected`]).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum Rejection {
    /// The run's parameter values make an invalid model: every problem found, each naming its
    /// field (as [`Model::validate`](armdyn_model::Model::validate) or
    /// [`SpatialModel::validate`](armdyn_model::SpatialModel::validate) give them).
    #[error("{}", join_problems(.0))]
    InvalidModel(Vec<FieldError>),
    /// The arm does not take the run's parameters by name (built from a model of another
    /// structure).
    #[error("the arm does not take the parameters of model `{model}`: {mismatch}")]
    Parameters {
        /// The model's name.
        model: String,
        /// The parameter that does not fit.
        mismatch: ParamsError,
    },
}

fn join_problems(problems: &[FieldError]) -> String {
    let list: Vec<&str> = problems.iter().map(|p| p.message.as_str()).collect();
    list.join("; ")
}

impl<const N: usize, E> RunStatus<N, E> {
    /// Whether the run simulated to its end.
    pub fn is_completed(&self) -> bool {
        matches!(self, RunStatus::Completed)
    }
}

impl<const N: usize, E: fmt::Display> fmt::Display for RunStatus<N, E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunStatus::Completed => write!(f, "completed"),
            RunStatus::Rejected(why) => write!(f, "not run: {why}"),
            RunStatus::Options(e) => write!(f, "not run: invalid simulation options: {e}"),
            RunStatus::Failed { t, q, qd, reason } => write!(
                f,
                "stopped at t = {} s with q = {:?}, q̇ = {:?}: {reason}",
                armdyn_model::seconds(*t, armdyn_model::TIME_DIGITS),
                q.as_slice(),
                qd.as_slice()
            ),
            RunStatus::Sink { t: Some(t), error } => {
                let t = armdyn_model::seconds(*t, armdyn_model::TIME_DIGITS);
                write!(f, "output stopped at t = {t} s: {error}")
            }
            RunStatus::Sink { t: None, error } => write!(f, "output failed: {error}"),
            RunStatus::Panicked(message) => write!(f, "panicked: {message}"),
        }
    }
}

/// What a run's rows came to, kept as they were produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunSummary<const N: usize, const D: usize = 2> {
    /// Rows given to the sink.
    pub rows: u64,
    /// The first row (the initial state).
    pub first: Option<Sample<N, D>>,
    /// The last row (the final state of a completed run).
    pub last: Option<Sample<N, D>>,
    /// The energy balance of the rows: `max |E(t) − E(0)|` ([`EnergyBalance::drift`], NaN if
    /// an energy was NaN, as [`Trajectory::energy_drift`](crate::Trajectory::energy_drift))
    /// and the energy that moves.
    pub energy: EnergyBalance,
    /// The integrator's work (zero when the run did not start or its sink refused a row).
    pub stats: Stats,
    /// Forward-dynamics evaluations made for the rows.
    pub output_evaluations: u64,
}

impl<const N: usize, const D: usize> RunSummary<N, D> {
    fn add(&mut self, s: &Sample<N, D>) {
        self.rows += 1;
        self.first.get_or_insert(*s);
        self.energy.add(s);
        self.last = Some(*s);
    }
}

/// One run's report.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport<const N: usize, O, E, const D: usize = 2> {
    /// The run's index, `0..count`.
    pub run: usize,
    /// How it ended.
    pub status: RunStatus<N, E>,
    /// Its rows' summary.
    pub summary: RunSummary<N, D>,
    /// What its closed sink left (`None` when the sink was not opened or not closed).
    pub output: Option<O>,
}

/// The reports of a batch into the sinks `K`, one per run in run order.
pub type BatchReports<const N: usize, K, const D: usize = 2> =
    Vec<RunReport<N, <K as BatchSinks<N, D>>::Output, <K as BatchSinks<N, D>>::Error, D>>;

/// Options of [`simulate_batch`].
#[derive(Clone, Copy, Default)]
pub struct BatchOptions<'a> {
    /// The number of threads; `None` runs on the current rayon pool (the global one: one
    /// thread per core, or `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// Called with the number of runs finished so far after each run ends (from the thread
    /// that ran it; calls may arrive out of order between threads).
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

impl fmt::Debug for BatchOptions<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BatchOptions")
            .field("threads", &self.threads)
            .field("progress", &self.progress.map(|_| "Fn(usize)"))
            .finish()
    }
}

/// Why a batch could not run at all (its runs' failures are in their reports).
#[derive(Debug, Error)]
pub enum BatchError {
    /// `threads` was 0.
    #[error("the number of threads must be at least 1")]
    NoThreads,
    /// The fixed step of a lane batch is not positive and finite.
    #[error("the step dt must be positive and finite, got {0} s")]
    InvalidStep(f64),
    /// The thread pool could not be created.
    #[error("cannot start {threads} threads: {message}")]
    ThreadPool {
        /// The threads asked for.
        threads: usize,
        /// Why.
        message: String,
    },
}

/// Sink wrapper that keeps the run's summary.
struct Tracked<S, const N: usize, const D: usize> {
    sink: S,
    summary: RunSummary<N, D>,
}

impl<S: SampleSink<N, D>, const N: usize, const D: usize> SampleSink<N, D> for Tracked<S, N, D> {
    type Error = S::Error;
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), S::Error> {
        self.sink.push(sample)?;
        self.summary.add(sample);
        Ok(())
    }
}

/// Runs `count` simulations in parallel: run `i` is `runs(i)`, streaming its rows into
/// `sinks.open(i)`. Returns one report per run, in run order.
///
/// Each run is [`simulate_into`] on one thread: its rows (and so its report) do not depend on
/// the number of threads or on the other runs. A run whose description fails, whose options
/// are invalid, that blows up, whose sink fails, or that panics is reported and the others
/// go on.
///
/// # Errors
///
/// [`BatchError`] when `options.threads` is 0 or the thread pool cannot be started; nothing
/// is run then.
pub fn simulate_batch<A, I, F, K, const N: usize, const D: usize>(
    count: usize,
    runs: F,
    sinks: &K,
    options: &BatchOptions<'_>,
) -> Result<BatchReports<N, K, D>, BatchError>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    F: Fn(usize) -> Result<BatchRun<A, I, N>, Rejection> + Sync,
    K: BatchSinks<N, D>,
    K::Error: Send,
{
    let done = AtomicUsize::new(0);
    let one = |i: usize| {
        let report = match catch_unwind(AssertUnwindSafe(|| run_one(i, &runs, sinks))) {
            Ok(report) => report,
            Err(panic) => RunReport {
                run: i,
                status: RunStatus::Panicked(panic_message(panic.as_ref())),
                summary: RunSummary::default(),
                output: None,
            },
        };
        let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(progress) = options.progress {
            progress(finished);
        }
        report
    };
    let all = || {
        let mut reports = Vec::with_capacity(count);
        (0..count)
            .into_par_iter()
            .map(one)
            .collect_into_vec(&mut reports);
        reports
    };
    on_threads(options.threads, all)
}

/// Runs `work` on a pool of `threads` threads, or on the current rayon pool for `None`.
pub(crate) fn on_threads<R: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> R + Send,
) -> Result<R, BatchError> {
    match threads {
        None => Ok(work()),
        Some(0) => Err(BatchError::NoThreads),
        Some(threads) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| BatchError::ThreadPool {
                    threads,
                    message: e.to_string(),
                })?;
            Ok(pool.install(work))
        }
    }
}

fn run_one<A, I, F, K, const N: usize, const D: usize>(
    i: usize,
    runs: &F,
    sinks: &K,
) -> RunReport<N, K::Output, K::Error, D>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    F: Fn(usize) -> Result<BatchRun<A, I, N>, Rejection>,
    K: BatchSinks<N, D>,
{
    let report = |status, summary, output| RunReport {
        run: i,
        status,
        summary,
        output,
    };
    let spec = match runs(i) {
        Ok(spec) => spec,
        Err(why) => return report(RunStatus::Rejected(why), RunSummary::default(), None),
    };
    let sink = match sinks.open(i) {
        Ok(sink) => sink,
        Err(error) => {
            let status = RunStatus::Sink { t: None, error };
            return report(status, RunSummary::default(), None);
        }
    };
    let mut tracked = Tracked {
        sink,
        summary: RunSummary::default(),
    };
    let result = simulate_into(
        &spec.arm,
        &spec.input,
        &spec.q0,
        &spec.qd0,
        &spec.options,
        &mut tracked,
    );
    let Tracked { sink, mut summary } = tracked;
    let status = match result {
        Ok(run) => {
            summary.stats = run.stats;
            summary.output_evaluations = run.output_evaluations;
            RunStatus::Completed
        }
        Err(StreamError::Sim(SimError::Options(e))) => RunStatus::Options(e),
        Err(StreamError::Sim(SimError::Failed(failure))) => {
            summary.stats = failure.partial.stats;
            summary.output_evaluations = failure.partial.output_evaluations;
            RunStatus::Failed {
                t: failure.t,
                q: failure.q,
                qd: failure.qd,
                reason: failure.reason,
            }
        }
        Err(StreamError::Sink { t, error, .. }) => RunStatus::Sink {
            t: Some(t),
            error: error.into(),
        },
    };
    match sinks.close(i, sink, status.is_completed()) {
        Ok(output) => report(status, summary, Some(output)),
        Err(error) if status.is_completed() => {
            report(RunStatus::Sink { t: None, error }, summary, None)
        }
        // The run's own failure is the better explanation.
        Err(_) => report(status, summary, None),
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}
