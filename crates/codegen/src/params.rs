//! The `…Params<T>` struct of a generated arm, planar or spatial: one field per parameter, the
//! model's values (`Default`), the names in order, and conversion from and to arrays and
//! `(name, value)` pairs.

use proc_macro2::{Ident, TokenStream};
use quote::quote;

/// What differs between the arms' parameter structs.
pub(crate) struct ParamsStruct<'a> {
    /// The struct's visibility and name, and its doc line.
    pub vis: &'a TokenStream,
    pub name: &'a Ident,
    pub doc: String,
    /// Per parameter: the field with its doc, its initialiser from the model's value, its
    /// identifier and its name.
    pub fields: Vec<TokenStream>,
    pub inits: Vec<TokenStream>,
    pub idents: &'a [Ident],
    pub names: &'a [&'a str],
    /// The bound on `T` (`RealField` or `SimdRealField`, with the runtime's path).
    pub bound: TokenStream,
    /// The doc lines of `from_values` that say how the names are formed.
    pub names_doc: &'a [&'a str],
    /// Whether the field names break the snake-case rule (spatial names such as `I1xx`).
    pub non_snake_case: bool,
}

/// The struct, its inherent methods and `Default` for `f64` (the model's values).
pub(crate) fn params_struct(p: ParamsStruct<'_>, rt: &TokenStream) -> TokenStream {
    let ParamsStruct {
        vis,
        name,
        doc,
        fields,
        inits,
        idents,
        names,
        bound,
        names_doc,
        non_snake_case,
    } = p;
    let count = proc_macro2::Literal::usize_unsuffixed(idents.len());
    let (struct_allow, impl_allow) = if non_snake_case {
        (
            quote!(#[allow(non_snake_case)]),
            quote!(#[allow(non_snake_case, clippy::approx_constant, clippy::excessive_precision)]),
        )
    } else {
        (
            quote!(),
            quote!(#[allow(clippy::approx_constant, clippy::excessive_precision)]),
        )
    };
    quote! {
        #[doc = #doc]
        #struct_allow
        #[derive(::core::clone::Clone, ::core::marker::Copy, ::core::fmt::Debug, ::core::cmp::PartialEq)]
        #vis struct #name<T = f64> {
            #(#fields)*
        }

        // The values are the model's, as written; they may look like constants.
        #impl_allow
        impl<T: #bound + ::core::marker::Copy> #name<T> {
            /// The model's parameter values, converted to `T`.
            pub fn model() -> Self {
                Self { #(#inits)* }
            }

            /// The field names, in the order of [`to_array`](Self::to_array).
            pub const NAMES: [&'static str; #count] = [#(#names),*];

            /// The parameters from their values in the order of [`NAMES`](Self::NAMES).
            pub fn from_array(values: [T; #count]) -> Self {
                let [#(#idents),*] = values;
                Self { #(#idents),* }
            }

            /// The parameters from `(name, value)` pairs in any order, every name of
            #(#[doc = #names_doc])*
            ///
            /// # Errors
            /// The first name that is not a parameter, is given twice, or is missing.
            pub fn from_values<'a>(values: &[(&'a str, T)]) -> ::core::result::Result<Self, #rt::ParamsError<'a>> {
                #rt::params::from_named(&Self::NAMES, values).map(Self::from_array)
            }

            /// The values in the order of [`NAMES`](Self::NAMES).
            pub fn to_array(&self) -> [T; #count] {
                [#(self.#idents),*]
            }
        }

        impl ::core::default::Default for #name<f64> {
            fn default() -> Self {
                Self::model()
            }
        }
    }
}
