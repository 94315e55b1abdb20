//! `armdyn inverse`: the joint torques that produce a motion, planned or recorded.

use std::path::PathBuf;

use armdyn_control::{ControlError, recorded_torques};
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::SVector;
use armdyn_sim::{Sample, Table};
use clap::{Args, ValueEnum};

use crate::arms::{self, ArmInfo, Task};
use crate::failure::Failure;
use crate::output;
use crate::plan::{self, PlanArgs, PlanOutputArgs};
use crate::rows;
use crate::shipped;
use crate::units::{self, Quantity};

/// Where q̇ and q̈ of a recorded motion come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DerivativesArg {
    /// Second-order finite differences of the recorded angles.
    Numeric,
    /// The file's own qd1…qdn and qdd1…qddn columns (as `armdyn simulate` writes them).
    Recorded,
}

/// Options of `armdyn inverse`.
#[derive(Args, Debug, Clone)]
pub struct InverseCommand {
    /// A model file (.toml) or the name of a shipped model (see `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    /// A recorded motion: CSV with a strictly increasing `t` column (s) and q1…qn (rad), at
    /// least 4 rows; other columns are ignored unless --derivatives recorded.
    #[arg(long, value_name = "FILE")]
    pub motion: Option<PathBuf>,
    /// How q̇ and q̈ of --motion are taken.
    #[arg(long, value_enum, default_value_t = DerivativesArg::Numeric, requires = "motion")]
    pub derivatives: DerivativesArg,
    #[command(flatten)]
    pub plan: PlanArgs,
    #[command(flatten)]
    pub out: PlanOutputArgs,
}

fn file_error(table: &Table, e: ControlError) -> Failure {
    let line = |row: usize| table.lines().get(row).copied().unwrap_or(0);
    let file = table.file();
    Failure::input(match e {
        ControlError::NonFinite { row, column, value } => {
            format!("{file}:{}: {column} = {value} is not finite", line(row))
        }
        ControlError::NonIncreasingTime {
            row,
            time,
            previous,
        } => format!(
            "{file}:{}: t = {time} s is not after the previous row's t = {previous} s",
            line(row)
        ),
        ControlError::TooFewSamples { got, need } => {
            format!("{file}: {got} rows are too few: the second-order q̇ and q̈ need at least {need}")
        }
        other => format!("{file}: {other}"),
    })
}

fn columns<'a, const N: usize>(table: &'a Table, prefix: &str) -> Result<Vec<&'a [f64]>, Failure> {
    (1..=N)
        .map(|i| {
            table.require(&format!("{prefix}{i}")).map_err(|e| {
                Failure::input(format!(
                    "--motion: {e} (--derivatives recorded needs qd1…qd{N} and qdd1…qdd{N})"
                ))
            })
        })
        .collect()
}

/// The rows of a recorded motion with its torques.
fn recorded<A: ArmDynamics<f64, N>, const N: usize>(
    arm: &A,
    path: &std::path::Path,
    derivatives: DerivativesArg,
    info: &ArmInfo,
) -> Result<Vec<Sample<N>>, Failure> {
    let table = Table::read_path(path).map_err(|e| Failure::input(format!("--motion: {e}")))?;
    table
        .require("q1")
        .map_err(|e| Failure::input(format!("--motion: {e}")))?;
    table.expect_joints(N).map_err(|e| {
        Failure::input(format!(
            "--motion: {e} (model `{}` has {N} joints)",
            info.name
        ))
    })?;
    let t = table.t();
    let q = columns::<N>(&table, "q")?;
    if let Some((bound, unit)) = Quantity::Angle.bound() {
        for (i, column) in q.iter().enumerate() {
            if let Some(r) = column.iter().position(|v| v.is_nan() || v.abs() > bound) {
                let line = table.lines().get(r).copied().unwrap_or(0);
                return Err(Failure::input(format!(
                    "{}:{line}: q{} = {} is beyond ±{} {unit}, the largest angle accepted",
                    table.file(),
                    i + 1,
                    units::sig(column[r]),
                    units::sig(bound)
                )));
            }
        }
    }
    let at = |cols: &[&[f64]], r: usize| SVector::<f64, N>::from_fn(|i, _| cols[i][r]);
    match derivatives {
        DerivativesArg::Numeric => {
            let samples: Vec<(f64, SVector<f64, N>)> =
                (0..t.len()).map(|r| (t[r], at(&q, r))).collect();
            let motion = recorded_torques(arm, &samples).map_err(|e| file_error(&table, e))?;
            Ok(motion
                .into_iter()
                .map(|m| Sample::of(arm, m.t, m.q, m.qd, m.qdd, m.tau))
                .collect())
        }
        DerivativesArg::Recorded => {
            let qd = columns::<N>(&table, "qd")?;
            let qdd = columns::<N>(&table, "qdd")?;
            Ok((0..t.len())
                .map(|r| {
                    let (angles, rates, accelerations) = (at(&q, r), at(&qd, r), at(&qdd, r));
                    let tau = arm.inverse_dynamics(&angles, &rates, &accelerations);
                    Sample::of(arm, t[r], angles, rates, accelerations, tau)
                })
                .collect())
        }
    }
}

impl Task for InverseCommand {
    type Output = ();

    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: ArmDynamics<f64, N> + Copy + 'static,
    {
        match &self.motion {
            Some(path) => {
                if self.plan.given() || self.out.t_end.is_some() || self.out.dt.is_some() {
                    return Err(Failure::input(
                        "--motion: the torques of a recorded motion are given at its own rows; \
                         plan options, --dt and --t-end apply to planned motions",
                    ));
                }
                let rows = recorded::<A, N>(&arm, path, self.derivatives, info)?;
                let what = format!("inverse dynamics of {}", info.name);
                rows::write(&rows, self.out.output.as_deref(), &what)?;
                rows::note(&format!(
                    "{what}: {} rows of {}",
                    rows.len(),
                    path.display()
                ));
                Ok(())
            }
            None => {
                let reference = plan::reference::<A, N>(&self.plan, arm, info)?;
                plan::write_reference(&arm, &reference, &self.out, info)
            }
        }
    }
}

/// Runs `armdyn inverse`.
pub fn run(args: InverseCommand) -> Result<(), Failure> {
    output::check("-o", args.out.output.as_deref(), &[])?;
    let model = shipped::load(&args.model)?;
    let origin = arms::origin(&args.model);
    let output = args.out.output.clone();
    let before = crate::sidecar::stamp(output.as_deref());
    let result = arms::with_arm(&model, &origin, args);
    crate::sidecar::record(output.as_deref(), &model, "inverse", before, result)
}
