//! Generated musculoskeletal code for spatial chains: the `Musculoskeletal` and
//! `SimdMusculoskeletal` implementations of a generated spatial arm with `[[muscles]]`.
//!
//! The paths come from one expression graph over `q` ([`armdyn_muscle::path_graph`]: geometric
//! paths `l = Σₛ ‖pₛ₊₁(q) − pₛ(q)‖` exactly, with square roots, and the model's geometry folded
//! in as numbers), with `rⱼ = −∂l/∂qⱼ` and `∂rⱼ/∂qₖ = −∂²l/∂qⱼ∂qₖ` differentiated on the graph;
//! the spatial emitter writes them as straight-line code with each joint's sine and cosine
//! computed once. The musculotendons and activation laws are the planar generator's
//! ([`crate::muscles::musculoskeletal_items`]), and the skeleton's forward dynamics and its
//! derivatives are the generated spatial arm's own (`ArmDerivatives`, `SimdDynamics`).
//!
//! The paths depend on the chain's geometry only, which a generated spatial arm holds as
//! constants (its parameters are inertial), so they stay exact when the parameters change.

use armdyn_model::{MuscleSpec, SpatialModel};
use armdyn_muscle::PathGraph;
use armdyn_spatial::SpatialDynamics;
use armdyn_spatial::armdyn_expr::{Graph, Id, Node, OpCount};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::muscles::{musculoskeletal_items, unsupported};
use crate::spatial::{Emitter, Source};
use crate::{Options, ParamsMode};

/// The path graph as the spatial emitter's source: its symbols are `q1 … qn`, no parameters.
struct Paths<'a> {
    graph: &'a Graph,
    dof: usize,
}

impl Source for Paths<'_> {
    fn graph(&self) -> &Graph {
        self.graph
    }
    fn parameters(&self) -> &[armdyn_spatial::Parameter] {
        &[]
    }
    fn dof(&self) -> usize {
        self.dof
    }
}

/// Operation counts of the generated path functions: `muscle_paths` (lengths and moment
/// arms) and `muscle_path_derivatives` (with `∂r/∂q`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpatialMuscleOps {
    /// `l(q)` and `r(q)`.
    pub paths: OpCount,
    /// `l(q)`, `r(q)` and `∂r/∂q`.
    pub path_derivatives: OpCount,
}

/// The `Musculoskeletal` and `SimdMusculoskeletal` implementations of the spatial arm of
/// `options` (whose skeleton [`crate::generate_spatial`] emits from `d`, derived from `model`)
/// driven by `muscles`, with the operation counts of its path functions. Nothing when
/// `muscles` is empty.
///
/// # Errors
///
/// A path that does not fit the chain (named by its muscle), a family other than De Groote
/// 2016, muscles with different tendon kinds, or a model whose joint count is not `d`'s.
pub fn generate_spatial_muscles(
    d: &SpatialDynamics,
    model: &SpatialModel,
    muscles: &[MuscleSpec],
    o: &Options,
) -> Result<(TokenStream, SpatialMuscleOps), String> {
    if muscles.is_empty() {
        return Ok((TokenStream::new(), SpatialMuscleOps::default()));
    }
    if let Some(problem) = unsupported(muscles) {
        return Err(problem);
    }
    if model.dof() != d.dof() {
        return Err(format!(
            "the model has {} movable joints and its equations {}",
            model.dof(),
            d.dof()
        ));
    }
    let PathGraph {
        mut graph,
        dof: n,
        q,
        muscles: nodes,
    } = armdyn_muscle::path_graph(model, muscles)?;
    // ∂rⱼ/∂qₖ for every muscle, row j and column k of its matrix.
    let arms: Vec<Id> = nodes
        .iter()
        .flat_map(|m| m.moment_arms.iter().copied())
        .collect();
    let mut darms = vec![Vec::new(); n];
    for (kq, qk) in q.iter().enumerate() {
        darms[kq] = graph.partials(&arms, *qk);
    }
    let source = Paths {
        graph: &graph,
        dof: n,
    };
    let rt = &o.runtime;
    let emitter = |simd: bool| Emitter {
        d: &source,
        mode: ParamsMode::Constants,
        runtime: rt,
        tau_slots: false,
        simd,
        hoisted: None,
    };
    let zero = |id: Id| matches!(graph.node(id), Node::Num(bits) if f64::from_bits(bits) == 0.0);
    let k = nodes.len();
    let (nn, kk) = (Literal::usize_unsuffixed(n), Literal::usize_unsuffixed(k));

    // Outputs: per muscle its length, then its n moment arms; then (with derivatives) per
    // muscle the n × n entries of ∂r/∂q, row by row.
    let mut outputs: Vec<Id> = Vec::new();
    for m in &nodes {
        outputs.push(m.length);
        outputs.extend(&m.moment_arms);
    }
    let paths_len = outputs.len();
    for at in 0..k * n {
        outputs.extend(darms.iter().map(|by_q| by_q[at]));
    }
    let body = |with_derivatives: bool, simd: bool| -> TokenStream {
        let wanted = if with_derivatives {
            &outputs[..]
        } else {
            &outputs[..paths_len]
        };
        let b = emitter(simd).body(wanted);
        let stmts = &b.stmts;
        let mut sets = Vec::new();
        for i in 0..k {
            let ii = Literal::usize_unsuffixed(i);
            let base = i * (n + 1);
            let l = &b.outputs[base];
            sets.push(quote!(lengths[#ii] = #l;));
            for j in 0..n {
                if zero(wanted[base + 1 + j]) {
                    continue;
                }
                let jj = Literal::usize_unsuffixed(j);
                let r = &b.outputs[base + 1 + j];
                sets.push(quote!(arms[(#jj, #ii)] = #r;));
            }
            if with_derivatives {
                for j in 0..n {
                    for kq in 0..n {
                        let at = paths_len + (i * n + j) * n + kq;
                        if zero(wanted[at]) {
                            continue;
                        }
                        let (jj, kl) =
                            (Literal::usize_unsuffixed(j), Literal::usize_unsuffixed(kq));
                        let v = &b.outputs[at];
                        sets.push(quote!(darms[#ii][(#jj, #kl)] = #v;));
                    }
                }
            }
        }
        let (darms_init, value) = if with_derivatives {
            (
                quote!(let mut darms = [#rt::nalgebra::SMatrix::<T, #nn, #nn>::zeros(); #kk];),
                quote!((#rt::MusclePaths { lengths, moment_arms: arms }, darms)),
            )
        } else {
            (
                quote!(),
                quote!(#rt::MusclePaths { lengths, moment_arms: arms }),
            )
        };
        quote! {
            #stmts
            let mut lengths = #rt::nalgebra::SVector::<T, #kk>::zeros();
            let mut arms = #rt::nalgebra::SMatrix::<T, #nn, #kk>::zeros();
            #darms_init
            #(#sets)*
            #value
        }
    };
    let ops = SpatialMuscleOps {
        paths: emitter(false).count(&outputs[..paths_len]),
        path_derivatives: emitter(false).count(&outputs),
    };
    let items =
        |o: &Options| musculoskeletal_items(muscles, o, n, &body(false, true), &body(true, false));
    let tokens = match crate::names::placeholder(o) {
        None => items(o),
        Some(placeholder) => crate::names::restore(items(&placeholder), &o.type_name),
    };
    Ok((tokens, ops))
}

/// A whole generated spatial module with the arm's musculoskeletal implementations (when
/// `muscles` is not empty) as formatted Rust source, under the `@generated` header.
///
/// # Errors
///
/// As [`generate_spatial_muscles`], and generated code that does not parse.
pub fn spatial_module_source_with_muscles(
    d: &SpatialDynamics,
    model: &SpatialModel,
    muscles: &[MuscleSpec],
    o: &Options,
) -> Result<String, String> {
    let mut tokens = crate::generate_spatial(d, o);
    tokens.extend(generate_spatial_muscles(d, model, muscles, o)?.0);
    crate::format_module(tokens, &o.source)
}

/// The musculoskeletal implementations alone (for an arm generated elsewhere, e.g. in a
/// module beside them) as formatted Rust source, under the `@generated` header.
///
/// # Errors
///
/// As [`generate_spatial_muscles`], and generated code that does not parse.
pub fn spatial_muscles_source(
    d: &SpatialDynamics,
    model: &SpatialModel,
    muscles: &[MuscleSpec],
    o: &Options,
) -> Result<String, String> {
    crate::format_module(generate_spatial_muscles(d, model, muscles, o)?.0, &o.source)
}
