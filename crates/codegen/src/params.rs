//! The `…Params<T>` struct of a generated arm, planar or spatial: one field per parameter, the
//! model's values (`Default`), the parameters and their names in order, and conversion from
//! and to arrays and `(parameter, value)` pairs.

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
    /// Per parameter: its identity, an expression of `armdyn_runtime::params::Parameter`
    /// (imported as `P`), e.g. `P::mass(0)`.
    pub parameters: Vec<TokenStream>,
    /// Whether the parameters have components (spatial arms: `C::X`, with
    /// `armdyn_runtime::params::Component` imported as `C`).
    pub components: bool,
    /// The bound on `T` (`RealField` or `SimdRealField`, with the runtime's path).
    pub bound: TokenStream,
    /// The doc lines of `NAMES` that say how the names are formed.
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
        parameters,
        components,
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
    let imports = if components {
        quote!(use #rt::params::{Component as C, Parameter as P};)
    } else {
        quote!(use #rt::params::Parameter as P;)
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

            /// What each parameter is, in the order of [`to_array`](Self::to_array).
            pub const PARAMETERS: [#rt::params::Parameter; #count] = {
                #imports
                [#(#parameters),*]
            };

            /// The field names, in the order of [`PARAMETERS`](Self::PARAMETERS) (their
            /// `Display`), as
            #(#[doc = #names_doc])*
            pub const NAMES: [&'static str; #count] = [#(#names),*];

            /// The parameters from their values in the order of [`PARAMETERS`](Self::PARAMETERS).
            pub fn from_array(values: [T; #count]) -> Self {
                let [#(#idents),*] = values;
                Self { #(#idents),* }
            }

            /// The parameters from `(parameter, value)` pairs in any order, every one of
            /// [`PARAMETERS`](Self::PARAMETERS) exactly once.
            ///
            /// # Errors
            /// The first parameter that the arm does not have, is given twice, or is missing.
            pub fn from_values(values: &[(#rt::params::Parameter, T)]) -> ::core::result::Result<Self, #rt::ParamsError> {
                #rt::params::from_parameters(&Self::PARAMETERS, values).map(Self::from_array)
            }

            /// The values in the order of [`PARAMETERS`](Self::PARAMETERS).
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
