//! The expansion: input → validated [`Model`] or [`SpatialModel`] (inline or from a file) →
//! cached or freshly derived code.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use armdyn_codegen::{Options, ParamsMode};
use armdyn_model::{
    AnyModel, Model, ModelError, MuscleModel, MuscleSpec, SpatialModel, SpatialMuscleModel,
};
use proc_macro2::TokenStream;
use quote::quote;
use syn::{Attribute, Ident, LitStr};

use crate::cache::Cache;
use crate::diag::{Diagnostics, Locator};
use crate::input::{Body, Input};
use crate::{inline, inline_spatial, valid};

/// What the expansion needs to know about its surroundings.
pub(crate) struct Context {
    /// The directory that relative model paths start from (`CARGO_MANIFEST_DIR`).
    pub(crate) manifest_dir: PathBuf,
    /// Where the macro was invoked, `file:line`, for the generated docs.
    pub(crate) call_site: String,
    /// The derivation cache, if any.
    pub(crate) cache: Option<Cache>,
}

/// A validated model of either kind.
pub(crate) enum Arm {
    /// A planar arm (inline, or a planar model file) and its muscles (possibly none).
    Planar(Model, Vec<MuscleSpec>),
    /// A spatial chain (inline, a `[[joints]]` or DH model file, or a URDF file's chain) and its
    /// muscles (possibly none).
    Spatial(SpatialModel, Vec<MuscleSpec>),
}

/// Derives and generates the code for a model: `armdyn_symbolic::derive` and
/// `armdyn_codegen::generate` (or `armdyn_spatial::derive` and
/// `armdyn_codegen::generate_spatial`) in the macro, a stand-in in tests.
pub(crate) type Generator<'a> = dyn FnMut(&Arm, &Options) -> Result<TokenStream, String> + 'a;

/// What the `#[armdyn(…)]` attributes ask for.
#[derive(Default)]
struct Settings {
    params: ParamsMode,
    /// `root = "link"`: a URDF file's base link.
    root: Option<LitStr>,
    /// `tip = "link"`: a URDF file's last link.
    tip: Option<LitStr>,
}

/// Stands for `Options::source` while generating, so that the cached code does not depend on
/// where the macro is invoked (an inline model moves whenever a line is added above it); it is
/// replaced by the real source afterwards.
const SOURCE_PLACEHOLDER: &str = "@@armdyn-macros:source@@";

/// Expands one invocation; every problem becomes a compile error.
pub(crate) fn expand(input: TokenStream, cx: &Context, generate: &mut Generator) -> TokenStream {
    match try_expand(input, cx, generate) {
        Ok(tokens) => tokens,
        Err(error) => error.to_compile_error(),
    }
}

fn try_expand(
    input: TokenStream,
    cx: &Context,
    generate: &mut Generator,
) -> syn::Result<TokenStream> {
    let input: Input = syn::parse2(input)?;
    let mut diags = Diagnostics::default();
    let (attrs, settings) = split_attributes(&input.attrs, &mut diags);
    let urdf = matches!(&input.body, Body::File(path) if is_urdf(&path.value()));
    if !urdf {
        for option in [&settings.root, &settings.tip].into_iter().flatten() {
            diags.push(
                0,
                syn::Error::new(
                    option.span(),
                    "`root` and `tip` select the chain of a URDF file: give them with \
                     `= \"robot.urdf\"`",
                ),
            );
        }
    }

    let (model, file) = match &input.body {
        Body::Inline(group) => {
            let mut locator = Locator::default();
            let default = valid::default_name(&input.ident.to_string());
            let model = if inline_spatial::is_spatial(group) {
                inline_spatial::parse_body(group, &input.ident, &default, &mut locator, &mut diags)
                    .map(|(m, muscles)| Arm::Spatial(m, muscles))
            } else {
                let parsed = inline::parse_body(group, &input.ident, &mut locator, &mut diags);
                valid::check(parsed, &default, &mut diags)
                    .map(|(m, muscles)| Arm::Planar(m, muscles))
            };
            (model, None)
        }
        Body::File(path) => match load_file(path, &cx.manifest_dir, &settings, &mut diags) {
            Some((model, file)) => (Some(model), Some(file)),
            None => (None, None),
        },
    };
    if let Some(error) = diags.into_error() {
        return Err(error);
    }
    let Some(model) = model else {
        return Err(syn::Error::new(
            input.ident.span(),
            "internal error in arm_dynamics!: no model and no error",
        ));
    };

    let vis = &input.vis;
    let options = Options {
        type_name: input.ident.to_string(),
        vis: quote!(#vis),
        attrs: quote!(#(#attrs)*),
        runtime: quote!(::armdyn::runtime),
        params: settings.params,
        source: SOURCE_PLACEHOLDER.to_string(),
    };
    let source = match &input.body {
        Body::Inline(_) => format!("inline in {}", cx.call_site),
        Body::File(path) => {
            // As `armdyn codegen` names a URDF file's chain.
            let selected: Vec<String> = [("root", &settings.root), ("tip", &settings.tip)]
                .into_iter()
                .filter_map(|(what, link)| link.as_ref().map(|l| format!("{what} `{}`", l.value())))
                .collect();
            if selected.is_empty() {
                path.value()
            } else {
                format!("{} ({})", path.value(), selected.join(", "))
            }
        }
    };

    let mut tokens = generated(&model, &options, &source, cx, generate, &input.ident)?;
    if let Some(file) = file.as_deref().and_then(Path::to_str) {
        // Makes cargo rebuild (and so re-expand) the crate when the model file changes.
        let file = LitStr::new(file, input.ident.span());
        tokens.extend(quote! { const _: &str = ::core::include_str!(#file); });
    }
    Ok(tokens)
}

/// The generated code for `model`: from the cache when it holds a readable entry, else
/// generated (and cached).
fn generated(
    model: &Arm,
    options: &Options,
    source: &str,
    cx: &Context,
    generate: &mut Generator,
    ident: &Ident,
) -> syn::Result<TokenStream> {
    let key = cache_key(model, options);
    if let Some(text) = cx.cache.as_ref().and_then(|c| c.get(&key))
        && let Ok(tokens) = with_source(&text, source).parse::<TokenStream>()
    {
        return Ok(tokens);
    }
    let fresh = match catch_unwind(AssertUnwindSafe(|| generate(model, options))) {
        Ok(Ok(tokens)) => tokens,
        Ok(Err(message)) => {
            return Err(syn::Error::new(
                ident.span(),
                format!("cannot derive the equations of motion of `{ident}`: {message}"),
            ));
        }
        Err(panic) => {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            return Err(syn::Error::new(
                ident.span(),
                format!("internal error in arm_dynamics! while generating `{ident}`: {message}"),
            ));
        }
    };
    let text = fresh.to_string();
    // The same path as a cache hit, so that both give identical tokens.
    let tokens = with_source(&text, source)
        .parse::<TokenStream>()
        .map_err(|e| {
            syn::Error::new(
                ident.span(),
                format!("internal error in arm_dynamics!: the generated code does not parse: {e}"),
            )
        })?;
    if let Some(cache) = &cx.cache {
        cache.put(&key, &text);
    }
    Ok(tokens)
}

/// Everything the generated code depends on, as one text.
fn cache_key(model: &Arm, options: &Options) -> String {
    let params = match options.params {
        ParamsMode::Fields => "fields",
        ParamsMode::Constants => "constants",
    };
    let (kind, model) = match model {
        Arm::Planar(m, muscles) if muscles.is_empty() => ("planar", m.to_toml_string()),
        Arm::Planar(m, muscles) => (
            "planar",
            format!("{}\nmuscles {muscles:?}", m.to_toml_string()),
        ),
        Arm::Spatial(m, muscles) if muscles.is_empty() => ("spatial", m.to_toml_string()),
        Arm::Spatial(m, muscles) => (
            "spatial",
            format!("{}\nmuscles {muscles:?}", m.to_toml_string()),
        ),
    };
    format!(
        "armdyn-macros {version}\nbuild {build}\ntype {type_name}\nvis {vis}\nattrs {attrs}\n\
         runtime {runtime}\nparams {params}\nsource {source}\n{kind} model\n{model}",
        version = env!("CARGO_PKG_VERSION"),
        build = env!("ARMDYN_MACROS_BUILD_ID"),
        type_name = options.type_name,
        vis = options.vis,
        attrs = options.attrs,
        runtime = options.runtime,
        source = options.source,
    )
}

/// `text` with the source placeholder replaced by `source`, escaped for a string literal.
fn with_source(text: &str, source: &str) -> String {
    let quoted = format!("{source:?}");
    let escaped = &quoted[1..quoted.len() - 1];
    text.replace(SOURCE_PLACEHOLDER, escaped)
}

/// Separates `#[armdyn(…)]` from the attributes passed on to the arm type.
fn split_attributes<'a>(
    attrs: &'a [Attribute],
    diags: &mut Diagnostics,
) -> (Vec<&'a Attribute>, Settings) {
    let mut passed = Vec::new();
    let mut settings = Settings::default();
    for attr in attrs {
        if !attr.path().is_ident("armdyn") {
            passed.push(attr);
            continue;
        }
        let result = attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("constants") {
                settings.params = ParamsMode::Constants;
                Ok(())
            } else if meta.path.is_ident("fields") {
                settings.params = ParamsMode::Fields;
                Ok(())
            } else if meta.path.is_ident("root") {
                settings.root = Some(meta.value()?.parse()?);
                Ok(())
            } else if meta.path.is_ident("tip") {
                settings.tip = Some(meta.value()?.parse()?);
                Ok(())
            } else {
                let path = &meta.path;
                let option = quote!(#path).to_string().replace(' ', "");
                let hint = if option.starts_with("const") {
                    " (did you mean `constants`?)"
                } else {
                    ""
                };
                Err(meta.error(format!(
                    "unknown armdyn option `{option}`{hint}; expected `constants` (the model's \
                     values folded into the code), `fields` (the default: parameters as fields), \
                     or `root = \"link\"` / `tip = \"link\"` (a URDF file's chain)"
                )))
            }
        });
        if let Err(error) = result {
            diags.push(0, error);
        }
    }
    (passed, settings)
}

fn is_urdf(path: &str) -> bool {
    Path::new(path)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// Reads and validates the model file at `path` (relative to `manifest_dir`): a planar or
/// spatial model file, or a URDF file's chain (`settings.root`, `settings.tip`), recording
/// every problem at the string literal. Returns the model and the file's full path.
fn load_file(
    path: &LitStr,
    manifest_dir: &Path,
    settings: &Settings,
    diags: &mut Diagnostics,
) -> Option<(Arm, PathBuf)> {
    let full = manifest_dir.join(path.value());
    let shown = full.display().to_string();
    let source = match std::fs::read_to_string(&full) {
        Ok(source) => source,
        Err(e) => {
            let hint = if Path::new(&path.value()).is_relative() {
                " (a relative path starts at the crate's directory, where its Cargo.toml is)"
            } else {
                ""
            };
            diags.push(
                0,
                syn::Error::new(
                    path.span(),
                    format!("cannot read the model file {shown}{hint}: {e}"),
                ),
            );
            return None;
        }
    };
    let loaded = if is_urdf(&path.value()) {
        let selection = armdyn_model::urdf::Selection {
            root: settings.root.as_ref().map(LitStr::value),
            tip: settings.tip.as_ref().map(LitStr::value),
            ..Default::default()
        };
        armdyn_model::urdf::import(&source, &shown, &selection)
            .map(|l| Arm::Spatial(l.model, Vec::new()))
    } else {
        AnyModel::from_toml_str(&source, &shown).and_then(|m| match m {
            // With its `[[muscles]]`, which generate the `Musculoskeletal` implementation.
            AnyModel::Planar(_) => {
                MuscleModel::from_toml_str(&source, &shown).map(|m| Arm::Planar(m.model, m.muscles))
            }
            AnyModel::Spatial(_) => SpatialMuscleModel::from_toml_str(&source, &shown)
                .map(|m| Arm::Spatial(m.model, m.muscles)),
        })
    };
    match loaded {
        Ok(model) => Some((model, full)),
        Err(e) => {
            report(&e, path, diags);
            None
        }
    }
}

/// Every problem of a model file at the path's string literal, `file:line:column: message`.
fn report(e: &ModelError, path: &LitStr, diags: &mut Diagnostics) {
    for p in &e.problems {
        let message = if p.line == 0 {
            format!("{}: {}", e.origin, p.message)
        } else {
            format!("{}:{}:{}: {}", e.origin, p.line, p.column, p.message)
        };
        diags.push(0, syn::Error::new(path.span(), message));
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;

    fn context(cache: &Path) -> Context {
        Context {
            manifest_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."),
            call_site: "src/lib.rs:3".into(),
            cache: Some(Cache::new(cache)),
        }
    }

    /// A stand-in for the derivation that counts its calls and writes the source into a doc.
    fn counting(calls: &Cell<usize>) -> impl FnMut(&Arm, &Options) -> Result<TokenStream, String> {
        move |model, options| {
            calls.set(calls.get() + 1);
            let name = syn::parse_str::<Ident>(&options.type_name).map_err(|e| e.to_string())?;
            let links = match model {
                Arm::Planar(m, _) => m.links.len(),
                Arm::Spatial(m, _) => m.dof(),
            };
            let doc = format!("From {}.", options.source);
            Ok(quote! {
                #[doc = #doc]
                pub struct #name;
                impl #name { pub const LINKS: usize = #links; }
            })
        }
    }

    const INLINE: &str = "pub struct Arm { links: [{ mass: 1, length: 0.5, shape: rod }] }";

    #[test]
    fn expanding_the_same_model_twice_uses_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let cx = context(dir.path());
        let calls = Cell::new(0);
        let mut generate = counting(&calls);
        let first = expand(INLINE.parse().unwrap(), &cx, &mut generate);
        assert_eq!(calls.get(), 1);
        assert!(
            first.to_string().contains("inline in src/lib.rs:3"),
            "{first}"
        );

        // Moved to another line: still a hit, with the new place in the docs.
        let moved = Context {
            call_site: "src/lib.rs:40".into(),
            ..context(dir.path())
        };
        let second = expand(INLINE.parse().unwrap(), &moved, &mut generate);
        assert_eq!(calls.get(), 1, "the second expansion derived again");
        assert_eq!(
            second.to_string(),
            first.to_string().replace("src/lib.rs:3", "src/lib.rs:40")
        );

        // A different model, or different options, is a miss.
        let heavier = "pub struct Arm { links: [{ mass: 2, length: 0.5, shape: rod }] }";
        expand(heavier.parse().unwrap(), &cx, &mut generate);
        assert_eq!(calls.get(), 2);
        let constants = format!("#[armdyn(constants)] {INLINE}");
        expand(constants.parse().unwrap(), &cx, &mut generate);
        assert_eq!(calls.get(), 3);
    }

    #[test]
    fn a_corrupt_cache_entry_is_regenerated() {
        let dir = tempfile::tempdir().unwrap();
        let cx = context(dir.path());
        let calls = Cell::new(0);
        let mut generate = counting(&calls);
        let first = expand(INLINE.parse().unwrap(), &cx, &mut generate);
        let entries: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(entries.len(), 1);
        std::fs::write(&entries[0], "armdyn-macros derivation cache v1\nbroken").unwrap();
        let second = expand(INLINE.parse().unwrap(), &cx, &mut generate);
        assert_eq!(calls.get(), 2);
        assert_eq!(second.to_string(), first.to_string());
        // And the entry is good again.
        expand(INLINE.parse().unwrap(), &cx, &mut generate);
        assert_eq!(calls.get(), 2);
    }

    #[test]
    fn the_file_form_reads_the_model_and_tracks_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let cx = context(dir.path());
        let calls = Cell::new(0);
        let mut generate = counting(&calls);
        let out = expand(
            r#"pub(crate) struct Three = "models/three_link.toml""#
                .parse()
                .unwrap(),
            &cx,
            &mut generate,
        )
        .to_string();
        assert!(out.contains("LINKS : usize = 3usize"), "{out}");
        assert!(out.contains("From models/three_link.toml."), "{out}");
        assert!(out.contains("include_str !"), "{out}");
        assert!(out.contains("three_link.toml\")"), "{out}");
    }

    #[test]
    fn spatial_files_and_urdf_chains_are_read_with_their_errors_at_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let cx = context(dir.path());
        let calls = Cell::new(0);
        let mut generate = counting(&calls);
        let mut run = |input: &str| expand(input.parse().unwrap(), &cx, &mut generate).to_string();
        let out = run(r#"pub struct Ur5 = "models/ur5.toml""#);
        assert!(out.contains("LINKS : usize = 6usize"), "{out}");
        assert!(out.contains("From models/ur5.toml."), "{out}");
        let out = run(
            r#"#[armdyn(tip = "panda_link8")] struct P = "crates/model/tests/data/panda.urdf""#,
        );
        assert!(out.contains("LINKS : usize = 7usize"), "{out}");
        assert!(
            out.contains("From crates/model/tests/data/panda.urdf (tip `panda_link8`)."),
            "{out}"
        );
        assert_eq!(calls.get(), 2);
        // A tip that is no link, a tip on a TOML file, a bad option value: errors, no derivation.
        let out = run(
            r#"#[armdyn(tip = "no_such_link")] struct P = "crates/model/tests/data/panda.urdf""#,
        );
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("panda.urdf"), "{out}");
        assert!(out.contains("no_such_link"), "{out}");
        let out = run(r#"#[armdyn(tip = "x")] struct U = "models/ur5.toml""#);
        assert!(
            out.contains("`root` and `tip` select the chain of a URDF file"),
            "{out}"
        );
        let out = run(r#"#[armdyn(tip = 3)] struct U = "models/ur5.toml""#);
        assert!(out.contains("compile_error"), "{out}");
        assert_eq!(calls.get(), 2);
    }

    #[test]
    fn derivation_errors_and_panics_become_compile_errors() {
        let dir = tempfile::tempdir().unwrap();
        let cx = Context {
            cache: None,
            ..context(dir.path())
        };
        let mut failing = |_: &Arm, _: &Options| Err("the lock is held by pid 42".to_string());
        let out = expand(INLINE.parse().unwrap(), &cx, &mut failing).to_string();
        assert!(
            out.contains(
                "cannot derive the equations of motion of `Arm`: the lock is held by pid 42"
            ),
            "{out}"
        );
        let mut panicking = |_: &Arm, _: &Options| -> Result<TokenStream, String> {
            panic!("codegen bug");
        };
        let out = expand(INLINE.parse().unwrap(), &cx, &mut panicking).to_string();
        assert!(out.contains("internal error"), "{out}");
        assert!(out.contains("codegen bug"), "{out}");
    }

    #[test]
    fn nothing_panics_on_odd_input() {
        let dir = tempfile::tempdir().unwrap();
        let cx = context(dir.path());
        let calls = Cell::new(0);
        let mut generate = counting(&calls);
        for input in [
            "",
            "struct",
            "pub struct",
            "struct A",
            "struct A = 3",
            "struct A = \"\"",
            "struct A = \"/\"",
            "struct A {} extra",
            "struct A<T> {}",
            "#[armdyn] struct A {}",
            "#[armdyn(speed)] struct A {}",
            "struct A { links: [{}] }",
            "struct A { links: [{ mass: -, length: --1, com: 1e999, inertia: 1u8 }] }",
            "struct A { links: [{ shape: cylinder { radius: { } } }] }",
            "struct A { links: [{ name: r#type, mass: 1, length: 1, shape: point }] }",
            "struct A { links: [[], (), 1] }",
            "struct A { name: \"x\", gravity: -9.81, angles: \"relative\", links: {} }",
            "struct A { joints: [] }",
            "struct A { joints: {} }",
            "struct A { joints: [{}], links: [] }",
            "struct A { dh: [{ joint: revolute }] }",
            "struct A { convention: , joints: 3, dh: [[]] }",
            "struct A { joints: [{ type: revolute, axis: [0, 0, 1], link: { mass: 1, inertia: { ixx: 1e999 } } }] }",
            "struct A { joints: [{ type: revolute, axis: [-, 0, 1], origin: { rpy: [pi/0, --pi, 2*pi*pi] } }] }",
            "struct A { joints: [{ type: r#fixed, link: { mass: 1, shape: {} } }, { type: fixed }] }",
            "struct A { joints: [{ type: revolute, axis: [0, 0, 1], link: { name: base, mass: 1, shape: point } }] }",
            "#[armdyn(tip = \"x\")] struct A { joints: [{ type: revolute, axis: [0, 0, 1], link: { mass: 1, shape: point, com: [1, 0, 0] } }] }",
        ] {
            let tokens: TokenStream = input.parse().unwrap();
            let out = expand(tokens, &cx, &mut generate).to_string();
            assert!(out.contains("compile_error"), "{input}: {out}");
        }
        assert_eq!(calls.get(), 0);
    }
}
