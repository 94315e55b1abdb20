//! The outer syntax of the macro: attributes, visibility, `struct Name`, and either an inline
//! model `{ … }` or `= "path/to/model.toml"`.

use proc_macro2::{Delimiter, Group, TokenTree};
use syn::parse::{Parse, ParseStream};
use syn::{Attribute, Ident, LitStr, Token, Visibility};

/// One invocation of `arm_dynamics!`.
pub(crate) struct Input {
    /// The attributes on the struct, including `#[armdyn(…)]`.
    pub(crate) attrs: Vec<Attribute>,
    pub(crate) vis: Visibility,
    pub(crate) ident: Ident,
    pub(crate) body: Body,
}

/// Where the model comes from.
pub(crate) enum Body {
    /// `{ gravity: …, links: [ … ] }`, the group with its braces.
    Inline(Group),
    /// `= "models/arm.toml"`, relative to `CARGO_MANIFEST_DIR`.
    File(LitStr),
}

impl Parse for Input {
    fn parse(input: ParseStream) -> syn::Result<Input> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        if !input.peek(Token![struct]) {
            return Err(input.error(
                "expected `struct`: `arm_dynamics! { pub struct MyArm { links: [ … ] } }` \
                 or `arm_dynamics!(pub struct MyArm = \"models/arm.toml\")`",
            ));
        }
        input.parse::<Token![struct]>()?;
        let ident: Ident = input.parse()?;
        if ident.to_string().starts_with("r#") {
            return Err(syn::Error::new(
                ident.span(),
                "the arm's name cannot be a raw identifier",
            ));
        }
        let body = if input.peek(syn::token::Brace) {
            match input.parse::<TokenTree>()? {
                TokenTree::Group(group) if group.delimiter() == Delimiter::Brace => {
                    Body::Inline(group)
                }
                other => return Err(syn::Error::new(other.span(), "expected `{`")),
            }
        } else if input.peek(Token![=]) {
            input.parse::<Token![=]>()?;
            if !input.peek(LitStr) {
                return Err(input.error(
                    "expected the model file's path as a string literal, \
                     e.g. `= \"models/arm.toml\"` (relative to the crate's directory)",
                ));
            }
            Body::File(input.parse()?)
        } else if input.peek(Token![<]) {
            return Err(input.error("an arm type takes no generic parameters here: the generated type is generic over its scalar already"));
        } else {
            return Err(input.error(format!(
                "expected the model after `{ident}`: `{{ gravity: …, links: [ … ] }}` \
                 or `= \"models/arm.toml\"`"
            )));
        };
        if input.peek(Token![;]) {
            input.parse::<Token![;]>()?;
        }
        if !input.is_empty() {
            return Err(input.error(
                "unexpected tokens after the arm: `arm_dynamics!` defines one arm per invocation",
            ));
        }
        Ok(Input {
            attrs,
            vis,
            ident,
            body,
        })
    }
}
