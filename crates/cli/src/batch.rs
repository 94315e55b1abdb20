//! `armdyn simulate MODEL --batch runs.csv`: many runs of one model in parallel, one row of the
//! batch file per run. Planar models run on their generated arm (one arm per row, built from
//! the row's parameters); spatial chains (shipped, model files, DH tables, URDF) on their
//! equations compiled once, each row on a view of the compiled code with its own parameter
//! values ([`CompiledSpatial::arm_with`](armdyn::jit::CompiledSpatial::arm_with)).
//!
//! The batch file is CSV with a header naming its columns, each optional and in any order:
//!
//! | column               | meaning (an empty cell takes the command line's value)          |
//! |----------------------|-----------------------------------------------------------------|
//! | `run`                | the run's name (`[A-Za-z0-9_.-]`, unique; default `run01` …)   |
//! | `g`, `m1`, `l1`, …   | the model's parameters by the names `armdyn derive` gives them  |
//! | `q1` … `qn`          | `q(0)`, radians or with a unit (`90deg`)                        |
//! | `qd1` … `qdn`        | `q̇(0)`, rad/s or with a unit (`90deg/s`)                        |
//! | `tau1` … `taun`      | constant joint torques, N·m                                     |
//! | `t_end`, `dt`        | end time and output interval, s                                 |
//! | `step`, `rtol`, `atol` | the integrator's settings, as `--step`, `--rtol`, `--atol`    |
//!
//! Blank lines and lines starting with `#` are skipped; cells are not quoted. A cell that
//! does not parse, an unknown or repeated column or a row of the wrong length is an input
//! error at `file:line:column` naming the column, and nothing runs. Parameters that make no
//! arm (a negative mass) fail that run only: every run's status and reason are in the
//! summary.
//!
//! A planar model's parameters are those of its symbol table (`g`, `m1`, `l1`, `r1`, `i1`,
//! `b1`, …); a spatial chain's those of its structured derivation (`g`, then per joint `mj`,
//! `cjx` … `cjz`, `Ijxx` … `Ijyz`, `bj`, the ones the model has nonzero: a value that is 0 in
//! the model is folded into the compiled code and cannot be varied).

use std::fs::File;
use std::io::{BufRead, BufReader, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use armdyn::jit::CompiledArm;
use armdyn::jit::select::SpatialArms;
use armdyn_model::{FieldError, Model, SpatialModel};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDynamics, ConstantTorque, HandKinematics};
use armdyn_sim::{
    BatchOptions, BatchRun, BatchSinks, Method, Rejection, RunReport, RunStatus, SimOptions,
    header_in, simulate_batch,
};
use armdyn_spatial::{
    Parameter, ParameterKind as SpatialKind, model_with_values, movable_positions,
};
use armdyn_symbolic::{Kind, ParameterKind, Symbols};
use clap::Args;
use indicatif::ProgressBar;

use crate::arms::{self, ArmInfo, SpatialTask, Task};
use crate::failure::Failure;
use crate::integrate::{self, IntegratorArgs};
use crate::output;
use crate::rows::{self, RowError, RowStats, RowWriter};
use crate::simulate::{SimulateArgs, joint_vector};
use crate::spatial::{self, Loaded};
use crate::units::{self, Measure};
use armdyn_generated::select::GeneratedArm;

/// The batch options of `armdyn simulate`.
#[derive(Args, Debug, Clone)]
pub struct BatchArgs {
    /// Run many simulations of MODEL in parallel, one per row of this CSV file: its header
    /// names any of `run`, the model's parameters (planar: g, m1, l1, r1, i1, b1, …; spatial
    /// chains: g, m1, c1x…c1z, I1xx…I1yz, b1, … as `armdyn derive` names them), q1…, qd1…,
    /// tau1…, t_end, dt, step, rtol, atol; an empty cell takes the command line's value.
    /// Writes one CSV per run into --out-dir, or one long CSV with a `run` column (-o), and a
    /// summary of every run (final state, energy drift, work done by the torques, status and
    /// reason of failures). The other options of simulate give every run's defaults. A
    /// spatial chain is compiled once and every run uses that code with its own parameters.
    #[arg(long, value_name = "FILE", conflicts_with = "torque_file")]
    pub batch: Option<PathBuf>,
    /// With --batch: write each run's rows to DIR/RUN.csv (DIR is created if missing).
    #[arg(
        long,
        value_name = "DIR",
        requires = "batch",
        conflicts_with = "output"
    )]
    pub out_dir: Option<PathBuf>,
    /// With --batch: where the summary goes (default DIR/summary.csv with --out-dir,
    /// FILE-summary.csv beside -o FILE).
    #[arg(long, value_name = "FILE", requires = "batch")]
    pub summary: Option<PathBuf>,
    /// With --batch: the number of threads (default: one per core).
    #[arg(long, value_name = "N", requires = "batch",
          value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub threads: Option<u32>,
}

/// What a column of the batch file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    Run,
    Param(usize),
    Q(usize),
    Qd(usize),
    Tau(usize),
    TEnd,
    Dt,
    Step,
    Rtol,
    Atol,
}

/// One row of the batch file, parsed: `None` takes the command line's value.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    line: usize,
    name: String,
    params: Vec<Option<f64>>,
    q0: Vec<Option<f64>>,
    qd0: Vec<Option<f64>>,
    tau: Vec<Option<f64>>,
    t_end: f64,
    dt: f64,
    method: Method,
}

/// The parsed batch file.
#[derive(Debug)]
struct Plan {
    file: String,
    rows: Vec<Row>,
}

/// At most this many problems of a batch file are listed.
const MAX_PROBLEMS: usize = 20;

/// The problems of a batch file: the first [`MAX_PROBLEMS`], and how many more.
#[derive(Default)]
struct Problems {
    list: Vec<String>,
    more: usize,
}

impl Problems {
    fn add(&mut self, problem: String) {
        if self.list.len() < MAX_PROBLEMS {
            self.list.push(problem);
        } else {
            self.more += 1;
        }
    }
}

/// The 1-based character column of byte offset `at` in `line`.
fn char_column(line: &str, at: usize) -> usize {
    line[..at].chars().count() + 1
}

/// The cells of a line with the byte offset where each starts (after leading spaces).
fn cells(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    for piece in line.split(',') {
        let trimmed = piece.trim_start();
        out.push((start + piece.len() - trimmed.len(), trimmed.trim_end()));
        start += piece.len() + 1;
    }
    out
}

/// The message of a failure, for a located error.
fn message(f: Failure) -> String {
    match f {
        Failure::Error { message, .. } => message,
        Failure::Reported(_) => "invalid".to_string(),
        Failure::BrokenPipe => "broken pipe".to_string(),
    }
}

/// The parameter names of `model` and its values, in the symbol table's order.
fn parameters(model: &Model) -> Vec<(String, f64)> {
    Symbols::new(model).named_values()
}

/// What each of `model`'s parameters is, in [`parameters`] order: its quantity and 0-based
/// link (`None` for gravity), from the symbol table.
fn parameter_kinds(model: &Model) -> Vec<(ParameterKind, Option<usize>)> {
    Symbols::new(model)
        .vars()
        .filter_map(|(_, kind)| match kind {
            Kind::Param { quantity, link } => Some((quantity, link)),
            _ => None,
        })
        .collect()
}

/// `model` with the parameter values of `values` (in [`parameters`] order; `None` keeps the
/// model's), each set on the field its symbol stands for.
fn apply(model: &Model, values: &[Option<f64>]) -> Model {
    let mut varied = model.clone();
    for ((quantity, link), value) in parameter_kinds(model).into_iter().zip(values) {
        let Some(v) = *value else { continue };
        // The symbol table gives a link for every parameter but gravity.
        let field = match (quantity, link) {
            (ParameterKind::Gravity, _) | (_, None) => &mut varied.gravity,
            (ParameterKind::Mass, Some(i)) => &mut varied.links[i].mass,
            (ParameterKind::Length, Some(i)) => &mut varied.links[i].length,
            (ParameterKind::Com, Some(i)) => &mut varied.links[i].com,
            (ParameterKind::Inertia, Some(i)) => &mut varied.links[i].inertia,
            (ParameterKind::Damping, Some(i)) => &mut varied.links[i].damping,
        };
        *field = v;
    }
    varied
}

/// Whether `name` can name a run's file.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c))
}

/// Reads and checks the batch file of an `n`-joint model whose parameters are `names`: every
/// problem located, nothing run on a bad file.
fn read_plan(
    path: &Path,
    names: &[String],
    n: usize,
    args: &SimulateArgs,
) -> Result<Plan, Failure> {
    let file = path.display().to_string();
    let handle = File::open(path).map_err(|e| Failure::input(format!("--batch {file}: {e}")))?;
    let (t_end, dt) = args.time.parse()?;
    let mut problems = Problems::default();
    let mut columns: Option<Vec<Column>> = None;
    let mut header_names: Vec<String> = Vec::new();
    let mut rows = Vec::new();
    let lines = BufReader::new(armdyn_sim::lines::LineLimited::new(handle)).lines();
    for (index, line) in lines.enumerate() {
        let number = index + 1;
        let line = match line {
            Ok(l) => l,
            Err(e) if armdyn_sim::lines::LineTooLong::of(&e).is_some() => {
                return Err(Failure::input(format!(
                    "--batch {}",
                    armdyn_sim::ReadError::io(&file, e)
                )));
            }
            Err(e) => {
                return Err(Failure::input(format!("{file}:{number}: cannot read: {e}")));
            }
        };
        let line = line.strip_suffix('\r').unwrap_or(&line);
        let line = if number == 1 {
            line.strip_prefix('\u{feff}').unwrap_or(line)
        } else {
            line
        };
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        if line.contains('"') {
            let at = char_column(line, line.find('"').unwrap_or(0));
            problems.add(format!(
                "{file}:{number}:{at}: quoted cells are not supported; write plain values"
            ));
            continue;
        }
        let Some(cols) = &columns else {
            // The header.
            let mut cols = Vec::new();
            for (at, cell) in cells(line) {
                let col = column(cell, names, n);
                let at = char_column(line, at);
                match col {
                    None => problems.add(format!(
                        "{file}:{number}:{at}: unknown column `{cell}`; the columns are run, {}, \
                         q1…q{n}, qd1…qd{n}, tau1…tau{n}, t_end, dt, step, rtol, atol",
                        names.join(", ")
                    )),
                    Some(c) if cols.contains(&c) => {
                        problems.add(format!("{file}:{number}:{at}: column `{cell}` is repeated"))
                    }
                    Some(_) => {}
                }
                cols.push(col.unwrap_or(Column::Run));
                header_names.push(cell.to_string());
            }
            columns = Some(cols);
            if !problems.list.is_empty() {
                break;
            }
            continue;
        };
        let cells = cells(line);
        if cells.len() != cols.len() {
            problems.add(format!(
                "{file}:{number}: {} cells; the header has {} columns ({})",
                cells.len(),
                cols.len(),
                header_names.join(",")
            ));
            continue;
        }
        let mut row = Row {
            line: number,
            name: String::new(),
            params: vec![None; names.len()],
            q0: vec![None; n],
            qd0: vec![None; n],
            tau: vec![None; n],
            t_end,
            dt,
            method: Method::Rk4 { dt: 1e-3 },
        };
        let mut integrator: IntegratorArgs = args.integrator.clone();
        let mut integrator_at: Option<usize> = None;
        let mut time_at: Option<usize> = None;
        let mut ok = true;
        for ((at, cell), (col, col_name)) in cells.iter().zip(cols.iter().zip(&header_names)) {
            let at = char_column(line, *at);
            let located = |m: String| format!("{file}:{number}:{at}: column `{col_name}`: {m}");
            if cell.is_empty() {
                continue;
            }
            let parsed = |q: Measure| {
                let v = units::parse_value(cell, q)?;
                // A bare `180` in a q cell is radians, as on the command line: say so.
                let option = format!("{file}:{number}:{at}: column `{col_name}`");
                if let Some(warning) = units::bare_angle_warning(&option, cell, q) {
                    rows::note(&warning);
                }
                Ok(v)
            };
            let result: Result<(), String> = match *col {
                Column::Run => {
                    if valid_name(cell) {
                        row.name = cell.to_string();
                        Ok(())
                    } else {
                        Err(format!(
                            "`{cell}` cannot name a file; use letters, digits, `_`, `-` and `.` \
                             (not first)"
                        ))
                    }
                }
                Column::Param(k) => parsed(Measure::Number).map(|v| row.params[k] = Some(v)),
                Column::Q(j) => parsed(Measure::Angle).map(|v| row.q0[j] = Some(v)),
                Column::Qd(j) => parsed(Measure::Rate).map(|v| row.qd0[j] = Some(v)),
                Column::Tau(j) => parsed(Measure::Torque).map(|v| row.tau[j] = Some(v)),
                Column::TEnd | Column::Dt => parsed(Measure::Time).and_then(|v| {
                    if v > 0.0 {
                        time_at.get_or_insert(at);
                        if *col == Column::TEnd {
                            row.t_end = v;
                        } else {
                            row.dt = v;
                        }
                        Ok(())
                    } else {
                        Err(format!("must be > 0, got `{cell}`"))
                    }
                }),
                Column::Step | Column::Rtol | Column::Atol => {
                    let slot = match *col {
                        Column::Step => &mut integrator.step,
                        Column::Rtol => &mut integrator.rtol,
                        _ => &mut integrator.atol,
                    };
                    *slot = Some(cell.to_string());
                    integrator_at.get_or_insert(at);
                    Ok(())
                }
            };
            if let Err(m) = result {
                problems.add(located(m));
                ok = false;
            }
        }
        if !ok {
            continue;
        }
        let at = |col: Option<usize>| col.map_or_else(String::new, |c| format!(":{c}"));
        match integrator.requested() {
            Ok(method) => {
                let cell = format!("{file}:{number}{}: rtol", at(integrator_at));
                if let Some(warning) = integrate::rtol_floor_warning(&method, &cell) {
                    rows::warning(&warning);
                }
                let cell = format!("{file}:{number}{}: atol", at(integrator_at));
                if let Some(warning) = integrate::atol_floor_warning(&method, &cell) {
                    rows::warning(&warning);
                }
                row.method = method.effective();
            }
            Err(f) => {
                problems.add(format!(
                    "{file}:{number}{}: {}",
                    at(integrator_at),
                    message(f)
                ));
                continue;
            }
        }
        if let Err(f) = integrate::check_rows(&args.limit, row.method, row.t_end, row.dt) {
            problems.add(format!("{file}:{number}{}: {}", at(time_at), message(f)));
            continue;
        }
        rows.push(row);
    }
    if columns.is_none() && problems.list.is_empty() {
        problems.add(format!(
            "{file}: no header line; the first line names the columns"
        ));
    }
    // Names: given or numbered, unique.
    let width = rows.len().max(1).to_string().len().max(2);
    let mut seen = std::collections::HashMap::new();
    for (k, row) in rows.iter_mut().enumerate() {
        if row.name.is_empty() {
            row.name = format!("run{:0width$}", k + 1);
        }
        if let Some(first) = seen.insert(row.name.to_ascii_lowercase(), row.line) {
            problems.add(format!(
                "{file}:{}: run `{}` is named on line {first} already (names are compared \
                 ignoring case, as file names may be)",
                row.line, row.name
            ));
        }
    }
    if problems.more > 0 {
        let more = problems.more;
        problems.list.push(format!("… and {more} more problems"));
    }
    if !problems.list.is_empty() {
        return Err(Failure::input(problems.list.join("\n")));
    }
    Ok(Plan { file, rows })
}

/// The column a header cell names.
fn column(cell: &str, names: &[String], n: usize) -> Option<Column> {
    let index = |prefix: &str| -> Option<usize> {
        let rest = cell.strip_prefix(prefix)?;
        let j: usize = rest.parse().ok()?;
        (rest == j.to_string() && (1..=n).contains(&j)).then(|| j - 1)
    };
    match cell {
        "run" => Some(Column::Run),
        "t_end" => Some(Column::TEnd),
        "dt" => Some(Column::Dt),
        "step" => Some(Column::Step),
        "rtol" => Some(Column::Rtol),
        "atol" => Some(Column::Atol),
        _ => names
            .iter()
            .position(|name| name == cell)
            .map(Column::Param)
            .or_else(|| index("qd").map(Column::Qd))
            .or_else(|| index("q").map(Column::Q))
            .or_else(|| index("tau").map(Column::Tau)),
    }
}

/// A sink's failure, as text.
#[derive(Debug)]
struct SinkError(String);

impl std::fmt::Display for SinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<RowError> for SinkError {
    fn from(e: RowError) -> Self {
        match e {
            RowError::NonFinite {
                row, column, value, ..
            } => SinkError(format!(
                "{column} = {value} is not finite in row {row}; the rows before it were kept"
            )),
            RowError::Write(f) => SinkError(message(f)),
        }
    }
}

/// One CSV file per run, each written atomically.
struct Files {
    paths: Vec<PathBuf>,
}

impl<const N: usize, const D: usize> BatchSinks<N, D> for Files {
    type Sink = RowWriter<N, D>;
    type Output = RowStats<N, D>;
    type Error = SinkError;
    fn open(&self, run: usize) -> Result<RowWriter<N, D>, SinkError> {
        RowWriter::create(Some(&self.paths[run])).map_err(|f| SinkError(message(f)))
    }
    fn close(&self, _: usize, sink: RowWriter<N, D>, _: bool) -> Result<RowStats<N, D>, SinkError> {
        sink.finish().map_err(|f| SinkError(message(f)))
    }
}

/// The batch run on the generated arm of a planar model's structure.
struct Batch {
    args: SimulateArgs,
    model: Model,
    plan: Plan,
}

/// Where the rows go.
enum Destination {
    Dir(PathBuf),
    Long(PathBuf),
}

impl Task for Batch {
    type Output = ();

    fn run<A, const N: usize>(self, _arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: GeneratedArm<N>,
    {
        let Batch { args, model, plan } = self;
        // Each run's arm, or the problems of its parameters (an arm that does not take a valid
        // model's values is an internal error, which stops the batch before it starts).
        let arms: Vec<Result<A, Rejection>> = plan
            .rows
            .iter()
            .map(|row| {
                let varied = apply(&model, &row.params);
                match varied.validate() {
                    Err(problems) => Ok(Err(Rejection::InvalidModel(problems))),
                    Ok(()) => A::from_model(&varied)
                        .map(Ok)
                        .map_err(|e| Failure::failed(e.to_string())),
                }
            })
            .collect::<Result<_, Failure>>()?;
        execute::<A, N, 2>(&args, &plan, info, &arms)
    }
}

/// The batch run on a spatial chain's compiled equations: one compilation, each row on a view
/// of the code with its own parameter values.
struct SpatialBatch {
    args: SimulateArgs,
    /// The chain as loaded (its parameters are checked on its fixed joints merged, as the
    /// derivation numbers them).
    model: SpatialModel,
    batch: PathBuf,
}

impl SpatialTask for SpatialBatch {
    type Output = ();

    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        let SpatialBatch { args, model, batch } = self;
        let code = arms::compiled(&arms)?.compiled();
        let parameters = code.parameters();
        let names: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();
        let plan = read_plan(&batch, &names, N, &args)?;
        check_outputs(&args, &batch, &plan)?;
        let merged = model.merge_fixed();
        // Each run's parameter values, or the problems they make.
        let values: Vec<Result<Vec<f64>, Rejection>> = plan
            .rows
            .iter()
            .map(|row| {
                let mut values = code.values().to_vec();
                for (v, given) in values.iter_mut().zip(&row.params) {
                    if let Some(x) = given {
                        *v = *x;
                    }
                }
                let varied = model_with_values(&merged, parameters, &values);
                match varied.validate() {
                    Ok(()) => Ok(values),
                    Err(problems) => Err(Rejection::InvalidModel(located(
                        problems,
                        &merged,
                        parameters,
                        &row.params,
                    ))),
                }
            })
            .collect();
        // A view the code refuses for valid values is an internal error.
        let arms: Vec<Result<CompiledArm<'_, N>, Rejection>> = values
            .iter()
            .map(|v| match v {
                Ok(values) => code
                    .arm_with::<N>(values)
                    .map(Ok)
                    .map_err(|e| Failure::failed(format!("internal error: {e}"))),
                Err(why) => Ok(Err(why.clone())),
            })
            .collect::<Result<_, Failure>>()?;
        execute::<CompiledArm<'_, N>, N, 3>(&args, &plan, info, &arms)
    }
}

/// The problems of a run's parameters, each message led by the row's values of the
/// parameters of the joint (or the gravity) it is about, so that it names the batch file's
/// columns: `m2 = -3: joints[2].link.mass …`.
fn located(
    problems: Vec<FieldError>,
    merged: &SpatialModel,
    parameters: &[Parameter],
    given: &[Option<f64>],
) -> Vec<FieldError> {
    let positions = movable_positions(merged);
    problems
        .into_iter()
        .map(|mut problem| {
            let cells: Vec<String> = parameters
                .iter()
                .zip(given)
                .filter_map(|(p, v)| {
                    let v = (*v)?;
                    let about = match p.joint.and_then(|j| positions.get(j)) {
                        Some(&k) => problem.field.starts_with(&format!("joints[{}].", k + 1)),
                        None if p.kind == SpatialKind::Gravity => problem.field == "gravity",
                        None => problem.field.starts_with("tip"),
                    };
                    about.then(|| format!("{} = {v}", p.name))
                })
                .collect();
            if !cells.is_empty() {
                problem.message = format!("{}: {}", cells.join(", "), problem.message);
            }
            problem
        })
        .collect()
}

/// The runs of `plan` on `arms` (one per row: the arm with the row's parameters, or why it
/// has none), with the command line's defaults, written as the options say: the rows, the
/// summary and a note of what ran.
fn execute<A, const N: usize, const D: usize>(
    args: &SimulateArgs,
    plan: &Plan,
    info: &ArmInfo,
    arms: &[Result<A, Rejection>],
) -> Result<(), Failure>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D> + Clone + Sync,
{
    let q0 = joint_vector::<N>("--q0", args.q0.as_deref(), Measure::Angle, info, false)?
        .unwrap_or_else(SVector::zeros);
    let qd0 = joint_vector::<N>("--qd0", args.qd0.as_deref(), Measure::Rate, info, false)?
        .unwrap_or_else(SVector::zeros);
    let tau = joint_vector::<N>(
        "--torque",
        args.torque.as_deref(),
        Measure::Torque,
        info,
        true,
    )?
    .unwrap_or_else(SVector::zeros);
    let destination = match (&args.batch.out_dir, &args.output) {
        (Some(dir), _) => Destination::Dir(dir.clone()),
        (None, Some(path)) => Destination::Long(path.clone()),
        (None, None) => unreachable!("checked in `run`"),
    };
    let summary_path = summary_path(args, &destination);
    // Where each run's rows go: the directory, or part files in a temporary directory
    // beside the long file, joined in run order at the end.
    let parts = match &destination {
        Destination::Dir(_) => None,
        Destination::Long(path) => Some(
            tempfile::Builder::new()
                .prefix(".armdyn-batch-")
                .tempdir_in(match output::target("-o", path)? {
                    output::Target::File(file) => output_parent(&file).to_path_buf(),
                    _ => std::env::temp_dir(),
                })
                .map_err(|e| {
                    Failure::failed(format!(
                        "cannot create a temporary directory beside {}: {e}",
                        path.display()
                    ))
                })?,
        ),
    };
    // Removed on an interrupt, with the part files in it.
    let parts_guard = match (&destination, &parts) {
        (Destination::Long(path), Some(parts)) => {
            Some(crate::interrupt::register_dir(parts.path(), path))
        }
        _ => None,
    };
    let dir = match (&destination, &parts) {
        (Destination::Dir(dir), _) => dir.clone(),
        (_, Some(parts)) => parts.path().to_path_buf(),
        _ => unreachable!(),
    };
    let paths: Vec<PathBuf> = plan
        .rows
        .iter()
        .map(|r| dir.join(format!("{}.csv", r.name)))
        .collect();
    if paths.contains(&summary_path) {
        return Err(Failure::input(format!(
            "the summary {} would overwrite a run's rows; rename that run or give --summary",
            summary_path.display()
        )));
    }
    let sinks = Files { paths };
    let rows = &plan.rows;
    let runs = |i: usize| -> Result<BatchRun<A, ConstantTorque<f64, N>, N>, Rejection> {
        let row = &rows[i];
        let arm = arms[i].clone()?;
        let pick = |given: &[Option<f64>], default: &SVector<f64, N>| {
            SVector::<f64, N>::from_fn(|j, _| given[j].unwrap_or(default[j]))
        };
        Ok(BatchRun {
            arm,
            input: ConstantTorque(pick(&row.tau, &tau)),
            q0: pick(&row.q0, &q0),
            qd0: pick(&row.qd0, &qd0),
            options: SimOptions::new(row.method, row.t_end, row.dt),
        })
    };
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(rows.len() as u64);
        if let Some(style) = crate::units::progress_style(
            "simulating {bar:40} {pos}/{len} runs, {elapsed} (eta {eta})",
        ) {
            bar.set_style(style);
        }
        bar
    });
    let progress = |_: usize| {
        if let Some(bar) = &bar {
            bar.inc(1);
        }
    };
    let options = BatchOptions {
        threads: args.batch.threads.map(|t| t as usize),
        progress: Some(&progress),
    };
    let start = Instant::now();
    let reports = simulate_batch(rows.len(), runs, &sinks, &options)
        .map_err(|e| Failure::failed(e.to_string()))?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let elapsed = start.elapsed().as_secs_f64();
    if let (Destination::Long(path), Some(_)) = (&destination, &parts) {
        join_long::<N, D>(path, rows, &sinks.paths, &reports)?;
    }
    drop(parts);
    drop(parts_guard);
    write_summary::<N, D>(&summary_path, rows, &reports)?;
    let failed: Vec<_> = reports
        .iter()
        .filter(|r| !r.status.is_completed())
        .collect();
    let threads = args.batch.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |t| t as usize,
    );
    let simulated: f64 = reports
        .iter()
        .filter_map(|r| Some(r.summary.last?.t - r.summary.first?.t))
        .sum();
    rows::note(&format!(
        "simulated {} runs of {} on {threads} thread{} in {} s ({} simulated s per wall s): \
             {} completed, {} failed; rows in {}, summary in {}",
        reports.len(),
        info.name,
        if threads == 1 { "" } else { "s" },
        units::wall(elapsed),
        units::sig(simulated / elapsed.max(1e-9)),
        reports.len() - failed.len(),
        failed.len(),
        match &destination {
            Destination::Dir(d) => d.display().to_string(),
            Destination::Long(p) => p.display().to_string(),
        },
        summary_path.display()
    ));
    for r in failed.iter().take(10) {
        let row = &rows[r.run];
        rows::warning(&format!(
            "run {} ({}:{}): {}",
            row.name, plan.file, row.line, r.status
        ));
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::failed(format!(
            "{} of {} runs failed (the others completed); every run's status and reason \
                 are in {}",
            failed.len(),
            reports.len(),
            summary_path.display()
        )))
    }
}

/// The directory a file is created in.
fn output_parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn summary_path(args: &SimulateArgs, destination: &Destination) -> PathBuf {
    match (&args.batch.summary, destination) {
        (Some(path), _) => path.clone(),
        (None, Destination::Dir(dir)) => dir.join("summary.csv"),
        (None, Destination::Long(path)) => output::with_suffix(path, "-summary"),
    }
}

type Reports<const N: usize, const D: usize> = [RunReport<N, RowStats<N, D>, SinkError, D>];

/// Joins the runs' part files into the long file `path` (a `run` column first), in run
/// order, atomically.
fn join_long<const N: usize, const D: usize>(
    path: &Path,
    rows: &[Row],
    parts: &[PathBuf],
    reports: &Reports<N, D>,
) -> Result<(), Failure> {
    let shown = path.display().to_string();
    output::write_file(path, |out| {
        let failed = |e: std::io::Error| Failure::failed(format!("cannot write {shown}: {e}"));
        writeln!(out, "run,{}", header_in(N, D).join(",")).map_err(failed)?;
        for (report, (row, part)) in reports.iter().zip(rows.iter().zip(parts)) {
            if report.output.is_none() {
                continue;
            }
            let reader = File::open(part).map_err(failed)?;
            for line in BufReader::new(reader).lines().skip(1) {
                let line = line.map_err(failed)?;
                writeln!(out, "{},{line}", row.name).map_err(failed)?;
            }
        }
        Ok(())
    })
}

/// The status column of the summary.
fn status_name<const N: usize, E>(status: &RunStatus<N, E>) -> &'static str {
    match status {
        RunStatus::Completed => "completed",
        RunStatus::Rejected(_) | RunStatus::Options(_) => "rejected",
        RunStatus::Failed { .. } => "failed",
        RunStatus::Sink { .. } => "output-failed",
        RunStatus::Panicked(_) => "panicked",
    }
}

/// Writes the summary: one line per run with its status, reason, final row, energy drift and
/// the work done by its constant torques.
fn write_summary<const N: usize, const D: usize>(
    path: &Path,
    rows: &[Row],
    reports: &Reports<N, D>,
) -> Result<(), Failure> {
    let shown = path.display().to_string();
    output::write_file(path, |out| {
        let failed = |e: csv::Error| Failure::failed(format!("cannot write {shown}: {e}"));
        let mut csv = csv::Writer::from_writer(out);
        let mut head: Vec<String> = ["run", "line", "status", "reason", "rows", "t"]
            .map(String::from)
            .to_vec();
        head.extend((1..=N).map(|j| format!("q{j}")));
        head.extend((1..=N).map(|j| format!("qd{j}")));
        head.extend(
            [
                "energy_initial",
                "energy_final",
                "energy_drift",
                "work",
                "steps",
                "evaluations",
            ]
            .map(String::from),
        );
        csv.write_record(&head).map_err(failed)?;
        for (report, row) in reports.iter().zip(rows) {
            let s = &report.summary;
            let reason = if report.status.is_completed() {
                String::new()
            } else {
                report.status.to_string()
            };
            let mut record = vec![
                row.name.clone(),
                row.line.to_string(),
                status_name(&report.status).to_string(),
                reason,
                s.rows.to_string(),
            ];
            match (s.first, s.last) {
                (Some(first), Some(last)) => {
                    record.push(last.t.to_string());
                    record.extend(last.q.iter().map(f64::to_string));
                    record.extend(last.qd.iter().map(f64::to_string));
                    record.push(first.total.to_string());
                    record.push(last.total.to_string());
                    record.push(s.energy.drift().to_string());
                    // The constant torques' work ∫ τ·q̇ dt = τ·(q(end) − q(0)).
                    record.push(last.tau.dot(&(last.q - first.q)).to_string());
                }
                _ => record.extend(std::iter::repeat_n(String::new(), 5 + 2 * N)),
            }
            record.push(s.stats.accepted.to_string());
            record.push((s.stats.rhs_evaluations + s.output_evaluations).to_string());
            csv.write_record(&record).map_err(failed)?;
        }
        csv.flush()
            .map_err(|e| Failure::failed(format!("cannot write {shown}: {e}")))
    })
}

/// Runs `armdyn simulate MODEL --batch FILE`.
pub fn run(args: SimulateArgs) -> Result<(), Failure> {
    let Some(batch) = args.batch.batch.clone() else {
        unreachable!("called with --batch");
    };
    let origin = arms::origin(&args.model);
    let model = spatial::load(&args.model, &args.chain)?;
    if let (Loaded::Spatial(_), crate::compiled::Engine::Reference) = (&model, args.engine) {
        return Err(Failure::input(
            "--batch runs a spatial chain on its compiled equations (each run with its own \
             parameter values); --engine reference runs one simulation at a time",
        ));
    }
    match (&args.batch.out_dir, &args.output) {
        (Some(dir), _) => {
            if dir.exists() && !dir.is_dir() {
                return Err(Failure::input(format!(
                    "--out-dir {}: is not a directory",
                    dir.display()
                )));
            }
            if !output_parent(dir).is_dir() {
                return Err(Failure::input(format!(
                    "--out-dir {}: the directory {} does not exist",
                    dir.display(),
                    output_parent(dir).display()
                )));
            }
        }
        (None, Some(path)) => output::check_file("-o", path, &[])?,
        (None, None) => {
            return Err(Failure::input(
                "--batch needs --out-dir DIR (one CSV per run) or -o FILE (one long CSV with a \
                 `run` column)",
            ));
        }
    }
    if let Some(path) = &args.batch.summary {
        output::check_file("--summary", path, &[])?;
    }
    if let (None, None, Some(path)) = (&args.batch.summary, &args.batch.out_dir, &args.output)
        && !output::is_file(path)
    {
        return Err(Failure::input(format!(
            "-o {} is not a file, so the summary cannot go beside it: give --summary FILE",
            path.display()
        )));
    }
    match model {
        Loaded::Planar(model) => {
            let names: Vec<String> = parameters(&model).into_iter().map(|(n, _)| n).collect();
            let plan = read_plan(&batch, &names, model.dof(), &args)?;
            check_outputs(&args, &batch, &plan)?;
            arms::with_arm(
                &model,
                &origin,
                Batch {
                    args,
                    model: model.clone(),
                    plan,
                },
            )
        }
        // The batch file is read once the chain is compiled: its parameters are the code's.
        Loaded::Spatial(model) => arms::with_spatial_arm(
            &model,
            &origin,
            SpatialBatch {
                args,
                model: model.clone(),
                batch,
            },
        ),
    }
}

/// Checks that no output is an input (the rows, the summary and every run's file) and
/// creates the output directory.
fn check_outputs(args: &SimulateArgs, batch: &Path, plan: &Plan) -> Result<(), Failure> {
    let summary = match (&args.batch.summary, &args.batch.out_dir, &args.output) {
        (Some(path), _, _) => Some(path.clone()),
        (None, Some(dir), _) => Some(dir.join("summary.csv")),
        (None, None, Some(path)) => Some(output::with_suffix(path, "-summary")),
        (None, None, None) => None,
    };
    let run_files: Vec<PathBuf> = args.batch.out_dir.as_ref().map_or_else(Vec::new, |dir| {
        plan.rows
            .iter()
            .map(|r| dir.join(format!("{}.csv", r.name)))
            .collect()
    });
    let mut outputs = vec![
        ("-o", args.output.as_deref()),
        ("--summary", summary.as_deref()),
    ];
    outputs.extend(run_files.iter().map(|p| ("--out-dir", Some(p.as_path()))));
    output::distinct(
        &outputs,
        &[
            ("the model", output::model_file(&args.model)),
            ("--batch", Some(batch)),
        ],
    )?;
    if let Some(dir) = &args.batch.out_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::failed(format!("cannot create {}: {e}", dir.display())))?;
        output::check_file("--out-dir", &dir.join("run.csv"), &[])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shipped;

    #[test]
    fn applied_values_are_the_symbol_tables_parameters() {
        let model = shipped::load("three_link").unwrap();
        let named = parameters(&model);
        // Every parameter set to a distinct value lands on the field the symbol table reads.
        let values: Vec<Option<f64>> = (0..named.len()).map(|k| Some(10.0 + k as f64)).collect();
        let varied = apply(&model, &values);
        let got = parameters(&varied);
        for (k, (name, v)) in got.iter().enumerate() {
            assert_eq!(*name, named[k].0);
            assert_eq!(*v, 10.0 + k as f64, "{name}");
        }
        // `None` keeps the model's value.
        let kept = apply(&model, &vec![None; named.len()]);
        assert_eq!(kept, model);
    }

    #[test]
    fn cells_start_after_leading_spaces() {
        assert_eq!(cells("a, b,,c "), [(0, "a"), (3, "b"), (5, ""), (6, "c")]);
        assert_eq!(char_column("µ,x", 3), 3);
    }

    #[test]
    fn columns_are_recognised_by_name_and_index() {
        let names: Vec<String> = ["g", "m1", "l1"].map(String::from).to_vec();
        assert_eq!(column("m1", &names, 2), Some(Column::Param(1)));
        assert_eq!(column("q2", &names, 2), Some(Column::Q(1)));
        assert_eq!(column("qd1", &names, 2), Some(Column::Qd(0)));
        assert_eq!(column("tau2", &names, 2), Some(Column::Tau(1)));
        assert_eq!(column("q3", &names, 2), None);
        assert_eq!(column("q01", &names, 2), None);
        assert_eq!(column("q0", &names, 2), None);
        assert_eq!(column("mass", &names, 2), None);
    }
}
