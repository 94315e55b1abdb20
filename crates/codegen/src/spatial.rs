//! Generated code for spatial chains: from the structured equations of `armdyn-spatial` (a
//! hash-consed straight-line graph, see `armdyn_expr`) to generic Rust implementing
//! `ArmDynamics<T, N>`, `HandKinematics<T, N, 3>` and `TipPose<T, N>`.
//!
//! Each function is the program of its outputs in the graph's topological order: a node that
//! the function uses twice or more (a shared intermediate of the recursion, an entry of `M`
//! and its mirror) is one `let x_k = …;`, a node used once is written where it is used, with
//! parentheses wherever the graph's order of operations needs them, so the code performs
//! exactly the graph's operations in the graph's order. Every sine and cosine of a joint angle
//! is computed once per function, all in one call of the runtime's vector routine
//! (`let [(s_1, c_1), …] = armdyn_runtime::trig::sin_cos_of([q[1], …]);`), constants are exact
//! `f64` literals (the shortest text that reads back to the same number), and the structural
//! zeros the graph already dropped cost nothing. Locals are `s_j`, `c_j`, `x_k`; model names
//! never become identifiers but as the parameter struct's field names, which are the
//! derivation's ASCII names (`g`, `m1`, `c1x`, `I1xx`, `b1`, …).

use std::collections::{BTreeMap, HashMap};

use armdyn_model::JointType;
use armdyn_spatial::armdyn_expr::{Graph, Id, Node, OpCount};
use armdyn_spatial::{ForwardRoute, Output, Parameter, ParameterKind, SpatialDynamics};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::params::{ParamsStruct, params_struct};
use crate::{Options, ParamsMode};

/// How tightly an emitted expression binds, for parentheses.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Unary,
    Atom,
}

#[derive(Clone)]
pub(crate) struct Expr {
    pub(crate) tokens: TokenStream,
    prec: Prec,
    /// For an inlined negation `−a`: `a`, so that `x + (−a)` is written `x − a`.
    negated: Option<Box<Expr>>,
}

impl Expr {
    fn atom(tokens: TokenStream) -> Expr {
        Expr {
            tokens,
            prec: Prec::Atom,
            negated: None,
        }
    }

    /// The tokens, parenthesized unless the expression binds at least as tightly as `min`.
    fn at(&self, min: Prec) -> TokenStream {
        let t = &self.tokens;
        if self.prec >= min {
            quote!(#t)
        } else {
            quote!((#t))
        }
    }
}

/// The body of one function: its statements and the expressions of its outputs.
pub(crate) struct Body {
    pub(crate) stmts: TokenStream,
    pub(crate) outputs: Vec<TokenStream>,
}

/// What the emitter reads of the equations: their graph, whose symbols are the parameters,
/// then `q`, `q̇` and `q̈` (`N` each) from [`Source::first_coordinate`] on.
pub(crate) trait Source {
    /// The expression graph.
    fn graph(&self) -> &Graph;
    /// The parameters, the graph's first symbols.
    fn parameters(&self) -> &[Parameter];
    /// The number of joints `N`.
    fn dof(&self) -> usize;
    /// The symbol index of `q₁`. A symbol below it that is not a parameter must not occur in
    /// what is emitted.
    fn first_coordinate(&self) -> usize {
        self.parameters().len()
    }
}

impl Source for SpatialDynamics {
    fn graph(&self) -> &Graph {
        SpatialDynamics::graph(self)
    }
    fn parameters(&self) -> &[Parameter] {
        SpatialDynamics::parameters(self)
    }
    fn dof(&self) -> usize {
        SpatialDynamics::dof(self)
    }
}

pub(crate) struct Emitter<'a> {
    pub(crate) d: &'a dyn Source,
    pub(crate) mode: ParamsMode,
    pub(crate) runtime: &'a TokenStream,
    /// The `q̈` symbols stand for `τ` (the forward-dynamics program, `Output::ForwardDynamics`).
    pub(crate) tau_slots: bool,
    /// Lane-wise trigonometry (`simd_sin_cos`, …) for `T: SimdRealField` (`SimdDynamics`).
    pub(crate) simd: bool,
    /// The nodes that depend on the parameters alone and that the arm computes once, when its
    /// parameters are set (see [`Hoisted`]): read as `h[k]`, their operands not computed.
    pub(crate) hoisted: Option<&'a Hoisted>,
}

/// What a generated arm computes from its parameters alone, once per parameter set rather
/// than on every call: the parameter-only nodes of the graph (no joint coordinate, velocity,
/// acceleration or torque below them) that some function reads from a node that is not
/// parameter-only (or returns). Masses times centres of mass, inertias about the link
/// origins, the constant parts of the composite inertias: a quarter of a spatial mass matrix.
pub(crate) struct Hoisted {
    /// The hoisted nodes in topological order; `h[k]` is `nodes[k]`.
    nodes: Vec<Id>,
    index: HashMap<Id, usize>,
}

impl Hoisted {
    /// The parameter-only frontier of the programs computing `sets` (each one function's
    /// outputs) in `d`'s graph.
    fn new(d: &SpatialDynamics, sets: &[&[Id]]) -> Hoisted {
        let g = d.graph();
        let params = d.parameters().len();
        let all: Vec<Id> = sets.iter().flat_map(|s| s.iter().copied()).collect();
        let program = g.program(&all);
        let top = program.last().map_or(0, |id| id.index() + 1);
        let mut param_only = vec![false; top];
        let mut read = vec![false; top];
        for o in &all {
            read[o.index()] = true;
        }
        for &id in &program {
            let only = match g.node(id) {
                Node::Num(_) => true,
                Node::Sym(k) => (k as usize) < params,
                _ => g.operands(id).all(|a| param_only[a.index()]),
            };
            param_only[id.index()] = only;
            if !only {
                for a in g.operands(id) {
                    read[a.index()] = true;
                }
            }
        }
        let nodes: Vec<Id> = program
            .into_iter()
            .filter(|id| param_only[id.index()] && read[id.index()])
            .filter(|&id| !matches!(g.node(id), Node::Num(_) | Node::Sym(_)))
            .collect();
        let index = nodes.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        Hoisted { nodes, index }
    }

    /// Nothing hoisted (parameters folded in as constants).
    fn none() -> Hoisted {
        Hoisted {
            nodes: Vec::new(),
            index: HashMap::new(),
        }
    }

    /// How many values the arm holds.
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }
}

impl Emitter<'_> {
    /// The number `x` in `T` (a negative one as the negation of its magnitude, which is exact).
    pub(crate) fn literal(&self, x: f64) -> Expr {
        let rt = self.runtime;
        let lit = Literal::f64_suffixed(x.abs());
        let magnitude = Expr::atom(quote!(#rt::nalgebra::convert::<f64, T>(#lit)));
        if x.is_sign_negative() && x != 0.0 {
            let t = &magnitude.tokens;
            Expr {
                tokens: quote!(-#t),
                prec: Prec::Unary,
                negated: Some(Box::new(magnitude)),
            }
        } else {
            magnitude
        }
    }

    /// A symbol: a parameter (`p.m1`, or its value with constants), `q[j]`, `qd[j]`, `qdd[j]`.
    fn symbol(&self, k: usize) -> Expr {
        let params = self.d.parameters();
        if let Some(p) = params.get(k) {
            return match self.mode {
                ParamsMode::Fields => {
                    let f = Ident::new(&p.name, Span::call_site());
                    Expr::atom(quote!(p.#f))
                }
                ParamsMode::Constants => self.literal(p.value),
            };
        }
        let n = self.d.dof();
        let k = k - self.d.first_coordinate();
        let j = Literal::usize_unsuffixed(k % n);
        Expr::atom(match k / n {
            0 => quote!(q[#j]),
            1 => quote!(qd[#j]),
            _ if self.tau_slots => quote!(tau[#j]),
            _ => quote!(qdd[#j]),
        })
    }

    /// The joint index `j` if `id` is the symbol `q[j]`.
    fn joint_angle(&self, id: Id) -> Option<usize> {
        let k = self.d.graph().as_symbol(id)?;
        let first = self.d.first_coordinate();
        (first..first + self.d.dof())
            .contains(&k)
            .then(|| k - first)
    }

    /// Whether the arm computes `id` once per parameter set: its index in `h`.
    fn hoisted_index(&self, id: Id) -> Option<usize> {
        self.hoisted.and_then(|h| h.index.get(&id).copied())
    }

    /// The nodes computing `outputs` in topological order, a hoisted node read rather than
    /// computed (its operands left out unless something else needs them).
    fn program(&self, outputs: &[Id]) -> Vec<Id> {
        let g = self.d.graph();
        let full = g.program(outputs);
        let mut need: std::collections::HashSet<Id> = outputs.iter().copied().collect();
        for &id in full.iter().rev() {
            if need.contains(&id) && self.hoisted_index(id).is_none() {
                need.extend(g.operands(id));
            }
        }
        full.into_iter().filter(|id| need.contains(id)).collect()
    }

    /// How often each node of [`Self::program`] is an operand of another computed node, or an
    /// output.
    fn uses(&self, outputs: &[Id]) -> HashMap<Id, usize> {
        let g = self.d.graph();
        let mut uses = HashMap::new();
        for id in self.program(outputs) {
            if self.hoisted_index(id).is_none() {
                for op in g.operands(id) {
                    *uses.entry(op).or_insert(0) += 1;
                }
            }
        }
        for o in outputs {
            *uses.entry(*o).or_insert(0) += 1;
        }
        uses
    }

    /// The operations of one call computing `outputs` (the hoisted nodes cost nothing).
    pub(crate) fn count(&self, outputs: &[Id]) -> OpCount {
        let g = self.d.graph();
        let mut c = OpCount::default();
        for id in self.program(outputs) {
            if self.hoisted_index(id).is_some() {
                continue;
            }
            match g.node(id) {
                Node::Num(_) | Node::Sym(_) => {}
                Node::Cos(_) | Node::Sin(_) => c.trig += 1,
                Node::Add(..) => c.adds += 1,
                Node::Mul(..) => c.muls += 1,
                Node::Neg(_) => c.negs += 1,
                Node::Recip(_) => c.divs += 1,
                Node::Sqrt(_) => c.roots += 1,
            }
        }
        c
    }

    /// `let p = &self.params;` if the program of `outputs` reads a parameter, `let h =
    /// &self.hoisted;` if it reads a hoisted value.
    fn binds(&self, outputs: &[Id]) -> TokenStream {
        let g = self.d.graph();
        let program = self.program(outputs);
        let mut out = TokenStream::new();
        if self.mode == ParamsMode::Fields
            && program.iter().any(|&id| {
                self.hoisted_index(id).is_none()
                    && g.as_symbol(id)
                        .is_some_and(|k| k < self.d.parameters().len())
            })
        {
            out.extend(quote!(let p = &self.params;));
        }
        if program.iter().any(|&id| self.hoisted_index(id).is_some()) {
            out.extend(quote!(let h = &self.hoisted;));
        }
        out
    }

    /// The straight-line program computing `outputs`.
    pub(crate) fn body(&self, outputs: &[Id]) -> Body {
        self.staged(&[outputs.to_vec()])
            .pop()
            .expect("one stage in, one out")
    }

    /// One straight-line program in stages: stage `k` holds the nodes its outputs need that
    /// no earlier stage computed, so that code placed between stages (a solve whose result a
    /// later stage reads as its symbols) sees every earlier stage's outputs, and a later stage
    /// reuses what an earlier one bound. Each joint's sine and cosine is in the first stage;
    /// a node used twice or more over all stages is bound once.
    fn staged(&self, stages: &[Vec<Id>]) -> Vec<Body> {
        let g: &Graph = self.d.graph();
        let all: Vec<Id> = stages.iter().flatten().copied().collect();
        let program = self.program(&all);
        let uses = self.uses(&all);
        // The stage of every node: the first whose outputs need it.
        let mut stage_of: HashMap<Id, usize> = HashMap::new();
        let mut prefix = Vec::new();
        for (k, outputs) in stages.iter().enumerate() {
            prefix.extend_from_slice(outputs);
            for id in self.program(&prefix) {
                stage_of.entry(id).or_insert(k);
            }
        }
        // Sines and cosines of joint angles: computed once, up front, in joint order.
        let mut trig: BTreeMap<usize, (bool, bool)> = BTreeMap::new();
        for &id in &program {
            match g.node(id) {
                Node::Sin(a) if self.joint_angle(a).is_some() => {
                    trig.entry(self.joint_angle(a).expect("checked"))
                        .or_default()
                        .0 = true;
                }
                Node::Cos(a) if self.joint_angle(a).is_some() => {
                    trig.entry(self.joint_angle(a).expect("checked"))
                        .or_default()
                        .1 = true;
                }
                _ => {}
            }
        }
        let mut stmts: Vec<TokenStream> = vec![TokenStream::new(); stages.len()];
        // All of them in one call: vector code for `f64`, the scalar's own `sin_cos` otherwise.
        if !trig.is_empty() {
            let rt = self.runtime;
            let (pairs, args): (Vec<TokenStream>, Vec<TokenStream>) = trig
                .iter()
                .map(|(&j, &(sin, cos))| {
                    let s = if sin {
                        let s = format_ident!("s_{}", j);
                        quote!(#s)
                    } else {
                        quote!(_)
                    };
                    let c = if cos {
                        let c = format_ident!("c_{}", j);
                        quote!(#c)
                    } else {
                        quote!(_)
                    };
                    let jl = Literal::usize_unsuffixed(j);
                    (quote!((#s, #c)), quote!(q[#jl]))
                })
                .unzip();
            let f = if self.simd {
                quote!(simd_sin_cos_of)
            } else {
                quote!(sin_cos_of)
            };
            stmts[0].extend(quote!(let [#(#pairs),*] = #rt::trig::#f([#(#args),*]);));
        }
        let mut exprs: HashMap<Id, Expr> = HashMap::new();
        let mut bound = 0usize;
        for &id in &program {
            if let Some(k) = self.hoisted_index(id) {
                let k = Literal::usize_unsuffixed(k);
                exprs.insert(id, Expr::atom(quote!(h[#k])));
                continue;
            }
            let e = |x: Id| exprs[&x].clone();
            let expr = match g.node(id) {
                Node::Num(bits) => self.literal(f64::from_bits(bits)),
                Node::Sym(k) => self.symbol(k as usize),
                Node::Sin(a) | Node::Cos(a) if self.joint_angle(a).is_some() => {
                    let j = self.joint_angle(a).expect("checked");
                    let sine = matches!(g.node(id), Node::Sin(_));
                    Expr::atom(if sine {
                        let s = format_ident!("s_{}", j);
                        quote!(#s)
                    } else {
                        let c = format_ident!("c_{}", j);
                        quote!(#c)
                    })
                }
                Node::Sin(a) => {
                    let a = e(a).at(Prec::Atom);
                    Expr::atom(if self.simd {
                        quote!(#a.simd_sin())
                    } else {
                        quote!(#a.sin())
                    })
                }
                Node::Cos(a) => {
                    let a = e(a).at(Prec::Atom);
                    Expr::atom(if self.simd {
                        quote!(#a.simd_cos())
                    } else {
                        quote!(#a.cos())
                    })
                }
                Node::Neg(a) => {
                    let a = e(a);
                    let inner = a.at(Prec::Unary);
                    Expr {
                        tokens: quote!(-#inner),
                        prec: Prec::Unary,
                        negated: Some(Box::new(a)),
                    }
                }
                Node::Recip(a) => {
                    let rt = self.runtime;
                    let a = e(a).at(Prec::Unary);
                    Expr {
                        tokens: quote!(#rt::nalgebra::one::<T>() / #a),
                        prec: Prec::Product,
                        negated: None,
                    }
                }
                Node::Sqrt(a) => {
                    let a = e(a).at(Prec::Atom);
                    Expr::atom(if self.simd {
                        quote!(#a.simd_sqrt())
                    } else {
                        quote!(#a.sqrt())
                    })
                }
                Node::Add(a, b) => {
                    let (a, b) = (e(a), e(b));
                    // a + (−b) = a − b and (−a) + b = b − a exactly in floating point.
                    let tokens = match (&a.negated, &b.negated) {
                        (_, Some(nb)) => {
                            let (l, r) = (a.at(Prec::Sum), nb.at(Prec::Product));
                            quote!(#l - #r)
                        }
                        (Some(na), None) => {
                            let (l, r) = (b.at(Prec::Sum), na.at(Prec::Product));
                            quote!(#l - #r)
                        }
                        (None, None) => {
                            let (l, r) = (a.at(Prec::Sum), b.at(Prec::Product));
                            quote!(#l + #r)
                        }
                    };
                    Expr {
                        tokens,
                        prec: Prec::Sum,
                        negated: None,
                    }
                }
                Node::Mul(a, b) => {
                    // Left-associative: only a right-hand product needs parentheses.
                    let (l, r) = (e(a).at(Prec::Product), e(b).at(Prec::Unary));
                    Expr {
                        tokens: quote!(#l * #r),
                        prec: Prec::Product,
                        negated: None,
                    }
                }
            };
            let operation = match g.node(id) {
                Node::Add(..) | Node::Mul(..) | Node::Neg(_) | Node::Recip(_) | Node::Sqrt(_) => {
                    true
                }
                Node::Sin(a) | Node::Cos(a) => self.joint_angle(a).is_none(),
                Node::Num(_) | Node::Sym(_) => false,
            };
            let expr = if operation && uses.get(&id).copied().unwrap_or(0) >= 2 {
                let x = format_ident!("x_{}", bound);
                bound += 1;
                let t = &expr.tokens;
                stmts[stage_of[&id]].extend(quote!(let #x = #t;));
                Expr::atom(quote!(#x))
            } else {
                expr
            };
            exprs.insert(id, expr);
        }
        stmts
            .into_iter()
            .zip(stages)
            .map(|(stmts, outputs)| Body {
                stmts,
                outputs: outputs.iter().map(|o| exprs[o].tokens.clone()).collect(),
            })
            .collect()
    }
}

/// One generated method: its name, doc, arguments, return type, outputs and how the outputs
/// make the value.
struct Function {
    function: SpatialFunction,
    doc: String,
    args: TokenStream,
    ret: TokenStream,
    outputs: Vec<Id>,
    shape: Shape,
}

enum Shape {
    Scalar,
    Vector,
    /// Rows × columns, the outputs row-major.
    Matrix(usize, usize),
    Point,
    /// `N` points, three outputs each.
    Points,
    /// Position (3) then rotation (3×3 row-major).
    Pose,
    /// An `N × N` matrix (row-major) then an `N`-vector, as a pair.
    MatrixAndVector,
    /// `N` accelerations then `N` pivots: the accelerations if every pivot is positive, else
    /// NaN.
    Accelerations,
}

/// The trait a generated spatial method implements (besides being an inherent method).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpatialTrait {
    /// `ArmDynamics<T, N>`.
    Dynamics,
    /// `HandKinematics<T, N, 3>`.
    Kinematics,
    /// `TipPose<T, N>`.
    Tip,
}

/// A method the spatial generator emits on the arm type, in the order of [`SpatialFunction::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpatialFunction {
    /// `mass_matrix`.
    MassMatrix,
    /// `coriolis`.
    Coriolis,
    /// `coriolis_matrix`.
    CoriolisMatrix,
    /// `gravity`.
    Gravity,
    /// `damping`.
    Damping,
    /// `kinetic_energy`.
    KineticEnergy,
    /// `potential_energy`.
    PotentialEnergy,
    /// `inverse_dynamics`.
    InverseDynamics,
    /// `bias_forces`.
    BiasForces,
    /// `mass_matrix_and_bias_forces`.
    MassMatrixAndBiasForces,
    /// `forward_dynamics`.
    ForwardDynamics,
    /// `hand_position`.
    HandPosition,
    /// `hand_jacobian`.
    HandJacobian,
    /// `hand_jacobian_dot`.
    HandJacobianDot,
    /// `com_positions`.
    ComPositions,
    /// `joint_positions`.
    JointPositions,
    /// `tip_pose`.
    TipPose,
    /// `tip_jacobian`.
    TipJacobian,
    /// `tip_jacobian_dot`.
    TipJacobianDot,
}

impl SpatialFunction {
    /// Every generated method, in the order of the generated code.
    pub const ALL: [SpatialFunction; 19] = [
        Self::MassMatrix,
        Self::Coriolis,
        Self::CoriolisMatrix,
        Self::Gravity,
        Self::Damping,
        Self::KineticEnergy,
        Self::PotentialEnergy,
        Self::InverseDynamics,
        Self::BiasForces,
        Self::MassMatrixAndBiasForces,
        Self::ForwardDynamics,
        Self::HandPosition,
        Self::HandJacobian,
        Self::HandJacobianDot,
        Self::ComPositions,
        Self::JointPositions,
        Self::TipPose,
        Self::TipJacobian,
        Self::TipJacobianDot,
    ];

    /// The method's name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::MassMatrix => "mass_matrix",
            Self::Coriolis => "coriolis",
            Self::CoriolisMatrix => "coriolis_matrix",
            Self::Gravity => "gravity",
            Self::Damping => "damping",
            Self::KineticEnergy => "kinetic_energy",
            Self::PotentialEnergy => "potential_energy",
            Self::InverseDynamics => "inverse_dynamics",
            Self::BiasForces => "bias_forces",
            Self::MassMatrixAndBiasForces => "mass_matrix_and_bias_forces",
            Self::ForwardDynamics => "forward_dynamics",
            Self::HandPosition => "hand_position",
            Self::HandJacobian => "hand_jacobian",
            Self::HandJacobianDot => "hand_jacobian_dot",
            Self::ComPositions => "com_positions",
            Self::JointPositions => "joint_positions",
            Self::TipPose => "tip_pose",
            Self::TipJacobian => "tip_jacobian",
            Self::TipJacobianDot => "tip_jacobian_dot",
        }
    }

    /// The trait whose method of the same name forwards to it.
    pub const fn implements(self) -> SpatialTrait {
        use SpatialFunction::*;
        match self {
            HandPosition | HandJacobian | HandJacobianDot | ComPositions | JointPositions => {
                SpatialTrait::Kinematics
            }
            TipPose | TipJacobian | TipJacobianDot => SpatialTrait::Tip,
            MassMatrix
            | Coriolis
            | CoriolisMatrix
            | Gravity
            | Damping
            | KineticEnergy
            | PotentialEnergy
            | InverseDynamics
            | BiasForces
            | MassMatrixAndBiasForces
            | ForwardDynamics => SpatialTrait::Dynamics,
        }
    }
}

/// A parameter's identity in generated code: an expression of
/// `armdyn_runtime::params::Parameter` (imported as `P`, its `Component` as `C`), e.g.
/// `P::com_component(2, C::X)`.
fn parameter_identity(p: &Parameter) -> TokenStream {
    let component = match p.component {
        "x" => quote!(C::X),
        "y" => quote!(C::Y),
        "z" => quote!(C::Z),
        "xx" => quote!(C::Xx),
        "yy" => quote!(C::Yy),
        "zz" => quote!(C::Zz),
        "xy" => quote!(C::Xy),
        "xz" => quote!(C::Xz),
        "yz" => quote!(C::Yz),
        _ => quote!(C::Scalar),
    };
    let at = p.joint.map(Literal::usize_unsuffixed);
    match (p.kind, at) {
        (ParameterKind::Gravity, _) => quote!(P::GRAVITY),
        (ParameterKind::Mass, Some(j)) => quote!(P::mass(#j)),
        (ParameterKind::Damping, Some(j)) => quote!(P::damping(#j)),
        (ParameterKind::Com, Some(j)) => quote!(P::com_component(#j, #component)),
        (ParameterKind::Inertia, Some(j)) => quote!(P::inertia_component(#j, #component)),
        (ParameterKind::Length, Some(j)) => quote!(P::offset(#j, #component)),
        (ParameterKind::Length, None) => quote!(P::tip(#component)),
        (kind, None) => unreachable!("a {kind:?} parameter belongs to a joint"),
    }
}

/// The doc line of a parameter field, from its kind, joint and component.
fn parameter_doc(d: &SpatialDynamics, p: &Parameter) -> String {
    let joints = d.joints();
    let rest = p.component;
    let link = |j: usize| format!("link {} (moved by joint `{}`)", j + 1, joints[j].0);
    match (p.kind, p.joint) {
        (ParameterKind::Gravity, _) => {
            " Gravitational acceleration along the model's gravity direction, m/s².".into()
        }
        (ParameterKind::Mass, Some(j)) => format!(" Mass of {}, kg.", link(j)),
        (ParameterKind::Com, Some(j)) => format!(
            " {rest} component of the centre of mass of {}, in its frame, m.",
            link(j)
        ),
        (ParameterKind::Inertia, Some(j)) => format!(
            " I{rest} of the inertia tensor of {} about its centre of mass, in its frame, kg·m².",
            link(j)
        ),
        (ParameterKind::Damping, Some(j)) => {
            let unit = if joints[j].1 == JointType::Prismatic {
                "N·s/m"
            } else {
                "N·m·s/rad"
            };
            format!(
                " Viscous damping of joint {} (`{}`), {unit}.",
                j + 1,
                joints[j].0
            )
        }
        (ParameterKind::Length, Some(j)) => format!(
            " {rest} component of joint {}'s (`{}`) origin, in its parent's frame, m.",
            j + 1,
            joints[j].0
        ),
        (ParameterKind::Length, None) => {
            format!(" {rest} component of the tip frame's origin, in the last link's frame, m.")
        }
        (_, None) => format!(" The parameter `{}`.", p.name),
    }
}

/// The items of a spatial arm: the parameter struct, the arm type with an inherent method per
/// quantity, and its `ArmDynamics`, `HandKinematics<T, N, 3>` and `TipPose` implementations
/// (forwarding to the inherent methods), and `ArmDerivatives` (`∂τ/∂q`, `∂τ/∂q̇`, and the
/// forward-dynamics derivatives with one factorization of `M`) for chains of any length.
pub fn generate_spatial(d: &SpatialDynamics, o: &Options) -> TokenStream {
    match crate::names::placeholder(o) {
        None => spatial_items(d, o),
        Some(placeholder) => crate::names::restore(spatial_items(d, &placeholder), &o.type_name),
    }
}

fn spatial_items(d: &SpatialDynamics, o: &Options) -> TokenStream {
    let n = d.dof();
    let rt = &o.runtime;
    let vis = &o.vis;
    let attrs = &o.attrs;
    let name = Ident::new(&o.type_name, Span::call_site());
    let params_name = format_ident!("{}Params", o.type_name);
    let nn = Literal::usize_unsuffixed(n);
    let v = quote!(#rt::nalgebra::SVector<T, #nn>);
    let mat = quote!(#rt::nalgebra::SMatrix<T, #nn, #nn>);
    let vec3 = quote!(#rt::nalgebra::Vector3<T>);
    let m3n = quote!(#rt::nalgebra::SMatrix<T, 3, #nn>);
    let m6n = quote!(#rt::nalgebra::SMatrix<T, 6, #nn>);
    let nodes = |q: Output| d.nodes(q).to_vec();
    let rows3 = |q: Output| d.nodes(q)[..3 * n].to_vec();
    let f = |function, doc: &str, args, ret, outputs, shape| Function {
        function,
        doc: doc.to_string(),
        args,
        ret,
        outputs,
        shape,
    };
    let functions: Vec<Function> = SpatialFunction::ALL
        .iter()
        .map(|&sf| match sf {
            SpatialFunction::MassMatrix => f(
                sf,
                "The mass matrix `M(q)` by the composite rigid body algorithm, unrolled: composite inertias from the tip in link frames, then each joint's unit-acceleration force carried to the base (symmetric, positive definite).",
                quote!(q: &#v),
                mat.clone(),
                nodes(Output::M),
                Shape::Matrix(n, n),
            ),
            SpatialFunction::Coriolis => f(
                sf,
                "The Coriolis and centrifugal vector `C(q, q̇)`: the torques at `q̈ = 0` without gravity and damping.",
                quote!(q: &#v, qd: &#v),
                v.clone(),
                nodes(Output::C),
                Shape::Vector,
            ),
            SpatialFunction::CoriolisMatrix => f(
                sf,
                "The Christoffel-form matrix `Cₘ(q, q̇)`, `Cₘᵢⱼ = Σₖ ½(∂Mᵢⱼ/∂qₖ + ∂Mᵢₖ/∂qⱼ − ∂Mⱼₖ/∂qᵢ) q̇ₖ`: `Cₘ q̇ = C` and `Ṁ − 2Cₘ` is skew-symmetric.",
                quote!(q: &#v, qd: &#v),
                mat.clone(),
                nodes(Output::Christoffel),
                Shape::Matrix(n, n),
            ),
            SpatialFunction::Gravity => f(
                sf,
                "The gravity vector `G(q) = ∂U/∂q`.",
                quote!(q: &#v),
                v.clone(),
                nodes(Output::G),
                Shape::Vector,
            ),
            SpatialFunction::Damping => f(
                sf,
                "The viscous damping `D(q̇) = diag(b) q̇`.",
                quote!(qd: &#v),
                v.clone(),
                nodes(Output::D),
                Shape::Vector,
            ),
            SpatialFunction::KineticEnergy => f(
                sf,
                "The kinetic energy `T = Σᵢ ½ mᵢ vᵢ·vᵢ + vᵢ·(ωᵢ × hᵢ) + ½ ωᵢ·Jᵢ ωᵢ = ½ q̇ᵀ M q̇` (link velocities in link frames).",
                quote!(q: &#v, qd: &#v),
                quote!(T),
                nodes(Output::T),
                Shape::Scalar,
            ),
            SpatialFunction::PotentialEnergy => f(
                sf,
                "The potential energy `U(q) = −Σᵢ mᵢ g·pᵢ(q)` relative to `q = 0` (`pᵢ` link `i`'s centre of mass).",
                quote!(q: &#v),
                quote!(T),
                nodes(Output::U),
                Shape::Scalar,
            ),
            SpatialFunction::InverseDynamics => f(
                sf,
                "Inverse dynamics `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)` in one unrolled recursive Newton–Euler pass (link frames).",
                quote!(q: &#v, qd: &#v, qdd: &#v),
                v.clone(),
                nodes(Output::Tau),
                Shape::Vector,
            ),
            SpatialFunction::BiasForces => f(
                sf,
                "The bias forces `C(q, q̇) + G(q) + D(q̇)` in one unrolled recursive Newton–Euler pass at `q̈ = 0`.",
                quote!(q: &#v, qd: &#v),
                v.clone(),
                nodes(Output::Bias),
                Shape::Vector,
            ),
            SpatialFunction::MassMatrixAndBiasForces => f(
                sf,
                "`M(q)` and the bias forces `C(q, q̇) + G(q) + D(q̇)` in one program: the joints' sines and cosines, the link rotations and velocities once for both (what forward dynamics solves with).",
                quote!(q: &#v, qd: &#v),
                quote!((#mat, #v)),
                [nodes(Output::M), nodes(Output::Bias)].concat(),
                Shape::MatrixAndVector,
            ),
            SpatialFunction::ForwardDynamics => f(
                sf,
                match d.forward_route() {
                    ForwardRoute::CompositeLdlt => "Forward dynamics `q̈ = M(q)⁻¹ (τ − C − G − D)`: `M` (composite rigid bodies) and the bias forces (recursive Newton–Euler) in one program, then `M = L D Lᵀ` unrolled and the two triangular solves (every component NaN if `M` is not positive definite). The cheaper route for this chain: see `ForwardRoute`.",
                    ForwardRoute::ArticulatedBody => "Forward dynamics `q̈ = M(q)⁻¹ (τ − C − G − D)` by the articulated body algorithm, unrolled: velocities and bias terms from the base, articulated inertias from the tip, accelerations from the base (every component NaN if `M` is not positive definite). The cheaper route for this chain: see `ForwardRoute`.",
                },
                quote!(q: &#v, qd: &#v, tau: &#v),
                v.clone(),
                [nodes(Output::ForwardDynamics), nodes(Output::ForwardPivots)].concat(),
                Shape::Accelerations,
            ),
            SpatialFunction::HandPosition => f(
                sf,
                "The hand position: the tip frame's origin in the base frame.",
                quote!(q: &#v),
                vec3.clone(),
                nodes(Output::TipPosition),
                Shape::Point,
            ),
            SpatialFunction::HandJacobian => f(
                sf,
                "The hand Jacobian (3 × N), rows 0–2 of the tip's geometric Jacobian: `ṗ = J q̇`.",
                quote!(q: &#v),
                m3n.clone(),
                rows3(Output::Jacobian),
                Shape::Matrix(3, n),
            ),
            SpatialFunction::HandJacobianDot => f(
                sf,
                "`J̇ = Σₖ (∂J/∂qₖ) q̇ₖ` of the hand Jacobian, so that `p̈ = J q̈ + J̇ q̇`.",
                quote!(q: &#v, qd: &#v),
                m3n.clone(),
                rows3(Output::JacobianDot),
                Shape::Matrix(3, n),
            ),
            SpatialFunction::ComPositions => f(
                sf,
                "The centre of mass of every link in the base frame, `oᵢ + Rᵢ cᵢ`.",
                quote!(q: &#v),
                quote!([#vec3; #nn]),
                nodes(Output::ComPositions),
                Shape::Points,
            ),
            SpatialFunction::JointPositions => f(
                sf,
                "The distal end of every link in the base frame: the origins of joint frames 2, …, n, then the tip.",
                quote!(q: &#v),
                quote!([#vec3; #nn]),
                nodes(Output::JointPositions),
                Shape::Points,
            ),
            SpatialFunction::TipPose => f(
                sf,
                "The tip frame in the base frame, `x_base = R(q) x_tip + p(q)`.",
                quote!(q: &#v),
                quote!(#rt::nalgebra::IsometryMatrix3<T>),
                [nodes(Output::TipPosition), nodes(Output::TipRotation)].concat(),
                Shape::Pose,
            ),
            SpatialFunction::TipJacobian => f(
                sf,
                "The geometric Jacobian of the tip frame (6 × N): `[ṗ; ω] = J q̇`.",
                quote!(q: &#v),
                m6n.clone(),
                nodes(Output::Jacobian),
                Shape::Matrix(6, n),
            ),
            SpatialFunction::TipJacobianDot => f(
                sf,
                "`J̇ = Σₖ (∂J/∂qₖ) q̇ₖ` of the tip Jacobian, so that `[p̈; ω̇] = J q̈ + J̇ q̇`.",
                quote!(q: &#v, qd: &#v),
                m6n.clone(),
                nodes(Output::JacobianDot),
                Shape::Matrix(6, n),
            ),
        })
        .collect();

    // Every program the module emits, for what the arm computes once per parameter set.
    let fd_outputs = [nodes(Output::ForwardDynamics), nodes(Output::ForwardPivots)].concat();
    let id_derivative_outputs = [
        nodes(Output::Tau),
        nodes(Output::TauDq),
        nodes(Output::TauDqd),
        nodes(Output::M),
    ]
    .concat();
    let fd_first = [nodes(Output::M), nodes(Output::Bias)].concat();
    let fd_second = [nodes(Output::TauDq), nodes(Output::TauDqd)].concat();
    let hoisted = match o.params {
        ParamsMode::Fields => {
            let mut sets: Vec<&[Id]> = functions.iter().map(|f| f.outputs.as_slice()).collect();
            sets.extend([
                fd_outputs.as_slice(),
                id_derivative_outputs.as_slice(),
                fd_first.as_slice(),
                fd_second.as_slice(),
            ]);
            Hoisted::new(d, &sets)
        }
        ParamsMode::Constants => Hoisted::none(),
    };
    let emitter = Emitter {
        d,
        mode: o.params,
        runtime: rt,
        tau_slots: false,
        simd: false,
        hoisted: Some(&hoisted),
    };
    let tau_emitter = Emitter {
        tau_slots: true,
        ..emitter
    };
    let simd_emitter = Emitter {
        simd: true,
        ..emitter
    };
    let mut inherent = Vec::new();
    let mut forwards: [Vec<TokenStream>; 3] = Default::default();
    let mut simd_methods = Vec::new();
    for f in &functions {
        // The quantities `SimdDynamics` has: the body is its method's (lane-wise trig, any
        // `T: SimdRealField`), the inherent method calls it.
        let simd = matches!(
            f.function,
            SpatialFunction::MassMatrix
                | SpatialFunction::BiasForces
                | SpatialFunction::KineticEnergy
                | SpatialFunction::PotentialEnergy
        );
        let body = if f.function == SpatialFunction::ForwardDynamics {
            tau_emitter.body(&f.outputs)
        } else if simd {
            simd_emitter.body(&f.outputs)
        } else {
            emitter.body(&f.outputs)
        };
        let exprs = &body.outputs;
        let value = match f.shape {
            Shape::Scalar => quote!(#(#exprs)*),
            Shape::Vector => quote!(#rt::nalgebra::SVector::<T, #nn>::from([#(#exprs),*])),
            Shape::Matrix(r, c) => {
                let (r, c) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
                quote!(#rt::nalgebra::SMatrix::<T, #r, #c>::from_row_slice(&[#(#exprs),*]))
            }
            Shape::Point => quote!(#rt::nalgebra::Vector3::new(#(#exprs),*)),
            Shape::Points => {
                let points = exprs.chunks(3).map(|p| {
                    let (x, y, z) = (&p[0], &p[1], &p[2]);
                    quote!(#rt::nalgebra::Vector3::new(#x, #y, #z))
                });
                quote!([#(#points),*])
            }
            Shape::Accelerations => {
                let (x, pivots) = exprs.split_at(n);
                let nan = quote!(#rt::nalgebra::convert::<f64, T>(f64::NAN));
                quote! {
                    if #(#pivots > #rt::nalgebra::zero::<T>())&&* {
                        #rt::nalgebra::SVector::<T, #nn>::from([#(#x),*])
                    } else {
                        #rt::nalgebra::SVector::<T, #nn>::repeat(#nan)
                    }
                }
            }
            Shape::MatrixAndVector => {
                let (m, b) = exprs.split_at(n * n);
                quote!((
                    #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#m),*]),
                    #rt::nalgebra::SVector::<T, #nn>::from([#(#b),*]),
                ))
            }
            Shape::Pose => {
                let (p, r) = exprs.split_at(3);
                quote! {
                    #rt::nalgebra::IsometryMatrix3::from_parts(
                        #rt::nalgebra::Translation3::new(#(#p),*),
                        #rt::nalgebra::Rotation3::from_matrix_unchecked(
                            #rt::nalgebra::Matrix3::new(#(#r),*),
                        ),
                    )
                }
            }
        };
        let ops = emitter.count(&f.outputs);
        let doc = format!(" {}", f.doc);
        let cost = format!(" Straight-line code: {ops}.");
        let fname = Ident::new(f.function.name(), Span::call_site());
        let (args, ret) = (&f.args, &f.ret);
        let stmts = &body.stmts;
        let bind = emitter.binds(&f.outputs);
        let call_args: Vec<Ident> = f
            .args
            .clone()
            .into_iter()
            .filter_map(|t| match t {
                proc_macro2::TokenTree::Ident(i)
                    if i == "q" || i == "qd" || i == "qdd" || i == "tau" =>
                {
                    Some(i)
                }
                _ => None,
            })
            .collect();
        if simd {
            let simd_name = format_ident!("simd_{}", f.function.name());
            simd_methods.push(quote! {
                #[doc = #doc]
                #[doc = ""]
                #[doc = #cost]
                #[inline]
                fn #simd_name(&self, #args) -> #ret {
                    #bind
                    #stmts
                    #value
                }
            });
            inherent.push(quote! {
                #[doc = #doc]
                #[doc = ""]
                #[doc = #cost]
                #[inline]
                pub fn #fname(&self, #args) -> #ret {
                    <Self as #rt::SimdDynamics<T, #nn>>::#simd_name(self, #(#call_args),*)
                }
            });
        } else {
            inherent.push(quote! {
                #[doc = #doc]
                #[doc = ""]
                #[doc = #cost]
                #[inline]
                pub fn #fname(&self, #args) -> #ret {
                    #bind
                    #stmts
                    #value
                }
            });
        }
        let slot = match f.function.implements() {
            SpatialTrait::Dynamics => 0,
            SpatialTrait::Kinematics => 1,
            SpatialTrait::Tip => 2,
        };
        forwards[slot].push(quote! {
            #[inline]
            fn #fname(&self, #args) -> #ret {
                #name::#fname(self, #(#call_args),*)
            }
        });
    }

    // Forward dynamics on lanes: the forward-dynamics program with lane-wise trig, and the mask
    // of the lanes whose pivots are positive and whose accelerations are finite.
    {
        let outputs = &fd_outputs;
        let lanes = Emitter {
            tau_slots: true,
            simd: true,
            ..emitter
        };
        let body = lanes.body(outputs);
        let (x, pivots) = body.outputs.split_at(n);
        let stmts = &body.stmts;
        let cost = format!(" Straight-line code: {}.", emitter.count(outputs));
        let b = emitter.binds(outputs);
        simd_methods.push(quote! {
            /// Forward dynamics on lanes by the arm's forward-dynamics program (see
            /// `forward_dynamics`), with the lanes whose pivots are positive and whose
            /// accelerations are finite.
            #[doc = ""]
            #[doc = #cost]
            #[inline]
            fn simd_forward_dynamics(&self, q: &#v, qd: &#v, tau: &#v) -> (#v, T::SimdBool) {
                #b
                #stmts
                let zero = #rt::nalgebra::zero::<T>();
                let qdd = #rt::nalgebra::SVector::<T, #nn>::from([#(#x),*]);
                let ok = #(#pivots.simd_gt(zero))&*;
                let ok = qdd.iter().fold(ok, |ok, x| ok & #rt::lanes::finite(*x));
                (qdd, ok)
            }
        });
    }

    let kinds: String = d
        .joints()
        .iter()
        .map(|(_, k)| if *k == JointType::Prismatic { 'P' } else { 'R' })
        .collect();
    let summary = format!(
        " Equations of motion of the spatial chain `{}` ({n} joint{}, {kinds}), derived by armdyn's recursive Newton–Euler engine from {}.",
        d.name(),
        if n == 1 { "" } else { "s" },
        o.source
    );
    let derivatives_doc = quote!(#[doc = " `ArmDerivatives` gives `∂τ/∂q`, `∂τ/∂q̇` and the forward-dynamics derivatives in straight-line code as well."]);
    let arm_doc = quote! {
        #[doc = ""]
        #[doc = #summary]
        #[doc = ""]
        #[doc = " Every quantity is an inherent method (straight-line code: each joint's sine and cosine computed once, no"]
        #[doc = " branches, no allocation); `ArmDynamics`, `HandKinematics<T, N, 3>` (the hand is the tip frame's origin)"]
        #[doc = " and `TipPose` forward to them. Coordinates are radians for revolute joints and metres for prismatic ones."]
        #derivatives_doc
    };
    let dof_doc = format!(" Number of joints ({n}).");

    let hk = Literal::usize_unsuffixed(hoisted.len());
    // The hoisted values' own program: lane-wise, so that lanes compute them too.
    let hoisted_fn = (o.params == ParamsMode::Fields).then(|| {
        let values = Emitter {
            simd: true,
            hoisted: None,
            ..emitter
        };
        let body = values.body(&hoisted.nodes);
        let stmts = &body.stmts;
        let exprs = &body.outputs;
        let cost = format!(
            " Straight-line code: {}, once per parameter set.",
            values.count(&hoisted.nodes)
        );
        quote! {
            #[allow(unused_variables, clippy::all)]
            impl<T: #rt::nalgebra::SimdRealField + ::core::marker::Copy> #name<T> {
                /// The values that depend on the parameters alone and that the other methods
                /// read instead of computing them on every call (products of masses and
                /// centres of mass, inertias about the link origins, the constant parts of the
                /// composite inertias).
                #[doc = ""]
                #[doc = #cost]
                fn hoisted_values(p: &#params_name<T>) -> [T; #hk] {
                    #stmts
                    [#(#exprs),*]
                }
            }
        }
    });
    let (params_items, arm_struct, ctor) = match o.params {
        ParamsMode::Fields => {
            let params = d.parameters();
            let idents: Vec<Ident> = params
                .iter()
                .map(|p| Ident::new(&p.name, Span::call_site()))
                .collect();
            let fields = params.iter().zip(&idents).map(|(p, id)| {
                let doc = parameter_doc(d, p);
                quote!(#[doc = #doc] pub #id: T,)
            });
            let inits = params.iter().zip(&idents).map(|(p, id)| {
                let lit = Literal::f64_suffixed(p.value.abs());
                let value = if p.value < 0.0 {
                    quote!(-#lit)
                } else {
                    quote!(#lit)
                };
                quote!(#id: #rt::nalgebra::convert::<f64, T>(#value),)
            });
            let pdoc = format!(
                " Parameters of [`{}`] (SI units, link frames); `Default` gives the model's values. A value that is exactly 0 in the model is no parameter: it is folded into the code.",
                o.type_name
            );
            let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
            let parameters = params.iter().map(parameter_identity).collect();
            let items = params_struct(
                ParamsStruct {
                    vis,
                    name: &params_name,
                    doc: pdoc,
                    fields: fields.collect(),
                    inits: inits.collect(),
                    idents: &idents,
                    names: &names,
                    parameters,
                    components: true,
                    bound: quote!(#rt::nalgebra::SimdRealField),
                    names_doc: &[
                        " the spatial derivation names them: `g`, then per joint `j` `mj cjx cjy",
                        " cjz Ijxx Ijyy Ijzz Ijxy Ijxz Ijyz bj`, those the model has nonzero.",
                    ],
                    non_snake_case: true,
                },
                rt,
            );
            let arm = quote! {
                #attrs
                #arm_doc
                #[derive(::core::clone::Clone, ::core::marker::Copy, ::core::fmt::Debug, ::core::cmp::PartialEq)]
                #vis struct #name<T = f64> {
                    /// The parameters (read with `params`, changed with `set_params`).
                    params: #params_name<T>,
                    /// What depends on the parameters alone, computed whenever they are set.
                    hoisted: [T; #hk],
                }
            };
            let accessors = crate::emit::parameter_methods(&params_name);
            let ctor = quote! {
                #[doc = #dof_doc]
                pub const DOF: usize = #nn;

                #accessors

                /// An arm with the model's parameter values, converted to `T`.
                pub fn with_model_values() -> Self {
                    Self::new(#params_name::model())
                }
            };
            let default = quote! {
                impl ::core::default::Default for #name<f64> {
                    fn default() -> Self {
                        Self::with_model_values()
                    }
                }

                impl #rt::IntoLanes for #name<f64> {
                    type Lanes = #name<#rt::lanes::WideF64x4>;

                    /// Four arms as one on lanes: lane `i` holds `arms[i]`'s parameters.
                    fn into_lanes(arms: [&Self; 4]) -> Self::Lanes {
                        let values = arms.map(|a| a.params.to_array());
                        let params = #params_name::from_array(::core::array::from_fn(|k| {
                            #rt::lanes::lanes4([values[0][k], values[1][k], values[2][k], values[3][k]])
                        }));
                        #name { hoisted: #name::hoisted_values(&params), params }
                    }
                }
            };
            (items, arm, (ctor, default))
        }
        ParamsMode::Constants => {
            let arm = quote! {
                #attrs
                #arm_doc
                #[doc = ""]
                #[doc = " The model's parameter values are folded into the code as constants."]
                #[derive(::core::clone::Clone, ::core::marker::Copy, ::core::fmt::Debug, ::core::cmp::PartialEq)]
                #vis struct #name<T = f64> {
                    scalar: ::core::marker::PhantomData<T>,
                }
            };
            let ctor = quote! {
                #[doc = #dof_doc]
                pub const DOF: usize = #nn;

                /// The arm (its parameters are constants).
                pub fn new() -> Self {
                    Self { scalar: ::core::marker::PhantomData }
                }
            };
            let default = quote! {
                impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> ::core::default::Default for #name<T> {
                    fn default() -> Self {
                        Self::new()
                    }
                }

                impl #rt::IntoLanes for #name<f64> {
                    type Lanes = #name<#rt::lanes::WideF64x4>;

                    /// Four arms as one on lanes (the parameters are constants).
                    fn into_lanes(_arms: [&Self; 4]) -> Self::Lanes {
                        #name { scalar: ::core::marker::PhantomData }
                    }
                }
            };
            (TokenStream::new(), arm, (ctor, default))
        }
    };
    let (ctor, default) = ctor;
    let [dynamics, kinematics, tip] = forwards;

    // `ArmDerivatives` for every chain. Inverse dynamics: τ, ∂τ/∂q, ∂τ/∂q̇ (see
    // `armdyn_spatial::Output::TauDq`) and M = ∂τ/∂q̈ in one straight-line body. Forward
    // dynamics: M and the bias forces, the Cholesky solve for q̈, then ∂τ/∂q and ∂τ/∂q̇ at that
    // q̈ reusing the first stage's rotations and velocities, and the solves with M's factor.
    let derivatives = {
        let outputs = &id_derivative_outputs;
        let body = emitter.body(outputs);
        let (tau, rest) = body.outputs.split_at(n);
        let (dq, rest) = rest.split_at(n * n);
        let (dqd, m) = rest.split_at(n * n);
        let stmts = &body.stmts;
        let cost = format!(
            " Straight-line code for `τ`, `∂τ/∂q`, `∂τ/∂q̇` and `M`: {}.",
            emitter.count(outputs)
        );
        let (first, second) = (&fd_first, &fd_second);
        let stages = emitter.staged(&[first.clone(), second.clone()]);
        let (mass, bias) = stages[0].outputs.split_at(n * n);
        let (fdq, fdqd) = stages[1].outputs.split_at(n * n);
        let (stmts1, stmts2) = (&stages[0].stmts, &stages[1].stmts);
        let fcost = format!(
            " Straight-line code for `M`, the bias forces, `∂τ/∂q` and `∂τ/∂q̇`: {}, and the solves.",
            emitter.count(&[first.as_slice(), second].concat())
        );
        let bind = emitter.binds(outputs);
        let fbind = emitter.binds(&[first.as_slice(), second].concat());
        quote! {
            #[allow(unused_variables, clippy::all)]
            impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #rt::ArmDerivatives<T, #nn> for #name<T> {
                /// `τ = M q̈ + C + G + D` with `∂τ/∂q` and `∂τ/∂q̇` differentiated on the
                /// recursive Newton–Euler expression graph (by the route of fewest operations:
                /// forward mode, the mass matrix's partials with the Christoffel matrix, or the
                /// analytical derivatives of the recursion), and `∂τ/∂q̈ = M`, in one program.
                #[doc = ""]
                #[doc = #cost]
                #[inline]
                fn inverse_dynamics_derivatives(&self, q: &#v, qd: &#v, qdd: &#v) -> #rt::InverseDerivatives<T, #nn> {
                    #bind
                    #stmts
                    #rt::InverseDerivatives {
                        tau: #rt::nalgebra::SVector::<T, #nn>::from([#(#tau),*]),
                        dtau_dq: #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#dq),*]),
                        dtau_dqd: #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#dqd),*]),
                        mass_matrix: #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#m),*]),
                    }
                }

                /// `q̈ = M⁻¹ (τ − C − G − D)` and `∂q̈/∂q = −M⁻¹ ∂ID/∂q`, `∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇`,
                /// `∂q̈/∂τ = M⁻¹` (implicit differentiation of `τ = ID(q, q̇, q̈)` at that `q̈`):
                /// `M` and the bias forces in one program, one Cholesky factorization of `M`,
                /// then `∂ID/∂q`, `∂ID/∂q̇` reusing the rotations and velocities, and the solves.
                #[doc = ""]
                #[doc = #fcost]
                #[inline]
                fn forward_dynamics_derivatives(&self, q: &#v, qd: &#v, tau: &#v) -> ::core::result::Result<#rt::ForwardDerivatives<T, #nn>, #rt::DynamicsError> {
                    #fbind
                    #stmts1
                    let mass = #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#mass),*]);
                    let bias = #rt::nalgebra::SVector::<T, #nn>::from([#(#bias),*]);
                    let (qdd, factor) = #rt::dynamics::forward_solve(q, qd, tau, &mass, &bias)?;
                    #stmts2
                    let dtau_dq = #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#fdq),*]);
                    let dtau_dqd = #rt::nalgebra::SMatrix::<T, #nn, #nn>::from_row_slice(&[#(#fdqd),*]);
                    ::core::result::Result::Ok(#rt::ForwardDerivatives::from_factor(qdd, &factor, &dtau_dq, &dtau_dqd))
                }
            }
        }
    };
    quote! {
        #params_items
        #arm_struct

        #[allow(unused_variables, clippy::all)]
        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #name<T> {
            #ctor
            #(#inherent)*
        }

        #hoisted_fn

        #default

        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #rt::ArmDynamics<T, #nn> for #name<T> {
            #(#dynamics)*

            /// [`forward_dynamics`](Self::forward_dynamics), accepted when the inputs and the
            /// accelerations are finite; otherwise `M`, the bias forces and their Cholesky
            /// factorization name what is wrong (as the trait's provided method does).
            #[inline]
            fn try_forward_dynamics(&self, q: &#v, qd: &#v, tau: &#v) -> ::core::result::Result<#v, #rt::DynamicsError> {
                let qdd = #name::forward_dynamics(self, q, qd, tau);
                if q.iter().chain(qd.iter()).chain(tau.iter()).chain(qdd.iter()).all(|x| x.is_finite()) {
                    ::core::result::Result::Ok(qdd)
                } else {
                    let (mass, bias) = #name::mass_matrix_and_bias_forces(self, q, qd);
                    #rt::dynamics::forward_solve(q, qd, tau, &mass, &bias).map(|(qdd, _)| qdd)
                }
            }
        }

        #[allow(unused_variables, clippy::all)]
        impl<T: #rt::nalgebra::SimdRealField + ::core::marker::Copy> #rt::SimdDynamics<T, #nn> for #name<T> {
            #(#simd_methods)*
        }

        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #rt::HandKinematics<T, #nn, 3> for #name<T> {
            #(#kinematics)*
        }

        impl<T: #rt::nalgebra::RealField + ::core::marker::Copy> #rt::TipPose<T, #nn> for #name<T> {
            #(#tip)*
        }

        #derivatives
    }
}

/// A whole generated spatial module as formatted Rust source (prettyplease), with the
/// `@generated` header naming where the model came from.
pub fn spatial_module_source(d: &SpatialDynamics, o: &Options) -> Result<String, String> {
    crate::format_module(generate_spatial(d, o), &o.source)
}
