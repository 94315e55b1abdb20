//! `armdyn optimize`: optimal reaching movements of a two-link arm — minimum jerk (Flash &
//! Hogan 1985), minimum torque change (Uno, Kawato & Suzuki 1989) and minimum torque — with
//! their hand paths and speed profiles.

use std::fmt::Write as _;
use std::path::PathBuf;

use armdyn_draw::{Panel, TimeSeriesPlot, XyPath, XyPlot};
use armdyn_generated::{TwoLinkArm, TwoLinkArmParams};
use armdyn_model::AngleConvention;
use armdyn_plan::{Elbow, TwoLinkIk};
use armdyn_reach::{
    Criterion, MotionSample, OptimizeOptions, ReachError, ReachProblem, discrete_cost,
    path_deviation, peak_speed, sample_motion,
};
use armdyn_runtime::nalgebra::Vector2;
use armdyn_sim::Sample;

use crate::arms;
use crate::failure::Failure;
use crate::output;
use crate::rows;
use crate::shipped;
use crate::units::{self, Measure};

/// The optimality criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Cost {
    /// Minimum hand jerk: ½∫|x⃛|² dt (straight path, bell-shaped speed).
    #[value(name = "min-jerk")]
    Jerk,
    /// Minimum torque change: ½∫Σ(dτᵢ/dt)² dt.
    #[value(name = "min-torque-change")]
    TorqueChange,
    /// Minimum torque: ½∫Στᵢ² dt.
    #[value(name = "min-torque")]
    Torque,
}

/// The elbow branch at the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ElbowArg {
    /// q₂ > 0.
    Positive,
    /// q₂ < 0.
    Negative,
}

/// Arguments of `armdyn optimize`.
#[derive(clap::Args)]
pub struct OptimizeArgs {
    /// A two-link model file (.toml) or shipped model name. Default: two_link.
    #[arg(value_name = "MODEL")]
    model: Option<String>,
    /// The criterion.
    #[arg(long, value_enum, default_value_t = Cost::TorqueChange)]
    cost: Cost,
    /// The hand's start `x,y` in m (the base is at the origin).
    #[arg(long, allow_hyphen_values = true)]
    from: String,
    /// The hand's end `x,y` in m.
    #[arg(long, allow_hyphen_values = true)]
    to: String,
    /// The movement time T in s.
    #[arg(long, default_value = "0.6")]
    duration: String,
    /// The elbow branch of the start posture (the end follows continuously).
    #[arg(long, value_enum, default_value_t = ElbowArg::Negative)]
    elbow: ElbowArg,
    /// Move in a horizontal plane (g = 0), as Uno et al.'s arm does.
    #[arg(long)]
    horizontal: bool,
    /// Collocation intervals of the dynamic criteria.
    #[arg(long, default_value_t = 100)]
    intervals: usize,
    /// Output step of the CSV rows in s.
    #[arg(long, default_value = "0.005")]
    dt: String,
    /// The CSV file (standard output if neither -o nor --compare is given).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also draw the three criteria's hand paths side by side (like Uno et al.'s Fig. 4), to
    /// FILE (.png or .svg); their speed profiles go to FILE with `-speed` before the extension.
    #[arg(long, value_name = "FILE")]
    compare: Option<PathBuf>,
}

fn point(option: &str, text: &str) -> Result<Vector2<f64>, Failure> {
    let v =
        units::list(option, text, Measure::Length).map_err(|e| Failure::input(e.to_string()))?;
    match v.as_slice() {
        [x, y] => Ok(Vector2::new(*x, *y)),
        _ => Err(Failure::input(format!(
            "{option}: `{text}` has {} value(s); a hand position is `x,y` in m",
            v.len()
        ))),
    }
}

fn reach_failure(e: ReachError) -> Failure {
    Failure::failed(e.to_string())
}

type Problem = ReachProblem<TwoLinkArm, TwoLinkIk, 2>;

/// The samples of one criterion's motion, with a one-line report.
fn solve(
    problem: &Problem,
    cost: Cost,
    options: &OptimizeOptions,
    step: f64,
) -> Result<(Vec<MotionSample<2>>, String), Failure> {
    let arm = problem.arm();
    let m = options.collocation_intervals;
    match cost {
        Cost::Jerk => {
            let motion = problem.minimum_jerk().map_err(reach_failure)?;
            let samples = sample_motion(arm, &motion, step).map_err(reach_failure)?;
            let tc =
                discrete_cost(arm, &motion, Criterion::TorqueChange, m).map_err(reach_failure)?;
            let t = discrete_cost(arm, &motion, Criterion::Torque, m).map_err(reach_failure)?;
            Ok((
                samples,
                format!(
                    "minimum jerk: closed form; torque-change cost {tc:.6} (N·m)²/s, torque cost {t:.6} (N·m)²·s"
                ),
            ))
        }
        Cost::TorqueChange | Cost::Torque => {
            let (criterion, name, unit) = if cost == Cost::Torque {
                (Criterion::Torque, "minimum torque", "(N·m)²·s")
            } else {
                (Criterion::TorqueChange, "minimum torque change", "(N·m)²/s")
            };
            let motion = problem
                .optimize(criterion, options)
                .map_err(reach_failure)?;
            let r = motion.report();
            let samples = sample_motion(arm, &motion, step).map_err(reach_failure)?;
            Ok((
                samples,
                format!(
                    "{name}: {} iterations, cost {:.6} → {:.6} {unit}, first-order optimality ‖Jᵀr‖ = {} ({} of the start), boundary residual {}, dynamics residual {}, {:.1} ms",
                    r.iterations,
                    r.initial_cost,
                    r.cost,
                    units::sig(r.gradient_norm),
                    units::sig(r.relative_gradient),
                    units::sig(r.boundary_residual),
                    units::sig(r.dynamics_residual),
                    r.wall_time.as_secs_f64() * 1e3
                ),
            ))
        }
    }
}

fn summary(name: &str, samples: &[MotionSample<2>]) -> String {
    let dev = path_deviation(samples);
    let peak = peak_speed(samples);
    format!(
        "{name}: hand path deviates from the straight line by at most {} m ({} % of {:.4} m); peak speed {:.4} m/s at t = {:.4} s",
        units::sig(dev.max_distance),
        units::sig(100.0 * dev.relative),
        dev.distance,
        peak.speed,
        peak.time
    )
}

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
    let arg = args.model.as_deref().unwrap_or(shipped::DEFAULT);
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
        &[("the model", output::model_file(arg))],
    )?;
    let origin = arms::origin(arg);
    let mut model = shipped::load(arg)?;
    if model.dof() != 2 || model.angles != AngleConvention::Relative {
        return Err(Failure::input(format!(
            "{origin}: `armdyn optimize` works on two-link arms with relative angles; model `{}` has {} link(s) with {} angles",
            model.name,
            model.dof(),
            model.angles.as_str()
        )));
    }
    if args.horizontal {
        model.gravity = 0.0;
    }
    let start = point("--from", &args.from)?;
    let end = point("--to", &args.to)?;
    let input = |e: units::ArgError| Failure::input(e.to_string());
    let duration = units::positive("--duration", &args.duration, Measure::Time).map_err(input)?;
    let step = units::positive("--dt", &args.dt, Measure::Time).map_err(input)?;
    if args.intervals < 8 {
        return Err(Failure::input(format!(
            "--intervals: {} must be at least 8 (the joint spline has intervals/4 pieces)",
            args.intervals
        )));
    }
    let arm = TwoLinkArm::new(arms::params(&model, TwoLinkArmParams::<f64>::from_values)?);
    let ik = TwoLinkIk::from_arm(&arm).map_err(|e| Failure::input(format!("{origin}: {e}")))?;
    let elbow = match args.elbow {
        ElbowArg::Positive => Elbow::Positive,
        ElbowArg::Negative => Elbow::Negative,
    };
    let seed = ik
        .solve_branch(&start, elbow)
        .map_err(|e| Failure::input(format!("--from: {e}")))?;
    let problem = ReachProblem::new(arm, ik, start, end, duration, seed)
        .map_err(|e| Failure::input(format!("--from/--to: {e}")))?;
    let options = OptimizeOptions::with_intervals(args.intervals);

    let (samples, report) = solve(&problem, args.cost, &options, step)?;
    let name = match args.cost {
        Cost::Jerk => "minimum jerk",
        Cost::TorqueChange => "minimum torque change",
        Cost::Torque => "minimum torque",
    };
    rows::note(&report);
    rows::note(&summary(name, &samples));
    let out: Vec<_> = samples
        .iter()
        .map(|s| Sample::of(&arm, s.t, s.q, s.qd, s.qdd, s.tau))
        .collect();
    // With --compare the figures are the answer: the rows go to standard output only when
    // neither -o nor --compare is given.
    if args.output.is_some() || args.compare.is_none() {
        rows::write(&out, args.output.as_deref(), &format!("{name} reach"))?;
    }
    if let Some(path) = args.output.as_deref().filter(|p| output::is_file(p)) {
        crate::sidecar::write(path, &model, "optimize")?;
    }

    if let Some(path) = &args.compare {
        let mut all = Vec::new();
        for (cost, label) in [
            (Cost::Jerk, "minimum jerk"),
            (Cost::TorqueChange, "minimum torque change"),
            (Cost::Torque, "minimum torque"),
        ] {
            let (s, report) = if cost == args.cost {
                (samples.clone(), String::new())
            } else {
                solve(&problem, cost, &options, step)?
            };
            if !report.is_empty() {
                rows::note(&report);
                rows::note(&summary(label, &s));
            }
            all.push((label, s));
        }
        let mut plot = XyPlot::new(format!(
            "Hand paths of `{}` from ({:.3}, {:.3}) to ({:.3}, {:.3}) m in {} s",
            model.name,
            start.x,
            start.y,
            end.x,
            end.y,
            units::sig(duration)
        ));
        for (label, s) in &all {
            plot = plot.panel(
                armdyn_draw::XyPanel::new(*label).path(
                    XyPath::new(
                        *label,
                        s.iter().map(|m| (m.hand.x, m.hand.y)).collect::<Vec<_>>(),
                    )
                    .with_end_markers(),
                ),
            );
        }
        output::write_via_path(path, |p| plot.save(p))?;
        let times: Vec<f64> = all[0].1.iter().map(|m| m.t).collect();
        let mut panel = Panel::new("hand speed [m/s]");
        for (label, s) in &all {
            panel = panel.series(*label, s.iter().map(|m| m.hand_speed).collect::<Vec<_>>());
        }
        let speed_path = output::with_suffix(path, "-speed");
        let speeds = TimeSeriesPlot::new("Hand speed profiles", times).panel(panel);
        output::write_via_path(&speed_path, |p| speeds.save(p))?;
        let mut note = String::new();
        let _ = write!(
            note,
            "wrote {} and {}",
            path.display(),
            speed_path.display()
        );
        rows::note(&note);
    }
    Ok(())
}
