//! Arm type names that collide with a name the generated items use unqualified: the scalar
//! parameter `T` and the primitive types (`f64`, `str`, `usize`, …).
//!
//! The generated items name the prelude's items by full paths (`::core::…`), so any other type
//! name is safe. For a colliding one the items are generated under a placeholder name and then
//! rewritten token by token: the scalar parameter becomes `Scalar` (when the arm is `T`), a
//! primitive the arm's name shadows becomes `::core::primitive::…`, and the placeholder becomes
//! the arm's name again. Every other name generates exactly the items it always did.

use proc_macro2::{Group, Ident, Literal, Punct, Spacing, TokenStream, TokenTree};

use crate::Options;

/// The scalar type parameter of the generated items.
const SCALAR: &str = "T";

/// The scalar parameter's name when the arm itself is named `T`.
const SCALAR_RENAMED: &str = "Scalar";

/// The primitive types, which a struct of the same name shadows.
const PRIMITIVES: [&str; 17] = [
    "bool", "char", "str", "f32", "f64", "i8", "i16", "i32", "i64", "i128", "isize", "u8", "u16",
    "u32", "u64", "u128", "usize",
];

/// The name the items are generated under when the arm's name collides.
const PLACEHOLDER: &str = "ArmdynGeneratedArmPlaceholder";

/// Whether `name` as an arm's type name collides with a name the generated items use.
pub fn collides(name: &str) -> bool {
    name == SCALAR || PRIMITIVES.contains(&name)
}

/// The options to generate the items under when the arm's type name collides (a placeholder
/// name; [`restore`] gives the items their name back), `None` when it does not.
pub(crate) fn placeholder(options: &Options) -> Option<Options> {
    collides(&options.type_name).then(|| Options {
        type_name: PLACEHOLDER.to_string(),
        ..options.clone()
    })
}

/// The items generated under [`placeholder`]'s options, named `name`.
pub(crate) fn restore(items: TokenStream, name: &str) -> TokenStream {
    rewrite(items, name)
}

/// `tokens` with the placeholder renamed to `name` and the names `name` would shadow replaced.
fn rewrite(tokens: TokenStream, name: &str) -> TokenStream {
    let mut out = TokenStream::new();
    for tree in tokens {
        match tree {
            TokenTree::Group(g) => {
                let mut inner = Group::new(g.delimiter(), rewrite(g.stream(), name));
                inner.set_span(g.span());
                out.extend([TokenTree::Group(inner)]);
            }
            TokenTree::Ident(i) => {
                let text = i.to_string();
                if let Some(rest) = text.strip_prefix(PLACEHOLDER) {
                    out.extend([TokenTree::Ident(Ident::new(
                        &format!("{name}{rest}"),
                        i.span(),
                    ))]);
                } else if text == SCALAR && name == SCALAR {
                    out.extend([TokenTree::Ident(Ident::new(SCALAR_RENAMED, i.span()))]);
                } else if text == name && PRIMITIVES.contains(&name) {
                    for part in ["core", "primitive", name] {
                        out.extend([
                            TokenTree::Punct(Punct::new(':', Spacing::Joint)),
                            TokenTree::Punct(Punct::new(':', Spacing::Alone)),
                            TokenTree::Ident(Ident::new(part, i.span())),
                        ]);
                    }
                } else {
                    out.extend([TokenTree::Ident(i)]);
                }
            }
            TokenTree::Literal(l) => {
                let text = l.to_string();
                let renamed = text
                    .contains(PLACEHOLDER)
                    .then(|| text.replace(PLACEHOLDER, name))
                    .and_then(|t| t.parse::<Literal>().ok());
                out.extend([TokenTree::Literal(renamed.unwrap_or(l))]);
            }
            punct @ TokenTree::Punct(_) => out.extend([punct]),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    #[test]
    fn a_colliding_name_is_restored_and_what_it_would_shadow_is_renamed() {
        let items = quote! {
            /// The arm `ArmdynGeneratedArmPlaceholder`.
            pub struct ArmdynGeneratedArmPlaceholder<T = f64> { p: ArmdynGeneratedArmPlaceholderParams<T>, n: &'static str }
        };
        let t = rewrite(items.clone(), "T").to_string();
        assert!(t.contains("pub struct T < Scalar = f64 >"), "{t}");
        assert!(t.contains("TParams < Scalar >"), "{t}");
        assert!(t.contains("The arm `T`"), "{t}");
        let f = rewrite(items, "f64").to_string();
        assert!(
            f.contains("pub struct f64 < T = :: core :: primitive :: f64 >"),
            "{f}"
        );
        assert!(f.contains("& 'static str"), "{f}");
        assert!(!collides("Result") && !collides("S") && !collides("N") && collides("usize"));
    }
}
