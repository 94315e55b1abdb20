//! The expansion: input → validated [`Model`] → cached or freshly derived code.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use armdyn_codegen::{Options, ParamsMode};
use armdyn_model::Model;
use proc_macro2::TokenStream;
use quote::quote;
use syn::{Attribute, Ident, LitStr};

use crate::cache::Cache;
use crate::diag::{Diagnostics, Locator};
use crate::input::{Body, Input};
use crate::{inline, valid};

/// What the expansion needs to know about its surroundings.
pub(crate) struct Context {
    /// The directory that relative model paths start from (`CARGO_MANIFEST_DIR`).
    pub(crate) manifest_dir: PathBuf,
    /// Where the macro was invoked, `file:line`, for the generated docs.
    pub(crate) call_site: String,
    /// The derivation cache, if any.
    pub(crate) cache: Option<Cache>,
}

/// Derives and generates the code for a model: `armdyn_symbolic::derive` and
/// `armdyn_codegen::generate` in the macro, a stand-in in tests.
pub(crate) type Generator<'a> = dyn FnMut(&Model, &Options) -> Result<TokenStream, String> + 'a;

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
    let (attrs, params) = split_attributes(&input.attrs, &mut diags);

    let (model, file) = match &input.body {
        Body::Inline(group) => {
            let mut locator = Locator::default();
            let parsed = inline::parse_body(group, &input.ident, &mut locator, &mut diags);
            let default = valid::default_name(&input.ident.to_string());
            (valid::check(parsed, &default, &mut diags), None)
        }
        Body::File(path) => match load_file(path, &cx.manifest_dir, &mut diags) {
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
        params,
        source: SOURCE_PLACEHOLDER.to_string(),
    };
    let source = match &input.body {
        Body::Inline(_) => format!("inline in {}", cx.call_site),
        Body::File(path) => path.value(),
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
    model: &Model,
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
fn cache_key(model: &Model, options: &Options) -> String {
    let params = match options.params {
        ParamsMode::Fields => "fields",
        ParamsMode::Constants => "constants",
    };
    format!(
        "armdyn-macros {version}\nbuild {build}\ntype {type_name}\nvis {vis}\nattrs {attrs}\n\
         runtime {runtime}\nparams {params}\nsource {source}\nmodel\n{model}",
        version = env!("CARGO_PKG_VERSION"),
        build = env!("ARMDYN_MACROS_BUILD_ID"),
        type_name = options.type_name,
        vis = options.vis,
        attrs = options.attrs,
        runtime = options.runtime,
        source = options.source,
        model = model.to_toml_string(),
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
) -> (Vec<&'a Attribute>, ParamsMode) {
    let mut passed = Vec::new();
    let mut params = ParamsMode::Fields;
    for attr in attrs {
        if !attr.path().is_ident("armdyn") {
            passed.push(attr);
            continue;
        }
        let result = attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("constants") {
                params = ParamsMode::Constants;
                Ok(())
            } else if meta.path.is_ident("fields") {
                params = ParamsMode::Fields;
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
                     values folded into the code) or `fields` (the default: parameters as fields)"
                )))
            }
        });
        if let Err(error) = result {
            diags.push(0, error);
        }
    }
    (passed, params)
}

/// Reads and validates the model file at `path` (relative to `manifest_dir`), recording every
/// problem at the string literal. Returns the model and the file's full path.
fn load_file(
    path: &LitStr,
    manifest_dir: &Path,
    diags: &mut Diagnostics,
) -> Option<(Model, PathBuf)> {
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
    match Model::from_toml_str(&source, &shown) {
        Ok(model) => Some((model, full)),
        Err(e) => {
            for p in &e.problems {
                let message = if p.line == 0 {
                    format!("{}: {}", e.origin, p.message)
                } else {
                    format!("{}:{}:{}: {}", e.origin, p.line, p.column, p.message)
                };
                diags.push(0, syn::Error::new(path.span(), message));
            }
            None
        }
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
    fn counting(
        calls: &Cell<usize>,
    ) -> impl FnMut(&Model, &Options) -> Result<TokenStream, String> {
        move |model, options| {
            calls.set(calls.get() + 1);
            let name = syn::parse_str::<Ident>(&options.type_name).map_err(|e| e.to_string())?;
            let links = model.links.len();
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
    fn derivation_errors_and_panics_become_compile_errors() {
        let dir = tempfile::tempdir().unwrap();
        let cx = Context {
            cache: None,
            ..context(dir.path())
        };
        let mut failing = |_: &Model, _: &Options| Err("the lock is held by pid 42".to_string());
        let out = expand(INLINE.parse().unwrap(), &cx, &mut failing).to_string();
        assert!(
            out.contains(
                "cannot derive the equations of motion of `Arm`: the lock is held by pid 42"
            ),
            "{out}"
        );
        let mut panicking = |_: &Model, _: &Options| -> Result<TokenStream, String> {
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
        ] {
            let tokens: TokenStream = input.parse().unwrap();
            let out = expand(tokens, &cx, &mut generate).to_string();
            assert!(out.contains("compile_error"), "{input}: {out}");
        }
        assert_eq!(calls.get(), 0);
    }
}
