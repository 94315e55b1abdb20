//! Every muscle's path on a spatial chain as nodes of one expression graph: what
//! `armdyn derive` prints and the code generator emits.
//!
//! The graph's symbols are the joint coordinates `q1 … qn` (symbol `k − 1` is `qₖ`); the
//! model's geometry is folded in as numbers. Geometric paths are exact, with square roots
//! ([`length_node`]); constant and polynomial paths are the polynomials they are. The moment
//! arms are `rⱼ = −∂l/∂qⱼ` (OpenSim's sign), differentiated exactly on the graph.

use armdyn_expr::{Graph, Id};
use armdyn_model::{MusclePathSpec, MuscleSpec, SpatialModel};

use crate::spatial_path::length_node;

/// The paths of a spatial chain's muscles in one graph.
#[derive(Clone, Debug)]
pub struct PathGraph {
    /// The graph; its symbols are `q1 … qn`, in order, and nothing else.
    pub graph: Graph,
    /// Movable joints `n`.
    pub dof: usize,
    /// The joint coordinates' symbol nodes `q1 … qn`.
    pub q: Vec<Id>,
    /// The muscles, in the model's order.
    pub muscles: Vec<PathNodes>,
}

/// One muscle's nodes in [`PathGraph::graph`].
#[derive(Clone, Debug)]
pub struct PathNodes {
    /// The muscle's name.
    pub name: String,
    /// `l(q)`.
    pub length: Id,
    /// `rⱼ = −∂l/∂qⱼ`, one per joint.
    pub moment_arms: Vec<Id>,
}

/// Every muscle's length `l(q)` and moment arms `rⱼ = −∂l/∂qⱼ` on the spatial chain `model`.
///
/// # Errors
///
/// A path that does not fit the chain (a point in a link it does not have, planar points, a
/// table without one value per joint), named by its muscle.
pub fn path_graph(model: &SpatialModel, specs: &[MuscleSpec]) -> Result<PathGraph, String> {
    let n = model.dof();
    let mut g = Graph::new();
    let q: Vec<Id> = (1..=n).map(|k| g.symbol(&format!("q{k}"))).collect();
    let mut muscles = Vec::with_capacity(specs.len());
    for m in specs {
        let per_joint = |what: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(format!(
                    "muscle {}: its {what} has {len} values for a chain of {n} movable joints",
                    m.name
                ))
            }
        };
        let length = match &m.path {
            MusclePathSpec::SpatialPoints(points) => length_node(model, points, &mut g, &q)
                .map_err(|e| format!("muscle {}: {e}", m.name))?,
            MusclePathSpec::Constant {
                length,
                moment_arms,
            } => {
                per_joint("moment-arm table", moment_arms.len())?;
                // l = l₀ − Σⱼ rⱼ qⱼ.
                let mut terms = vec![g.num(*length)];
                for (j, r) in moment_arms.iter().enumerate() {
                    let c = g.num(-r);
                    terms.push(g.mul(c, q[j]));
                }
                g.sum(&terms)
            }
            MusclePathSpec::Polynomial { a0, a1, a2, a3 } => {
                for (what, v) in [("a1", a1), ("a2", a2), ("a3", a3)] {
                    per_joint(what, v.len())?;
                }
                // l = a₀ + Σⱼ (a₁ⱼ + a₂ⱼ dⱼ) dⱼ, dⱼ = qⱼ − a₃ⱼ.
                let mut terms = vec![g.num(*a0)];
                for j in 0..n {
                    let shift = g.num(-a3[j]);
                    let d = g.add(q[j], shift);
                    let (c1, c2) = (g.num(a1[j]), g.num(a2[j]));
                    let slope = g.mul(c2, d);
                    let factor = g.add(c1, slope);
                    terms.push(g.mul(factor, d));
                }
                g.sum(&terms)
            }
            MusclePathSpec::Points(_) => {
                return Err(format!(
                    "muscle {}: its path has planar points (two coordinates); a spatial chain \
                     takes points with three",
                    m.name
                ));
            }
        };
        let moment_arms = q
            .iter()
            .map(|qj| {
                let dl = g.partials(&[length], *qj)[0];
                g.neg(dl)
            })
            .collect();
        muscles.push(PathNodes {
            name: m.name.clone(),
            length,
            moment_arms,
        });
    }
    Ok(PathGraph {
        graph: g,
        dof: n,
        q,
        muscles,
    })
}
