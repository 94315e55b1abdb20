//! `armdyn inverse`: the joint torques that produce a motion, planned or recorded.

use std::path::PathBuf;

use armdyn_control::{ControlError, recorded_torques};
use armdyn_draw::{Panel, TimeSeriesPlot};
use armdyn_plan::Trajectory as _;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDynamics, HandKinematics, TorqueTerms};
use armdyn_sim::{Method, Sample, SimOptions, Table};
use clap::{Args, ValueEnum};

use crate::arms::ArmInfo;
use crate::failure::Failure;
use crate::motion::MotionTask;
use crate::output;
use crate::plan::{self, MotionArm, PlanArgs, PlanOutputArgs};
use crate::rows;
use crate::units::{self, Measure};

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
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub chain: crate::spatial::ChainArgs,
    /// A recorded motion: CSV with a strictly increasing `t` column (s) and q1…qn (rad, or m for
    /// prismatic joints), at
    /// least 4 rows; other columns are ignored unless --derivatives recorded.
    #[arg(long, value_name = "FILE")]
    pub motion: Option<PathBuf>,
    /// How q̇ and q̈ of --motion are taken.
    #[arg(long, value_enum, default_value_t = DerivativesArg::Numeric, requires = "motion")]
    pub derivatives: DerivativesArg,
    /// Write the torques term by term (Hollerbach & Flash 1982) instead: per joint j the
    /// torque of its own acceleration Mⱼⱼq̈ⱼ (self_j), the interaction torques of the other
    /// joints' accelerations Σₖ≠ⱼ Mⱼₖq̈ₖ (interaction_accel_j) and of the velocities Cⱼ
    /// (interaction_vel_j), gravity Gⱼ (gravity_j), damping Dⱼ (damping_j) and the actuator
    /// torque τⱼ that balances them, their sum (actuator_j); after t, q, q̇, q̈.
    #[arg(long)]
    pub decompose: bool,
    /// With --decompose: also draw the terms against time, one panel per joint (.png or
    /// .svg).
    #[arg(long, value_name = "FILE", requires = "decompose")]
    pub plot: Option<PathBuf>,
    /// Models with [[muscles]] (the shipped arm26, human_arm): instead of the torques, the muscle
    /// activations that produce them at each row of --motion, by static optimization (as
    /// OpenSim's): least Σ aᵢᵖ + Σ |uⱼ|ᵖ (p = 2, see --exponent) with 0 ≤ a ≤ 1, rigid tendons at each row's lengths
    /// and velocities, and one reserve actuator per joint (torque ρ·uⱼ, see --reserve) for
    /// what the muscles cannot produce. Rows: t, q, q̇, q̈, tau1…taun (the motion's torques),
    /// then a_NAME (activation) and F_NAME (tendon force, N) per muscle, muscle_tau1…n (Σ rF)
    /// and reserve1…n (N·m), cost. The summary names where the reserves were needed.
    #[arg(long, requires = "motion", conflicts_with = "decompose")]
    pub muscles: bool,
    /// With --muscles: the reserve actuators' optimal torque ρ in N·m (default 1: a reserve
    /// torque of 1 N·m costs as much as one fully active muscle; smaller values penalize
    /// the reserves more).
    #[arg(
        long,
        value_name = "TORQUE",
        requires = "muscles",
        allow_hyphen_values = true
    )]
    pub reserve: Option<String>,
    /// With --muscles: the exponent p of the cost Σ aᵢᵖ + Σ |uⱼ|ᵖ (OpenSim's
    /// activation_exponent), a number in (1, 100]; default 2.
    #[arg(
        long,
        value_name = "P",
        requires = "muscles",
        allow_hyphen_values = true
    )]
    pub exponent: Option<String>,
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
            "{file}:{}: t = {} s is not after the previous row's t = {} s",
            line(row),
            units::time(time),
            units::time(previous)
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
pub(crate) fn recorded<A, const N: usize, const D: usize>(
    arm: &A,
    path: &std::path::Path,
    derivatives: DerivativesArg,
    info: &ArmInfo,
) -> Result<Vec<Sample<N, D>>, Failure>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
{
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
    if let Some((bound, unit)) = Measure::Angle.bound() {
        for (i, column) in q.iter().enumerate() {
            if let Some(r) = column.iter().position(|v| v.is_nan() || v.abs() > bound) {
                let line = table.lines().get(r).copied().unwrap_or(0);
                if column[r].is_nan() {
                    let name = format!("q{}", i + 1);
                    let c = table
                        .names()
                        .iter()
                        .position(|n| *n == name)
                        .map_or(0, |c| c + 1);
                    return Err(Failure::input(format!(
                        "{}:{line}, column {c} (`{name}`): the angle is NaN, not a number",
                        table.file(),
                    )));
                }
                return Err(Failure::input(format!(
                    "{}:{line}: q{} = {} is beyond ±{} {unit}, the largest angle accepted",
                    table.file(),
                    i + 1,
                    armdyn_model::human(column[r]),
                    units::bound(bound)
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

impl MotionTask for InverseCommand {
    fn run<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: MotionArm<N, D>,
    {
        self.inverse::<A, N, D>(arm, info)
    }
}

impl InverseCommand {
    /// The inverse dynamics of a plan or a recorded motion on `arm`, planar (`D = 2`) or
    /// spatial (`D = 3`).
    fn inverse<A: MotionArm<N, D>, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        match &self.motion {
            Some(path) => {
                if self.plan.given() || self.out.t_end.is_some() || self.out.dt.is_some() {
                    return Err(Failure::input(
                        "--motion: the torques of a recorded motion are given at its own rows; \
                         plan options, --dt and --t-end apply to planned motions",
                    ));
                }
                let rows = recorded::<A, N, D>(&arm, path, self.derivatives, info)?;
                let what = format!("inverse dynamics of {}", info.name);
                if self.decompose {
                    return decomposed(&arm, &rows, &self, &what);
                }
                rows::write(&rows, self.out.output.as_deref(), &what)?;
                rows::note(&format!(
                    "{what}: {} rows of {}",
                    rows.len(),
                    path.display()
                ));
                Ok(())
            }
            None => {
                let reference = plan::reference::<A, N, D>(&self.plan, arm, info)?;
                if !self.decompose {
                    return plan::write_reference(&arm, &reference, &self.out, info);
                }
                let (t_end, dt) = self.out.parse(reference.duration())?;
                let grid = SimOptions::new(Method::Rk4 { dt }, t_end, dt);
                let count = grid
                    .output_count()
                    .map_err(|e| Failure::input(format!("--t-end/--dt: {e}")))?;
                self.out.limit.check(count, t_end, dt)?;
                let rows = grid
                    .output_time_iter()
                    .map_err(|e| Failure::input(format!("--t-end/--dt: {e}")))?
                    .map(|t| plan::reference_row(&arm, &reference, t))
                    .collect::<Result<Vec<_>, _>>()?;
                let what = format!("inverse dynamics of the planned {}", info.name);
                decomposed(&arm, &rows, &self, &what)
            }
        }
    }
}

/// The CSV names of the terms of joint `j` (1-based), in the order of [`term_values`].
fn term_names(j: usize) -> [String; 6] {
    [
        format!("self_{j}"),
        format!("interaction_accel_{j}"),
        format!("interaction_vel_{j}"),
        format!("gravity_{j}"),
        format!("damping_{j}"),
        format!("actuator_{j}"),
    ]
}

/// The legend of each term in the plot.
const TERM_LABELS: [&str; 6] = [
    "self: own acceleration",
    "interaction: accelerations of the others",
    "interaction: velocities",
    "gravity",
    "damping",
    "actuator",
];

/// The terms of joint `j` (0-based).
fn term_values<const N: usize>(terms: &TorqueTerms<f64, N>, j: usize) -> [f64; 6] {
    [
        terms.own_acceleration[j],
        terms.interaction_acceleration[j],
        terms.interaction_velocity[j],
        terms.gravity[j],
        terms.damping[j],
        terms.actuator[j],
    ]
}

/// The header of the decomposition CSV: t, q1…qn, qd1…qdn, qdd1…qddn, then the six terms of
/// each joint.
fn decomposition_header(n: usize) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd"] {
        names.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    for j in 1..=n {
        names.extend(term_names(j));
    }
    names
}

/// Writes the decomposition of `rows` (CSV to -o or standard output, atomically; the plot to
/// --plot), refusing a value that is not finite before anything is written.
fn decomposed<A: ArmDynamics<f64, N>, const N: usize, const D: usize>(
    arm: &A,
    rows: &[Sample<N, D>],
    args: &InverseCommand,
    what: &str,
) -> Result<(), Failure> {
    let names = decomposition_header(N);
    let mut text = names.join(",");
    text.push('\n');
    let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); 6 * N];
    let mut values = Vec::with_capacity(names.len());
    for (r, s) in rows.iter().enumerate() {
        let terms = TorqueTerms::of(arm, &s.q, &s.qd, &s.qdd);
        values.clear();
        values.push(s.t);
        values.extend(s.q.iter().chain(&s.qd).chain(&s.qdd));
        for j in 0..N {
            let v = term_values(&terms, j);
            for (column, value) in columns[6 * j..].iter_mut().zip(v) {
                column.push(value);
            }
            values.extend(v);
        }
        if let Some(c) = values.iter().position(|v| !v.is_finite()) {
            return Err(Failure::failed(format!(
                "{what}: row {} (t = {} s): {} = {} is not finite; nothing was written",
                r + 1,
                units::time(s.t),
                names[c],
                values[c]
            )));
        }
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            // −0 (a product with a zero velocity) is written as 0.
            text.push_str(&(v + 0.0).to_string());
        }
        text.push('\n');
    }
    if let Some(path) = &args.plot {
        let t: Vec<f64> = rows.iter().map(|s| s.t).collect();
        let mut figure = TimeSeriesPlot::new(format!("{what}: torques by term"), t);
        for j in 0..N {
            let mut panel = Panel::new(format!("joint {} [N·m]", j + 1));
            for (k, label) in TERM_LABELS.iter().enumerate() {
                panel = panel.series(*label, columns[6 * j + k].clone());
            }
            figure = figure.panel(panel);
        }
        output::write_via_path(path, |p| figure.save(p))?;
    }
    output::emit(args.out.output.as_deref(), &text)?;
    let plot = args
        .plot
        .as_ref()
        .map_or_else(String::new, |p| format!(", plot {}", p.display()));
    rows::note(&format!(
        "{what}, term by term: {} rows to {}{plot}",
        rows.len(),
        rows::destination(args.out.output.as_deref())
    ));
    Ok(())
}

/// Runs `armdyn inverse`.
pub fn run(args: InverseCommand) -> Result<(), Failure> {
    output::check("-o", args.out.output.as_deref(), &[])?;
    if args.muscles {
        return crate::muscles::inverse(args);
    }
    if let Some(plot) = &args.plot {
        output::check_file("--plot", plot, &["png", "svg"])?;
    }
    output::distinct(
        &[
            ("-o", args.out.output.as_deref()),
            ("--plot", args.plot.as_deref()),
        ],
        &[
            ("the model", output::model_file(&args.model)),
            ("--motion", args.motion.as_deref()),
        ],
    )?;
    let output = args.out.output.clone();
    let (model, chain) = (args.model.clone(), args.chain.clone());
    plan::on_any_arm(&model, &chain, output.as_deref(), "inverse", args)
}
