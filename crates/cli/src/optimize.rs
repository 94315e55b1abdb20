//! `armdyn optimize`: optimal reaching movements of any arm, planar or spatial — minimum jerk
//! (Flash & Hogan 1985), minimum torque change (Uno, Kawato & Suzuki 1989), minimum torque,
//! minimum mechanical energy, and for muscle-driven models (`[[muscles]]`, e.g. `arm26`)
//! minimum activation, muscle force and activation change (planar and spatial muscle models),
//! and weighted sums of them — with their hand paths and speed profiles. Minimum torque also
//! by DDP (`--solver ddp`).

use std::path::PathBuf;

use armdyn_control::FieldArm;
use armdyn_draw::{Panel, SpatialPath, TimeSeriesPlot, View, XyPath, XyPlot};
use armdyn_generated::select::DerivativeArm;
use armdyn_model::{AngleConvention, Model};
use armdyn_muscle::{MuscleDrivenArm, Path as MusclePath, Tendon};
use armdyn_plan::Trajectory;
use armdyn_plan::{
    DlsIk, Elbow, InverseKinematics, JointSpec, MotionArm, PointToPoint, Profile, TwoLinkIk,
};
use armdyn_reach::{
    Cost, Criterion, DdpOptions, MotionSample, MuscleOptions, OptimalMotion, OptimizeOptions,
    ReachError, ReachProblem, ShootingProblem, StageCost, ViaPoint, discrete_costs, optimize,
    optimize_muscles, path_deviation, peak_speed, sample_motion, solve_ddp,
};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::Rnea;
use armdyn_runtime::{ArmDerivatives, DualDerivatives, HandKinematics, PlanarArm, dual::Dual64};
use armdyn_sim::Sample;

use crate::arms::{self, ArmInfo, SpatialTask, Task};
use crate::compiled::Engine;
use crate::failure::Failure;
use crate::output;
use crate::rows;
use crate::simulate::joint_vector;
use crate::spatial::{self, ChainArgs, Loaded};
use crate::units::{self, Measure};
use armdyn::jit::select::SpatialArms;
use armdyn_generated::select::FromModel;

/// The elbow branch at the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ElbowArg {
    /// q₂ > 0.
    Positive,
    /// q₂ < 0.
    Negative,
}

/// The solver of `--cost min-torque`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverArg {
    /// Direct collocation on a quintic B-spline, Levenberg–Marquardt (every criterion).
    Collocation,
    /// Differential dynamic programming (Gauss–Newton DDP, as Crocoddyl's) on the shooting
    /// problem of --intervals semi-implicit Euler steps.
    Ddp,
}

/// Arguments of `armdyn optimize`.
#[derive(clap::Args)]
pub struct OptimizeArgs {
    /// A model file (.toml, planar or spatial; .urdf) or shipped model name. Default: two_link.
    #[arg(value_name = "MODEL")]
    model: Option<String>,
    /// The criterion: `min-jerk` (hand jerk, closed form: straight path, bell-shaped speed),
    /// `min-torque-change` (½∫Σ(dτᵢ/dt)² dt), `min-torque` (½∫Στᵢ² dt), `min-energy`
    /// (∫Σ|τᵢq̇ᵢ| dt, smoothed by δ = 0.01 W), or a weighted sum of the terms `torque`,
    /// `torque-change`, `energy` and `hand-jerk`, e.g. `torque-change=1,energy=0.1`. Models
    /// with muscles also take `min-activation` ((1/p)∫Σaᵢᵖ dt), `min-muscle-force`
    /// (½∫ΣFᵢ² dt), `min-activation-change` (½∫Σȧᵢ² dt) and the terms `activation`,
    /// `muscle-force`, `activation-change`, e.g. `activation=1,torque-change=0.1`.
    #[arg(long, default_value = "min-torque-change", value_name = "COST")]
    cost: String,
    /// Muscle criteria: the exponent p of (1/p)∫Σaᵖ dt, in [2, 10] (OpenSim's
    /// activation_exponent).
    #[arg(long, default_value = "2", value_name = "P")]
    exponent: String,
    /// Muscle criteria: one reserve actuator per joint with this optimal torque ρ in N·m, as
    /// static optimization (`inverse --muscles`) adds them; their excitations τᵣ/ρ cost
    /// (1/p)∫Σ|τᵣ/ρ|ᵖ dt. Without it the muscles alone must produce the torques (to 10⁻⁶ N·m),
    /// and the command fails naming the joint and time where they cannot. With
    /// min-muscle-force the reserves' τᵣ/ρ compete with forces in N: a ρ of a moment arm
    /// (about 0.03) makes a reserve cost what a muscle does, ρ = 1 makes reserves cheap.
    #[arg(long, value_name = "TORQUE")]
    reserve: Option<String>,
    /// Muscle criteria: keep the excitations that activation dynamics need within [0, 1]
    /// (rate bounds on the activations; slow beyond a few dozen --intervals). Without it they
    /// are reported, and a muscle that switches off in finite time needs e < 0.
    #[arg(long)]
    bound_excitations: bool,
    /// The hand's start in m: `x,y` for planar arms, `x,y,z` for spatial ones (base frame).
    #[arg(long, allow_hyphen_values = true, value_name = "POINT")]
    from: Option<String>,
    /// The hand's end in m (as --from).
    #[arg(long, allow_hyphen_values = true, value_name = "POINT")]
    to: Option<String>,
    /// Instead of --from: the start posture, joint angles (rad or deg; m for prismatic joints).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "ANGLES",
        conflicts_with = "from"
    )]
    from_q: Option<String>,
    /// Instead of --to: the end posture (as --from-q).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "ANGLES",
        conflicts_with = "to"
    )]
    to_q: Option<String>,
    /// The movement time T in s.
    #[arg(long, default_value = "0.6")]
    duration: String,
    /// Two-link planar arms: the elbow branch of the start posture (the end follows
    /// continuously). Default: negative.
    #[arg(long, value_enum)]
    elbow: Option<ElbowArg>,
    /// Other arms, with --from: joint angles near the wanted start posture; inverse kinematics
    /// starts there (default 30° at every revolute joint whose limits allow it, else the middle
    /// of the joint's range).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    seed: Option<String>,
    /// Move without gravity (g = 0): for planar arms a horizontal plane, as Uno et al.'s arm.
    #[arg(long)]
    horizontal: bool,
    /// Bounds on the joint torques |τᵢ| ≤ bᵢ in N·m (N for prismatic joints): one value for
    /// every joint, or one per joint (`inf` for none).
    #[arg(long, value_name = "TORQUES")]
    torque_bound: Option<String>,
    /// Position limits of the joints, kept at every collocation point of the dynamic
    /// criteria: `model` (default: the model's limits, none for planar models), `none`, or
    /// `LO:HI` per joint, comma-separated (rad or deg, m for prismatic joints; `-inf`/`inf`
    /// for an open side), e.g. `-1:1,0:2.5,-inf:inf`.
    #[arg(long, value_name = "LIMITS", allow_hyphen_values = true)]
    joint_limits: Option<String>,
    /// A point the hand passes through: `T:x,y` (planar) or `T:x,y,z` (spatial), T in s
    /// strictly inside the movement, the point in m; repeat for several. The minimum-jerk path
    /// passes it too (a piecewise quintic).
    #[arg(long = "via", value_name = "T:POINT", allow_hyphen_values = true)]
    via: Vec<String>,
    /// Collocation intervals of the dynamic criteria.
    #[arg(long, default_value_t = 100)]
    intervals: usize,
    /// The largest number of Levenberg–Marquardt iterations (over all rounds of the torque
    /// bounds, joint limits and via points) before the solve fails.
    #[arg(long, default_value_t = 200, value_name = "N")]
    max_iterations: usize,
    /// The solver: `collocation` (every criterion) or `ddp` (`--cost min-torque` only):
    /// differential dynamic programming over the torques of --intervals semi-implicit Euler
    /// steps of T/intervals from the start at rest, minimizing Σ Δt ½‖τₖ‖² (the rectangle rule
    /// of ½∫Σ τᵢ² dt) plus the terminal penalty ½ w ‖(q_T − q_end, q̇_T)‖² that stands for
    /// collocation's end at rest (w = --terminal-weight); torque bounds, joint limits and via
    /// points are not taken. Its rows are the steps (not --dt).
    #[arg(long, value_enum, default_value = "collocation")]
    solver: SolverArg,
    /// --solver ddp: the weight w of the terminal penalty, in (N·m)²·s per rad².
    #[arg(
        long,
        default_value = "1e6",
        value_name = "W",
        allow_hyphen_values = true
    )]
    terminal_weight: String,
    /// Output step of the CSV rows in s.
    #[arg(long, default_value = "0.005")]
    dt: String,
    /// The CSV file (standard output if neither -o nor --compare is given).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also draw the hand paths of minimum jerk, minimum torque change, minimum torque (and of
    /// --cost if it is another; for models with muscles also minimum activation, muscle force
    /// and activation change) side by side (like Uno et al.'s Fig. 4; for spatial arms every
    /// path in the four views), to FILE (.png or .svg); their speed profiles go to FILE with
    /// `-speed` before the extension.
    #[arg(long, value_name = "FILE")]
    compare: Option<PathBuf>,
    /// Reach in a hand force field (see `simulate --field`): the costs are of the actuators'
    /// torques τ = M q̈ + C + G + D − Jᵀ F, and the CSV's τ columns hold them.
    #[command(flatten)]
    field: crate::field::FieldArgs,
    #[command(flatten)]
    chain: ChainArgs,
    /// What a spatial chain runs on: its equations and their derivatives ∂τ/∂q, ∂τ/∂q̇
    /// compiled to native code when the command starts (compiled), or the hand-written
    /// recursive Newton–Euler chain with dual-number derivatives (reference; slower, the
    /// reference the compiled code is tested against).
    #[arg(long, value_enum, default_value = "compiled")]
    engine: crate::compiled::Engine,
}

/// What `--cost` asks for.
#[derive(Clone, Debug, PartialEq)]
enum Goal {
    /// The closed-form minimum-jerk motion (through inverse kinematics).
    Jerk,
    /// A cost minimized by the optimizer.
    Optimal(Cost),
}

impl Goal {
    fn parse(text: &str) -> Result<Goal, Failure> {
        let single = |c: Criterion| Ok(Goal::Optimal(Cost::from(c)));
        match text.trim() {
            "min-jerk" => Ok(Goal::Jerk),
            "min-torque-change" => single(Criterion::TorqueChange),
            "min-torque" => single(Criterion::Torque),
            "min-energy" => single(Criterion::Energy),
            "min-activation" => single(Criterion::Activation),
            "min-muscle-force" => single(Criterion::MuscleForce),
            "min-activation-change" => single(Criterion::ActivationChange),
            other => Cost::parse(other).map(Goal::Optimal).map_err(|e| {
                Failure::input(format!(
                    "--cost `{text}`: {e} (or one of min-jerk, min-torque-change, min-torque, \
                     min-energy, min-activation, min-muscle-force, min-activation-change)"
                ))
            }),
        }
    }

    fn needs_muscles(&self) -> bool {
        matches!(self, Goal::Optimal(c) if c.needs_muscles())
    }

    fn name(&self) -> String {
        match self {
            Goal::Jerk => "minimum jerk".into(),
            Goal::Optimal(c) => match c.single() {
                Some(Criterion::TorqueChange) => "minimum torque change".into(),
                Some(Criterion::Torque) => "minimum torque".into(),
                Some(Criterion::Energy) => "minimum energy".into(),
                Some(Criterion::HandJerk) => "minimum hand jerk (optimized)".into(),
                Some(Criterion::Activation) => "minimum activation".into(),
                Some(Criterion::MuscleForce) => "minimum muscle force".into(),
                Some(Criterion::ActivationChange) => "minimum activation change".into(),
                _ => format!("minimum {c}"),
            },
        }
    }
}

fn reach_failure(e: ReachError) -> Failure {
    Failure::failed(e.to_string())
}

/// The arguments once checked, with the model's description.
struct Job {
    args: OptimizeArgs,
    goal: Goal,
    duration: f64,
    step: f64,
    /// The planar model (for the two-link closed-form IK branch and the reference chain of
    /// arms without generated derivatives), if planar.
    planar: Option<Model>,
    /// The settings of the muscle criteria.
    muscle: MuscleOptions,
}

/// Solves a muscle criterion from a starting motion: the optimal motion and the lines of its
/// muscles' report.
type MuscleSolver<'a, const N: usize> = dyn Fn(&Cost, &dyn Trajectory<N>, &OptimizeOptions) -> Result<(OptimalMotion<N>, String), Failure>
    + 'a;

/// Runs `armdyn optimize`.
pub fn run(args: OptimizeArgs) -> Result<(), Failure> {
    // Every destination is checked before the solve, and before anything is overwritten.
    output::check("-o", args.output.as_deref(), &[])?;
    if let Some(path) = &args.compare {
        output::check_file("--compare", path, &["png", "svg"])?;
        output::check_file(
            "--compare",
            &output::with_suffix(path, "-speed"),
            &["png", "svg"],
        )?;
    }
    let arg = args
        .model
        .clone()
        .unwrap_or_else(|| crate::shipped::DEFAULT.to_string());
    let speed = args
        .compare
        .as_deref()
        .map(|p| output::with_suffix(p, "-speed"));
    output::distinct(
        &[
            ("-o", args.output.as_deref()),
            ("--compare", args.compare.as_deref()),
            ("--compare", speed.as_deref()),
        ],
        &[("the model", output::model_file(&arg))],
    )?;
    let goal = Goal::parse(&args.cost)?;
    let input = |e: units::ArgError| Failure::input(e.to_string());
    let exponent = match args.exponent.trim().parse::<f64>() {
        Ok(p) if p.is_finite() && (2.0..=10.0).contains(&p) => p,
        _ => {
            return Err(Failure::input(format!(
                "--exponent `{}`: the exponent p of (1/p)∫Σaᵖ must be a number in [2, 10]",
                args.exponent
            )));
        }
    };
    let reserve = match &args.reserve {
        Some(text) => Some(units::positive("--reserve", text, Measure::Torque).map_err(input)?),
        None => None,
    };
    let muscle = MuscleOptions {
        exponent,
        reserve,
        excitation_bounds: args.bound_excitations,
        ..MuscleOptions::default()
    };
    if args.solver == SolverArg::Ddp {
        check_ddp(&args, &goal)?;
    } else if args.terminal_weight.trim() != "1e6" {
        return Err(Failure::input(
            "--terminal-weight is the end penalty of --solver ddp; collocation meets the end \
             exactly",
        ));
    }
    let duration = units::positive("--duration", &args.duration, Measure::Time).map_err(input)?;
    let step = units::positive("--dt", &args.dt, Measure::Time).map_err(input)?;
    if args.intervals < 8 {
        return Err(Failure::input(format!(
            "--intervals: {} must be at least 8 (the joint spline has intervals/4 pieces)",
            args.intervals
        )));
    }
    if args.from.is_none() && args.from_q.is_none() {
        return Err(Failure::input(
            "the reach needs its start: --from POINT (hand, m) or --from-q ANGLES (joints)",
        ));
    }
    if args.to.is_none() && args.to_q.is_none() {
        return Err(Failure::input(
            "the reach needs its end: --to POINT (hand, m) or --to-q ANGLES (joints)",
        ));
    }
    let origin = arms::origin(&arg);
    let chain = args.chain.clone();
    let output_path = args.output.clone();
    let before = crate::sidecar::stamp(output_path.as_deref());
    match spatial::load(&arg, &chain)? {
        Loaded::Planar(mut model) => {
            if args.horizontal {
                model.gravity = 0.0;
            }
            if args.elbow.is_some()
                && !(model.dof() == 2 && model.angles == AngleConvention::Relative)
            {
                return Err(Failure::input(format!(
                    "--elbow picks the branch of a two-link arm with relative angles; model `{}` \
                     has {} link(s) with {} angles: give --seed ANGLES",
                    model.name,
                    model.dof(),
                    model.angles.as_str()
                )));
            }
            let has_muscles = !crate::muscles::specs_of(&arg).is_empty();
            if goal.needs_muscles() && !has_muscles {
                return Err(Failure::input(format!(
                    "--cost {}: a muscle criterion needs a model with [[muscles]]; model `{}` has \
                     none (the shipped arm26 and arm26_paths have six)",
                    args.cost, model.name
                )));
            }
            if has_muscles && (goal.needs_muscles() || args.compare.is_some()) {
                let mut loaded = crate::muscles::load(&arg, "`armdyn optimize`")?;
                let crate::muscles::Skeleton::Planar(skeleton) = &mut loaded.skeleton else {
                    return Err(Failure::input(format!(
                        "--cost {}: the muscle criteria take planar muscle-driven models; `{}` \
                         is a spatial chain",
                        args.cost, model.name
                    )));
                };
                if args.horizontal {
                    skeleton.gravity = 0.0;
                }
                let skeleton = skeleton.clone();
                let job = Job {
                    args,
                    goal,
                    duration,
                    step,
                    planar: Some(skeleton),
                    muscle,
                };
                let result = crate::muscles::with_muscle_arm(&loaded, MuscleJob(job));
                return crate::sidecar::record(
                    output_path.as_deref(),
                    &model,
                    "optimize",
                    before,
                    result,
                );
            }
            let job = Job {
                args,
                goal,
                duration,
                step,
                planar: Some(model.clone()),
                muscle,
            };
            let result = arms::with_arm(&model, &origin, job);
            crate::sidecar::record(output_path.as_deref(), &model, "optimize", before, result)
        }
        Loaded::Spatial(mut model) => {
            if args.horizontal {
                model.gravity = [0.0; 3];
            }
            if args.elbow.is_some() {
                return Err(Failure::input(
                    "--elbow picks the branch of a two-link planar arm; for a spatial chain \
                     give --seed ANGLES",
                ));
            }
            let has_muscles = !crate::muscles::spatial_specs_of(&arg).is_empty();
            if goal.needs_muscles() && !has_muscles {
                return Err(Failure::input(format!(
                    "--cost {}: a muscle criterion needs a model with [[muscles]]; model `{}` has \
                     none (the shipped human_arm has six)",
                    args.cost, model.name
                )));
            }
            if has_muscles && (goal.needs_muscles() || args.compare.is_some()) {
                let mut loaded = crate::muscles::load(&arg, "`armdyn optimize`")?;
                if let crate::muscles::Skeleton::Spatial(skeleton) = &mut loaded.skeleton
                    && args.horizontal
                {
                    skeleton.gravity = [0.0; 3];
                }
                let job = Job {
                    args,
                    goal,
                    duration,
                    step,
                    planar: None,
                    muscle,
                };
                let result = crate::muscles::with_muscle_arm(&loaded, MuscleJob(job));
                return crate::sidecar::record(
                    output_path.as_deref(),
                    &model,
                    "optimize",
                    before,
                    result,
                );
            }
            let job = Job {
                args,
                goal,
                duration,
                step,
                planar: None,
                muscle,
            };
            let result = arms::with_spatial_arm(&model, &origin, job);
            crate::sidecar::record(output_path.as_deref(), &model, "optimize", before, result)
        }
    }
}

/// What `--solver ddp` takes: minimum torque between two postures, without constraints.
fn check_ddp(args: &OptimizeArgs, goal: &Goal) -> Result<(), Failure> {
    let refuse = |what: &str| {
        Err(Failure::input(format!(
            "--solver ddp: {what} (DDP solves --cost min-torque without constraints; use \
             --solver collocation)"
        )))
    };
    if !matches!(goal, Goal::Optimal(c) if c.single() == Some(Criterion::Torque)) {
        return refuse(&format!("--cost {} is not taken", args.cost));
    }
    if !args.via.is_empty() {
        return refuse("--via is not taken");
    }
    if args.torque_bound.is_some() {
        return refuse("--torque-bound is not taken");
    }
    if args
        .joint_limits
        .as_deref()
        .is_some_and(|t| !matches!(t.trim(), "none" | "model"))
    {
        return refuse("--joint-limits is not taken");
    }
    if args.compare.is_some() {
        return refuse("--compare is not taken");
    }
    match args.terminal_weight.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w > 0.0 => Ok(()),
        _ => Err(Failure::input(format!(
            "--terminal-weight `{}`: must be a positive number",
            args.terminal_weight
        ))),
    }
}

impl Task for Job {
    type Output = ();

    /// Planar arms without generated derivatives (more than six links): the reference
    /// recursive Newton–Euler chain of the same model with dual-number derivatives.
    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: PlanarArm<f64, N> + FromModel + Copy + Send + Sync + 'static,
    {
        let model = self.planar.as_ref().ok_or_else(|| {
            Failure::failed("internal error: a planar arm without its model".to_string())
        })?;
        if model.angles != AngleConvention::Relative {
            return Err(Failure::input(format!(
                "model `{}`: `armdyn optimize` needs relative angles for arms without \
                 generated derivatives",
                model.name
            )));
        }
        let per_link = |f: &dyn Fn(&armdyn_model::Link) -> f64| -> [f64; N] {
            std::array::from_fn(|i| f(&model.links[i]))
        };
        let rnea = Rnea::new(
            per_link(&|l| l.mass),
            per_link(&|l| l.length),
            per_link(&|l| l.com),
            per_link(&|l| l.inertia),
            per_link(&|l| l.damping),
            model.gravity,
        );
        let dual = Rnea::new(
            rnea.mass.map(Dual64::from),
            rnea.length.map(Dual64::from),
            rnea.com.map(Dual64::from),
            rnea.inertia.map(Dual64::from),
            rnea.damping.map(Dual64::from),
            Dual64::from(rnea.gravity),
        );
        let _ = arm;
        self.solve::<_, _, N, 2>(DualDerivatives::new(rnea, dual), rnea, &[], info)
    }

    fn run_with_derivatives<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: DerivativeArm<N>,
    {
        self.solve::<_, _, N, 2>(arm, arm, &[], info)
    }
}

/// A spatial chain: the compiled equations with their compiled `∂τ/∂q`, `∂τ/∂q̇` (or, with
/// `--engine reference`, the reference chain with dual-number derivatives); inverse
/// kinematics on the reference chain either way, so both engines start from the same
/// postures.
impl SpatialTask for Job {
    type Output = ();

    fn engine(&self) -> Engine {
        self.args.engine
    }

    fn derivatives(&self) -> bool {
        self.args.engine == Engine::Compiled
    }

    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        let joints = crate::plan::joint_specs(info);
        match self.args.engine {
            Engine::Compiled => {
                let arm = arms::compiled(&arms)?;
                self.solve::<_, _, N, 3>(arm, arms.chain, &joints, info)
            }
            Engine::Reference => self.solve::<_, _, N, 3>(
                DualDerivatives::spatial(arms.chain),
                arms.chain,
                &joints,
                info,
            ),
        }
    }
}

/// A hand position of `D` coordinates.
fn point<const D: usize>(
    option: &str,
    text: &str,
    info: &ArmInfo,
) -> Result<SVector<f64, D>, Failure> {
    let axes = if D == 2 { "x,y" } else { "x,y,z" };
    let v =
        units::list(option, text, Measure::Length).map_err(|e| Failure::input(e.to_string()))?;
    if v.len() != D {
        return Err(Failure::input(format!(
            "{option}: `{text}` has {} value(s); a hand position of model `{}` is `{axes}` in m",
            v.len(),
            info.name
        )));
    }
    Ok(SVector::from_iterator(v))
}

/// One criterion's motion: its samples and the lines of its report.
struct Solved<const N: usize, const D: usize> {
    name: String,
    samples: Vec<MotionSample<N, D>>,
    report: String,
}

/// Whether the via points go to the optimizer's options rather than into a hand-space reach
/// problem (whose minimum-jerk path passes them): reaches between joint postures.
fn joint_space_via(args: &OptimizeArgs) -> bool {
    args.from_q.is_some() || args.to_q.is_some()
}

impl Job {
    /// The via points of `--via`, in order of time.
    fn via<const D: usize>(&self, info: &ArmInfo) -> Result<Vec<(f64, SVector<f64, D>)>, Failure> {
        let mut out: Vec<(f64, SVector<f64, D>)> = Vec::new();
        for text in &self.args.via {
            let Some((t, x)) = text.split_once(':') else {
                return Err(Failure::input(format!(
                    "--via `{text}`: expected T:POINT, the time in s and the hand position in m, \
                     e.g. `0.3:{}`",
                    if D == 2 { "0.2,0.4" } else { "0.3,0.1,0.4" }
                )));
            };
            let t = units::positive("--via", t, Measure::Time)
                .map_err(|e| Failure::input(format!("{e} (in `{text}`)")))?;
            let x = point::<D>("--via", x, info)?;
            if out.iter().any(|(u, _)| *u == t) {
                return Err(Failure::input(format!(
                    "--via `{text}`: another via point has the time {} s",
                    units::time(t)
                )));
            }
            out.push((t, x));
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(out)
    }

    /// The joint limits of `--joint-limits` (by default the model's).
    fn joint_limits<const N: usize>(&self, info: &ArmInfo) -> Result<Vec<(f64, f64)>, Failure> {
        let model = || -> Vec<(f64, f64)> {
            if info.joints.len() != N
                || info
                    .joints
                    .iter()
                    .all(|j| j.lower.is_none() && j.upper.is_none())
            {
                return Vec::new();
            }
            info.joints
                .iter()
                .map(|j| {
                    (
                        j.lower.unwrap_or(f64::NEG_INFINITY),
                        j.upper.unwrap_or(f64::INFINITY),
                    )
                })
                .collect()
        };
        let text = match self.args.joint_limits.as_deref().map(str::trim) {
            None | Some("model") => return Ok(model()),
            Some("none") => return Ok(Vec::new()),
            Some(text) => text,
        };
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() != N {
            return Err(Failure::input(format!(
                "--joint-limits: `{text}` has {} range(s); model `{}` has {N} joints (LO:HI for \
                 each, or `model` or `none`)",
                parts.len(),
                info.name
            )));
        }
        let mut out = Vec::with_capacity(N);
        for (j, part) in parts.iter().enumerate() {
            let quantity = if info.joints.get(j).is_some_and(|x| x.prismatic) {
                Measure::Length
            } else {
                Measure::Angle
            };
            let Some((lo, hi)) = part.split_once(':') else {
                return Err(Failure::input(format!(
                    "--joint-limits: `{part}` (joint {}) is not LO:HI",
                    j + 1
                )));
            };
            let side = |v: &str, open: f64| -> Result<f64, Failure> {
                match v.trim() {
                    "inf" | "+inf" if open > 0.0 => Ok(f64::INFINITY),
                    "-inf" if open < 0.0 => Ok(f64::NEG_INFINITY),
                    v => units::scalar("--joint-limits", v, quantity)
                        .map_err(|e| Failure::input(format!("{e} (joint {})", j + 1))),
                }
            };
            let (lo, hi) = (side(lo, -1.0)?, side(hi, 1.0)?);
            if lo > hi {
                return Err(Failure::input(format!(
                    "--joint-limits: `{part}` (joint {}): the lower limit is above the upper",
                    j + 1
                )));
            }
            out.push((lo, hi));
        }
        Ok(out)
    }

    /// The torque bounds of `--torque-bound`.
    fn bounds<const N: usize>(&self, info: &ArmInfo) -> Result<Vec<f64>, Failure> {
        let Some(text) = &self.args.torque_bound else {
            return Ok(Vec::new());
        };
        let v = units::list("--torque-bound", text, Measure::Torque)
            .map_err(|e| Failure::input(e.to_string()))?;
        if !(v.len() == 1 || v.len() == N) {
            return Err(Failure::input(format!(
                "--torque-bound: `{text}` has {} value(s); model `{}` needs 1 (every joint) or {N}",
                v.len(),
                info.name
            )));
        }
        if let Some(b) = v.iter().find(|b| b.is_nan() || **b <= 0.0) {
            return Err(Failure::input(format!(
                "--torque-bound: {} is not a positive torque",
                armdyn_model::human(*b)
            )));
        }
        Ok(v)
    }

    /// The start posture: the closed-form elbow branch for two-link arms, else IK from the
    /// seed.
    fn start_posture<I, S, const N: usize, const D: usize>(
        &self,
        ik_arm: &I,
        ik: &S,
        start: &SVector<f64, D>,
        joints: &[JointSpec],
        info: &ArmInfo,
    ) -> Result<SVector<f64, N>, Failure>
    where
        I: HandKinematics<f64, N, D>,
        S: InverseKinematics<N, D>,
    {
        let relative = self
            .planar
            .as_ref()
            .is_some_and(|m| m.angles == AngleConvention::Relative);
        if D == 2 && N == 2 && relative {
            let (l1, l2) = {
                let l = self
                    .planar
                    .as_ref()
                    .map(|m| (m.links[0].length, m.links[1].length));
                l.unwrap_or((0.0, 0.0))
            };
            let closed = TwoLinkIk::new(l1, l2).map_err(|e| Failure::input(format!("{e}")))?;
            let elbow = match self.args.elbow.unwrap_or(ElbowArg::Negative) {
                ElbowArg::Positive => Elbow::Positive,
                ElbowArg::Negative => Elbow::Negative,
            };
            if self.args.seed.is_none() {
                let target = armdyn_runtime::nalgebra::Vector2::new(start[0], start[1]);
                let q = closed
                    .solve_branch(&target, elbow)
                    .map_err(|e| Failure::input(format!("--from: {e}")))?;
                return Ok(SVector::from_iterator(q.iter().copied()));
            }
        }
        let seed = joint_vector::<N>(
            "--seed",
            self.args.seed.as_deref(),
            Measure::Angle,
            info,
            true,
        )?
        .unwrap_or_else(|| armdyn_plan::default_seed::<N>(joints));
        let _ = ik_arm;
        ik.solve(start, &seed)
            .map_err(|e| Failure::input(format!("--from: {e}")))
    }

    /// `--solver ddp`: minimum torque from `q0` at rest to `q1` at rest (a terminal penalty) by
    /// DDP; the rows are the steps `tₖ = kΔt` with their torques `τₖ` and accelerations
    /// `(q̇ₖ₊₁ − q̇ₖ)/Δt`, then the end state.
    fn ddp<A, const N: usize, const D: usize>(
        &self,
        arm: &A,
        q0: SVector<f64, N>,
        q1: SVector<f64, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
    {
        let weight: f64 = self.args.terminal_weight.trim().parse().map_err(|_| {
            Failure::input(format!(
                "--terminal-weight `{}`: must be a positive number",
                self.args.terminal_weight
            ))
        })?;
        let steps = self.args.intervals;
        let step = self.duration / steps as f64;
        let zero = SVector::<f64, N>::zeros();
        let at_rest = |control: f64, state: f64| StageCost {
            control,
            state,
            state_reference: (q1, zero),
            hand: 0.0,
            hand_target: SVector::<f64, D>::zeros(),
        };
        let problem = ShootingProblem {
            step,
            steps,
            start: (q0, zero),
            running: at_rest(1.0, 0.0),
            terminal: at_rest(0.0, weight),
        };
        // Gravity compensation at the start.
        let initial = vec![arm.inverse_dynamics(&q0, &zero, &zero); steps];
        let options = DdpOptions {
            max_iterations: self.args.max_iterations,
            ..DdpOptions::default()
        };
        macro_rules! by_size {
            ($($n:literal => $x:literal),*) => {
                match N {
                    $($n => solve_ddp::<_, N, D, $x>(arm, &problem, &initial, &options),)*
                    _ => {
                        return Err(Failure::input(format!(
                            "--solver ddp: model `{}` has {N} joints; DDP runs for 1 to 7",
                            info.name
                        )));
                    }
                }
            };
        }
        let solution = by_size!(1 => 2, 2 => 4, 3 => 6, 4 => 8, 5 => 10, 6 => 12, 7 => 14)
            .map_err(|e| Failure::failed(format!("--solver ddp: {e}")))?;
        let (q_end, v_end) = solution.states[steps];
        let position_error = (q_end - q1).amax();
        let speed_error = v_end.amax();
        let penalty = 0.5 * weight * ((q_end - q1).norm_squared() + v_end.norm_squared());
        rows::note(&format!(
            "minimum torque (DDP, {steps} steps of {} s): {} iterations, cost {} → {} (N·m)²·s \
             (torque {} + terminal penalty {}), gradient ‖∇_τ J‖ = {} ({} of the start), end \
             posture missed by {} rad, end speed {} rad/s, {} s",
            units::sig(step),
            solution.iterations,
            units::sig(solution.initial_cost),
            units::sig(solution.cost),
            units::sig(solution.cost - penalty),
            units::sig(penalty),
            units::sig(solution.gradient_norm),
            units::sig(
                solution.gradient_norm / solution.initial_gradient_norm.max(f64::MIN_POSITIVE)
            ),
            units::sig(position_error),
            units::sig(speed_error),
            units::wall(solution.wall_time.as_secs_f64())
        ));
        let mut out: Vec<Sample<N, D>> = Vec::with_capacity(steps + 1);
        for k in 0..steps {
            let (q, v) = solution.states[k];
            let acceleration = (solution.states[k + 1].1 - v) / step;
            out.push(Sample::of(
                arm,
                k as f64 * step,
                q,
                v,
                acceleration,
                solution.controls[k],
            ));
        }
        // The end state, with the torque of zero acceleration there (gravity's at rest).
        let tau_end = arm.inverse_dynamics(&q_end, &v_end, &zero);
        out.push(Sample::of(arm, self.duration, q_end, v_end, zero, tau_end));
        rows::write(
            &out,
            self.args.output.as_deref(),
            "minimum torque (DDP) reach",
        )?;
        Ok(())
    }

    /// The reach on `arm`, or on `arm` in the `--field` field.
    fn solve<A, I, const N: usize, const D: usize>(
        self,
        arm: A,
        ik_arm: I,
        joints: &[JointSpec],
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + Copy,
        I: MotionArm<N, D>,
    {
        match self.args.field.parse::<D>(info)? {
            Some(field) => {
                self.solve_on::<_, _, N, D>(FieldArm::new(arm, field), ik_arm, joints, info, None)
            }
            None => self.solve_on::<_, _, N, D>(arm, ik_arm, joints, info, None),
        }
    }

    fn solve_on<A, I, const N: usize, const D: usize>(
        self,
        arm: A,
        ik_arm: I,
        joints: &[JointSpec],
        info: &ArmInfo,
        muscles: Option<&MuscleSolver<'_, N>>,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + Copy,
        I: MotionArm<N, D>,
    {
        let via = self.via::<D>(info)?;
        let options = OptimizeOptions {
            torque_bounds: self.bounds::<N>(info)?,
            joint_limits: self.joint_limits::<N>(info)?,
            via_points: if joint_space_via(&self.args) {
                via.iter()
                    .map(|(time, x)| ViaPoint {
                        time: *time,
                        hand: x.iter().copied().collect(),
                    })
                    .collect()
            } else {
                Vec::new()
            },
            max_iterations: self.args.max_iterations,
            ..OptimizeOptions::with_intervals(self.args.intervals)
        };
        let ik = ik_arm
            .ik(joints)
            .map_err(|e| Failure::input(format!("inverse kinematics: {e}")))?;
        let joint_space = self.args.from_q.is_some() || self.args.to_q.is_some();
        let problem = if joint_space {
            None
        } else {
            let (Some(from), Some(to)) = (&self.args.from, &self.args.to) else {
                return Err(Failure::input(
                    "the reach needs --from and --to (or --from-q/--to-q)",
                ));
            };
            let start = point::<D>("--from", from, info)?;
            let end = point::<D>("--to", to, info)?;
            let seed = self.start_posture(&ik_arm, &ik, &start, joints, info)?;
            let mut knots = vec![(0.0, start)];
            for &(t, _) in &via {
                if t >= self.duration {
                    return Err(Failure::input(format!(
                        "--via: the time {} s is not before the end of the movement ({} s)",
                        units::time(t),
                        units::time(self.duration)
                    )));
                }
            }
            knots.extend(via.iter().copied());
            knots.push((self.duration, end));
            Some(
                ReachProblem::through(arm, ik, &knots, seed)
                    .map_err(|e| Failure::input(format!("--from/--to/--via: {e}")))?,
            )
        };
        // Joint postures at the ends: one of them may be a hand position (solved by IK).
        let joint_ends =
            |ik: &DlsIk<I, N, D>| -> Result<(SVector<f64, N>, SVector<f64, N>), Failure> {
                let posture = |option: &str, text: &Option<String>| {
                    joint_vector::<N>(option, text.as_deref(), Measure::Angle, info, false)
                };
                let q0 = match posture("--from-q", &self.args.from_q)? {
                    Some(q) => q,
                    None => {
                        let p =
                            point::<D>("--from", self.args.from.as_deref().unwrap_or(""), info)?;
                        self.start_posture(&ik_arm, ik, &p, joints, info)?
                    }
                };
                let q1 = match posture("--to-q", &self.args.to_q)? {
                    Some(q) => q,
                    None => {
                        let p = point::<D>("--to", self.args.to.as_deref().unwrap_or(""), info)?;
                        ik.solve(&p, &q0)
                            .map_err(|e| Failure::input(format!("--to: {e}")))?
                    }
                };
                Ok((q0, q1))
            };
        let quintic = if joint_space {
            let (q0, q1) = joint_ends(&ik)?;
            Some(
                PointToPoint::new(Profile::Quintic, q0, q1, self.duration)
                    .map_err(|e| Failure::input(format!("--from-q/--to-q: {e}")))?,
            )
        } else {
            None
        };
        if self.args.solver == SolverArg::Ddp {
            let (q0, q1) = match &quintic {
                Some(q) => (q.sample(0.0).position, q.sample(self.duration).position),
                None => joint_ends(&ik)?,
            };
            if !options.joint_limits.is_empty() {
                rows::note(
                    "--solver ddp: the model's joint limits are not imposed (--joint-limits none \
                     says so)",
                );
            }
            return self.ddp::<_, N, D>(&arm, q0, q1, info);
        }
        let m = options.collocation_intervals;
        let solve_goal = |goal: &Goal| -> Result<Solved<N, D>, Failure> {
            let name = goal.name();
            match goal {
                Goal::Jerk => {
                    let (samples, costs) = if let Some(problem) = &problem {
                        let motion = problem.minimum_jerk().map_err(reach_failure)?;
                        let s = sample_motion(&arm, &motion, self.step).map_err(reach_failure)?;
                        let c = criteria_costs(&arm, &motion, m)?;
                        (s, c)
                    } else {
                        return Err(Failure::input(
                            "--cost min-jerk is the closed-form straight hand path between hand \
                             positions (--from/--to); between joint postures give --cost \
                             hand-jerk (the optimized hand jerk)",
                        ));
                    };
                    Ok(Solved {
                        name,
                        samples,
                        report: format!("minimum jerk: closed form; {costs}"),
                    })
                }
                Goal::Optimal(cost) if cost.needs_muscles() => {
                    let Some(solver) = muscles else {
                        return Err(Failure::input(format!(
                            "--cost {cost}: a muscle criterion needs a model with [[muscles]]"
                        )));
                    };
                    let (motion, note) = match (&problem, &quintic) {
                        (Some(problem), _) => {
                            let jerk = problem.minimum_jerk().map_err(reach_failure)?;
                            solver(cost, &jerk, &options)?
                        }
                        (None, Some(q)) => solver(cost, q, &options)?,
                        (None, None) => {
                            return Err(Failure::input(
                                "the reach needs --from and --to (or --from-q/--to-q)",
                            ));
                        }
                    };
                    let samples = sample_motion(&arm, &motion, self.step).map_err(reach_failure)?;
                    Ok(Solved {
                        report: format!("{}; {note}", report_line(&name, cost, &motion, &options)),
                        name,
                        samples,
                    })
                }
                Goal::Optimal(cost) => {
                    let motion = match (&problem, &quintic) {
                        (Some(problem), _) => problem.optimize(cost.clone(), &options),
                        (None, Some(q)) => optimize(&arm, q, cost.clone(), &options),
                        (None, None) => Err(ReachError::InvalidSetting {
                            setting: "start and end",
                            value: 0.0,
                            requirement: "must be given as hand positions or joint postures",
                        }),
                    }
                    .map_err(reach_failure)?;
                    let samples = sample_motion(&arm, &motion, self.step).map_err(reach_failure)?;
                    Ok(Solved {
                        report: report_line(&name, cost, &motion, &options),
                        name,
                        samples,
                    })
                }
            }
        };
        let main = solve_goal(&self.goal)?;
        rows::note(&main.report);
        rows::note(&summary(&main.name, &main.samples));
        let out: Vec<Sample<N, D>> = main
            .samples
            .iter()
            .map(|s| Sample::of(&arm, s.t, s.q, s.qd, s.qdd, s.tau))
            .collect();
        // With --compare the figures are the answer: the rows go to standard output only when
        // neither -o nor --compare is given.
        if self.args.output.is_some() || self.args.compare.is_none() {
            rows::write(
                &out,
                self.args.output.as_deref(),
                &format!("{} reach", main.name),
            )?;
        }
        let Some(path) = &self.args.compare else {
            return Ok(());
        };
        let mut goals = vec![
            Goal::Jerk,
            Goal::Optimal(Criterion::TorqueChange.into()),
            Goal::Optimal(Criterion::Torque.into()),
        ];
        if problem.is_none() {
            goals[0] = Goal::Optimal(Criterion::HandJerk.into());
        }
        if muscles.is_some() {
            goals.extend(Criterion::MUSCLE.map(|c| Goal::Optimal(c.into())));
        }
        if !goals.contains(&self.goal) {
            goals.push(self.goal.clone());
        }
        let mut all = Vec::new();
        for goal in &goals {
            if *goal == self.goal {
                all.push((main.name.clone(), main.samples.clone()));
                continue;
            }
            let s = solve_goal(goal)?;
            rows::note(&s.report);
            rows::note(&summary(&s.name, &s.samples));
            all.push((s.name, s.samples));
        }
        let (first, last) = (
            &main.samples[0].hand,
            &main.samples[main.samples.len() - 1].hand,
        );
        let coords = |p: &SVector<f64, D>| {
            p.iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let title = format!(
            "Hand paths of `{}` from ({}) to ({}) m in {} s",
            info.name,
            coords(first),
            coords(last),
            units::time(self.duration)
        );
        let plot = if D == 2 {
            let mut plot = XyPlot::new(title);
            for (label, s) in &all {
                plot = plot.panel(
                    armdyn_draw::XyPanel::new(label.as_str()).path(
                        XyPath::new(
                            label.as_str(),
                            s.iter().map(|m| (m.hand[0], m.hand[1])).collect::<Vec<_>>(),
                        )
                        .with_end_markers(),
                    ),
                );
            }
            plot
        } else {
            let paths: Vec<SpatialPath> = all
                .iter()
                .map(|(label, s)| {
                    SpatialPath::new(
                        label.as_str(),
                        s.iter()
                            .map(|m| [m.hand[0], m.hand[1], m.hand[2]])
                            .collect::<Vec<_>>(),
                    )
                    .with_end_markers()
                })
                .collect();
            XyPlot::views(title, &View::ALL, &paths, Some([0.0; 3]))
        };
        output::write_via_path(path, |p| plot.save(p))?;
        let times: Vec<f64> = all[0].1.iter().map(|m| m.t).collect();
        let mut panel = Panel::new("hand speed [m/s]");
        for (label, s) in &all {
            panel = panel.series(
                label.as_str(),
                s.iter().map(|m| m.hand_speed).collect::<Vec<_>>(),
            );
        }
        let speed_path = output::with_suffix(path, "-speed");
        let speeds = TimeSeriesPlot::new("Hand speed profiles", times).panel(panel);
        output::write_via_path(&speed_path, |p| speeds.save(p))?;
        rows::note(&format!(
            "wrote {} and {}",
            path.display(),
            speed_path.display()
        ));
        Ok(())
    }
}

/// The report of an optimized motion: iterations, cost, first-order optimality and the
/// constraint violations.
fn report_line<const N: usize>(
    name: &str,
    cost: &Cost,
    motion: &OptimalMotion<N>,
    options: &OptimizeOptions,
) -> String {
    let r = motion.report();
    let unit = match cost.single() {
        Some(c) => format!(" {}", c.unit()),
        None => String::new(),
    };
    let terms = if cost.single().is_some() {
        String::new()
    } else {
        format!(
            " ({})",
            r.term_costs
                .iter()
                .map(|(c, v)| format!("{c} {} {}", units::sig(*v), c.unit()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let bounds = if options.torque_bounds.is_empty() {
        String::new()
    } else {
        format!(
            ", torque-bound excess {} N·m after {} rounds",
            units::sig(r.bound_violation),
            r.rounds
        )
    };
    let muscles = if cost.needs_muscles() {
        format!(
            ", torque balance |τ − Σ r F| {} N·m after {} rounds, reserve cost {}",
            units::sig(r.torque_balance),
            r.rounds,
            units::sig(r.reserve_cost)
        )
    } else {
        String::new()
    };
    let limits = if options.joint_limits.is_empty() {
        String::new()
    } else {
        format!(", joint-limit excess {}", units::sig(r.limit_violation))
    };
    let via = if r.via_distance > 0.0 || !options.via_points.is_empty() {
        format!(", via points missed by {} m", units::sig(r.via_distance))
    } else {
        String::new()
    };
    format!(
        "{name}: {} iterations ({} evaluations), cost {} → {}{unit}{terms}, first-order optimality ‖∇f‖ = {} ({} of the start), boundary residual {}{bounds}{limits}{via}{muscles}, constraint violation {}, dynamics residual {}, {} s",
        r.iterations,
        r.evaluations,
        units::sig(r.initial_cost),
        units::sig(r.cost),
        units::sig(r.gradient_norm),
        units::sig(r.relative_gradient),
        units::sig(r.boundary_residual),
        units::sig(r.constraint_violation()),
        units::sig(r.dynamics_residual),
        units::wall(r.wall_time.as_secs_f64())
    )
}

/// `armdyn optimize` on a model with muscles.
struct MuscleJob(Job);

impl crate::muscles::MuscleTask for MuscleJob {
    type Output = ();

    fn run<A, const D: usize, const N: usize, const K: usize, const MR: usize, const ME: usize>(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + MotionArm<N, D> + Copy,
    {
        let job = self.0;
        if tendon == Tendon::Elastic {
            rows::note(
                "the muscle criteria take the tendons as rigid (as static optimization does); \
                 the model's tendons are elastic",
            );
        }
        let muscle = job.muscle.clone();
        let skeleton = arm.skeleton;
        match job.args.field.parse::<D>(info)? {
            Some(field) => {
                let on = FieldArm::new(skeleton, field);
                let in_field = MuscleDrivenArm {
                    skeleton: on,
                    muscles: arm.muscles.clone(),
                    activation: arm.activation,
                };
                let solver = |cost: &Cost, start: &dyn Trajectory<N>, options: &OptimizeOptions| {
                    muscle_solve(&in_field, cost, start, options, &muscle)
                };
                job.solve_on::<_, _, N, D>(on, skeleton, &[], info, Some(&solver))
            }
            None => {
                let solver = |cost: &Cost, start: &dyn Trajectory<N>, options: &OptimizeOptions| {
                    muscle_solve(&arm, cost, start, options, &muscle)
                };
                job.solve_on::<_, _, N, D>(skeleton, skeleton, &[], info, Some(&solver))
            }
        }
    }
}

/// A muscle criterion's optimum and its muscles' report: peak activation, the excitations
/// that activation dynamics need, and the reserves or the torque balance.
fn muscle_solve<S, const N: usize, const K: usize, const D: usize>(
    arm: &MuscleDrivenArm<S, MusclePath<N>, N, K>,
    cost: &Cost,
    start: &dyn Trajectory<N>,
    options: &OptimizeOptions,
    muscle: &MuscleOptions,
) -> Result<(OptimalMotion<N>, String), Failure>
where
    S: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
{
    let m = optimize_muscles::<_, _, _, N, K, D>(arm, start, cost.clone(), options, muscle)
        .map_err(reach_failure)?;
    let names = m.names();
    let peak = m.peak_activation();
    let (low, high) = m.excitation_range();
    let mut text = format!(
        "muscles: peak activation {} ({} at t = {} s); excitations from {} ({} at t = {} s) to {} ({} at t = {} s)",
        units::sig(peak.value),
        names[peak.index],
        units::time(peak.time),
        units::sig(low.value),
        names[low.index],
        units::time(low.time),
        units::sig(high.value),
        names[high.index],
        units::time(high.time),
    );
    if !m.realizable() {
        text.push_str(
            ", outside [0, 1]: activation dynamics cannot follow these activations exactly (a \
             muscle switches off faster than its deactivation time constant allows)",
        );
    }
    let reserve = m.largest_reserve();
    if let Some(rho) = muscle.reserve {
        text.push_str(&format!(
            "; reserve actuators (ρ = {} N·m): largest {} N·m at joint {} (t = {} s)",
            armdyn_model::human(rho),
            units::sig(reserve.value),
            reserve.index + 1,
            units::time(reserve.time)
        ));
    }
    Ok((m.motion().clone(), text))
}

/// The discretized torque-change and torque costs of a motion, for the minimum-jerk report.
fn criteria_costs<A, P, const N: usize, const D: usize>(
    arm: &A,
    motion: &P,
    intervals: usize,
) -> Result<String, Failure>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
    P: armdyn_plan::Trajectory<N>,
{
    let cost = Cost::new(&[(Criterion::TorqueChange, 1.0), (Criterion::Torque, 1.0)])
        .map_err(reach_failure)?;
    let (_, terms) = discrete_costs(arm, motion, cost, intervals, 1e-2).map_err(reach_failure)?;
    Ok(terms
        .iter()
        .map(|(c, v)| format!("{c} cost {} {}", units::sig(*v), c.unit()))
        .collect::<Vec<_>>()
        .join(", "))
}

fn summary<const N: usize, const D: usize>(name: &str, samples: &[MotionSample<N, D>]) -> String {
    let dev = path_deviation(samples);
    let peak = peak_speed(samples);
    format!(
        "{name}: hand path deviates from the straight line by at most {} m ({} % of {} m); peak speed {} m/s at t = {} s",
        units::sig(dev.max_distance),
        units::sig(100.0 * dev.relative),
        units::sig(dev.distance),
        units::sig(peak.speed),
        units::time(peak.time)
    )
}
