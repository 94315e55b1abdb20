//! `armdyn plan`: a reference motion in joint or hand space, with the torques it takes.
//!
//! The plan options are shared by `plan`, `track` and `inverse`. Planar arms (`D = 2`, the
//! generated code) and spatial chains (`D = 3`, the runtime's `SpatialChain`) run the same
//! generic bodies through [`MotionArm`].

use std::path::PathBuf;

use armdyn_plan::{
    HandPlan, JointLimits, JointSpec, Limits, Path, PlanError, PointToPoint, Profile, Reference,
    Trajectory, ViaPoints,
};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{ArmDynamics, HandKinematics};
use armdyn_sim::{Method, Sample, SimOptions};
use clap::{Args, ValueEnum};

use crate::arms::{self, ArmInfo};
use crate::failure::Failure;
use crate::motion::{Motion, MotionTask};
use crate::output;
use crate::rows::{self, RowLimit};
use crate::simulate::joint_vector;
use crate::units::{self, Measure};

/// The arms the motion commands run on (planar, `D = 2`, and the runtime's spatial chain,
/// `D = 3`), with their inverse kinematics: `armdyn_plan::MotionArm`.
pub use armdyn_plan::MotionArm;

/// The kinds and limits of a model's joints, for the inverse-kinematics policy of
/// [`MotionArm::ik`] and [`armdyn_plan::default_seed`] (none for planar models).
pub fn joint_specs(info: &ArmInfo) -> Vec<JointSpec> {
    info.joints
        .iter()
        .map(|j| JointSpec {
            prismatic: j.prismatic,
            lower: j.lower,
            upper: j.upper,
        })
        .collect()
}

/// The joint limits of a spatial model's joints (none for planar models). The model loaders
/// have checked them (finite, lower ≤ upper).
pub fn joint_limits<const N: usize>(info: &ArmInfo) -> JointLimits<N> {
    armdyn_plan::joint_limits::<N>(&joint_specs(info))
}

/// How joint `j` (0-based) is named in messages: `q2`, with the model's joint name for
/// spatial models (`q2 (joint `shoulder_lift`)`).
pub fn joint_name(info: &ArmInfo, j: usize) -> String {
    match info.joints.get(j) {
        Some(joint) => format!("q{} (joint `{}`)", j + 1, joint.name),
        None => format!("q{}", j + 1),
    }
}

/// The unit of joint `j`'s coordinate: m for prismatic joints, rad for the others.
pub fn joint_unit(info: &ArmInfo, j: usize) -> &'static str {
    match info.joints.get(j) {
        Some(joint) if joint.prismatic => "m",
        _ => "rad",
    }
}

/// A plan that leaves the joint limits, as a failure naming the joint, the time and the value.
pub fn limit_failure(info: &ArmInfo, e: PlanError) -> Failure {
    match e {
        PlanError::JointLimit {
            joint,
            time,
            value,
            lower,
            upper,
        } => {
            let unit = joint_unit(info, joint);
            let (side, bound) = if value < lower {
                ("lower", lower)
            } else {
                ("upper", upper)
            };
            Failure::input(format!(
                "the plan leaves the joint limits of model `{}`: {} = {} {unit} at t = {} s is \
                 beyond its {side} limit {} {unit} (limits [{}, {}] {unit})",
                info.name,
                joint_name(info, joint),
                units::sig(value),
                units::time(time),
                armdyn_model::human(bound),
                armdyn_model::human(lower),
                armdyn_model::human(upper)
            ))
        }
        e => plan_error(e),
    }
}

/// The velocity profile of a point-to-point motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProfileArg {
    /// s(τ) = 3τ² − 2τ³: zero velocity at both ends.
    Cubic,
    /// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (minimum jerk): zero velocity and acceleration at both ends.
    Quintic,
}

/// The plan options.
#[derive(Args, Debug, Clone, Default)]
pub struct PlanArgs {
    /// Start joint coordinates, one per joint: angles in radians (0.5, 1.2rad) or degrees
    /// (30deg), prismatic joints in m.
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub from: Option<String>,
    /// End joint coordinates, one per joint.
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub to: Option<String>,
    /// Start hand position in m (or with cm, mm): a straight hand path, mapped to the joints
    /// by inverse kinematics. Planar models: x,y, x to the right, y up, the base at (0, 0).
    /// Spatial models: x,y,z in their base frame; inverse kinematics keeps their joint limits.
    #[arg(
        long,
        value_name = "X,Y[,Z]",
        allow_hyphen_values = true,
        conflicts_with_all = ["from", "to"]
    )]
    pub hand_from: Option<String>,
    /// End hand position x,y (spatial models: x,y,z) in m.
    #[arg(long, value_name = "X,Y[,Z]", allow_hyphen_values = true, conflicts_with_all = ["from", "to"])]
    pub hand_to: Option<String>,
    /// A via point (repeatable), in the plan's space (joint coordinates, or the hand's x,y — x,y,z for spatial models — with --hand-from),
    /// optionally at a time: `--via 45deg,30deg@0.8`. Without times the via points are spread
    /// evenly over --duration. The plan becomes a C² cubic spline through start, via points
    /// and end, at rest at both ends.
    #[arg(long, value_name = "POINT[@SECONDS]", allow_hyphen_values = true)]
    pub via: Vec<String>,
    /// Velocity profile of a point-to-point plan (default quintic). Not for via-point plans,
    /// which are cubic splines.
    #[arg(long, value_enum)]
    pub profile: Option<ProfileArg>,
    /// Duration of the motion in s.
    #[arg(
        long,
        value_name = "SECONDS",
        allow_hyphen_values = true,
        conflicts_with = "max_velocity"
    )]
    pub duration: Option<String>,
    /// Instead of --duration: the shortest motion whose speed stays within this limit — for
    /// joint plans every joint's rate (rad/s, or deg/s; m/s for prismatic joints), for hand
    /// plans the hand's speed (m/s).
    #[arg(long, value_name = "RATE", allow_hyphen_values = true)]
    pub max_velocity: Option<String>,
    /// With --max-velocity (or alone): also keep every joint's acceleration (rad/s², or
    /// deg/s^2; m/s² for prismatic joints), or the hand's (m/s²), within this limit.
    #[arg(
        long,
        value_name = "ACCELERATION",
        allow_hyphen_values = true,
        conflicts_with = "duration"
    )]
    pub max_acceleration: Option<String>,
    /// Hand plans: joint angles near the wanted posture; inverse kinematics starts there and
    /// so picks the elbow branch (default 30deg at every joint; for spatial models at every
    /// revolute joint whose limits allow it, else the middle of the joint's range).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub seed: Option<String>,
}

impl PlanArgs {
    /// Whether any plan option is given.
    pub fn given(&self) -> bool {
        self.from.is_some()
            || self.to.is_some()
            || self.hand_from.is_some()
            || self.hand_to.is_some()
            || !self.via.is_empty()
            || self.profile.is_some()
            || self.duration.is_some()
            || self.max_velocity.is_some()
            || self.max_acceleration.is_some()
            || self.seed.is_some()
    }
}

fn input(e: units::ArgError) -> Failure {
    Failure::input(e.to_string())
}

/// A point in the plan's space: `D` values of `quantity`.
fn point<const D: usize>(
    option: &str,
    text: &str,
    quantity: Measure,
    what: &str,
) -> Result<SVector<f64, D>, Failure> {
    let values = units::vector(option, text, quantity, D, what, false).map_err(input)?;
    Ok(SVector::from_iterator(values))
}

/// The quantities of a plan's positions, velocities and accelerations.
struct Space<'a> {
    position: Measure,
    velocity: Measure,
    acceleration: Measure,
    /// What a point must match, for messages ("model `x` (2 joints)", "a hand position").
    what: &'a str,
    from: &'static str,
    to: &'static str,
}

fn plan_error(e: PlanError) -> Failure {
    Failure::input(format!("cannot plan the motion: {e}"))
}

/// The path from `from` to `to` (via the `--via` points) in `D` coordinates.
fn path<const D: usize>(
    args: &PlanArgs,
    from: SVector<f64, D>,
    to: SVector<f64, D>,
    space: &Space<'_>,
) -> Result<Path<D>, Failure> {
    let duration = match &args.duration {
        Some(text) => Some(units::positive("--duration", text, Measure::Time).map_err(input)?),
        None => None,
    };
    if !args.via.is_empty() {
        if args.profile.is_some() {
            return Err(Failure::input(
                "--profile: a via-point plan is a C² cubic spline; --profile applies to \
                 point-to-point plans (without --via)",
            ));
        }
        if args.max_velocity.is_some() || args.max_acceleration.is_some() {
            return Err(Failure::input(
                "--max-velocity/--max-acceleration: a via-point plan needs --duration (the \
                 time of the end point)",
            ));
        }
        let total = duration.ok_or_else(|| {
            Failure::input("--via: a via-point plan needs --duration (the time of the end point)")
        })?;
        let mut knots = vec![(0.0, from)];
        let count = args.via.len();
        let mut timed = None;
        for (i, text) in args.via.iter().enumerate() {
            let (point_text, time) = match text.split_once('@') {
                Some((p, t)) => {
                    let t = units::positive("--via", t, Measure::Time).map_err(input)?;
                    (p, Some(t))
                }
                None => (text.as_str(), None),
            };
            if timed.is_some_and(|was| was != time.is_some()) {
                return Err(Failure::input(format!(
                    "--via `{text}`: give a time (@SECONDS) to every via point or to none"
                )));
            }
            timed = Some(time.is_some());
            let t = time.unwrap_or(total * (i + 1) as f64 / (count + 1) as f64);
            if t >= total {
                return Err(Failure::input(format!(
                    "--via `{text}`: at t = {} s, not before the end of the plan (--duration {} s)",
                    units::time(t),
                    units::time(total)
                )));
            }
            let p = point::<D>("--via", point_text, space.position, space.what)?;
            knots.push((t, p));
        }
        knots.push((total, to));
        return ViaPoints::new(&knots)
            .map(Path::Via)
            .map_err(|e| Failure::input(format!("--via: {e}")));
    }
    let profile = match args.profile.unwrap_or(ProfileArg::Quintic) {
        ProfileArg::Cubic => Profile::Cubic,
        ProfileArg::Quintic => Profile::Quintic,
    };
    if let Some(duration) = duration {
        return PointToPoint::new(profile, from, to, duration)
            .map(Path::PointToPoint)
            .map_err(plan_error);
    }
    let v = match &args.max_velocity {
        Some(t) => units::positive("--max-velocity", t, space.velocity).map_err(input)?,
        None => f64::INFINITY,
    };
    let a = match &args.max_acceleration {
        Some(t) => {
            Some(units::positive("--max-acceleration", t, space.acceleration).map_err(input)?)
        }
        None => None,
    };
    if args.max_velocity.is_none() && a.is_none() {
        return Err(Failure::input(
            "the plan needs its timing: give --duration SECONDS, or --max-velocity (and \
             --max-acceleration)",
        ));
    }
    if from == to {
        return Err(Failure::input(format!(
            "{} and {} are the same point: the plan has no motion to time; give --duration",
            space.from, space.to
        )));
    }
    let plan = if space.position == Measure::Length {
        PointToPoint::with_speed_limit(profile, from, to, v, a)
    } else {
        let mut limits = Limits::uniform_velocity(v);
        if let Some(a) = a {
            limits = limits.with_acceleration(SVector::repeat(a));
        }
        PointToPoint::with_limits(profile, from, to, &limits)
    };
    plan.map(Path::PointToPoint).map_err(plan_error)
}

/// Builds the reference the plan options describe for `arm`, planar or spatial: joint paths
/// checked against the joint limits, hand paths in `D` coordinates through inverse
/// kinematics within them.
pub fn reference<A, const N: usize, const D: usize>(
    args: &PlanArgs,
    arm: A,
    info: &ArmInfo,
) -> Result<Reference<A, N, D>, Failure>
where
    A: MotionArm<N, D>,
{
    let axes = A::AXES.to_uppercase();
    if args.hand_from.is_some() || args.hand_to.is_some() {
        let (Some(hand_from), Some(hand_to)) = (&args.hand_from, &args.hand_to) else {
            return Err(Failure::input(format!(
                "a hand plan needs both --hand-from {axes} and --hand-to {axes} (in m)"
            )));
        };
        let what = format!("a hand position ({}) of model `{}`", A::AXES, info.name);
        let space = Space {
            position: Measure::Length,
            velocity: Measure::Speed,
            acceleration: Measure::LinearAcceleration,
            what: &what,
            from: "--hand-from",
            to: "--hand-to",
        };
        let from = point::<D>("--hand-from", hand_from, Measure::Length, space.what)?;
        let to = point::<D>("--hand-to", hand_to, Measure::Length, space.what)?;
        let path = path(args, from, to, &space)?;
        let seed = joint_vector::<N>("--seed", args.seed.as_deref(), Measure::Angle, info, true)?
            .unwrap_or_else(|| armdyn_plan::default_seed::<N>(&joint_specs(info)));
        let solver = arm
            .ik(&joint_specs(info))
            .map_err(|e| Failure::input(format!("inverse kinematics: {e}")))?;
        let plan = HandPlan::new(arm, solver, path, seed).map_err(|e| {
            Failure::input(format!(
                "--hand-from/--hand-to: the hand path cannot be followed: {e}"
            ))
        })?;
        return Ok(Reference::Hand(Box::new(plan)));
    }
    if args.seed.is_some() {
        return Err(Failure::input(
            "--seed picks the inverse-kinematics branch of hand plans (--hand-from/--hand-to); \
             a joint plan starts at --from",
        ));
    }
    let (Some(from_text), Some(to_text)) = (&args.from, &args.to) else {
        return Err(Failure::input(format!(
            "the plan needs its end points: --from ANGLES --to ANGLES (joint space), or \
             --hand-from {axes} --hand-to {axes} (hand space)"
        )));
    };
    let what = format!("model `{}` ({N} joints)", info.name);
    let space = Space {
        position: Measure::Angle,
        velocity: Measure::Rate,
        acceleration: Measure::Acceleration,
        what: &what,
        from: "--from",
        to: "--to",
    };
    let from = point::<N>("--from", from_text, Measure::Angle, &what)?;
    let to = point::<N>("--to", to_text, Measure::Angle, &what)?;
    let path = path(args, from, to, &space)?;
    // Every millisecond (at most 10⁵ samples), and the end.
    let step = (path.duration() / 1e5).max(1e-3);
    joint_limits::<N>(info)
        .check(&path, step)
        .map_err(|e| limit_failure(info, e))?;
    Ok(Reference::Joint(path))
}

/// The row of a reference at `t` with the torques it takes (inverse dynamics with the
/// reference's exact derivatives), its energies and hand position.
pub fn reference_row<A, const N: usize, const D: usize>(
    arm: &A,
    reference: &Reference<A, N, D>,
    t: f64,
) -> Result<Sample<N, D>, Failure>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
{
    let s = reference.try_sample(t).map_err(|e| {
        Failure::input(format!(
            "the hand path cannot be followed at t = {} s: {e}",
            units::time(t)
        ))
    })?;
    let tau = arm.inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
    Ok(Sample::of(
        arm,
        t,
        s.position,
        s.velocity,
        s.acceleration,
        tau,
    ))
}

/// `--dt`, `--t-end` and `-o` of `plan`.
#[derive(Args, Debug, Clone)]
pub struct PlanOutputArgs {
    /// Output interval in s (default 0.01).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub dt: Option<String>,
    /// Last output time in s (default: the end of the plan; later rows hold the end at rest).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub t_end: Option<String>,
    /// Write the CSV to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub limit: RowLimit,
}

impl PlanOutputArgs {
    /// `(t_end, dt)` for a plan of `duration` s.
    pub fn parse(&self, duration: f64) -> Result<(f64, f64), Failure> {
        let dt = units::positive("--dt", self.dt.as_deref().unwrap_or("0.01"), Measure::Time)
            .map_err(input)?;
        let t_end = match &self.t_end {
            Some(t) => units::positive("--t-end", t, Measure::Time).map_err(input)?,
            None => duration,
        };
        Ok((t_end, dt))
    }
}

/// Options of `armdyn plan`.
#[derive(Args, Debug, Clone)]
pub struct PlanCommand {
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub plan: PlanArgs,
    #[command(flatten)]
    pub out: PlanOutputArgs,
    #[command(flatten)]
    pub chain: crate::spatial::ChainArgs,
}

impl MotionTask for PlanCommand {
    fn run<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: MotionArm<N, D>,
    {
        self.plan::<A, N, D>(arm, info)
    }
}

impl PlanCommand {
    fn plan<A: MotionArm<N, D>, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        let reference = reference::<A, N, D>(&self.plan, arm, info)?;
        write_reference(&arm, &reference, &self.out, info)
    }
}

/// Writes the rows of a reference and a summary line.
pub fn write_reference<A, const N: usize, const D: usize>(
    arm: &A,
    reference: &Reference<A, N, D>,
    out: &PlanOutputArgs,
    info: &ArmInfo,
) -> Result<(), Failure>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
{
    let duration = reference.duration();
    let (t_end, dt) = out.parse(duration)?;
    let grid = SimOptions::new(Method::Rk4 { dt }, t_end, dt);
    let count = grid
        .output_count()
        .map_err(|e| Failure::input(format!("--t-end/--dt: {e}")))?;
    out.limit.check(count, t_end, dt)?;
    let times = grid
        .output_time_iter()
        .map_err(|e| Failure::input(format!("--t-end/--dt: {e}")))?;
    let what = format!("planned {}", info.name);
    let rows = rows::write_each(
        times,
        |t| reference_row(arm, reference, t),
        out.output.as_deref(),
        &what,
    )?;
    rows::note(&format!(
        "{what}: {} s, {} rows, largest torque {} N·m",
        units::time(duration),
        rows.rows,
        units::sig(rows.peak_torque)
    ));
    Ok(())
}

/// Runs `task` on the model `arg` names, planar or spatial (a `.urdf` file's chain as `chain`
/// selects), with the sidecar of `output` (`command` names the command): the planar model,
/// or the spatial chain as a `[[joints]]` file.
pub fn on_any_arm<T: MotionTask>(
    arg: &str,
    chain: &crate::spatial::ChainArgs,
    output: Option<&std::path::Path>,
    command: &str,
    task: T,
) -> Result<(), Failure> {
    let origin = arms::origin(arg);
    let before = crate::sidecar::stamp(output);
    let model = match crate::spatial::load(arg, chain)? {
        crate::spatial::Loaded::Planar(model) => model,
        crate::spatial::Loaded::Spatial(model) => {
            let result = arms::with_spatial_arm(&model, &origin, Motion(task));
            return crate::sidecar::record(output, &model, command, before, result);
        }
    };
    let result = arms::with_arm(&model, &origin, Motion(task));
    crate::sidecar::record(output, &model, command, before, result)
}

/// Runs `armdyn plan`.
pub fn run(args: PlanCommand) -> Result<(), Failure> {
    output::check("-o", args.out.output.as_deref(), &[])?;
    output::distinct(
        &[("-o", args.out.output.as_deref())],
        &[("the model", output::model_file(&args.model))],
    )?;
    let output = args.out.output.clone();
    let chain = args.chain.clone();
    let model = args.model.clone();
    on_any_arm(&model, &chain, output.as_deref(), "plan", args)
}
