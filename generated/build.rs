//! Derives every model in `models/` (and the test chains in `generated/chains/`) and writes its
//! generated module, formatted, to `OUT_DIR`: planar arms through the canonical Lagrangian
//! derivation (Symbolica), spatial chains (`[[joints]]` and DH files, and the Panda's URDF)
//! through the structured Newton–Euler engine of `armdyn-spatial`.

use std::path::{Path, PathBuf};

use std::fmt::Write as _;

use armdyn_codegen::{
    FUNCTIONS, Options, ParamsMode, generate_with_report, module_source_with_muscles,
    regressor_module_source, spatial_module_source, spatial_muscles_source, type_name_for,
};
use quote::quote;

fn main() {
    let manifest = PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"),
    );
    let models = manifest.join("../models");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let mut report = String::from("| model | n |");
    for f in FUNCTIONS {
        let _ = write!(report, " {f} |");
    }
    report.push_str("\n|---|---:|");
    report.push_str(&"---:|".repeat(FUNCTIONS.len()));
    report.push('\n');
    let mut muscle_report =
        String::from("| model | muscle_paths | muscle_path_derivatives |\n|---|---|---|\n");
    for (dir, source_dir) in [
        (models.clone(), "models"),
        (manifest.join("chains"), "generated/chains"),
    ] {
        generate_dir(&dir, source_dir, &out, &mut report, &mut muscle_report);
    }
    std::fs::write(out.join("spatial_muscle_op_counts.md"), &muscle_report)
        .unwrap_or_else(|e| panic!("cannot write spatial_muscle_op_counts.md: {e}"));
    // What only this crate's tests and benches read (feature `checks`, which its
    // dev-dependency on itself turns on): a second derivation of every shipped model, and the
    // `_constants` variants written by `generate_dir`. The crates that link the arms build
    // without it.
    if !checks() {
        let panda = write_panda(&manifest, &out);
        write_regressors(&models, &panda, &out, "");
        std::fs::write(out.join("op_counts.md"), report)
            .unwrap_or_else(|e| panic!("cannot write op_counts.md: {e}"));
        return;
    }
    // A second derivation of every shipped model in this process, written beside the first
    // (`<stem>.second.rs`), for the test that compares the two byte for byte.
    for stem in [
        "arm26",
        "arm26_paths",
        "double_pendulum",
        "one_link",
        "three_link",
        "two_link",
    ] {
        let path = models.join(format!("{stem}.toml"));
        let (source, _) =
            generate(&path, stem, "models", &mut String::new()).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(out.join(format!("{stem}.second.rs")), source)
            .unwrap_or_else(|e| panic!("cannot write {stem}.second.rs: {e}"));
    }
    let panda = write_panda(&manifest, &out);
    write_regressors(&models, &panda, &out, "");
    write_regressors(&models, &panda, &out, ".second");
    // Second derivations of the spatial chains too, for the same test.
    for stem in ["human_arm", "scara", "puma560", "ur5"] {
        let path = models.join(format!("{stem}.toml"));
        let model = armdyn_model::SpatialModel::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let source = generate_spatial(&model, stem, &format!("models/{stem}.toml"))
            .unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(out.join(format!("{stem}.second.rs")), source)
            .unwrap_or_else(|e| panic!("cannot write {stem}.second.rs: {e}"));
    }
    // And of the human arm's muscles.
    let path = models.join("human_arm.toml");
    let armdyn_model::SpatialMuscleModel { model, muscles } =
        armdyn_model::SpatialMuscleModel::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let (source, _) =
        generate_spatial_muscles(&model, &muscles, "human_arm", "models/human_arm.toml")
            .unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out.join("human_arm_muscles.second.rs"), source)
        .unwrap_or_else(|e| panic!("cannot write human_arm_muscles.second.rs: {e}"));
    let source = generate_spatial(
        &panda,
        "panda",
        "crates/model/tests/data/panda.urdf (tip `panda_hand_tcp`)",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out.join("panda.second.rs"), source)
        .unwrap_or_else(|e| panic!("cannot write panda.second.rs: {e}"));
    std::fs::write(out.join("op_counts.md"), report)
        .unwrap_or_else(|e| panic!("cannot write op_counts.md: {e}"));
}

/// Whether the build has feature `checks` (the second derivations and `_constants` variants).
fn checks() -> bool {
    std::env::var_os("CARGO_FEATURE_CHECKS").is_some()
}

/// The Panda from its URDF, base to the tool centre point (the hand merged into link 7), into
/// `OUT_DIR/panda.rs`; returns the imported model.
fn write_panda(manifest: &Path, out: &Path) -> armdyn_model::SpatialModel {
    let urdf = manifest.join("../crates/model/tests/data/panda.urdf");
    println!("cargo:rerun-if-changed={}", urdf.display());
    let selection = armdyn_model::urdf::Selection {
        root: None,
        tip: Some("panda_hand_tcp".into()),
        ..Default::default()
    };
    let panda = armdyn_model::urdf::import_file(&urdf, &selection)
        .unwrap_or_else(|e| panic!("{}: {e}", urdf.display()))
        .model;
    let source = generate_spatial(
        &panda,
        "panda",
        "crates/model/tests/data/panda.urdf (tip `panda_hand_tcp`)",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out.join("panda.rs"), source)
        .unwrap_or_else(|e| panic!("cannot write panda.rs: {e}"));
    panda
}

/// The regressors of the two-link arm, the UR5 and the Panda (`panda`, imported) into
/// `OUT_DIR/regressor_<stem><suffix>.rs`: `armdyn-identify`'s regressor with the damping
/// columns, its base parameters, and the regressor generator.
fn write_regressors(models: &Path, panda: &armdyn_model::SpatialModel, out: &Path, suffix: &str) {
    use armdyn_identify::{BaseParameters, Regressor, RegressorOptions};
    let two_link = armdyn_model::Model::from_file(&models.join("two_link.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let ur5 = armdyn_model::SpatialModel::from_file(&models.join("ur5.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let options = RegressorOptions::default();
    let arms = [
        (
            "two_link",
            "models/two_link.toml",
            Regressor::planar(&two_link, options),
        ),
        ("ur5", "models/ur5.toml", Regressor::spatial(&ur5, options)),
        (
            "panda",
            "crates/model/tests/data/panda.urdf (tip `panda_hand_tcp`)",
            Regressor::spatial(panda, options),
        ),
    ];
    for (stem, source, regressor) in arms {
        let regressor = regressor.unwrap_or_else(|e| panic!("{source}: {e}"));
        let base = BaseParameters::of(&regressor).unwrap_or_else(|e| panic!("{source}: {e}"));
        let options = Options {
            type_name: type_name_for(stem),
            vis: quote!(pub),
            attrs: quote!(),
            runtime: quote!(::armdyn_runtime),
            params: ParamsMode::Fields,
            source: source.to_string(),
        };
        let text = regressor_module_source(&regressor, &base, &options)
            .unwrap_or_else(|e| panic!("{source}: {e}"));
        let file = format!("regressor_{stem}{suffix}.rs");
        std::fs::write(out.join(&file), text)
            .unwrap_or_else(|e| panic!("cannot write {file}: {e}"));
    }
}

/// Generates `OUT_DIR/<stem>.rs` for every `<stem>.toml` in `dir` (and, with feature
/// `checks`, `<stem>_constants.rs` for the planar ones); for a spatial chain with
/// `[[muscles]]` also `<stem>_muscles.rs`, its arm's musculoskeletal implementations (the arm
/// itself stays in `<stem>.rs`), with their path functions' operation counts in
/// `muscle_report`.
fn generate_dir(
    models: &Path,
    source_dir: &str,
    out: &Path,
    report: &mut String,
    muscle_report: &mut String,
) {
    println!("cargo:rerun-if-changed={}", models.display());
    let mut stems: Vec<String> = std::fs::read_dir(models)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", models.display()))
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    stems.sort();
    for stem in &stems {
        let path = models.join(format!("{stem}.toml"));
        println!("cargo:rerun-if-changed={}", path.display());
        // Spatial chains (`[[joints]]`, DH tables): the structured engine.
        if let Ok(armdyn_model::AnyModel::Spatial(model)) = armdyn_model::AnyModel::from_file(&path)
        {
            let shown = format!("{source_dir}/{stem}.toml");
            let source = generate_spatial(&model, stem, &shown).unwrap_or_else(|e| panic!("{e}"));
            std::fs::write(out.join(format!("{stem}.rs")), source)
                .unwrap_or_else(|e| panic!("cannot write {stem}.rs: {e}"));
            let muscles = armdyn_model::SpatialMuscleModel::from_file(&path)
                .unwrap_or_else(|e| panic!("{e}"))
                .muscles;
            if !muscles.is_empty() {
                let (source, ops) = generate_spatial_muscles(&model, &muscles, stem, &shown)
                    .unwrap_or_else(|e| panic!("{e}"));
                std::fs::write(out.join(format!("{stem}_muscles.rs")), source)
                    .unwrap_or_else(|e| panic!("cannot write {stem}_muscles.rs: {e}"));
                let _ = writeln!(
                    muscle_report,
                    "| {stem} | {} | {} |",
                    ops.paths, ops.path_derivatives
                );
            }
            continue;
        }
        let (source, constants) =
            generate(&path, stem, source_dir, report).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(out.join(format!("{stem}.rs")), source)
            .unwrap_or_else(|e| panic!("cannot write {stem}.rs: {e}"));
        if let Some(constants) = constants {
            std::fs::write(out.join(format!("{stem}_constants.rs")), constants)
                .unwrap_or_else(|e| panic!("cannot write {stem}_constants.rs: {e}"));
        }
    }
}

/// The module with parameter fields (the crate's), and, with feature `checks`, the same model
/// with its values folded in as constants (`ParamsMode::Constants`,
/// `OUT_DIR/<stem>_constants.rs`), which the `dynamics` bench compares with it: the most that computing the parameter products once,
/// instead of on every call, could gain.
fn generate(
    path: &Path,
    stem: &str,
    source_dir: &str,
    report: &mut String,
) -> Result<(String, Option<String>), String> {
    // The skeleton and its `[[muscles]]` (none for most models).
    let armdyn_model::MuscleModel { model, muscles } =
        armdyn_model::MuscleModel::from_file(path).map_err(|e| e.to_string())?;
    let dynamics = armdyn_symbolic::derive(&model).map_err(|e| e.to_string())?;
    let options = Options {
        type_name: type_name_for(stem),
        vis: quote!(pub),
        attrs: quote!(),
        runtime: quote!(::armdyn_runtime),
        params: ParamsMode::Fields,
        source: format!("{source_dir}/{stem}.toml"),
    };
    // Operation counts (adds / multiplies / sin-cos) of every generated function.
    let (_, ops) = generate_with_report(&dynamics, &options);
    let _ = write!(report, "| {stem} | {} |", dynamics.dof());
    for name in armdyn_codegen::FUNCTIONS {
        match ops.iter().find(|(f, _)| *f == name) {
            Some((_, c)) => {
                let _ = write!(report, " {}/{}/{} |", c.adds, c.muls, c.trig);
            }
            None => report.push_str(" — |"),
        }
    }
    report.push('\n');
    let constants = Options {
        params: ParamsMode::Constants,
        ..options.clone()
    };
    let constants = if checks() {
        Some(module_source_with_muscles(&dynamics, &muscles, &constants)?)
    } else {
        None
    };
    Ok((
        module_source_with_muscles(&dynamics, &muscles, &options)?,
        constants,
    ))
}

/// The module of a spatial chain: `armdyn_spatial::derive` with the default options (every
/// nonzero inertial value a parameter field), then the spatial generator.
fn generate_spatial(
    model: &armdyn_model::SpatialModel,
    stem: &str,
    source: &str,
) -> Result<String, String> {
    let dynamics = armdyn_spatial::derive(model, &armdyn_spatial::Options::default())
        .map_err(|e| format!("{source}: {e}"))?;
    let options = Options {
        type_name: type_name_for(stem),
        vis: quote!(pub),
        attrs: quote!(),
        runtime: quote!(::armdyn_runtime),
        params: ParamsMode::Fields,
        source: source.to_string(),
    };
    spatial_module_source(&dynamics, &options)
}

/// The musculoskeletal implementations of a spatial chain's generated arm (named as
/// [`generate_spatial`] names it) driven by `muscles`, and their path functions' operation
/// counts.
fn generate_spatial_muscles(
    model: &armdyn_model::SpatialModel,
    muscles: &[armdyn_model::MuscleSpec],
    stem: &str,
    source: &str,
) -> Result<(String, armdyn_codegen::SpatialMuscleOps), String> {
    let dynamics = armdyn_spatial::derive(model, &armdyn_spatial::Options::default())
        .map_err(|e| format!("{source}: {e}"))?;
    let options = Options {
        type_name: type_name_for(stem),
        vis: quote!(pub),
        attrs: quote!(),
        runtime: quote!(::armdyn_runtime),
        params: ParamsMode::Fields,
        source: source.to_string(),
    };
    let (_, ops) = armdyn_codegen::generate_spatial_muscles(&dynamics, model, muscles, &options)
        .map_err(|e| format!("{source}: {e}"))?;
    let text = spatial_muscles_source(&dynamics, model, muscles, &options)
        .map_err(|e| format!("{source}: {e}"))?;
    Ok((text, ops))
}
