//! The regressor `Y(q, q̇, q̈)` with `τ = Y π`, derived on the expression graph.
//!
//! [`armdyn_spatial::derive_standard`] builds the recursive Newton–Euler algorithm with the
//! standard parameters `π` as the graph's symbols. Every node of `τ` is then linear in `π`, so
//! the forward derivative `∂τ/∂πₖ` (one pass of [`Graph::partials`] per parameter) is the
//! exact column `k` of `Y`, and the graph's constructors reduce it to an expression in `q`, `q̇`,
//! `q̈` alone (every product `a·πₖ` differentiates to `a`, every term without `πₖ` to `0`).
//! This keeps one RNEA in the code base, shares the cosines, sines and the kinematic
//! intermediates of all columns, and needs no symbolic engine: differentiating the model's own
//! graph would not do, since `τ` is not linear in `(m, c, I_c)` and the model's structural
//! zeros (a centre of mass on an axis) are numbers there, not symbols.

use std::collections::HashMap;

use armdyn_expr::{Graph, Id, Node};
use armdyn_model::{AnyModel, JointType, Model, SpatialModel};
use nalgebra::{DMatrix, DVector};

use crate::Error;
use crate::standard::{
    LinkStandard, PlanarStandard, check_planar, spatial_standard, with_planar_standard,
    with_spatial_standard,
};

/// Which columns the regressor has besides the inertial ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RegressorOptions {
    /// Viscous damping `bⱼ` (column `q̇ⱼ`). On by default.
    pub damping: bool,
    /// Coulomb friction `f_cⱼ` (column `sign q̇ⱼ`). Off by default.
    pub coulomb: bool,
}

impl Default for RegressorOptions {
    fn default() -> Self {
        RegressorOptions {
            damping: true,
            coulomb: false,
        }
    }
}

/// Which parameter set the regressor is written in.
#[derive(Clone, Debug, PartialEq)]
pub enum Family {
    /// A spatial chain: per link `m mx my mz xx yy zz xy xz yz` (then `b`, `fc`).
    Spatial(SpatialModel),
    /// A planar arm (relative angles, joint dampers): per link `m mr zz` (then `b`, `fc`), its
    /// centre of mass on the link's line.
    Planar(Model),
}

/// One standard parameter: a column of the regressor.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its name: the kind and the 1-based joint number, `m1`, `mx2`, `zz3`, `mr1`, `b1`, `fc1`.
    pub name: String,
    /// The 0-based joint (fixed joints merged) whose link or joint it belongs to.
    pub joint: usize,
    /// Its position in [`LinkStandard::values`] (`0` mass … `10` damping, `11` Coulomb).
    pub entry: usize,
    /// `+1`, or `−1` for the planar first moment `m r = −h_y` (the spatial form of a planar
    /// arm has its links along −y).
    pub sign: f64,
    /// Its unit.
    pub unit: &'static str,
}

const UNITS: [&str; 12] = [
    "kg",
    "kg·m",
    "kg·m",
    "kg·m",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "kg·m²",
    "N·m·s/rad",
    "N·m",
];

#[derive(Clone, Copy, Debug)]
enum Op {
    Num(f64),
    Sym(usize),
    Cos(usize),
    Sin(usize),
    Add(usize, usize),
    Mul(usize, usize),
    Neg(usize),
    Recip(usize),
    Sqrt(usize),
}

/// A straight-line program over slots, compiled from the graph once.
#[derive(Clone, Debug)]
struct Tape {
    ops: Vec<Op>,
    outputs: Vec<usize>,
}

impl Tape {
    fn compile(graph: &Graph, outputs: &[Id]) -> Tape {
        let mut slot = HashMap::new();
        let mut ops = Vec::new();
        for id in graph.program(outputs) {
            let s = |x: Id| slot[&x];
            let op = match graph.node(id) {
                Node::Num(b) => Op::Num(f64::from_bits(b)),
                Node::Sym(k) => Op::Sym(k as usize),
                Node::Cos(a) => Op::Cos(s(a)),
                Node::Sin(a) => Op::Sin(s(a)),
                Node::Add(a, b) => Op::Add(s(a), s(b)),
                Node::Mul(a, b) => Op::Mul(s(a), s(b)),
                Node::Neg(a) => Op::Neg(s(a)),
                Node::Recip(a) => Op::Recip(s(a)),
                Node::Sqrt(a) => Op::Sqrt(s(a)),
            };
            slot.insert(id, ops.len());
            ops.push(op);
        }
        let outputs = outputs.iter().map(|o| slot[o]).collect();
        Tape { ops, outputs }
    }

    fn run(&self, symbols: &[f64], scratch: &mut Vec<f64>, out: &mut [f64]) {
        scratch.clear();
        for op in &self.ops {
            let v = match *op {
                Op::Num(x) => x,
                Op::Sym(k) => symbols[k],
                Op::Cos(a) => armdyn_runtime::trig::sin_cos(scratch[a]).1,
                Op::Sin(a) => armdyn_runtime::trig::sin_cos(scratch[a]).0,
                Op::Add(a, b) => scratch[a] + scratch[b],
                Op::Mul(a, b) => scratch[a] * scratch[b],
                Op::Neg(a) => -scratch[a],
                Op::Recip(a) => 1.0 / scratch[a],
                Op::Sqrt(a) => scratch[a].sqrt(),
            };
            scratch.push(v);
        }
        for (o, s) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[*s];
        }
    }
}

/// The regressor of a chain: `τ = Y(q, q̇, q̈) π` exactly, `Y` n × p.
#[derive(Clone, Debug)]
pub struct Regressor {
    family: Family,
    options: RegressorOptions,
    n: usize,
    joints: Vec<(String, JointType)>,
    parameters: Vec<Parameter>,
    graph: Graph,
    /// Row-major n × p; Coulomb columns are placeholders (filled numerically).
    columns: Vec<Id>,
    /// `τ` with the standard parameters as symbols (the graph's first `11 n` symbols).
    tau: Vec<Id>,
    tape: Tape,
    /// The graph's symbol count before `q` (the standard parameters, set to 0).
    offset: usize,
}

impl Regressor {
    /// The regressor of a spatial chain in the ten standard parameters of every link.
    ///
    /// # Errors
    ///
    /// [`Error::Derive`] when the model is invalid or its geometry overflows.
    pub fn spatial(model: &SpatialModel, options: RegressorOptions) -> Result<Regressor, Error> {
        let entries: Vec<(usize, &str, f64)> = armdyn_spatial::STANDARD_NAMES[..10]
            .iter()
            .enumerate()
            .map(|(k, name)| (k, *name, 1.0))
            .collect();
        Regressor::build(Family::Spatial(model.clone()), model, &entries, options)
    }

    /// The regressor of a planar arm (relative angles, joint dampers) in its planar standard
    /// parameters `m`, `mr = m r`, `zz = I + m r²` per link, from its spatial form
    /// [`SpatialModel::from_planar`] (links along −y: `mr` is `−h_y`).
    ///
    /// # Errors
    ///
    /// [`Error::PlanarConvention`] for absolute angles or link dampers.
    pub fn planar(model: &Model, options: RegressorOptions) -> Result<Regressor, Error> {
        check_planar(model)?;
        let spatial = SpatialModel::from_planar(model);
        let entries = [(0, "m", 1.0), (2, "mr", -1.0), (6, "zz", 1.0)];
        Regressor::build(Family::Planar(model.clone()), &spatial, &entries, options)
    }

    /// The regressor of either kind of model.
    ///
    /// # Errors
    ///
    /// As [`Regressor::spatial`] and [`Regressor::planar`].
    pub fn of(model: &AnyModel, options: RegressorOptions) -> Result<Regressor, Error> {
        match model {
            AnyModel::Planar(m) => Regressor::planar(m, options),
            AnyModel::Spatial(m) => Regressor::spatial(m, options),
        }
    }

    fn build(
        family: Family,
        model: &SpatialModel,
        entries: &[(usize, &str, f64)],
        options: RegressorOptions,
    ) -> Result<Regressor, Error> {
        let s = armdyn_spatial::derive_standard(model).map_err(Error::Derive)?;
        let n = s.tau.len();
        let mut graph = s.graph;
        let mut parameters = Vec::new();
        let mut per_column: Vec<Vec<Id>> = Vec::new();
        let zero = graph.zero();
        for j in 0..n {
            let mut list: Vec<(usize, &str, f64)> = entries.to_vec();
            if options.damping {
                list.push((10, "b", 1.0));
            }
            if options.coulomb {
                list.push((11, "fc", 1.0));
            }
            for (entry, name, sign) in list {
                let col = if entry == 11 {
                    vec![zero; n]
                } else {
                    let d = graph.partials(&s.tau, s.parameters[11 * j + entry]);
                    if sign < 0.0 {
                        d.into_iter().map(|x| graph.neg(x)).collect()
                    } else {
                        d
                    }
                };
                per_column.push(col);
                parameters.push(Parameter {
                    name: format!("{name}{}", j + 1),
                    joint: j,
                    entry,
                    sign,
                    unit: match (entry, s.joints[j].1) {
                        (10, JointType::Prismatic) => "N·s/m",
                        (11, JointType::Prismatic) => "N",
                        _ => UNITS[entry],
                    },
                });
            }
        }
        if graph.has_non_finite() {
            return Err(Error::Derive(armdyn_spatial::Error::Overflow));
        }
        let p = parameters.len();
        let columns: Vec<Id> = (0..n * p).map(|k| per_column[k % p][k / p]).collect();
        let tape = Tape::compile(&graph, &columns);
        Ok(Regressor {
            family,
            options,
            n,
            joints: s.joints,
            parameters,
            graph,
            columns,
            tau: s.tau,
            tape,
            offset: 11 * n,
        })
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The parameters (columns), in order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// The movable joints' names and types.
    pub fn joints(&self) -> &[(String, JointType)] {
        &self.joints
    }

    /// The model and parameter set.
    pub fn family(&self) -> &Family {
        &self.family
    }

    /// The columns that were asked for.
    pub fn options(&self) -> RegressorOptions {
        self.options
    }

    /// The graph and the nodes of `Y` (row-major n × p, functions of the symbols `q…`, `qd…`,
    /// `qdd…`, which follow the `11 n` standard-parameter symbols), for printing or code
    /// generation. Coulomb columns are the number 0 here (`sign q̇ⱼ` is not a graph node).
    pub fn nodes(&self) -> (&Graph, &[Id]) {
        (&self.graph, &self.columns)
    }

    /// The nodes of `τ = Y π` in [`Regressor::nodes`]' graph with the standard parameters as
    /// its symbols (per joint `m mx my mz xx yy zz xy xz yz b`, whatever the family): the
    /// inverse dynamics whose operations [`Graph::count`] gives.
    pub fn tau_nodes(&self) -> &[Id] {
        &self.tau
    }

    /// `Y(q, q̇, q̈)`, n × p.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] for a wrong length, [`Error::NonFinite`] for a value that is not
    /// finite, and [`Error::NonFiniteResult`] when `Y` overflows.
    pub fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<DMatrix<f64>, Error> {
        let mut y = DMatrix::zeros(self.n, self.parameters.len());
        let mut scratch = Vec::new();
        self.eval_into(q, qd, qdd, &mut scratch, &mut y)?;
        Ok(y)
    }

    /// [`Regressor::eval`] into `y` (n × p), reusing `scratch`.
    ///
    /// # Errors
    ///
    /// As [`Regressor::eval`].
    pub fn eval_into(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        scratch: &mut Vec<f64>,
        y: &mut DMatrix<f64>,
    ) -> Result<(), Error> {
        let n = self.n;
        for (what, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if v.len() != n {
                return Err(Error::Length {
                    what,
                    expected: n,
                    got: v.len(),
                });
            }
            if let Some((index, value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(Error::NonFinite {
                    what,
                    index,
                    value: *value,
                });
            }
        }
        let mut symbols = vec![0.0; self.offset];
        symbols.extend_from_slice(q);
        symbols.extend_from_slice(qd);
        symbols.extend_from_slice(qdd);
        let p = self.parameters.len();
        let mut flat = vec![0.0; n * p];
        self.tape.run(&symbols, scratch, &mut flat);
        *y = DMatrix::from_row_slice(n, p, &flat);
        for (k, par) in self.parameters.iter().enumerate() {
            if par.entry == 11 {
                let v = qd[par.joint];
                y[(par.joint, k)] = if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                };
            }
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFiniteResult);
        }
        Ok(())
    }

    /// `π` of standard parameters per link, in the regressor's order.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] unless there is one link per joint.
    pub fn values_of(&self, links: &[LinkStandard]) -> Result<DVector<f64>, Error> {
        if links.len() != self.n {
            return Err(Error::Length {
                what: "links",
                expected: self.n,
                got: links.len(),
            });
        }
        Ok(DVector::from_iterator(
            self.parameters.len(),
            self.parameters
                .iter()
                .map(|p| p.sign * links[p.joint].values()[p.entry]),
        ))
    }

    /// `π` of the model the regressor was derived from.
    pub fn model_values(&self) -> DVector<f64> {
        let links = match &self.family {
            Family::Spatial(m) => spatial_standard(m),
            Family::Planar(m) => spatial_standard(&SpatialModel::from_planar(m)),
        };
        self.values_of(&links)
            .expect("one link per joint of the same model")
    }

    /// The model with standard parameters `pi` (the regressor's order): the spatial chain with
    /// its fixed joints merged, or the planar arm with its lengths. Entries without a column
    /// (Coulomb friction, or the damping without its column) keep the model's values; Coulomb
    /// friction, which model files do not hold, is dropped.
    ///
    /// # Errors
    ///
    /// [`Error::Length`], and [`Error::NotPhysical`] naming every link whose parameters are not
    /// a rigid body's.
    pub fn model_with(&self, pi: &DVector<f64>) -> Result<AnyModel, Error> {
        if pi.len() != self.parameters.len() {
            return Err(Error::Length {
                what: "parameters",
                expected: self.parameters.len(),
                got: pi.len(),
            });
        }
        match &self.family {
            Family::Spatial(model) => {
                let mut values: Vec<[f64; 12]> =
                    spatial_standard(model).iter().map(|l| l.values()).collect();
                for (p, v) in self.parameters.iter().zip(pi.iter()) {
                    values[p.joint][p.entry] = p.sign * v;
                }
                let links: Vec<LinkStandard> =
                    values.iter().map(LinkStandard::from_values).collect();
                with_spatial_standard(model, &links).map(AnyModel::Spatial)
            }
            Family::Planar(model) => {
                let mut links: Vec<PlanarStandard> = crate::standard::planar_standard(model);
                for (p, v) in self.parameters.iter().zip(pi.iter()) {
                    let l = &mut links[p.joint];
                    match p.entry {
                        0 => l.mass = *v,
                        2 => l.first_moment = *v,
                        6 => l.inertia = *v,
                        10 => l.damping = *v,
                        _ => l.coulomb = *v,
                    }
                }
                with_planar_standard(model, &links).map(AnyModel::Planar)
            }
        }
    }
}
