//! `armdyn codegen`: the generated Rust module of a model, formatted.

use std::path::Path;

use armdyn_codegen::{Options, ParamsMode, module_source, type_name_for};

use crate::derive;
use crate::failure::Failure;
use crate::output;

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
    /// Path of the runtime crate, e.g. `::armdyn::runtime`.
    pub runtime_path: &'a str,
    /// The bound on the derivation.
    pub limit: derive::Limit,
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
    let dynamics = derive::dynamics_within(r.model, r.limit)?;
    let source = if Path::new(r.model).is_file() {
        r.model.to_string()
    } else {
        format!("models/{stem}.toml")
    };
    let options = Options {
        type_name,
        vis: quote::quote!(pub),
        attrs: proc_macro2::TokenStream::new(),
        runtime,
        params: if r.constants {
            ParamsMode::Constants
        } else {
            ParamsMode::Fields
        },
        source,
    };
    let text = module_source(&dynamics, &options).map_err(Failure::failed)?;
    output::emit(r.output, &text)
}
