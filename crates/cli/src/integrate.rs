//! Integration options shared by `simulate` and `track`, the progress bar and the summary line.

use std::cell::OnceCell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDerivatives, ArmDynamics, HandKinematics, TorqueInput};
use armdyn_sim::{
    Method, Run, SampleSink, SimError, SimOptions, StreamError, simulate_into,
    simulate_into_with_derivatives,
};
use clap::{Args, ValueEnum};
use indicatif::ProgressBar;

use crate::failure::Failure;
use crate::rows::{self, RowError, RowLimit, RowStats, RowWriter};
use crate::units::{self, Measure};

/// The integration methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Adaptive Dormand–Prince 5(4) with error control (the pair of MATLAB's ode45 and
    /// SciPy's RK45); --rtol, --atol.
    Dopri5,
    /// Adaptive Dormand–Prince of order 8 (Hairer's DOP853, error estimators of orders 5 and
    /// 3, 7th-order dense output), for tight tolerances (the place of MATLAB's ode113);
    /// --rtol, --atol.
    Dop853,
    /// Classical fixed-step Runge–Kutta of order 4; --step.
    Rk4,
    /// Implicit Radau IIA of order 5 (Hairer's RADAU5, like MATLAB's ode15s row for stiff
    /// problems: high-gain PD, heavy damping) with error control; --rtol, --atol. Its Jacobian
    /// is analytic (generated derivatives, up to 6 links, and a joint PD's gains), else by
    /// finite differences; the summary says which.
    Radau5,
    /// dopri5 with Hairer's stiffness detection (h·|λ| > 3.25 on 15 steps), switching to
    /// radau5 where the run turns stiff; the summary says which ran and when.
    Auto,
}

impl MethodArg {
    fn name(self) -> &'static str {
        match self {
            MethodArg::Dopri5 => "dopri5",
            MethodArg::Dop853 => "dop853",
            MethodArg::Rk4 => "rk4",
            MethodArg::Radau5 => "radau5",
            MethodArg::Auto => "auto",
        }
    }
}

/// `--method`, `--rtol`, `--atol`, `--step`.
#[derive(Args, Debug, Clone)]
pub struct IntegratorArgs {
    /// The integrator.
    #[arg(long, value_enum, default_value_t = MethodArg::Dopri5)]
    pub method: MethodArg,
    /// Relative tolerance of dopri5, dop853, radau5 and auto (default 1e-9).
    #[arg(long, value_name = "TOL", allow_hyphen_values = true)]
    pub rtol: Option<String>,
    /// Absolute tolerance of dopri5, dop853, radau5 and auto (default 1e-9; rad for q, rad/s
    /// for q̇, and m, m/s for prismatic joints).
    #[arg(long, value_name = "TOL", allow_hyphen_values = true)]
    pub atol: Option<String>,
    /// The step of rk4 in s (default 1e-3); with dopri5, dop853, radau5 and auto, the largest step
    /// it may take (default: no limit).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub step: Option<String>,
}

/// The warning for an `rtol` (given as `option`) below what double precision can meet, which
/// the integrators raise to [`MIN_RTOL`](armdyn_sim::ode::MIN_RTOL); `None` when `method`'s
/// tolerance is attainable (or it has none).
pub fn rtol_floor_warning(method: &Method, option: &str) -> Option<String> {
    let (asked, used) = (method.rtol()?, method.effective().rtol()?);
    (used != asked).then(|| {
        format!(
            "{option} {asked:e} is below what double precision can meet; the run uses rtol \
             {used:e} (100 ε, the smallest the integrators work to)"
        )
    })
}

/// The warning for an `atol` (given as `option`) below what double precision can meet —
/// zero included — which the integrators raise to [`MIN_ATOL`](armdyn_sim::ode::MIN_ATOL);
/// `None` when `method`'s absolute tolerance is attainable (or it has none).
pub fn atol_floor_warning(method: &Method, option: &str) -> Option<String> {
    let (asked, used) = (method.atol()?, method.effective().atol()?);
    (used != asked).then(|| {
        format!(
            "{option} {asked:e} is below what double precision can meet near a zero of the \
             state; the run uses atol {used:e} (ε in the state's units, the smallest the \
             integrators work to)"
        )
    })
}

impl IntegratorArgs {
    /// The method these options describe, as it runs: an `rtol` or `atol` below what double
    /// precision can meet is raised to [`MIN_RTOL`](armdyn_sim::ode::MIN_RTOL) or
    /// [`MIN_ATOL`](armdyn_sim::ode::MIN_ATOL), with a warning.
    pub fn method(&self) -> Result<Method, Failure> {
        let method = self.requested()?;
        if let Some(warning) = rtol_floor_warning(&method, "--rtol") {
            rows::warning(&warning);
        }
        if let Some(warning) = atol_floor_warning(&method, "--atol") {
            rows::warning(&warning);
        }
        Ok(method.effective())
    }

    /// The method these options describe, with the tolerances as given.
    pub fn requested(&self) -> Result<Method, Failure> {
        let input = |e: units::ArgError| Failure::input(e.to_string());
        match self.method {
            MethodArg::Rk4 => {
                for (name, given) in [("--rtol", &self.rtol), ("--atol", &self.atol)] {
                    if given.is_some() {
                        return Err(Failure::input(format!(
                            "{name} applies to --method dopri5, dop853, radau5 and auto; rk4 \
                             takes a fixed step (--step)"
                        )));
                    }
                }
                let dt = match &self.step {
                    Some(s) => units::positive("--step", s, Measure::Time).map_err(input)?,
                    None => 1e-3,
                };
                Ok(Method::Rk4 { dt })
            }
            MethodArg::Dopri5 | MethodArg::Dop853 | MethodArg::Radau5 | MethodArg::Auto => {
                let tol = |name: &str, v: &Option<String>| -> Result<f64, Failure> {
                    match v {
                        Some(s) => units::positive(name, s, Measure::Number).map_err(input),
                        None => Ok(1e-9),
                    }
                };
                let rtol = tol("--rtol", &self.rtol)?;
                let atol = match &self.atol {
                    Some(s) => {
                        let v = units::scalar("--atol", s, Measure::Number).map_err(input)?;
                        if v < 0.0 {
                            return Err(Failure::input(format!("--atol: must be ≥ 0, got `{s}`")));
                        }
                        v
                    }
                    None => 1e-9,
                };
                let max_step = match &self.step {
                    Some(s) => units::positive("--step", s, Measure::Time).map_err(input)?,
                    None => f64::INFINITY,
                };
                if matches!(self.method, MethodArg::Radau5 | MethodArg::Auto) && rtol >= 1.0 {
                    return Err(Failure::input(format!(
                        "--rtol: must be below 1 for --method {}, got {rtol}",
                        self.method.name()
                    )));
                }
                Ok(match self.method {
                    MethodArg::Radau5 => Method::Radau5 {
                        rtol,
                        atol,
                        max_step,
                        initial_step: None,
                    },
                    MethodArg::Auto => Method::Auto {
                        rtol,
                        atol,
                        max_step,
                    },
                    MethodArg::Dop853 => Method::Dop853 {
                        rtol,
                        atol,
                        max_step,
                        initial_step: None,
                    },
                    _ => Method::Dopri5 {
                        rtol,
                        atol,
                        max_step,
                        initial_step: None,
                    },
                })
            }
        }
    }
}

/// `, largest step … s` when there is one.
fn limit(max_step: f64) -> String {
    if max_step.is_finite() {
        format!(", largest step {} s", units::time(max_step))
    } else {
        String::new()
    }
}

/// The method with its settings, for the summary line.
pub fn describe(method: &Method) -> String {
    match method {
        Method::Rk4 { dt } => format!("{} (step {} s)", MethodArg::Rk4.name(), units::time(*dt)),
        Method::Dopri5 {
            rtol,
            atol,
            max_step,
            ..
        } => {
            let limit = if max_step.is_finite() {
                format!(", largest step {} s", units::time(*max_step))
            } else {
                String::new()
            };
            format!(
                "{} (rtol {rtol:e}, atol {atol:e}{limit})",
                MethodArg::Dopri5.name()
            )
        }
        Method::Dopri5Fixed { dt } => {
            format!("fixed-step Dormand–Prince (step {} s)", units::time(*dt))
        }
        Method::Radau5 {
            rtol,
            atol,
            max_step,
            ..
        } => format!("radau5 (rtol {rtol:e}, atol {atol:e}{})", limit(*max_step)),
        Method::Auto {
            rtol,
            atol,
            max_step,
        } => format!("auto (rtol {rtol:e}, atol {atol:e}{})", limit(*max_step)),
        Method::Dop853 {
            rtol,
            atol,
            max_step,
            ..
        } => format!("dop853 (rtol {rtol:e}, atol {atol:e}{})", limit(*max_step)),
    }
}

/// How long a run must take before the progress bar appears.
const QUIET_FOR: Duration = Duration::from_millis(400);

/// The number of rows of a run over `[0, t_end]` every `output_dt`, checked against
/// `--max-rows` before any work.
pub fn check_rows(
    limit: &RowLimit,
    method: Method,
    t_end: f64,
    output_dt: f64,
) -> Result<(), Failure> {
    let rows = SimOptions::new(method, t_end, output_dt)
        .output_count()
        .map_err(|e| Failure::input(format!("--t-end/--dt: {e}")))?;
    limit.check(rows, t_end, output_dt)
}

/// How a command's arm is simulated: [`Numeric`] for any arm (the implicit method's Jacobian
/// by finite differences), [`Analytic`] for arms with the generated derivatives.
pub trait Integrate<A, const N: usize, const D: usize> {
    /// `simulate_into` or `simulate_into_with_derivatives`.
    fn simulate_into<I, S>(
        arm: &A,
        input: &I,
        q0: &SVector<f64, N>,
        qd0: &SVector<f64, N>,
        options: &SimOptions<'_>,
        sink: S,
    ) -> Result<Run, StreamError<N, S::Error, D>>
    where
        I: TorqueInput<f64, N>,
        S: SampleSink<N, D>;
}

/// Any arm: [`simulate_into`].
pub struct Numeric;

impl<A, const N: usize, const D: usize> Integrate<A, N, D> for Numeric
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
{
    fn simulate_into<I, S>(
        arm: &A,
        input: &I,
        q0: &SVector<f64, N>,
        qd0: &SVector<f64, N>,
        options: &SimOptions<'_>,
        sink: S,
    ) -> Result<Run, StreamError<N, S::Error, D>>
    where
        I: TorqueInput<f64, N>,
        S: SampleSink<N, D>,
    {
        simulate_into(arm, input, q0, qd0, options, sink)
    }
}

/// An arm with the generated derivatives: [`simulate_into_with_derivatives`].
pub struct Analytic;

impl<A, const N: usize, const D: usize> Integrate<A, N, D> for Analytic
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
{
    fn simulate_into<I, S>(
        arm: &A,
        input: &I,
        q0: &SVector<f64, N>,
        qd0: &SVector<f64, N>,
        options: &SimOptions<'_>,
        sink: S,
    ) -> Result<Run, StreamError<N, S::Error, D>>
    where
        I: TorqueInput<f64, N>,
        S: SampleSink<N, D>,
    {
        simulate_into_with_derivatives(arm, input, q0, qd0, options, sink)
    }
}

/// Simulates with a progress bar on standard error when it is a terminal and the run takes
/// longer than a moment; quiet otherwise. Each row goes to `sink` as it is computed.
#[allow(clippy::too_many_arguments)]
pub fn run<J: Integrate<A, N, D>, A, I, S, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    method: Method,
    t_end: f64,
    output_dt: f64,
    sink: S,
) -> Result<Run, StreamError<N, S::Error, D>>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    S: SampleSink<N, D>,
{
    let start = Instant::now();
    let terminal = std::io::stderr().is_terminal();
    let bar: OnceCell<ProgressBar> = OnceCell::new();
    let progress = |fraction: f64| {
        if !terminal || (bar.get().is_none() && start.elapsed() < QUIET_FOR) {
            return;
        }
        let bar = bar.get_or_init(|| {
            let bar = ProgressBar::new(1000);
            if let Some(style) = crate::units::progress_style(
                "simulating {bar:40} {percent:>3}% of the time span, {elapsed} (eta {eta})",
            ) {
                bar.set_style(style);
            }
            bar
        });
        bar.set_position((fraction * 1000.0).round() as u64);
    };
    let options = SimOptions::new(method, t_end, output_dt).with_progress(&progress);
    let result = J::simulate_into(arm, input, q0, qd0, &options, sink);
    if let Some(bar) = bar.get() {
        bar.finish_and_clear();
    }
    result
}

/// The one-line summary of a finished simulation: work done and energy behaviour.
/// `conservative`: no torque and no damping act, so the energy should stay constant.
pub fn summary<const N: usize, const D: usize>(
    what: &str,
    run: &Run,
    rows: &RowStats<N, D>,
    method: &Method,
    conservative: bool,
) -> String {
    let s = &run.stats;
    let (Some(first), Some(last)) = (rows.first, rows.last) else {
        return format!("{what}: no rows");
    };
    let rejected = if s.rejected > 0 {
        format!(" ({} rejected)", s.rejected)
    } else {
        String::new()
    };
    let e0 = first.total;
    let energy = if conservative {
        let drift = rows.energy.drift();
        let moving = rows.energy.moving();
        let relative = if moving > 0.0 {
            format!(
                " ({} of the {} J that moves)",
                units::sig(drift / moving),
                units::sig(moving)
            )
        } else {
            String::new()
        };
        format!(
            "energy drift max|E(t) − E(0)| = {} J{relative}",
            units::sig(drift)
        )
    } else {
        format!(
            "energy change E(end) − E(0) = {} J (torques or damping act: not conserved)",
            units::sig(last.total - e0)
        )
    };
    let implicit = match (&run.implicit, method) {
        (Some(i), _) => format!(
            ", {} Jacobians, {} factorizations ({})",
            s.jacobian_evaluations,
            s.decompositions,
            i.jacobian.describe()
        ),
        _ => String::new(),
    };
    format!(
        "{what}: {} s with {}: {} steps{rejected}, {} evaluations{implicit}, {} rows; {energy}",
        units::time(last.t),
        describe(method),
        s.accepted,
        s.rhs_evaluations + run.output_evaluations,
        rows.rows
    )
}

/// What `--method auto` chose, for standard error (`None` for the other methods).
pub fn auto_choice(run: &Run, method: &Method) -> Option<String> {
    if !matches!(method, Method::Auto { .. }) {
        return None;
    }
    Some(match &run.implicit {
        Some(i) => format!(
            "auto: stiffness detected at t = {} s (dopri5's h·|λ| estimate above 3.25 on 15 \
             steps); switched from dopri5 to radau5 there",
            units::time(i.from)
        ),
        None => "auto: no stiffness detected; dopri5 throughout".to_string(),
    })
}

/// The warning for a free run whose energy drifted beyond what an accurate integration leaves
/// ([`EnergyBalance::inaccurate`](armdyn_sim::EnergyBalance::inaccurate)), if it did.
pub fn drift_warning<const N: usize, const D: usize>(rows: &RowStats<N, D>) -> Option<String> {
    let drift = rows.energy.inaccurate()?;
    Some(format!(
        "the energy of this free run (no torque, no damping) drifted by {} J, more than {:e} \
         of the energy that moves in it ({} J, the largest kinetic energy or the range of the \
         potential energy): the integration is not accurate; tighten --rtol/--atol (dopri5) \
         or shorten --step",
        units::sig(drift.drift),
        armdyn_sim::energy::DRIFT_TOLERANCE,
        units::sig(drift.moving)
    ))
}

/// Ends a simulation whose rows went to `writer`: on success, flushes them and reports the
/// summary line (and a warning when a free run's energy drifted); on a blow-up or a
/// non-finite value, keeps the rows before and fails naming the time and state, or the row
/// and column.
pub fn finish<const N: usize, const D: usize>(
    what: &str,
    result: Result<Run, StreamError<N, RowError, D>>,
    writer: RowWriter<N, D>,
    method: &Method,
    conservative: bool,
) -> Result<RowStats<N, D>, Failure> {
    match result {
        Ok(run) => {
            let rows = writer.finish()?;
            if let Some(choice) = auto_choice(&run, method) {
                rows::note(&choice);
            }
            rows::note(&summary(what, &run, &rows, method, conservative));
            if conservative && let Some(warning) = drift_warning(&rows) {
                rows::warning(&warning);
            }
            Ok(rows)
        }
        Err(StreamError::Sim(SimError::Options(e))) => Err(Failure::input(e.to_string())),
        Err(StreamError::Sim(SimError::Failed(failure))) => {
            let destination = writer.destination().to_string();
            writer.finish()?;
            Err(Failure::failed(format!(
                "{what}: {failure}\nthe {} rows before the failure were written to {destination}",
                failure.rows
            )))
        }
        Err(StreamError::Sink { error, .. }) => Err(writer.stop(error, what)),
    }
}
