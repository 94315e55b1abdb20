//! Straight-line code for a set of canonical expressions evaluated together.
//!
//! Within one generated function every distinct `sin`/`cos` is computed once, all of them in
//! one call of the runtime's `trig::sin_cos_of` (vector code for `f64`), every distinct product of parameters and every distinct parameter
//! polynomial is bound once to a temporary, and each output is a sum over its trigonometric
//! factors of `trig · Σ coefficient · velocity-monomial`. Temporaries are named `s_…`, `c_…`,
//! `w_…`, `k_…`, `v_…`; model names never become identifiers, so nothing can shadow the
//! arguments `q`, `qd`, `qdd`, `tau` or the parameters `p`.

use std::collections::BTreeMap;

use armdyn_symbolic::trig::rational_to_f64;
use armdyn_symbolic::{Angle, Kind, Monomial, Rational, Symbols, Trig, TrigPoly};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::ParamsMode;

/// Counts of the arithmetic a generated function performs, for the benchmark report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// `sin`/`cos` evaluations (a `sin_cos` counts as one).
    pub trig: usize,
}

/// Builds the statements of one function body.
pub struct Emitter<'a> {
    symbols: &'a Symbols,
    mode: ParamsMode,
    runtime: TokenStream,
    stmts: Vec<TokenStream>,
    angles: BTreeMap<Angle, (Ident, Ident, bool, bool)>,
    param_monomials: BTreeMap<Monomial, Ident>,
    coefficients: BTreeMap<Vec<(Monomial, Rational)>, Ident>,
    motions: BTreeMap<Monomial, Ident>,
    simd: bool,
    /// Operation counts so far.
    pub ops: OpCount,
}

type Grouped = BTreeMap<Trig, BTreeMap<Monomial, Vec<(Monomial, Rational)>>>;

impl<'a> Emitter<'a> {
    /// A new, empty function body.
    pub fn new(symbols: &'a Symbols, mode: ParamsMode, runtime: TokenStream) -> Self {
        Emitter {
            symbols,
            mode,
            runtime,
            stmts: Vec::new(),
            angles: BTreeMap::new(),
            param_monomials: BTreeMap::new(),
            coefficients: BTreeMap::new(),
            motions: BTreeMap::new(),
            simd: false,
            ops: OpCount::default(),
        }
    }

    /// A body for a `T: SimdRealField` scalar: the trigonometric functions are called by
    /// their lane-wise names (`simd_sin_cos`, …), the same functions for every `RealField`.
    pub fn simd(mut self) -> Self {
        self.simd = true;
        self
    }

    /// The literal `x` converted to the scalar type `T`.
    pub fn literal(&self, x: f64) -> TokenStream {
        let rt = &self.runtime;
        let lit = Literal::f64_suffixed(x);
        quote!(#rt::nalgebra::convert::<f64, T>(#lit))
    }

    fn param_field(&self, v: armdyn_symbolic::Var) -> Ident {
        Ident::new(&self.symbols.field_name(v), Span::call_site())
    }

    /// A polynomial variable: a parameter (`p.m1` or its value), `qd[j]` or `qdd[j]`.
    fn var(&self, v: armdyn_symbolic::Var) -> TokenStream {
        match self.symbols.kind(v) {
            Kind::Param { .. } => match self.mode {
                ParamsMode::Fields => {
                    let f = self.param_field(v);
                    quote!(p.#f)
                }
                ParamsMode::Constants => self.literal(self.symbols.values()[v as usize]),
            },
            Kind::Velocity(j) => {
                let j = Literal::usize_unsuffixed(j);
                quote!(qd[#j])
            }
            Kind::Acceleration(j) => {
                let j = Literal::usize_unsuffixed(j);
                quote!(qdd[#j])
            }
        }
    }

    /// `Π vᵢ^eᵢ` as a product of factors.
    fn product(&mut self, m: &Monomial) -> TokenStream {
        let mut factors = Vec::new();
        for &(v, e) in &m.0 {
            for _ in 0..e {
                factors.push(self.var(v));
            }
        }
        self.ops.muls += factors.len().saturating_sub(1);
        join(&factors, quote!(*))
    }

    fn bind(&mut self, prefix: &str, index: usize, value: TokenStream) -> Ident {
        let name = format_ident!("{}_{}", prefix, index);
        self.stmts.push(quote!(let #name = #value;));
        name
    }

    /// A product of parameters, bound once when it has two or more factors.
    fn param_monomial(&mut self, m: &Monomial) -> TokenStream {
        let degree: u32 = m.0.iter().map(|(_, e)| e).sum();
        if degree <= 1 || self.mode == ParamsMode::Constants {
            return self.product(m);
        }
        if let Some(id) = self.param_monomials.get(m) {
            return quote!(#id);
        }
        let value = self.product(m);
        let id = self.bind("w", self.param_monomials.len(), value);
        self.param_monomials.insert(m.clone(), id.clone());
        quote!(#id)
    }

    /// A velocity/acceleration monomial, bound once when it has two or more factors.
    fn motion(&mut self, m: &Monomial) -> TokenStream {
        let degree: u32 = m.0.iter().map(|(_, e)| e).sum();
        if degree <= 1 {
            return self.product(m);
        }
        if let Some(id) = self.motions.get(m) {
            return quote!(#id);
        }
        let value = self.product(m);
        let id = self.bind("v", self.motions.len(), value);
        self.motions.insert(m.clone(), id.clone());
        quote!(#id)
    }

    /// A parameter polynomial `Σ cᵢ · wᵢ`: a literal in constants mode, else a temporary.
    fn coefficient(&mut self, terms: &[(Monomial, Rational)]) -> TokenStream {
        if self.mode == ParamsMode::Constants {
            let values = self.symbols.values();
            let x: f64 = terms
                .iter()
                .map(|(m, c)| rational_to_f64(c) * m.eval(values))
                .sum();
            return self.literal(x);
        }
        if let [(m, c)] = terms
            && *c == Rational::from(1)
        {
            return self.param_monomial(m);
        }
        if let Some(id) = self.coefficients.get(terms) {
            return quote!(#id);
        }
        let mut parts: Vec<(bool, TokenStream)> = Vec::new();
        for (m, c) in terms {
            let w = self.param_monomial(m);
            let negative = *c < Rational::from(0);
            let mag = if negative { -*c } else { *c };
            let term = if mag == Rational::from(1) {
                w
            } else if m.0.is_empty() {
                self.literal(rational_to_f64(&mag))
            } else {
                self.ops.muls += 1;
                let l = self.literal(rational_to_f64(&mag));
                quote!(#l * #w)
            };
            parts.push((negative, term));
        }
        let value = self.signed_sum(parts);
        let id = self.bind("k", self.coefficients.len(), value);
        self.coefficients.insert(terms.to_vec(), id.clone());
        quote!(#id)
    }

    fn signed_sum(&mut self, parts: Vec<(bool, TokenStream)>) -> TokenStream {
        let mut out = TokenStream::new();
        for (i, (negative, t)) in parts.into_iter().enumerate() {
            match (i, negative) {
                (0, false) => out.extend(t),
                (0, true) => out.extend(quote!(-#t)),
                (_, false) => {
                    self.ops.adds += 1;
                    out.extend(quote!(+ #t));
                }
                (_, true) => {
                    self.ops.adds += 1;
                    out.extend(quote!(- #t));
                }
            }
        }
        if out.is_empty() {
            self.literal(0.0)
        } else {
            out
        }
    }

    /// Registers that `sin` or `cos` of `a` is needed and returns its temporary.
    fn trig_of(&mut self, a: &Angle, sine: bool) -> Ident {
        let index = self.angles.len();
        let entry = self.angles.entry(a.clone()).or_insert_with(|| {
            (
                format_ident!("s_{}", index),
                format_ident!("c_{}", index),
                false,
                false,
            )
        });
        if sine {
            entry.2 = true;
            entry.0.clone()
        } else {
            entry.3 = true;
            entry.1.clone()
        }
    }

    fn group(&self, poly: &TrigPoly) -> Grouped {
        let mut groups: Grouped = BTreeMap::new();
        for (t, m, c) in poly.terms() {
            let (params, motion): (Vec<_>, Vec<_>) =
                m.0.iter().partition(|(v, _)| self.symbols.is_param(*v));
            groups
                .entry(t.clone())
                .or_default()
                .entry(Monomial(motion))
                .or_default()
                .push((Monomial(params), *c));
        }
        groups
    }

    /// The expression of one output, using (and extending) the shared temporaries.
    pub fn expr(&mut self, poly: &TrigPoly) -> TokenStream {
        let groups = self.group(poly);
        let mut parts: Vec<(bool, TokenStream)> = Vec::new();
        for (trig, by_motion) in groups {
            let mut inner: Vec<(bool, TokenStream)> = Vec::new();
            for (motion, coeffs) in by_motion {
                // Pull an overall sign out of single-term coefficients: `- w_0 * v_1`.
                let (negative, coeffs) = match coeffs.as_slice() {
                    [(m, c)] if *c < Rational::from(0) => (true, vec![(m.clone(), -*c)]),
                    _ => (false, coeffs),
                };
                let k = self.coefficient(&coeffs);
                let term = if motion.0.is_empty() {
                    k
                } else {
                    let v = self.motion(&motion);
                    self.ops.muls += 1;
                    quote!(#k * #v)
                };
                inner.push((negative, term));
            }
            let (negative, body) = match inner.as_slice() {
                [(neg, t)] => (*neg, t.clone()),
                _ => (false, {
                    let s = self.signed_sum(inner);
                    quote!((#s))
                }),
            };
            let term = match &trig {
                Trig::One => body,
                Trig::Cos(a) => {
                    let c = self.trig_of(a, false);
                    self.ops.muls += 1;
                    quote!(#c * #body)
                }
                Trig::Sin(a) => {
                    let s = self.trig_of(a, true);
                    self.ops.muls += 1;
                    quote!(#s * #body)
                }
            };
            parts.push((negative, term));
        }
        self.signed_sum(parts)
    }

    /// Binds an output expression to a temporary, for outputs used more than once.
    pub fn bind_output(&mut self, index: usize, value: TokenStream) -> TokenStream {
        let id = self.bind("e", index, value);
        quote!(#id)
    }

    /// The statements, starting with the angle sums and their sines and cosines.
    pub fn finish(mut self) -> (TokenStream, OpCount) {
        let mut head = Vec::new();
        let mut args = Vec::new();
        let mut pairs = Vec::new();
        for (a, (s, c, need_s, need_c)) in &self.angles {
            let mut angle = TokenStream::new();
            for (j, &k) in a.0.iter().enumerate().filter(|(_, k)| **k != 0) {
                let j = Literal::usize_unsuffixed(j);
                let mag = k.unsigned_abs();
                let term = if mag == 1 {
                    quote!(q[#j])
                } else {
                    self.ops.muls += 1;
                    let l = self.literal(f64::from(mag));
                    quote!(#l * q[#j])
                };
                angle.extend(match (angle.is_empty(), k < 0) {
                    (true, false) => term,
                    (true, true) => quote!(-#term),
                    (false, false) => quote!(+ #term),
                    (false, true) => quote!(- #term),
                });
            }
            let parts = a.0.iter().filter(|k| **k != 0).count();
            self.ops.adds += parts.saturating_sub(1);
            self.ops.trig += 1;
            let s = if *need_s { quote!(#s) } else { quote!(_) };
            let c = if *need_c { quote!(#c) } else { quote!(_) };
            pairs.push(quote!((#s, #c)));
            args.push(angle);
        }
        // Every angle's sine and cosine in one call: vector code for `f64`, the scalar's own
        // `sin_cos` otherwise.
        if !args.is_empty() {
            let rt = &self.runtime;
            let f = if self.simd {
                quote!(simd_sin_cos_of)
            } else {
                quote!(sin_cos_of)
            };
            head.push(quote!(let [#(#pairs),*] = #rt::trig::#f([#(#args),*]);));
        }
        let stmts = self.stmts;
        (quote!(#(#head)* #(#stmts)*), self.ops)
    }
}

fn join(items: &[TokenStream], sep: TokenStream) -> TokenStream {
    let mut out = TokenStream::new();
    for (i, t) in items.iter().enumerate() {
        if i > 0 {
            out.extend(sep.clone());
        }
        out.extend(t.clone());
    }
    out
}

/// The methods through which a generated arm's parameters are set and read, planar and spatial
/// alike: `new`, `params`, `set_params` and `update_params`. Every setter recomputes `hoisted`
/// (the values that depend on the parameters alone, from the arm's `hoisted_values`), so no
/// method can read values left over from other parameters.
pub(crate) fn parameter_methods(params_name: &Ident) -> TokenStream {
    quote! {
        /// An arm with the given parameters (and what follows from them alone, computed
        /// once here rather than on every call).
        pub fn new(params: #params_name<T>) -> Self {
            Self { hoisted: Self::hoisted_values(&params), params }
        }

        /// The parameters.
        pub fn params(&self) -> &#params_name<T> {
            &self.params
        }

        /// Replaces the parameters (and recomputes what follows from them alone).
        pub fn set_params(&mut self, params: #params_name<T>) {
            *self = Self::new(params);
        }

        /// Changes the parameters in place, e.g. `arm.update_params(|p| p.m2 = 1.8)`,
        /// and recomputes what follows from them alone.
        pub fn update_params(&mut self, change: impl ::core::ops::FnOnce(&mut #params_name<T>)) {
            let mut params = self.params;
            change(&mut params);
            self.set_params(params);
        }
    }
}
