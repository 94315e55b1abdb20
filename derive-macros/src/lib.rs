//! The `arm_dynamics!` macro of armdyn (use it as `armdyn::arm_dynamics`).
//!
//! It reads an arm's model, written inline or in a model file, validates it with the same
//! rules as the model files (`armdyn_model`), derives the equations of motion at compile time
//! (a planar arm with `armdyn_symbolic`, a spatial chain with `armdyn_spatial`) and emits
//! straight-line nalgebra code with `armdyn_codegen`. The derivation, and with it Symbolica, runs only inside the compiler: the
//! generated code depends on `armdyn::runtime` (nalgebra) alone.
//!
//! Layout: `input` reads the outer syntax, `inline` an inline planar model into a
//! `RawModel` located at the macro's tokens, `valid` runs `armdyn_model::validate` on it,
//! `inline_spatial` reads an inline spatial chain with the model files' spatial reader,
//! `expand` ties it together with the file form and the derivation `cache`, and `diag`
//! collects every error so that all of them are reported at once.

#![forbid(unsafe_code)]

extern crate proc_macro;

mod cache;
mod diag;
mod expand;
mod inline;
mod inline_spatial;
mod input;
mod valid;

use std::path::PathBuf;

use armdyn_codegen::Options;
use proc_macro2::TokenStream;

use crate::expand::Arm;

/// Defines an arm type whose equations of motion are derived at compile time.
///
/// ```ignore
/// use armdyn::prelude::*;
///
/// arm_dynamics! {
///     /// The lecture's two-link arm.
///     pub struct TwoLinkArm {
///         gravity: 9.81,             // m/s² along −y; optional, default 9.81
///         angles: relative,          // or `absolute`; optional, default `relative`
///         links: [
///             { name: upper_arm, mass: 2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
///             { name: forearm, mass: 1.65, length: 0.4554, com: 0.2277, inertia: 0.075,
///               damping: 0.1 },
///         ],
///     }
/// }
///
/// // The same from a model file, relative to the crate's directory (CARGO_MANIFEST_DIR).
/// arm_dynamics!(pub struct ThreeLinkArm = "models/three_link.toml");
///
/// // A spatial chain: a `[[joints]]` or DH model file, or a URDF file's chain.
/// arm_dynamics!(pub struct Ur5 = "models/ur5.toml");
/// arm_dynamics!(#[armdyn(tip = "panda_hand_tcp")] pub struct Panda = "robots/panda.urdf");
///
/// // A spatial chain inline: the keys of a `[[joints]]` model file.
/// arm_dynamics! {
///     pub struct Slider {
///         gravity: [0.0, 0.0, -9.81],
///         joints: [
///             { name: yaw, type: revolute, origin: { xyz: [0, 0, 0.1], rpy: [0, -pi/4, 0] },
///               axis: [0, 0, 1],
///               link: { mass: 1.5, com: [0.02, 0, 0.05],
///                       inertia: { ixx: 0.01, iyy: 0.012, izz: 0.008 } } },
///             { name: slide, type: prismatic, axis: [1, 0, 0], limits: { lower: 0, upper: 0.3 },
///               link: { mass: 0.8, shape: { box: { size: [0.2, 0.05, 0.04] } } } },
///         ],
///     }
/// }
///
/// let arm = TwoLinkArm::default();
/// let m = arm.mass_matrix(&SVector::<f64, 2>::new(0.3, -0.7));
/// ```
///
/// # The model
///
/// The keys and rules are those of the model files (see the `armdyn_model` crate and the
/// README): `name` (an identifier; default: the type's name in snake case), `gravity`,
/// `angles`, `damping` (`relative` or `absolute`: the rates the links' damping acts on) and
/// `links`, and per link `name`, `mass`, `length`, `com`, `inertia`, `damping` and
/// `shape` (`rod`, `point` or `cylinder { radius: 0.04 }`, instead of `inertia`). Numbers are
/// integer or float literals with an optional leading `-`; names, `angles` and `damping` are
/// identifiers. `#[armdyn(constants)]` on the struct folds the model's values into the code
/// instead of generating a parameter struct with public fields.
///
/// An inline model with `joints` (or `convention` and `dh`, a DH table) is a spatial chain,
/// with the keys of the spatial model files (`name`, `gravity`, `base`, `tip`; per joint
/// `name`, `type`, `origin`, `axis`, `damping`, `limits`, `link`; per DH row `joint`, `a`,
/// `alpha`, `d`, `theta`, …) as Rust tokens: tables in braces, lists in brackets, names,
/// joint types and `point` as identifiers, angles as numbers or `pi/2`, `-pi`, `3*pi/4`. It is
/// read by the model files' reader, so the rules are theirs; `links` beside `joints` is an
/// error.
///
/// Such a chain, a spatial model file (`[[joints]]` or a DH table) or a `.urdf` file
/// (`#[armdyn(root = "…", tip = "…")]` select its chain, as `--root`/`--tip` do for the CLI)
/// gives a spatial arm from
/// the structured Newton–Euler equations (`armdyn_spatial`; no Symbolica): it implements
/// `ArmDynamics`, `HandKinematics<T, N, 3>` and `TipPose`, with every quantity an inherent
/// method, the same code as `armdyn codegen` writes.
///
/// Every mistake is a compile error at the offending token, and all of them are reported at
/// once; a model file's problems are reported with their `file:line:column` at the path.
///
/// # Build
///
/// The expansion contains `include_str!` of a model file, so cargo rebuilds when the file
/// changes. Generated code is cached (see `ARMDYN_CACHE_DIR`; default `~/.cache/armdyn`), so
/// re-expanding an unchanged model does not start Symbolica. When it does run, Symbolica allows
/// one process per user without a licence: the compiler that derives holds a lock while it
/// derives, and other compilers that need to derive wait (up to `ARMDYN_LOCK_TIMEOUT` seconds,
/// default 900) and then fail with a compile error naming the holder. Inside rust-analyzer,
/// whose macro server lives as long as the IDE, the macro does not start Symbolica at all and
/// uses only what the cache holds from a cargo build.
#[proc_macro]
pub fn arm_dynamics(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let call_site = proc_macro::Span::call_site();
    let manifest_dir = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_default();
    let cx = expand::Context {
        manifest_dir,
        call_site: format!("{}:{}", call_site.file(), call_site.line()),
        cache: Some(cache::Cache::from_env()),
    };
    expand::expand(input.into(), &cx, &mut derive_and_generate).into()
}

/// The derivation proper: Symbolica (through `armdyn_symbolic`'s serialized engine), then code
/// generation.
#[cfg(feature = "derive")]
fn derive_and_generate(model: &Arm, options: &Options) -> Result<TokenStream, String> {
    use armdyn_symbolic::DeriveError;
    use std::sync::OnceLock;

    /// The first failure to get Symbolica in this compiler process. The compilation fails with
    /// it anyway, so the other invocations report it at once instead of waiting again.
    static ENGINE_FAILURE: OnceLock<String> = OnceLock::new();

    let (model, muscles) = match model {
        Arm::Planar(model, muscles) => (model, muscles),
        // The structured Newton–Euler engine: no Symbolica. With constants every model value
        // is folded into the equations.
        // With `[[muscles]]`, the `Musculoskeletal` implementation too.
        Arm::Spatial(model, muscles) => {
            let spatial = armdyn_spatial::Options {
                symbolic_lengths: false,
                numeric: options.params == armdyn_codegen::ParamsMode::Constants,
            };
            let d = armdyn_spatial::derive(model, &spatial).map_err(|e| e.to_string())?;
            let mut tokens = armdyn_codegen::generate_spatial(&d, options);
            tokens.extend(armdyn_codegen::generate_spatial_muscles(&d, model, muscles, options)?.0);
            return Ok(tokens);
        }
    };
    if let Some(message) = ENGINE_FAILURE.get() {
        return Err(format!("{message} (not tried again in this compilation)"));
    }
    if in_ide_macro_server() {
        return Err(
            "not derived inside rust-analyzer: Symbolica allows one process per user, \
                    and the IDE's macro server would hold it for as long as it runs. Build the \
                    crate with cargo once; the IDE then reads the result from the derivation \
                    cache"
                .into(),
        );
    }
    match armdyn_symbolic::derive(model) {
        Ok(dynamics) => {
            let mut tokens = armdyn_codegen::generate(&dynamics, options);
            // A model with `[[muscles]]` also implements `Musculoskeletal`.
            tokens.extend(armdyn_codegen::generate_muscles(
                &dynamics, muscles, options,
            )?);
            Ok(tokens)
        }
        Err(error @ DeriveError::Engine(_)) => {
            let message = error.to_string();
            let _ = ENGINE_FAILURE.set(message.clone());
            Err(message)
        }
        Err(error) => Err(error.to_string()),
    }
}

/// Without the `derive` feature nothing is derived: only cached expansions are available.
#[cfg(not(feature = "derive"))]
fn derive_and_generate(_: &Arm, _: &Options) -> Result<TokenStream, String> {
    Err(
        "not derived: this build of armdyn-macros has no `derive` feature, so it expands only \
         what the derivation cache holds; enable the feature (it is on by default) to derive"
            .into(),
    )
}

/// Whether this process is rust-analyzer's long-lived proc-macro server rather than `rustc`.
#[cfg(feature = "derive")]
fn in_ide_macro_server() -> bool {
    std::env::current_exe()
        .ok()
        .and_then(|exe| exe.file_name().map(|n| n.to_string_lossy().into_owned()))
        .is_some_and(|name| name.contains("rust-analyzer") || name.contains("proc-macro-srv"))
}

#[cfg(all(test, feature = "derive"))]
mod tests {
    use super::*;

    /// The macro's expansion of a model file is the module that the `generated/` build script
    /// commits and `armdyn codegen` writes (a CLI test checks that one), item for item, but for
    /// the runtime path (`::armdyn::runtime` here, `::armdyn_runtime` there) and the
    /// `include_str!` that makes cargo watch the file.
    /// The expansion of `input` against the committed module `generated/committed/<stem>.rs`.
    fn expands_to_committed(input: &str, stem: &str) {
        expands_to_committed_from(input, stem, None);
    }

    /// The same for an inline model, whose generated docs name where it was written (here
    /// `inline in src/lib.rs:1`) instead of the model file `file`: with that one text replaced,
    /// the expansion is the committed module of the file.
    fn inline_expands_to_committed(input: &str, stem: &str, file: &str) {
        expands_to_committed_from(input, stem, Some(file));
    }

    fn expands_to_committed_from(input: &str, stem: &str, inline_for: Option<&str>) {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let cx = expand::Context {
            manifest_dir: root.clone(),
            call_site: "src/lib.rs:1".into(),
            cache: None,
        };
        let expanded = expand::expand(input.parse().unwrap(), &cx, &mut derive_and_generate);
        let mut from_macro: syn::File = syn::parse2(expanded).unwrap();
        let before = from_macro.items.len();
        from_macro
            .items
            .retain(|item| !matches!(item, syn::Item::Const(c) if c.ident == "_"));
        // A model file is watched through an `include_str!` item; an inline model has none.
        let watched = usize::from(inline_for.is_none());
        assert_eq!(
            from_macro.items.len(),
            before - watched,
            "{stem}: include_str! items"
        );
        let mut from_macro = prettyplease::unparse(&from_macro);
        if let Some(file) = inline_for {
            assert!(from_macro.contains("inline in src/lib.rs:1"), "{stem}");
            from_macro = from_macro.replace("inline in src/lib.rs:1", file);
        }

        let committed =
            std::fs::read_to_string(root.join(format!("generated/committed/{stem}.rs")))
                .unwrap()
                .replace("::armdyn_runtime::", "::armdyn::runtime::");
        let committed = syn::parse_file(&committed).unwrap();
        assert!(
            committed.items.len() >= 4,
            "{stem}: {} items",
            committed.items.len()
        );
        assert_eq!(from_macro, prettyplease::unparse(&committed), "{stem}");
    }

    /// The macro's expansion of a model file is the module that the `generated/` build script
    /// commits and `armdyn codegen` writes (a CLI test checks that one), item for item, but for
    /// the runtime path (`::armdyn::runtime` here, `::armdyn_runtime` there) and the
    /// `include_str!` that makes cargo watch the file.
    #[test]
    fn file_form_expands_to_the_committed_module() {
        expands_to_committed(
            r#"pub struct TwoLinkArm = "models/two_link.toml""#,
            "two_link",
        );
    }

    /// The same for spatial chains: a `[[joints]]`/DH model file and a URDF file's chain.
    #[test]
    fn spatial_files_expand_to_the_committed_modules() {
        expands_to_committed(r#"pub struct Ur5 = "models/ur5.toml""#, "ur5");
        expands_to_committed(r#"pub struct Scara = "models/scara.toml""#, "scara");
        expands_to_committed(
            r#"#[armdyn(tip = "panda_hand_tcp")] pub struct Panda = "crates/model/tests/data/panda.urdf""#,
            "panda",
        );
    }

    /// Shipped spatial models written inline expand to the committed modules of their files:
    /// the SCARA's DH table (`models/scara.toml`) and the human arm's `[[joints]]`
    /// (`models/human_arm.toml`), key for key.
    #[test]
    fn inline_spatial_models_expand_to_the_committed_modules_of_their_files() {
        inline_expands_to_committed(
            "pub struct Scara {
                name: scara,
                convention: standard,
                gravity: [0.0, 0.0, -9.81],
                base: base,
                dh: [
                    { name: shoulder, joint: revolute, a: 0.325, alpha: 0, d: 0.387, theta: 0,
                      link: { name: inner_arm, mass: 5.0, com: [-0.1625, 0.0, 0.0],
                              shape: { cylinder: { radius: 0.05, length: 0.325, axis: [1, 0, 0] } } } },
                    { name: elbow, joint: revolute, a: 0.275, alpha: pi, d: 0, theta: 0,
                      link: { name: outer_arm, mass: 3.0, com: [-0.1375, 0.0, 0.0],
                              shape: { cylinder: { radius: 0.04, length: 0.275, axis: [1, 0, 0] } } } },
                    { name: quill, joint: prismatic, a: 0, alpha: 0, d: 0, theta: 0,
                      limits: { lower: 0.0, upper: 0.21 },
                      link: { name: quill, mass: 1.0, com: [0.0, 0.0, -0.175],
                              shape: { cylinder: { radius: 0.01, length: 0.35, axis: [0, 0, 1] } } } },
                    { name: roll, joint: revolute, a: 0, alpha: 0, d: 0, theta: 0,
                      link: { name: flange, mass: 0.5, com: [0.0, 0.0, 0.015],
                              shape: { cylinder: { radius: 0.04, length: 0.03, axis: [0, 0, 1] } } } },
                ],
            }",
            "scara",
            "models/scara.toml",
        );
        inline_expands_to_committed(
            "pub struct HumanArm {
                name: human_arm,
                gravity: [0.0, 0.0, -9.81],
                base: thorax,
                tip: { xyz: [0.0, 0.0, -0.0862] },
                joints: [
                    { name: shoulder_flexion, type: continuous, axis: [0, -1, 0],
                      link: { name: shoulder_frame_1 } },
                    { name: shoulder_abduction, type: continuous, axis: [-1, 0, 0],
                      link: { name: shoulder_frame_2 } },
                    { name: shoulder_rotation, type: continuous, axis: [0, 0, 1],
                      link: { name: upper_arm, mass: 1.9783, com: [0.0, 0.0, -0.16259724],
                              inertia: { ixx: 0.01275133234, iyy: 0.01135979267, izz: 0.003919042912 } } },
                    { name: elbow_flexion, type: continuous, origin: { xyz: [0.0, 0.0, -0.2817] },
                      axis: [0, -1, 0],
                      link: { name: forearm, mass: 1.1826, com: [0.0, 0.0, -0.12299486],
                              inertia: { ixx: 0.006513848347, iyy: 0.006004975322, izz: 0.001251959326 } } },
                    { name: wrist, type: fixed, origin: { xyz: [0.0, 0.0, -0.2689] },
                      link: { name: hand, mass: 0.4453, com: [0.0, 0.0, -0.068098],
                              inertia: { ixx: 0.001304927893, iyy: 0.0008707669901, izz: 0.0005320543178 } } },
                ],
            }",
            "human_arm",
            "models/human_arm.toml",
        );
    }
}
