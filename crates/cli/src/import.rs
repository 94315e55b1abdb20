//! `armdyn import`: the model file a URDF file means.

use std::path::PathBuf;

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, SideBranches, to_toml};
use clap::Args;

use crate::failure::Failure;
use crate::models::joint_types;
use crate::output;
use crate::rows;

/// Options of `armdyn import`.
#[derive(Args, Debug, Clone)]
pub struct ImportCommand {
    /// The URDF file.
    #[arg(value_name = "ROBOT.urdf")]
    pub input: PathBuf,
    /// The fixed base link of the chain (default: the link that is no joint's child).
    #[arg(long, value_name = "LINK")]
    pub root: Option<String>,
    /// The last link of the chain (default: the only leaf below the root; required when the
    /// tree branches).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// Subtrees behind a movable joint off the chain (finger joints): `lock` their joints at 0
    /// and merge them into the chain as rigid payload, or `drop` them (their mass is left out).
    /// Subtrees on fixed joints are always merged.
    #[arg(long, value_name = "lock|drop", default_value_t = SideBranches::Lock)]
    pub side_branches: SideBranches,
    /// Lock this joint off the chain at Q (rad or m) instead of 0; repeat for several joints.
    #[arg(long = "lock", value_name = "JOINT=Q", value_parser = crate::spatial::parse_lock)]
    pub locked_at: Vec<(String, f64)>,
    /// Write the model to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `armdyn import`: imports the chain, checks that the written file reads back to the
/// same model, writes it (atomically with -o) and prints the notes and a summary on standard
/// error.
pub fn run(args: ImportCommand) -> Result<(), Failure> {
    output::check("-o", args.output.as_deref(), &[])?;
    output::distinct(
        &[("-o", args.output.as_deref())],
        &[("the URDF file", Some(&args.input))],
    )?;
    let selection = Selection {
        root: args.root.clone(),
        tip: args.tip.clone(),
        side_branches: args.side_branches,
        locked_at: args.locked_at.clone(),
    };
    let loaded = crate::spatial::import_urdf(&args.input, &selection)?;
    let source = args.input.display().to_string();
    let name = args
        .input
        .file_name()
        .map_or_else(|| source.clone(), |n| n.to_string_lossy().into_owned());
    let text = to_toml(&loaded, &name);
    // The file must mean exactly the imported model.
    let shown = args.output.as_ref().map_or_else(
        || "the imported model".to_string(),
        |p| p.display().to_string(),
    );
    match SpatialModel::from_toml_str(&text, &shown) {
        Ok(back) if back == loaded.model => {}
        Ok(_) => {
            return Err(Failure::failed(format!(
                "{source}: the written model does not read back to the imported one"
            )));
        }
        Err(e) => {
            return Err(Failure::failed(format!(
                "{source}: the written model does not read back:\n{e}"
            )));
        }
    }
    output::emit(args.output.as_deref(), &text)?;
    for line in loaded.notes_text(&source).lines() {
        rows::note(line);
    }
    let m = &loaded.model;
    let last = m.joints.last().map_or(m.base.as_str(), |j| &j.link.name);
    let tip = args.tip.as_deref().unwrap_or(last);
    let mass: f64 = m.joints.iter().map(|j| j.link.mass).sum();
    rows::note(&format!(
        "{}: {} joints ({}) from `{}` to `{tip}`, {:.4} kg moving{}",
        m.name,
        m.dof(),
        joint_types(m),
        m.base,
        armdyn_model::human(mass),
        args.output
            .as_ref()
            .map_or_else(String::new, |p| format!(" → {}", p.display()))
    ));
    Ok(())
}
