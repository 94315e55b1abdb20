//! `armdyn experiment force-field`: Shadmehr & Mussa-Ivaldi (1994)'s internal-model
//! experiment on a two-link arm — centre-out reaches to eight targets under a joint impedance
//! controller, in the null field, in the viscous field with the null field's feedforward
//! (before adaptation), with the field's internal model in the feedforward (after adaptation),
//! and the after-effect (field off, internal model kept).

use std::path::PathBuf;

use armdyn_control::HandField;
use armdyn_draw::{XyPanel, XyPath, XyPlot};
use armdyn_model::AngleConvention;
use armdyn_plan::{DlsIk, Elbow, HandPlan, PointToPoint, Profile, Trajectory, TwoLinkIk};
use armdyn_runtime::nalgebra::{Matrix2, SVector, Vector2};
use armdyn_runtime::{ArmDynamics, HandKinematics};
use armdyn_sim::{Method, SimOptions, simulate};

use crate::arms::{self, ArmInfo, Task};
use crate::failure::Failure;
use crate::field::FieldArgs;
use crate::output;
use crate::rows;
use crate::spatial::{self, ChainArgs, Loaded};
use crate::units::{self, Measure};
use armdyn_generated::select::GeneratedArm;

/// The experiments.
#[derive(clap::Subcommand)]
pub enum Experiment {
    /// Centre-out reaches in a hand force field (Shadmehr & Mussa-Ivaldi 1994): null field,
    /// field before adaptation, field with its internal model, after-effect.
    ForceField(ForceFieldArgs),
}

/// Arguments of `armdyn experiment force-field`.
#[derive(clap::Args)]
pub struct ForceFieldArgs {
    /// A two-link planar model file or shipped model name. Default: two_link (the lecture's
    /// arm, not the paper's subjects': their arm parameters are not shipped, since they could
    /// not be checked against the paper here), moving in a horizontal plane (g = 0), read from
    /// above with +x to the right and +y forward away from the body (the paper's axes), the
    /// shoulder at the origin.
    #[arg(value_name = "MODEL")]
    model: Option<String>,
    /// The centre of the eight targets, `x,y` in m.
    #[arg(long, default_value = "0.1,0.45", allow_hyphen_values = true)]
    centre: String,
    /// The distance of the targets from the centre, m.
    #[arg(long, default_value = "0.1")]
    distance: String,
    /// The duration of each minimum-jerk reach, s.
    #[arg(long, default_value = "0.5")]
    duration: String,
    /// The field during the "field" conditions (see `simulate --field`). Default: `shadmehr`.
    #[command(flatten)]
    field: FieldArgs,
    /// The figure of the four conditions' hand paths (.png or .svg).
    #[arg(long, value_name = "FILE")]
    figure: Option<PathBuf>,
    #[command(flatten)]
    chain: ChainArgs,
}

/// Shadmehr & Mussa-Ivaldi (1994)'s joint stiffness `K` (N·m/rad) and viscosity `V`
/// (N·m·s/rad), with the published signs (values as cited for the paper, not re-checked
/// against its text here): their controller adds `K (q − q_d) + V (q̇ − q̇_d)`, so the
/// negative-definite matrices restore. In armdyn's sign of a PD controller,
/// `τ = Kp (q_d − q) + Kd (q̇_d − q̇)`, that is `Kp = −K`, `Kd = −V`.
pub const STIFFNESS: [[f64; 2]; 2] = [[-15.0, -6.0], [-6.0, -16.0]];
/// See [`STIFFNESS`].
pub const VISCOSITY: [[f64; 2]; 2] = [[-2.3, -0.9], [-0.9, -2.4]];

/// The four conditions.
const CONDITIONS: [(&str, bool, bool); 4] = [
    ("null field", false, false),
    ("field, null-field feedforward", true, false),
    ("field, internal model", true, true),
    ("after-effect", false, true),
];

/// Runs `armdyn experiment`.
pub fn run(experiment: Experiment) -> Result<(), Failure> {
    let Experiment::ForceField(args) = experiment;
    if let Some(path) = &args.figure {
        output::check_file("--figure", path, &["png", "svg"])?;
    }
    let arg = args
        .model
        .clone()
        .unwrap_or_else(|| crate::shipped::DEFAULT.to_string());
    let origin = arms::origin(&arg);
    let Loaded::Planar(mut model) = spatial::load(&arg, &args.chain)? else {
        return Err(Failure::input(format!(
            "{origin}: the force-field experiment uses a two-link planar arm (the joint \
             impedance is 2×2)"
        )));
    };
    if model.dof() != 2 || model.angles != AngleConvention::Relative {
        return Err(Failure::input(format!(
            "{origin}: the force-field experiment uses a two-link planar arm with relative \
             angles; model `{}` has {} link(s) with {} angles",
            model.name,
            model.dof(),
            model.angles.as_str()
        )));
    }
    model.gravity = 0.0;
    arms::with_arm(&model, &origin, args)
}

/// One reach: the desired hand path and the actual hand positions.
struct Reach {
    angle: f64,
    actual: Vec<Vector2<f64>>,
    /// The largest signed distance from the straight line (positive to the left of the
    /// direction of movement), m.
    deviation: f64,
}

impl Task for ForceFieldArgs {
    type Output = ();

    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: GeneratedArm<N>,
    {
        if N != 2 {
            return Err(Failure::input(format!(
                "model `{}`: the force-field experiment uses a two-link arm",
                info.name
            )));
        }
        let input = |e: units::ArgError| Failure::input(e.to_string());
        let c = units::vector(
            "--centre",
            &self.centre,
            Measure::Length,
            2,
            "a hand position",
            false,
        )
        .map_err(input)?;
        let centre = Vector2::new(c[0], c[1]);
        let distance =
            units::positive("--distance", &self.distance, Measure::Length).map_err(input)?;
        let duration =
            units::positive("--duration", &self.duration, Measure::Time).map_err(input)?;
        let field = match self.field.parse::<2>(info)? {
            Some(f) => f,
            None => HandField::shadmehr_1994(),
        };
        let lengths = armdyn_plan::link_lengths(&arm);
        let closed = TwoLinkIk::new(lengths[0], lengths[1])
            .map_err(|e| Failure::input(format!("model `{}`: {e}", info.name)))?;
        // A right arm seen from above with +y forward: the elbow out to the right.
        let start = closed
            .solve_branch(&centre, Elbow::Positive)
            .map_err(|e| Failure::input(format!("--centre: {e}")))?;
        let q_start = SVector::<f64, N>::from_iterator(start.iter().copied());
        let ik = DlsIk::new(arm).map_err(|e| Failure::input(format!("{e}")))?;
        let kp =
            -armdyn_runtime::nalgebra::SMatrix::<f64, 2, 2>::from_row_slice(&STIFFNESS.concat());
        let kd =
            -armdyn_runtime::nalgebra::SMatrix::<f64, 2, 2>::from_row_slice(&VISCOSITY.concat());
        let mut results: Vec<Vec<Reach>> = Vec::new();
        for (_, field_on, internal_model) in CONDITIONS {
            let mut reaches = Vec::new();
            for i in 0..8 {
                let angle = std::f64::consts::TAU * i as f64 / 8.0;
                let target = centre + distance * Vector2::new(angle.cos(), angle.sin());
                let path = PointToPoint::new(Profile::Quintic, centre, target, duration)
                    .map_err(|e| Failure::input(format!("the reach to {target}: {e}")))?;
                let plan = HandPlan::new(arm, ik, path, q_start).map_err(|e| {
                    Failure::input(format!("the reach at {:.0}°: {e}", angle.to_degrees()))
                })?;
                let reach = one_reach::<A, N>(
                    &arm,
                    &plan,
                    field,
                    field_on,
                    internal_model,
                    &kp,
                    &kd,
                    duration,
                    angle,
                    centre,
                    target,
                )?;
                reaches.push(reach);
            }
            results.push(reaches);
        }
        let mut table = String::from("target_deg");
        for (name, ..) in CONDITIONS {
            table.push_str(&format!(
                ",{}_mm",
                name.replace([' ', ','], "_").replace("__", "_")
            ));
        }
        table.push('\n');
        for i in 0..8 {
            table.push_str(&format!("{}", 45 * i));
            for condition in &results {
                table.push_str(&format!(",{:.4}", 1e3 * condition[i].deviation));
            }
            table.push('\n');
        }
        output::print(&table)?;
        rows::note(&format!(
            "peak signed deviation from the straight line (mm, positive to the left of the \
             movement) of `{}`'s reaches of {} m in {} s from ({}, {}) m, joint impedance \
             K = {STIFFNESS:?} N·m/rad, V = {VISCOSITY:?} N·m·s/rad",
            info.name,
            units::sig(distance),
            units::time(duration),
            units::sig(centre.x),
            units::sig(centre.y)
        ));
        if let Some(path) = &self.figure {
            let mut plot = XyPlot::new(format!(
                "Centre-out reaches of `{}` in a hand force field",
                info.name
            ));
            for ((name, ..), reaches) in CONDITIONS.iter().zip(&results) {
                let mut panel = XyPanel::new(*name);
                for r in reaches {
                    panel = panel.path(
                        XyPath::new(
                            format!("{:.0}°", r.angle.to_degrees()),
                            r.actual.iter().map(|x| (x.x, x.y)).collect::<Vec<_>>(),
                        )
                        .with_end_markers(),
                    );
                }
                plot = plot.panel(panel);
            }
            output::write_via_path(path, |p| plot.save(p))?;
            rows::note(&format!("wrote {}", path.display()));
        }
        Ok(())
    }
}

/// Simulates one reach: `τ = τ_ff(t) + Kp (q_d − q) + Kd (q̇_d − q̇) [+ Jᵀ F]`, with
/// `τ_ff = ID(q_d, q̇_d, q̈_d) [− J(q_d)ᵀ F(x_d, ẋ_d)]` (the internal model), until 0.3 s after
/// the end of the plan.
#[allow(clippy::too_many_arguments)]
fn one_reach<A, const N: usize>(
    arm: &A,
    plan: &impl Trajectory<N>,
    field: HandField<2>,
    field_on: bool,
    internal_model: bool,
    kp: &Matrix2<f64>,
    kd: &Matrix2<f64>,
    duration: f64,
    angle: f64,
    centre: Vector2<f64>,
    target: Vector2<f64>,
) -> Result<Reach, Failure>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, 2>,
{
    let kp =
        armdyn_runtime::nalgebra::SMatrix::<f64, N, N>::from_fn(|i, j| kp[(i.min(1), j.min(1))]);
    let kd =
        armdyn_runtime::nalgebra::SMatrix::<f64, N, N>::from_fn(|i, j| kd[(i.min(1), j.min(1))]);
    let field_torque = |q: &SVector<f64, N>, qd: &SVector<f64, N>| {
        let j = arm.hand_jacobian(q);
        j.transpose() * field.force(&arm.hand_position(q), &(j * qd))
    };
    let input = |t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>| {
        let d = plan.sample(t);
        let mut tau = arm.inverse_dynamics(&d.position, &d.velocity, &d.acceleration)
            + kp * (d.position - q)
            + kd * (d.velocity - qd);
        if internal_model {
            tau -= field_torque(&d.position, &d.velocity);
        }
        if field_on {
            tau += field_torque(q, qd);
        }
        tau
    };
    let start = plan.sample(0.0);
    let options = SimOptions::new(Method::dopri5(1e-10, 1e-12), duration + 0.3, 1e-3);
    let run = simulate(arm, &input, &start.position, &start.velocity, &options)
        .map_err(|e| Failure::failed(format!("the reach at {:.0}°: {e}", angle.to_degrees())))?;
    let u = (target - centre).normalize();
    let mut deviation: f64 = 0.0;
    let actual: Vec<Vector2<f64>> = run.samples.iter().map(|s| s.hand).collect();
    for x in &actual {
        let d = x - centre;
        let signed = u.x * d.y - u.y * d.x;
        if signed.abs() > deviation.abs() {
            deviation = signed;
        }
    }
    Ok(Reach {
        angle,
        actual,
        deviation,
    })
}
