//! `armdyn track`: a controller follows a plan in closed loop, `ẋ = f(x, τ(t, x, x_d(t)))`.

use std::path::PathBuf;

use armdyn_control::{ComputedTorque, Gains, HandPd, JointPd, TrackingErrors};
use armdyn_plan::{HandOf, Reference, Trajectory};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::{HandKinematics, TorqueInput};
use armdyn_sim::{Sample as Row, SampleSink};
use clap::{Args, ValueEnum};

use crate::arms::ArmInfo;
use crate::failure::Failure;
use crate::integrate::{self, Integrate, IntegratorArgs};
use crate::motion::MotionTask;
use crate::output;
use crate::plan::{self, MotionArm, PlanArgs};
use crate::rows::{self, RowError, RowLimit, RowWriter};
use crate::simulate::joint_vector;
use crate::units::{self, Measure};

/// The controllers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Joint PD: τ = Kp (q_d − q) + Kd (q̇_d − q̇); gains in N·m/rad and N·m·s/rad (N/m
    /// and N·s/m for prismatic joints; default 100, 20). Sags under gravity.
    Pd,
    /// Joint PD plus the model's gravity G(q).
    PdGravity,
    /// Computed torque: τ = M(q) (q̈_d + Kd ė + Kp e) + C + G + D, e = q_d − q; the error obeys
    /// ë + Kd ė + Kp e = 0. Gains in 1/s² and 1/s (default 100, 20: critically damped at
    /// 10 rad/s).
    ComputedTorque,
    /// Hand PD: τ = Jᵀ (Kp (x_d − x) + Kd (ẋ_d − ẋ)) + G(q), gains in N/m and N·s/m along x
    /// and y, and z for spatial models (default 1000, 100).
    HandPd,
}

/// Options of `armdyn track`.
#[derive(Args, Debug, Clone)]
pub struct TrackCommand {
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub plan: PlanArgs,
    #[command(flatten)]
    pub chain: crate::spatial::ChainArgs,
    /// The controller.
    #[arg(long, value_enum, default_value_t = ControllerArg::ComputedTorque)]
    pub controller: ControllerArg,
    /// Proportional gains: one per joint (for hand-pd one per hand axis: x,y, or x,y,z for
    /// spatial models), or one for all.
    #[arg(long, value_name = "GAINS", allow_hyphen_values = true)]
    pub kp: Option<String>,
    /// Derivative gains: one per joint (one per hand axis for hand-pd), or one for all.
    #[arg(long, value_name = "GAINS", allow_hyphen_values = true)]
    pub kd: Option<String>,
    /// Initial joint coordinates (rad, or m for prismatic joints; default: the plan's start,
    /// so the error starts at zero).
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Initial joint rates (default: the plan's, zero).
    #[arg(long, value_name = "RATES", allow_hyphen_values = true)]
    pub qd0: Option<String>,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    /// Output interval in s.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value = "0.01",
        allow_hyphen_values = true
    )]
    pub dt: String,
    /// End time in s (default: the end of the plan; later the controller holds the end).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub t_end: Option<String>,
    /// Write the CSV of the actual motion to this file instead of standard output. After the
    /// trajectory columns come the plan's `q_d1…` and `qd_d1…` at each row's time.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub limit: RowLimit,
    #[command(flatten)]
    pub field: crate::field::FieldArgs,
}

fn gains<const D: usize>(
    args: &TrackCommand,
    defaults: (f64, f64),
    what: &str,
) -> Result<Gains<D>, Failure> {
    let one = |option: &str, text: &Option<String>, default: f64| -> Result<_, Failure> {
        match text {
            None => Ok(SVector::<f64, D>::repeat(default)),
            Some(t) => {
                let v = units::vector(option, t, Measure::Number, D, what, true)
                    .map_err(|e| Failure::input(e.to_string()))?;
                Ok(SVector::from_iterator(v))
            }
        }
    };
    let kp = one("--kp", &args.kp, defaults.0)?;
    let kd = one("--kd", &args.kd, defaults.1)?;
    Gains::new(kp, kd).map_err(|e| Failure::input(format!("--kp/--kd: {e}")))
}

/// Writes the rows and keeps the largest errors against the reference as they pass.
struct Tracking<'a, A, R, const N: usize, const D: usize> {
    writer: &'a mut RowWriter<N, D>,
    arm: &'a A,
    reference: &'a R,
    errors: TrackingErrors,
    /// Per joint, the largest |q − q_ref| (rad or m) and when it occurs (s).
    per_joint: [(f64, f64); N],
    /// The row's desired coordinates and rates, `q_d1…q_dN, qd_d1…qd_dN` (reused).
    desired: Vec<f64>,
}

/// The columns a tracking run writes after the trajectory's: the plan's coordinates
/// `q_d1…q_dn` and rates `qd_d1…qd_dn` at each row's time.
fn desired_columns(n: usize) -> Vec<String> {
    let q = (1..=n).map(|i| format!("q_d{i}"));
    q.chain((1..=n).map(|i| format!("qd_d{i}"))).collect()
}

impl<A, R, const N: usize, const D: usize> SampleSink<N, D> for Tracking<'_, A, R, N, D>
where
    A: HandKinematics<f64, N, D>,
    R: Trajectory<N>,
{
    type Error = RowError;
    fn push(&mut self, s: &Row<N, D>) -> Result<(), RowError> {
        let desired = self.reference.sample(s.t);
        self.desired.clear();
        self.desired.extend(desired.position.iter());
        self.desired.extend(desired.velocity.iter());
        self.writer.push_with(s, &self.desired)?;
        self.errors.add(self.arm, self.reference, s.t, &s.q);
        let error = s.q - desired.position;
        for (worst, e) in self.per_joint.iter_mut().zip(error.iter()) {
            // A NaN error counts as the largest.
            if e.abs() > worst.0 || (e.is_nan() && !worst.0.is_nan()) {
                *worst = (e.abs(), s.t);
            }
        }
        Ok(())
    }
}

impl TrackCommand {
    fn go<J, A, C, const N: usize, const D: usize>(
        &self,
        arm: A,
        info: &ArmInfo,
        reference: &Reference<A, N, D>,
        controller: &C,
        (t_end, dt): (f64, f64),
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: MotionArm<N, D>,
        C: TorqueInput<f64, N>,
    {
        let start = reference.sample(0.0);
        let q0 = joint_vector::<N>("--q0", self.q0.as_deref(), Measure::Angle, info, false)?
            .unwrap_or(start.position);
        let qd0 = joint_vector::<N>("--qd0", self.qd0.as_deref(), Measure::Rate, info, false)?
            .unwrap_or(start.velocity);
        let method = self.integrator.method()?;
        integrate::check_rows(&self.limit, method, t_end, dt)?;
        // A hand force field adds its Jᵀ F to the controller's torques (the τ columns hold the
        // sum).
        let controller = crate::field::Fielded::new(&arm, controller, self.field.parse::<D>(info)?);
        let mut writer =
            RowWriter::<N, D>::with_columns(self.output.as_deref(), desired_columns(N))?;
        let mut tracking = Tracking {
            writer: &mut writer,
            arm: &arm,
            reference,
            errors: TrackingErrors::default(),
            per_joint: [(0.0, 0.0); N],
            desired: Vec::with_capacity(2 * N),
        };
        let result = integrate::run::<J, _, _, _, N, D>(
            &arm,
            &controller,
            &q0,
            &qd0,
            method,
            t_end,
            dt,
            &mut tracking,
        );
        let e = tracking.errors;
        let per_joint = tracking.per_joint;
        let name = self
            .controller
            .to_possible_value()
            .map(|v| v.get_name().to_owned())
            .unwrap_or_default();
        let what = format!("tracked with {name}");
        integrate::finish(&what, result, writer, &method, false)?;
        // Each joint in its own unit: a prismatic joint's error is a length, a revolute
        // one's an angle (also in degrees).
        let joints: Vec<String> = per_joint
            .iter()
            .enumerate()
            .map(|(j, (err, t))| {
                let value = if plan::joint_unit(info, j) == "m" {
                    format!("{} m", units::sig(*err))
                } else {
                    format!(
                        "{} rad ({}°)",
                        units::sig(*err),
                        units::sig(err.to_degrees())
                    )
                };
                format!("q{} {value} at t = {} s", j + 1, units::time(*t))
            })
            .collect();
        let free = if matches!(self.controller, ControllerArg::HandPd) {
            " (hand-pd tracks the hand: a redundant joint may drift from the reference's)"
        } else {
            ""
        };
        rows::note(&format!(
            "max hand error {} m at t = {} s; max joint errors{free}: {}",
            units::sig(e.hand),
            units::time(e.hand_time),
            joints.join(", ")
        ));
        Ok(())
    }
}

/// Planar and spatial arms alike; spatial chains run on their compiled equations, hand PD
/// with the rows x, y, z of the tip's Jacobian.
impl MotionTask for TrackCommand {
    fn run<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: MotionArm<N, D>,
    {
        self.track::<J, A, N, D>(arm, info)
    }
}

impl TrackCommand {
    fn track<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: MotionArm<N, D>,
    {
        let reference = plan::reference::<A, N, D>(&self.plan, arm, info)?;
        let input = |e: units::ArgError| Failure::input(e.to_string());
        let dt = units::positive("--dt", &self.dt, Measure::Time).map_err(input)?;
        let t_end = match &self.t_end {
            Some(t) => units::positive("--t-end", t, Measure::Time).map_err(input)?,
            None => reference.duration(),
        };
        if t_end <= 0.0 {
            return Err(Failure::input(
                "the plan has zero duration; give --t-end to hold its point",
            ));
        }
        let joints = format!("model `{}` ({N} joints)", info.name);
        let span = (t_end, dt);
        match self.controller {
            ControllerArg::Pd | ControllerArg::PdGravity => {
                let mut c =
                    JointPd::new(arm, &reference, gains::<N>(&self, (100.0, 20.0), &joints)?);
                if self.controller == ControllerArg::PdGravity {
                    c = c.with_gravity_compensation();
                }
                self.go::<J, _, _, N, D>(arm, info, &reference, &c, span)
            }
            ControllerArg::ComputedTorque => {
                let c = ComputedTorque::new(
                    arm,
                    &reference,
                    gains::<N>(&self, (100.0, 20.0), &joints)?,
                );
                self.go::<J, _, _, N, D>(arm, info, &reference, &c, span)
            }
            ControllerArg::HandPd => {
                let what = format!("hand-pd ({} of the hand)", A::AXES);
                let g = gains::<D>(&self, (1000.0, 100.0), &what)?;
                match reference.hand_path() {
                    Some(path) => {
                        let c = HandPd::new(arm, path, g).with_gravity_compensation();
                        self.go::<J, _, _, N, D>(arm, info, &reference, &c, span)
                    }
                    None => {
                        let hand = HandOf::<_, _, N, D>::new(arm, &reference);
                        let c = HandPd::new(arm, hand, g).with_gravity_compensation();
                        self.go::<J, _, _, N, D>(arm, info, &reference, &c, span)
                    }
                }
            }
        }
    }
}

/// Runs `armdyn track`.
pub fn run(args: TrackCommand) -> Result<(), Failure> {
    output::check("-o", args.output.as_deref(), &[])?;
    output::distinct(
        &[("-o", args.output.as_deref())],
        &[("the model", output::model_file(&args.model))],
    )?;
    let output = args.output.clone();
    let (model, chain) = (args.model.clone(), args.chain.clone());
    plan::on_any_arm(&model, &chain, output.as_deref(), "track", args)
}
