//! `armdyn anthropometric`: a model file of a subject's arm from Winter's segment table.

use std::path::PathBuf;

use armdyn_model::anthropometric::{AnthropometricError, Segment, Subject, arm, arm_toml};
use clap::Args;

use crate::failure::Failure;
use crate::output;
use crate::rows;
use crate::units::{self, Measure};

/// Options of `armdyn anthropometric`.
#[derive(Args, Debug, Clone)]
pub struct AnthropometricCommand {
    /// Body height H in m (or cm).
    #[arg(long, value_name = "METRES", allow_hyphen_values = true)]
    pub height: String,
    /// Body mass M in kg.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: String,
    /// The links, shoulder outwards, comma-separated: upper_arm, forearm, hand, or
    /// forearm_and_hand (forearm and hand as one rigid link).
    #[arg(
        long,
        value_name = "SEGMENTS",
        default_value = "upper_arm,forearm,hand"
    )]
    pub segments: String,
    /// Write the model to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `armdyn anthropometric`.
pub fn run(args: AnthropometricCommand) -> Result<(), Failure> {
    output::check("-o", args.output.as_deref(), &[])?;
    let height = units::positive("--height", &args.height, Measure::Length)
        .map_err(|e| Failure::input(e.to_string()))?;
    let mass = units::positive("--mass", &args.mass, Measure::Number)
        .map_err(|e| Failure::input(e.to_string()))?;
    let subject = Subject::new(height, mass).map_err(|e| Failure::input(e.to_string()))?;
    let segments: Vec<Segment> = args
        .segments
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<Segment>()
                .map_err(|e| Failure::input(format!("--segments: {e}")))
        })
        .collect::<Result<_, _>>()?;
    let model = arm(subject, &segments).map_err(|e| {
        // Blame the argument the problem comes from.
        let option = match e {
            AnthropometricError::InvalidHeight(_) => "--height",
            AnthropometricError::InvalidMass(_) => "--mass",
            // Valid on their own but too extreme together with the table: blame the one that
            // fails with an ordinary value of the other (1.75 m, 70 kg).
            AnthropometricError::OutOfRange { .. } => {
                let fine = |h, m| Subject::new(h, m).is_ok_and(|s| arm(s, &segments).is_ok());
                match (fine(1.75, mass), fine(height, 70.0)) {
                    (true, false) => "--height",
                    (false, true) => "--mass",
                    _ => "--height and --mass",
                }
            }
            _ => "--segments",
        };
        Failure::input(format!("{option}: {e}"))
    })?;
    let text = arm_toml(subject, &segments).map_err(|e| Failure::input(e.to_string()))?;
    output::emit(args.output.as_deref(), &text)?;
    let links: Vec<String> = model
        .links
        .iter()
        .map(|l| {
            format!(
                "{} {:.3} kg, {:.3} m",
                l.name,
                armdyn_model::human(l.mass),
                armdyn_model::human(l.length)
            )
        })
        .collect();
    rows::note(&format!(
        "{} links for H = {} m, M = {} kg: {}{}",
        model.dof(),
        armdyn_model::human(height),
        armdyn_model::human(mass),
        links.join("; "),
        args.output
            .as_ref()
            .map_or_else(String::new, |p| format!(" → {}", p.display()))
    ));
    Ok(())
}
