//! `armdyn simulate`: integrates a model's equations of motion from an initial state under
//! zero, constant or recorded torques and writes the trajectory as CSV.

use std::path::PathBuf;

use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDynamics, HandKinematics, TorqueDerivatives, TorqueInput};
use armdyn_sim::{Table, TorqueTable};
use clap::Args;

use crate::arms::{self, ArmInfo};
use crate::failure::Failure;
use crate::integrate::{self, Integrate, IntegratorArgs};
use crate::motion::{Motion, MotionTask};
use crate::output;
use crate::plan::MotionArm;
use crate::rows::{RowLimit, RowWriter};
use crate::spatial::{self, ChainArgs, Loaded};
use crate::units::{self, Measure};

/// Options of `armdyn simulate`.
#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub chain: ChainArgs,
    #[command(flatten)]
    pub time: TimeArgs,
    /// Initial joint coordinates q(0), one per joint, comma-separated: angles in radians (0.5,
    /// 1.2rad) or degrees (180deg), prismatic joints in m (or cm, mm). Default: all 0 (a planar
    /// arm hanging straight down; a spatial chain in the pose its model file defines).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Initial joint rates q̇(0), one per joint: rad/s (0.5, 0.5rad/s) or deg/s (90deg/s), m/s
    /// for prismatic joints. Default: all 0.
    #[arg(long, value_name = "RATES", allow_hyphen_values = true)]
    pub qd0: Option<String>,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    /// Constant joint torques τ in N·m (forces in N for prismatic joints), one per joint (or one
    /// value for all joints).
    /// Default: 0 (the arm moves under gravity and its damping).
    #[arg(
        long,
        value_name = "TORQUES",
        allow_hyphen_values = true,
        conflicts_with = "torque_file"
    )]
    pub torque: Option<String>,
    /// Recorded torques: a CSV file with a `t` column (s) and `tau1 … taun` (N·m, N for prismatic joints), as written by
    /// `armdyn inverse`; other columns are ignored. Interpolated linearly in time, the first
    /// and last rows held outside the recording.
    #[arg(long, value_name = "FILE")]
    pub torque_file: Option<PathBuf>,
    /// Models with [[muscles]] (the shipped arm26, human_arm): drive the arm by its muscles'
    /// excitations e ∈ [0, 1] instead of torques — one value for every muscle (0.05), one per
    /// muscle in the file's order (0.1,0,0.3,…), or a CSV file with a header `t,…` (one column
    /// per muscle) and rows of time in s and excitations, interpolated linearly and held
    /// beyond its first and last rows. Activations start at the excitations at t = 0, elastic
    /// fibres in static equilibrium. De Groote et al. (2016) musculotendons; rigid tendons
    /// through --method dopri5 (the default) or dop853, elastic ones through radau5 with the
    /// exact Jacobian (--method auto picks dopri5 for rigid and radau5 for elastic tendons).
    /// The CSV rows add, per muscle (columns named after it): a_NAME activation, e_NAME
    /// excitation, l_NAME musculotendon length in m, v_NAME its lengthening velocity in m/s,
    /// F_NAME tendon force in N (positive in tension), and for elastic tendons lm_NAME the
    /// normalized fibre length; tau1…taun are the muscles' joint torques Σ rᵢFᵢ in N·m
    /// (moment arms r = −∂l/∂q, OpenSim's sign).
    #[arg(
        long,
        value_name = "E",
        conflicts_with_all = ["torque", "torque_file"]
    )]
    pub excitation: Option<String>,
    /// With --excitation: the initial activations a(0) in [0, 1], one for every muscle or one
    /// per muscle. Default: the excitations at t = 0.
    #[arg(long, value_name = "A", requires = "excitation")]
    pub a0: Option<String>,
    #[command(flatten)]
    pub field: crate::field::FieldArgs,
    /// Write the CSV to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub limit: RowLimit,
    #[command(flatten)]
    pub batch: crate::batch::BatchArgs,
    /// What a spatial chain runs on: its equations compiled to native code when the command
    /// starts (compiled), or the hand-written recursive Newton–Euler chain the compiled code
    /// is tested against (reference).
    #[arg(long, value_enum, default_value = "compiled")]
    pub engine: crate::compiled::Engine,
}

/// `--t-end` and `--dt`.
#[derive(Args, Debug, Clone)]
pub struct TimeArgs {
    /// End time in s; the run starts at t = 0.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value = "10",
        allow_hyphen_values = true
    )]
    pub t_end: String,
    /// Output interval in s: one CSV row at t = 0, dt, 2·dt, … and at the end time (the
    /// integrator's own steps are set by --method).
    #[arg(
        long,
        value_name = "SECONDS",
        default_value = "0.01",
        allow_hyphen_values = true
    )]
    pub dt: String,
}

impl TimeArgs {
    /// `(t_end, dt)`.
    pub fn parse(&self) -> Result<(f64, f64), Failure> {
        let input = |e: units::ArgError| Failure::input(e.to_string());
        let t_end = units::positive("--t-end", &self.t_end, Measure::Time).map_err(input)?;
        let dt = units::positive("--dt", &self.dt, Measure::Time).map_err(input)?;
        Ok((t_end, dt))
    }
}

/// A joint vector option: `n` values of `quantity`, or `default` when absent.
pub fn joint_vector<const N: usize>(
    option: &str,
    text: Option<&str>,
    quantity: Measure,
    info: &ArmInfo,
    broadcast: bool,
) -> Result<Option<SVector<f64, N>>, Failure> {
    let Some(text) = text else {
        return Ok(None);
    };
    let what = format!("model `{}` ({N} joints)", info.name);
    let values = units::vector(option, text, quantity, N, &what, broadcast)
        .map_err(|e| Failure::input(e.to_string()))?;
    Ok(Some(SVector::from_iterator(values)))
}

/// The applied torques.
enum Input<const N: usize> {
    Constant(SVector<f64, N>),
    Recorded(TorqueTable<N>),
}

impl<const N: usize> TorqueInput<f64, N> for Input<N> {
    fn torque(&self, t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        match self {
            Input::Constant(tau) => *tau,
            Input::Recorded(table) => table.torque(t, q, qd),
        }
    }
    fn torque_derivatives(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Option<TorqueDerivatives<f64, N>> {
        match self {
            Input::Constant(_) => Some(TorqueDerivatives::zero()),
            Input::Recorded(table) => table.torque_derivatives(t, q, qd),
        }
    }
}

/// Reads the recorded torques of `path` for an `N`-joint arm.
fn torque_file<const N: usize>(path: &std::path::Path) -> Result<TorqueTable<N>, Failure> {
    let table =
        Table::read_path(path).map_err(|e| Failure::input(format!("--torque-file: {e}")))?;
    TorqueTable::from_table(&table).map_err(|e| Failure::input(format!("--torque-file: {e}")))
}

/// Planar models run on their generated arms (with the generated derivatives where they
/// exist), spatial chains on their compiled equations (or, with `--engine reference`, the
/// runtime's numeric chain), with the CSV's hand columns `hand_x, hand_y, hand_z`.
impl MotionTask for SimulateArgs {
    fn engine(&self) -> crate::compiled::Engine {
        self.engine
    }

    fn run<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: MotionArm<N, D>,
    {
        self.simulate::<J, A, N, D>(arm, info)
    }
}

impl SimulateArgs {
    /// The simulation of `arm`, planar (`D = 2`) or spatial (`D = 3`): the same options, the
    /// same CSV with one column per joint and the hand's `D` coordinates.
    fn simulate<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    {
        let (t_end, dt) = self.time.parse()?;
        let q0 = joint_vector::<N>("--q0", self.q0.as_deref(), Measure::Angle, info, false)?
            .unwrap_or_else(SVector::zeros);
        let qd0 = joint_vector::<N>("--qd0", self.qd0.as_deref(), Measure::Rate, info, false)?
            .unwrap_or_else(SVector::zeros);
        let method = self.integrator.method()?;
        let input = match (&self.torque, &self.torque_file) {
            (_, Some(path)) => Input::Recorded(torque_file::<N>(path)?),
            (Some(text), None) => Input::Constant(
                joint_vector::<N>("--torque", Some(text), Measure::Torque, info, true)?
                    .unwrap_or_else(SVector::zeros),
            ),
            (None, None) => Input::Constant(SVector::zeros()),
        };
        integrate::check_rows(&self.limit, method, t_end, dt)?;
        let undamped = arm.damping(&SVector::repeat(1.0)).iter().all(|d| *d == 0.0);
        let field = self.field.parse::<D>(info)?;
        let unforced = field.is_none()
            && matches!(&input, Input::Constant(tau) if tau.iter().all(|v| *v == 0.0));
        let input = crate::field::Fielded::new(&arm, &input, field);
        let mut writer = RowWriter::<N, D>::create(self.output.as_deref())?;
        let result = integrate::run::<J, _, _, _, N, D>(
            &arm,
            &input,
            &q0,
            &qd0,
            method,
            t_end,
            dt,
            &mut writer,
        );
        integrate::finish(
            &format!("simulated {}", info.name),
            result,
            writer,
            &method,
            undamped && unforced,
        )
        .map(|_| ())
    }
}

/// Runs `armdyn simulate`.
pub fn run(mut args: SimulateArgs) -> Result<(), Failure> {
    if let Some(excitation) = args.excitation.take() {
        if !args.field.fields.is_empty() {
            return Err(Failure::input(
                "--field applies to torque-driven runs; a run driven by --excitation takes no \
                 force field",
            ));
        }
        return crate::muscles::simulate(args, excitation);
    }
    if args.batch.batch.is_some() {
        if !args.field.fields.is_empty() {
            return Err(Failure::input(
                "--field applies to single runs; --batch runs take no force field",
            ));
        }
        return crate::batch::run(args);
    }
    output::check("-o", args.output.as_deref(), &[])?;
    output::distinct(
        &[("-o", args.output.as_deref())],
        &[
            ("the model", output::model_file(&args.model)),
            ("--torque-file", args.torque_file.as_deref()),
        ],
    )?;
    let origin = arms::origin(&args.model);
    let output = args.output.clone();
    let before = crate::sidecar::stamp(output.as_deref());
    let model = match spatial::load(&args.model, &args.chain)? {
        Loaded::Planar(model) => model,
        Loaded::Spatial(model) => {
            let result = arms::with_spatial_arm(&model, &origin, Motion(args));
            return crate::sidecar::record(output.as_deref(), &model, "simulate", before, result);
        }
    };
    let result = arms::with_arm(&model, &origin, Motion(args));
    crate::sidecar::record(output.as_deref(), &model, "simulate", before, result)
}
