//! `armdyn excite`: an excitation trajectory for identification (finite Fourier series that
//! minimize the condition number of the stacked base regressor), written as a motion CSV.

use std::fmt::Write as _;
use std::path::PathBuf;

use armdyn_identify::excite::{ExciteLimits, ExciteOptions, excite};
use armdyn_identify::{BaseParameters, Regressor, RegressorOptions};
use armdyn_model::AnyModel;
use clap::Args;

use crate::failure::Failure;
use crate::output;
use crate::spatial::{ChainArgs, Loaded};

/// Options of `armdyn excite`.
#[derive(Args, Debug, Clone)]
pub struct ExciteArgs {
    /// A model file (.toml, planar or spatial; .urdf) or a shipped name: the geometry, and the
    /// parameters the torque limit is checked with.
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub chain: ChainArgs,
    /// The period T of the Fourier series in s.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub period: f64,
    /// Harmonics per joint.
    #[arg(long, value_name = "L", default_value_t = 5)]
    pub harmonics: usize,
    /// Times per period at which the regressor is stacked for the condition number.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub samples: usize,
    /// Evaluations of the condition number at most (Nelder–Mead).
    #[arg(long, value_name = "N", default_value_t = 4000)]
    pub evaluations: usize,
    /// The seed of the starting coefficients.
    #[arg(long, default_value_t = 1997)]
    pub seed: u64,
    /// Position range LO,HI (rad, or m for prismatic joints) for every joint; default: each
    /// joint's limits in the model, else −1.5,1.5.
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Largest speed (rad/s or m/s) for every joint; default: each joint's velocity limit in
    /// the model, else 2.
    #[arg(long, value_name = "SPEED")]
    pub speed: Option<f64>,
    /// Largest torque (N·m or N) for every joint, with the model's parameters; default: each
    /// joint's effort limit when the model gives every joint one, else none.
    #[arg(long, value_name = "TORQUE")]
    pub torque: Option<f64>,
    /// Output interval in s.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.01)]
    pub dt: f64,
    /// Periods written.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub periods: usize,
    /// Write the motion CSV (t, q, qd, qdd) to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

fn positive(option: &str, v: f64) -> Result<f64, Failure> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Failure::input(format!("{option} must be > 0, got {v}")))
    }
}

/// Runs `armdyn excite`.
pub fn run(args: ExciteArgs) -> Result<(), Failure> {
    output::check("-o", args.output.as_deref(), &[])?;
    positive("--period", args.period)?;
    positive("--dt", args.dt)?;
    if args.periods == 0 || args.periods as f64 * args.period / args.dt > 1e7 {
        return Err(Failure::input(format!(
            "--periods × --period / --dt must be between 1 and 10⁷ rows, got {} × {} / {}",
            args.periods, args.period, args.dt
        )));
    }
    let (model, joint_limits) = match crate::spatial::load(&args.model, &args.chain)? {
        Loaded::Planar(m) => {
            let n = m.links.len();
            (
                AnyModel::Planar(m),
                vec![armdyn_model::Limits::default(); n],
            )
        }
        Loaded::Spatial(m) => {
            let limits = m.merge_fixed().joints.iter().map(|j| j.limits).collect();
            (AnyModel::Spatial(m), limits)
        }
    };
    let regressor = Regressor::of(&model, RegressorOptions::default())
        .map_err(|e| Failure::input(format!("{}: {e}", args.model)))?;
    let n = regressor.dof();
    let range = match &args.range {
        Some(text) => {
            let parts: Vec<&str> = text.split(',').collect();
            let parsed: Vec<f64> = parts.iter().filter_map(|p| p.trim().parse().ok()).collect();
            if parts.len() != 2
                || parsed.len() != 2
                || !parsed.iter().all(|x| x.is_finite())
                || parsed[0] >= parsed[1]
            {
                return Err(Failure::input(format!(
                    "--range must be LO,HI with LO < HI, got `{text}`"
                )));
            }
            Some((parsed[0], parsed[1]))
        }
        None => None,
    };
    let speed = args.speed.map(|v| positive("--speed", v)).transpose()?;
    let torque = args.torque.map(|v| positive("--torque", v)).transpose()?;
    let limits = ExciteLimits {
        position: joint_limits
            .iter()
            .map(|l| {
                range.unwrap_or(match (l.lower, l.upper) {
                    (Some(lo), Some(hi)) if lo < hi => (lo, hi),
                    _ => (-1.5, 1.5),
                })
            })
            .collect(),
        velocity: joint_limits
            .iter()
            .map(|l| speed.unwrap_or(l.velocity.filter(|v| *v > 0.0).unwrap_or(2.0)))
            .collect(),
        torque: match torque {
            Some(t) => Some(vec![t; n]),
            None => joint_limits
                .iter()
                .map(|l| l.effort.filter(|v| *v > 0.0))
                .collect(),
        },
    };
    let base = BaseParameters::of(&regressor).map_err(|e| Failure::failed(e.to_string()))?;
    let options = ExciteOptions {
        period: args.period,
        harmonics: args.harmonics,
        samples: args.samples,
        evaluations: args.evaluations,
        seed: args.seed,
    };
    let prior = regressor.model_values();
    let e = excite(&regressor, &base, &prior, &limits, &options)
        .map_err(|e| Failure::input(format!("{}: {e}", args.model)))?;
    crate::rows::note(&format!(
        "excitation of {} base parameters: condition number {:.4e} (from {:.4e} at the start, \
         {} evaluations), period {} s, {} harmonics",
        base.len(),
        e.condition,
        e.initial_condition,
        e.evaluations,
        crate::units::time(args.period),
        args.harmonics
    ));
    let mut csv = String::from("t");
    for prefix in ["q", "qd", "qdd"] {
        for j in 1..=n {
            let _ = write!(csv, ",{prefix}{j}");
        }
    }
    csv.push('\n');
    let rows = (args.periods as f64 * args.period / args.dt).round() as usize;
    for k in 0..=rows {
        let t = k as f64 * args.dt;
        let (q, qd, qdd) = e.fourier.state(t);
        // `{}` prints the shortest decimals that read back to the same f64.
        let _ = write!(csv, "{t}");
        for v in q.iter().chain(&qd).chain(&qdd) {
            let _ = write!(csv, ",{v}");
        }
        csv.push('\n');
    }
    match &args.output {
        Some(path) => output::write_text(path, &csv),
        None => output::print(&csv),
    }
}
