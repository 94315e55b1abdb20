//! `armdyn codegen`: the generated Rust module of a model, formatted: planar arms from the
//! canonical Lagrangian derivation, spatial chains (`[[joints]]`/DH files, shipped spatial
//! names, `.urdf` files with `--root`/`--tip`) from the structured Newton–Euler equations, each
//! with the `Musculoskeletal` implementation of a model with `[[muscles]]`; with
//! `--regressor` the arm's `ArmRegressor` code instead (`armdyn-identify`'s regressor and base
//! parameters).

use std::path::Path;

use armdyn_codegen::{
    Options, ParamsMode, module_source_with_muscles, regressor_module_source,
    spatial_module_source_with_muscles, type_name_for,
};

use crate::failure::Failure;
use crate::{derive, output, spatial};

/// What to generate.
pub struct Request<'a> {
    /// A model file or the name of a shipped model.
    pub model: &'a str,
    /// Where to write (standard output when `None`).
    pub output: Option<&'a Path>,
    /// The arm type's name; derived from the model's file name when `None`.
    pub type_name: Option<&'a str>,
    /// Fold parameters in as constants.
    pub constants: bool,
    /// The regressor (`ArmRegressor`) instead of the arm.
    pub regressor: bool,
    /// Path of the runtime crate, e.g. `::armdyn::runtime`.
    pub runtime_path: &'a str,
    /// The bound on the derivation.
    pub limit: derive::Limit,
    /// The chain of a URDF file.
    pub chain: &'a spatial::ChainArgs,
}

/// Derives the model and writes its module.
pub fn run(r: &Request<'_>) -> Result<(), Failure> {
    let stem = Path::new(r.model)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| r.model.to_string());
    let type_name = r
        .type_name
        .map_or_else(|| type_name_for(&stem), str::to_string);
    if let Err(why) = armdyn_model::check_identifier(&type_name) {
        return Err(Failure::input(match r.type_name {
            Some(_) => format!("--type-name `{type_name}` {why}"),
            None => format!(
                "the type name `{type_name}` made from the file name `{stem}` {why}; \
                 give one with --type-name"
            ),
        }));
    }
    let runtime: proc_macro2::TokenStream = r.runtime_path.parse().map_err(|_| {
        Failure::input(format!(
            "--runtime-path `{}` is not a Rust path",
            r.runtime_path
        ))
    })?;
    output::check("-o", r.output, &[])?;
    output::distinct(
        &[("-o", r.output)],
        &[("the model", output::model_file(r.model))],
    )?;
    let loaded = spatial::load(r.model, r.chain)?;
    let source = source_name(r, &stem);
    let params = if r.constants {
        ParamsMode::Constants
    } else {
        ParamsMode::Fields
    };
    let options = Options {
        type_name,
        vis: quote::quote!(pub),
        attrs: proc_macro2::TokenStream::new(),
        runtime,
        params,
        source,
    };
    if r.regressor {
        let text = regressor_source(&loaded, &options)?;
        return output::emit(r.output, &text);
    }
    let text = match loaded {
        spatial::Loaded::Planar(model) => {
            let dynamics = derive::of_model(&model, r.limit)?;
            // With `[[muscles]]`, the arm's `Musculoskeletal` implementation too.
            let muscles = crate::muscles::specs_of(r.model);
            module_source_with_muscles(&dynamics, &muscles, &options)
        }
        spatial::Loaded::Spatial(model) => {
            // With constants every model value is folded into the equations themselves.
            let dynamics = spatial::derive(
                &model,
                &armdyn_spatial::Options {
                    symbolic_lengths: false,
                    numeric: r.constants,
                },
                r.limit,
            )?;
            // With `[[muscles]]`, the arm's `Musculoskeletal` implementation too.
            let muscles = crate::muscles::spatial_specs_of(r.model);
            spatial_module_source_with_muscles(&dynamics, &model, &muscles, &options)
                .map_err(|e| format!("model `{}`: {e}", model.name))
        }
    }
    .map_err(Failure::failed)?;
    output::emit(r.output, &text)
}

/// The regressor module of a loaded model: the regressor with the damping columns, its base
/// parameters, and the code.
fn regressor_source(loaded: &spatial::Loaded, options: &Options) -> Result<String, Failure> {
    use armdyn_identify::{BaseParameters, Regressor, RegressorOptions};
    let regressor = Regressor::of(loaded, RegressorOptions::default())
        .map_err(|e| Failure::input(format!("--regressor: {e}")))?;
    let base = BaseParameters::of(&regressor)
        .map_err(|e| Failure::failed(format!("--regressor: the base parameters: {e}")))?;
    regressor_module_source(&regressor, &base, options).map_err(Failure::failed)
}

/// Where the model came from, for the generated docs: the file as given (with the URDF chain
/// selected, `crates/model/tests/data/panda.urdf (tip `panda_hand_tcp`)`), or
/// `models/<name>.toml` for a shipped name.
fn source_name(r: &Request<'_>, stem: &str) -> String {
    if !Path::new(r.model).is_file() {
        return format!("models/{stem}.toml");
    }
    let selected: Vec<String> = [("root", &r.chain.root), ("tip", &r.chain.tip)]
        .into_iter()
        .filter_map(|(what, link)| link.as_ref().map(|l| format!("{what} `{l}`")))
        .collect();
    if selected.is_empty() {
        r.model.to_string()
    } else {
        format!("{} ({})", r.model, selected.join(", "))
    }
}
