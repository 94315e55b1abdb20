//! Code generation: from derived [`Dynamics`] to straight-line Rust that implements
//! `ArmDynamics` and `HandKinematics<T, N, 2>` of the runtime crate on nalgebra's fixed-size types,
//! and (feature `spatial`, `spatial.rs`) from the structured equations of a spatial chain
//! (`armdyn_spatial::SpatialDynamics`) to code implementing `ArmDynamics`,
//! `HandKinematics<T, N, 3>` and `TipPose`.
//!
//! Only token streams are produced here; writing files and formatting belong to the callers
//! (the `arm_dynamics!` macro, the `generated` crate's build script, `armdyn codegen`).
//!
//! Feature `generate` (default) holds the generator itself, which needs the derived
//! [`Dynamics`] of `armdyn-symbolic` (and so Symbolica). Without it only the [`Options`] and
//! the naming rules are left: what `arm_dynamics!` needs to look an expansion up in its cache,
//! in a build that cannot derive (see the macro crate's `derive` feature). Feature `spatial`
//! (part of `generate`) holds the spatial generator, which needs no Symbolica. Feature
//! `regressor` (default) holds the generator of `ArmRegressor` code (`regressor.rs`) from
//! `armdyn-identify`'s regressor and base parameters.

#[cfg(feature = "generate")]
mod emit;
#[cfg(feature = "generate")]
mod items;
#[cfg(feature = "generate")]
mod muscles;
#[cfg(feature = "spatial")]
mod names;
#[cfg(feature = "spatial")]
mod params;
#[cfg(feature = "generate")]
mod recursive;
#[cfg(feature = "regressor")]
mod regressor;
#[cfg(feature = "spatial")]
mod spatial;
#[cfg(feature = "generate")]
mod spatial_muscles;

#[cfg(feature = "spatial")]
pub use names::collides as type_name_collides;
#[cfg(feature = "regressor")]
pub use regressor::{generate_regressor, regressor_module_source, regressor_type_name};
#[cfg(feature = "spatial")]
pub use spatial::{SpatialFunction, SpatialTrait, generate_spatial, spatial_module_source};

#[cfg(feature = "generate")]
use armdyn_symbolic::Dynamics;
use proc_macro2::TokenStream;

#[cfg(feature = "generate")]
pub use emit::OpCount;
#[cfg(feature = "generate")]
pub use muscles::generate_muscles;
#[cfg(feature = "generate")]
pub use spatial_muscles::{
    SpatialMuscleOps, generate_spatial_muscles, spatial_module_source_with_muscles,
    spatial_muscles_source,
};

/// How model parameters appear in the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ParamsMode {
    /// Public fields of a generated `…Params<T>` struct, defaulting to the model's values, so
    /// they can be changed at run time.
    #[default]
    Fields,
    /// The model's values folded into the code as constants.
    Constants,
}

/// What to generate.
#[derive(Clone, Debug)]
pub struct Options {
    /// The arm type's name, e.g. `TwoLinkArm`; the parameters are `TwoLinkArmParams`.
    pub type_name: String,
    /// Visibility of the generated items, e.g. `pub`.
    pub vis: TokenStream,
    /// Attributes (doc comments) to put on the arm type.
    pub attrs: TokenStream,
    /// Path of the runtime crate in the user's crate, e.g. `::armdyn::runtime`.
    pub runtime: TokenStream,
    /// Parameters as fields or constants.
    pub params: ParamsMode,
    /// Where the model came from, for the generated docs.
    pub source: String,
}

/// Operation counts of each generated function, in the order of [`FUNCTIONS`].
#[cfg(feature = "generate")]
pub type OpReport = Vec<(&'static str, OpCount)>;

/// The largest number of links of a planar arm for which `ArmDerivatives` (`∂τ/∂q`, `∂τ/∂q̇`)
/// is generated: the symbolic derivatives of the Lagrangian forces grow like n⁴ (about 5 800
/// operations at n = 6, 73 000 at n = 10). Spatial chains get `ArmDerivatives` at every size:
/// the forward-mode derivatives of the RNEA grow like n² (about 3 400 operations for the UR5,
/// 9 000 for the Panda).
pub const MAX_DERIVATIVE_DOF: usize = 6;

/// The generated functions, in order.
pub const FUNCTIONS: [&str; 16] = [
    "mass_matrix",
    "coriolis",
    "coriolis_matrix",
    "gravity",
    "damping",
    "kinetic_energy",
    "potential_energy",
    "hand_position",
    "hand_jacobian",
    "hand_jacobian_dot",
    "com_positions",
    "joint_positions",
    "inverse_dynamics",
    "bias_forces",
    "forward_dynamics",
    "inverse_dynamics_derivatives",
];

/// The items of the generated arm: the parameter struct, the arm type and its
/// `ArmDynamics` and `HandKinematics` implementations.
#[cfg(feature = "generate")]
pub fn generate(dynamics: &Dynamics, options: &Options) -> TokenStream {
    generate_with_report(dynamics, options).0
}

/// As [`generate`], also returning the operation count of every generated function.
#[cfg(feature = "generate")]
pub fn generate_with_report(dynamics: &Dynamics, options: &Options) -> (TokenStream, OpReport) {
    match names::placeholder(options) {
        None => items::generate(dynamics, options),
        Some(placeholder) => {
            let (items, report) = items::generate(dynamics, &placeholder);
            (names::restore(items, &options.type_name), report)
        }
    }
}

/// The type name armdyn gives a model file's arm: `two_link` → `TwoLinkArm`,
/// `double_pendulum` → `DoublePendulum` (`Arm` is added when the name ends in `link`, and to
/// `t` and `self`, which would collide with the scalar parameter `T` and the keyword `Self`).
pub fn type_name_for(stem: &str) -> String {
    let mut out: String = stem
        .split(['_', '-'])
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut cs = w.chars();
            cs.next()
                .map(|c| c.to_uppercase().chain(cs).collect::<String>())
                .unwrap_or_default()
        })
        .collect();
    // `T` is the generated items' scalar parameter and `Self` a keyword: neither can name the
    // arm.
    if out.ends_with("Link") || out == "T" || out == "Self" {
        out.push_str("Arm");
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "Arm");
    }
    out
}

/// A whole generated module as formatted Rust source (prettyplease), with an `@generated`
/// header naming where the model came from.
#[cfg(feature = "generate")]
pub fn module_source(dynamics: &Dynamics, options: &Options) -> Result<String, String> {
    format_module(generate(dynamics, options), &options.source)
}

/// As [`module_source`], with the arm's `Musculoskeletal` implementation when `muscles` is
/// not empty ([`generate_muscles`]).
///
/// # Errors
///
/// As [`generate_muscles`], and generated code that does not parse.
#[cfg(feature = "generate")]
pub fn module_source_with_muscles(
    dynamics: &Dynamics,
    muscles: &[armdyn_model::MuscleSpec],
    options: &Options,
) -> Result<String, String> {
    let mut tokens = generate(dynamics, options);
    tokens.extend(generate_muscles(dynamics, muscles, options)?);
    format_module(tokens, &options.source)
}

/// Formats generated items as a module (prettyplease) under the `@generated` header.
#[cfg(feature = "spatial")]
fn format_module(tokens: TokenStream, source: &str) -> Result<String, String> {
    let file: syn::File =
        syn::parse2(tokens).map_err(|e| format!("generated code does not parse: {e}"))?;
    let body = prettyplease::unparse(&file);
    Ok(format!(
        "// @generated by armdyn {} from {source}. Do not edit: regenerate instead.\n\n{body}",
        env!("CARGO_PKG_VERSION"),
    ))
}
