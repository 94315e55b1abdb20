//! Structured symbolic equations of motion of spatial serial chains: a customized recursive
//! Newton–Euler algorithm (Khalil & Dombre, OpenSYMORO) built on the hash-consed expression
//! graph of [`armdyn_expr`], whose simplifying constructors drop every known zero and one.
//!
//! [`derive()`] turns a [`SpatialModel`] (URDF semantics, fixed joints merged) into
//! [`SpatialDynamics`]: the mass matrix `M(q)`, the Coriolis/centrifugal vector `C(q, q̇)`, the
//! gravity vector `G(q)`, the damping `D(q̇)`, the inverse dynamics `τ`, the Christoffel matrix
//! `Cₘ`, the energies `T` and `U`, the tip pose and the geometric Jacobian `J` with `J̇`, as nodes
//! of one graph whose symbols are the parameters (named as the shared convention of spatial
//! derivations names them, see [`Parameter`]) and `q`, `q̇`, `q̈`.
//!
//! # The recursion (link frames, Khalil & Dombre's notation)
//!
//! Joint `i`'s child frame is `ⁱ⁻¹Tᵢ = (Rᵢ, pᵢ)` in its parent's frame: `Rᵢ = R₀ᵢ Rot(aᵢ, qᵢ)`,
//! `pᵢ = tᵢ` for a revolute joint, `Rᵢ = R₀ᵢ`, `pᵢ = tᵢ + R₀ᵢ aᵢ qᵢ` for a prismatic one
//! (`R₀ᵢ`, `tᵢ` the fixed origin, `aᵢ` the axis, also in the child frame). With
//! `Rot(a, q) = a aᵀ + cos q (E − a aᵀ) + sin q [a]×` and exact quarter-turn origins, a z axis
//! gives the sparse `Rz(q)` and a signed permutation `R₀ᵢ` costs nothing. In each link's own
//! frame, with `ω̄ = Rᵢᵀ ωᵢ₋₁`, `σᵢ = 1` for a prismatic joint and `σ̄ᵢ = 1 − σᵢ`:
//!
//! ```text
//! ωᵢ = ω̄ + σ̄ᵢ aᵢ q̇ᵢ
//! ω̇ᵢ = Rᵢᵀ ω̇ᵢ₋₁ + σ̄ᵢ (aᵢ q̈ᵢ + ω̄ × aᵢ q̇ᵢ)
//! v̇ᵢ = Rᵢᵀ (v̇ᵢ₋₁ + ω̇ᵢ₋₁ × pᵢ + ωᵢ₋₁ × (ωᵢ₋₁ × pᵢ)) + σᵢ (aᵢ q̈ᵢ + 2 ω̄ × aᵢ q̇ᵢ)
//! Fᵢ = mᵢ v̇ᵢ + ω̇ᵢ × hᵢ + ωᵢ × (ωᵢ × hᵢ)           (hᵢ = mᵢ cᵢ, the first moment)
//! Nᵢ = Jᵢ ω̇ᵢ + ωᵢ × Jᵢ ωᵢ + hᵢ × v̇ᵢ                (Jᵢ = Iᵢ + mᵢ(|cᵢ|² E − cᵢcᵢᵀ), about the origin)
//! fᵢ = Fᵢ + Rᵢ₊₁ fᵢ₊₁,   nᵢ = Nᵢ + Rᵢ₊₁ nᵢ₊₁ + pᵢ₊₁ × Rᵢ₊₁ fᵢ₊₁
//! τᵢ = aᵢ · nᵢ (revolute) or aᵢ · fᵢ (prismatic)
//! ```
//!
//! from `ω₀ = ω̇₀ = 0` and `v̇₀ = −g` (gravity as an upward acceleration of the base). Then
//! `C = RNEA(q, q̇, 0)` without gravity, `G = RNEA(q, 0, 0)`, `τ = RNEA(q, q̇, q̈) + D` in one
//! pass, `Cₘ = Σₖ Γᵢⱼₖ q̇ₖ` with `Γᵢⱼₖ = ½(∂ₖMᵢⱼ + ∂ⱼMᵢₖ − ∂ᵢMⱼₖ)` by differentiating `M`, and
//! `J̇ = Σₖ ∂J/∂qₖ q̇ₖ`.
//!
//! # The mass matrix (composite rigid bodies)
//!
//! `M` is the composite rigid body algorithm in the same link frames, equal to the columns
//! `RNEA(q, 0, eⱼ)` without gravity at a fraction of their cost. The composite body of links
//! `i…n`, `Iᶜᵢ = (mᶜ, hᶜ, Jᶜ)` (mass, first moment, rotational inertia about the link origin,
//! its six entries), is accumulated from the tip, `Iᶜᵢ = Iᵢ + ⁱXᵢ₊₁ Iᶜᵢ₊₁`, where moving
//! `(m, h, J)` across a joint `(R, p)` gives, with `hᵣ = R h`, `h' = hᵣ + m p`, `u = hᵣ + h'`,
//!
//! ```text
//! m' = m,   J'ₐₐ = (R J Rᵀ)ₐₐ + Σ_{b≠a} p_b u_b,   J'ₐᵦ = (R J Rᵀ)ₐᵦ − pₐ h'ᵦ − pᵦ hᵣₐ
//! ```
//!
//! and `R J Rᵀ` about a coordinate axis is the rotation in the axis's plane (`e = J_uu − J_vv`,
//! `t = s² e + 2cs J_uv`: `J_uu − t`, `J_vv + t`, `cs e + (1 − 2s²) J_uv`, and the two
//! mixed entries rotated like a vector) followed by the fixed `R₀`, which costs nothing when
//! it is a signed permutation. Then for each joint `j` the force of its unit acceleration,
//! `fⱼ = aⱼ × hᶜ`, `nⱼ = Jᶜ aⱼ` (revolute) or `fⱼ = mᶜ aⱼ`, `nⱼ = hᶜ × aⱼ` (prismatic), is
//! carried to the base, `f ← Rᵢ₊₁ f`, `n ← Rᵢ₊₁ n + pᵢ₊₁ × Rᵢ₊₁ f`, and
//! `Mᵢⱼ = Mⱼᵢ = aᵢ · n` (revolute `i`) or `aᵢ · f` (prismatic `i`) for `i ≤ j`.
//!
//! # Example
//!
//! ```
//! use armdyn_model::SpatialModel;
//! use armdyn_spatial::{Options, Output, derive};
//!
//! // A pendulum about x, its centre of mass 0.5 m below the axis, URDF's gravity.
//! let src = "[[joints]]\ntype = \"revolute\"\naxis = [1, 0, 0]\n[joints.link]\nmass = 2\n\
//!            com = [0, 0, -0.5]\ninertia = { ixx = 0.04, iyy = 0.04, izz = 0.001 }\n";
//! let model = SpatialModel::from_toml_str(src, "pendulum.toml")?;
//! let d = derive(&model, &Options::default())?;
//! let names: Vec<&str> = d.parameters().iter().map(|p| p.name.as_str()).collect();
//! assert_eq!(names, ["g", "m1", "c1z", "I1xx", "I1yy", "I1zz"]);
//! // M = Iₓₓ + m c𝓏² and G = −m c𝓏 g sin q.
//! let e = d.evaluate(&d.default_parameters(), &[0.3], &[0.0], &[0.0])?;
//! assert!((e.m[(0, 0)] - (0.04 + 2.0 * 0.25)).abs() < 1e-15);
//! assert!((e.g[0] - 2.0 * 0.5 * 9.81 * 0.3f64.sin()).abs() < 1e-14);
//! assert_eq!(d.count(&[Output::M]).total(), 3); // m·c, c·(m·c), + Iₓₓ
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod print;
mod standard;
mod values;

use std::collections::HashMap;
use std::fmt;

use armdyn_expr::{Graph, Id, OpCount};
use armdyn_model::{FieldError, JointType, SpatialModel};
use nalgebra::{DMatrix, DVector, Matrix3, RealField, Vector3};

pub use armdyn_expr;
pub use print::{
    Listing, MusclePathNodes, MusclePaths, PrintedProgram, Syntax, muscles_to_json,
    muscles_to_latex, muscles_to_sympy, muscles_to_unicode, number_text, print_program,
    symbol_text, to_json, to_latex, to_summary, to_sympy, to_unicode,
};
pub use standard::{STANDARD_NAMES, StandardRnea, derive_standard};
pub use values::{model_with_values, movable_positions};

/// What [`derive()`] leaves symbolic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Also every nonzero component of the joint origins' and the tip's translations
    /// (`p{j}x`, …, `ptx`, …).
    pub symbolic_lengths: bool,
    /// No parameter symbols at all: every model value is a number (only `q`, `q̇`, `q̈` stay
    /// symbols). Overrides `symbolic_lengths`.
    pub numeric: bool,
}

/// What a parameter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterKind {
    /// The gravity magnitude `g` in m/s².
    Gravity,
    /// A link mass in kg.
    Mass,
    /// A centre-of-mass component in m, in the link frame.
    Com,
    /// An inertia tensor component about the centre of mass, in kg·m².
    Inertia,
    /// A joint damping in N·m·s/rad or N·s/m.
    Damping,
    /// A translation component of a joint origin or of the tip, in m.
    Length,
}

/// A symbolic parameter: its ASCII name (`m1`, `c2x`, `I3xy`, `b1`, `p2z`, `ptx`), what it is,
/// which joint it belongs to, and its default (the model's value).
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The ASCII name, also the symbol's name in the graph.
    pub name: String,
    /// What the parameter is.
    pub kind: ParameterKind,
    /// The 0-based index of the (merged) joint it belongs to: the joint's damping or origin, or
    /// the inertial values of the link the joint moves. `None` for `g` and the tip's origin.
    pub joint: Option<usize>,
    /// The component: `x`, `y`, `z` of a centre of mass or a translation, `xx` … `yz` of an
    /// inertia tensor; empty for `g`, masses and dampings.
    pub component: &'static str,
    /// The model's value.
    pub value: f64,
}

/// An error of [`derive()`] or of [`SpatialDynamics::evaluate`].
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The model breaks the rules of [`SpatialModel::validate`]: every problem, each with the
    /// field it is about (`joints[2].axis`).
    InvalidModel(Vec<FieldError>),
    /// A product of the model's numbers overflowed while the equations were built (with
    /// [`Options::numeric`], or in the fixed geometry).
    Overflow,
    /// An argument of the wrong length.
    Length {
        /// `params`, `q`, `qd` or `qdd`.
        argument: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A non-finite input value.
    NonFinite {
        /// `params`, `q`, `qd` or `qdd`.
        argument: &'static str,
        /// The 0-based position of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The equations overflowed at a finite input.
    NonFiniteResult {
        /// The output that holds a non-finite value.
        output: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidModel(problems) => {
                let lines: Vec<&str> = problems.iter().map(|p| p.message.as_str()).collect();
                write!(f, "the model is invalid: {}", lines.join("; "))
            }
            Error::Overflow => write!(
                f,
                "the model's values overflow: a product of its numbers is not finite"
            ),
            Error::Length {
                argument,
                expected,
                got,
            } => write!(f, "{argument} must hold {expected} values, got {got}"),
            Error::NonFinite {
                argument,
                index,
                value,
            } => write!(f, "{argument}[{index}] must be finite, got {value}"),
            Error::NonFiniteResult { output } => write!(
                f,
                "{output} is not finite at this state (the values overflow)"
            ),
        }
    }
}

impl std::error::Error for Error {}

/// An output of a derivation, for [`SpatialDynamics::nodes`] and [`SpatialDynamics::count`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Output {
    /// The mass matrix `M(q)`, n×n row-major (composite rigid bodies, see the crate
    /// documentation).
    M,
    /// The Coriolis/centrifugal vector `C(q, q̇)`.
    C,
    /// The gravity vector `G(q)`.
    G,
    /// The damping `D(q̇) = diag(b) q̇`.
    D,
    /// The inverse dynamics `τ = M q̈ + C + G + D` (one RNEA pass).
    Tau,
    /// The Christoffel matrix `Cₘ(q, q̇)`, n×n row-major, `Cₘ q̇ = C`.
    Christoffel,
    /// The kinetic energy `T = ½ q̇ᵀ M q̇`.
    T,
    /// The potential energy `U(q)`, zero at `q = 0`.
    U,
    /// The tip position `p(q)` in the base frame.
    TipPosition,
    /// The tip rotation `R(q)`, 3×3 row-major.
    TipRotation,
    /// The geometric Jacobian, 6×n row-major (linear velocity rows, then angular).
    Jacobian,
    /// Its time derivative `J̇(q, q̇)`.
    JacobianDot,
    /// The bias forces `C + G + D = τ(q, q̇, 0)` (one RNEA pass without accelerations).
    Bias,
    /// The centre of mass of every link in the base frame, n×3 row-major (a row per link).
    ComPositions,
    /// The origins of joint frames 2…n in the base frame, then the tip position, n×3
    /// row-major (where each link's distal end is).
    JointPositions,
    /// `∂τ/∂q`, n×n row-major: entry `(j, k)` is `∂τⱼ/∂qₖ` (by the cheapest route on the
    /// graph: forward-mode derivatives of the RNEA's nodes, the mass matrix's partials, or the
    /// analytical derivatives of the RNEA, see [`SpatialDynamics::analytic_derivatives`]).
    TauDq,
    /// `∂τ/∂q̇`, n×n row-major: entry `(j, k)` is `∂τⱼ/∂q̇ₖ`.
    TauDqd,
    /// Forward dynamics `q̈ = M⁻¹ (τ − C − G − D)`, n entries, by the cheaper of the two
    /// routes on this graph ([`SpatialDynamics::forward_route`]). Its inputs are `q`, `q̇` and
    /// `τ`: `τ` takes the places of the `q̈` symbols.
    ForwardDynamics,
    /// The pivots of that route, n entries: positive exactly when `M` is positive definite
    /// (the diagonal of `M = L D Lᵀ`, or the articulated inertias `Sᵢᵀ Iᴬᵢ Sᵢ`).
    ForwardPivots,
}

/// How [`Output::ForwardDynamics`] is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForwardRoute {
    /// `M` by the composite rigid body algorithm and the bias forces by RNEA (one program,
    /// shared rotations), then `M = L D Lᵀ` unrolled on the graph (structural zeros of `M` and
    /// their fill-in skipped) and the two triangular solves.
    CompositeLdlt,
    /// The articulated body algorithm (Featherstone): velocities and bias terms from the base,
    /// articulated inertias from the tip, accelerations from the base, in link frames.
    ArticulatedBody,
}

impl Output {
    /// Every printed quantity, in the order of the printers ([`Output::Bias`],
    /// [`Output::ComPositions`], [`Output::JointPositions`], [`Output::TauDq`] and
    /// [`Output::TauDqd`], which only generated code uses, are left out).
    pub const ALL: [Output; 12] = [
        Output::M,
        Output::C,
        Output::G,
        Output::D,
        Output::Tau,
        Output::Christoffel,
        Output::T,
        Output::U,
        Output::TipPosition,
        Output::TipRotation,
        Output::Jacobian,
        Output::JacobianDot,
    ];

    /// The key of the quantity in JSON output.
    pub fn key(self) -> &'static str {
        match self {
            Output::M => "M",
            Output::C => "C",
            Output::G => "G",
            Output::D => "D",
            Output::Tau => "tau",
            Output::Christoffel => "christoffel",
            Output::T => "T",
            Output::U => "U",
            Output::TipPosition => "tip_position",
            Output::TipRotation => "tip_rotation",
            Output::Jacobian => "J",
            Output::JacobianDot => "Jdot",
            Output::Bias => "bias",
            Output::ComPositions => "com_positions",
            Output::JointPositions => "joint_positions",
            Output::TauDq => "dtau_dq",
            Output::TauDqd => "dtau_dqd",
            Output::ForwardDynamics => "forward_dynamics",
            Output::ForwardPivots => "forward_pivots",
        }
    }

    /// (rows, columns) of the quantity for `n` coordinates.
    pub fn shape(self, n: usize) -> (usize, usize) {
        match self {
            Output::M | Output::Christoffel | Output::TauDq | Output::TauDqd => (n, n),
            Output::C
            | Output::G
            | Output::D
            | Output::Tau
            | Output::Bias
            | Output::ForwardDynamics
            | Output::ForwardPivots => (n, 1),
            Output::ComPositions | Output::JointPositions => (n, 3),
            Output::T | Output::U => (1, 1),
            Output::TipPosition => (3, 1),
            Output::TipRotation => (3, 3),
            Output::Jacobian | Output::JacobianDot => (6, n),
        }
    }
}

/// The equations of motion of a spatial chain as nodes of one expression graph.
///
/// Graph symbols are numbered: the parameters ([`SpatialDynamics::parameters`]) first, then
/// `q₁…qₙ`, `q̇₁…q̇ₙ`, `q̈₁…q̈ₙ`.
#[derive(Clone, Debug)]
pub struct SpatialDynamics {
    name: String,
    graph: Graph,
    parameters: Vec<Parameter>,
    joints: Vec<(String, JointType)>,
    outputs: HashMap<Output, Vec<Id>>,
    forward: ForwardRoute,
    /// The operations of both forward-dynamics programs (with their pivots).
    forward_counts: [(ForwardRoute, OpCount); 2],
    /// Both programs' q̈ and pivots, in the order of `forward_counts`.
    forward_programs: [(Vec<Id>, Vec<Id>); 2],
    /// `∂τ/∂q`, `∂τ/∂q̇` by the analytical derivatives of the RNEA.
    analytic: (Vec<Id>, Vec<Id>),
}

/// Numeric values of every output at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation<T: RealField + Copy> {
    /// `M(q)`.
    pub m: DMatrix<T>,
    /// `C(q, q̇)`.
    pub c: DVector<T>,
    /// `G(q)`.
    pub g: DVector<T>,
    /// `D(q̇)`.
    pub d: DVector<T>,
    /// `τ`.
    pub tau: DVector<T>,
    /// `Cₘ(q, q̇)`.
    pub christoffel: DMatrix<T>,
    /// `T`.
    pub kinetic: T,
    /// `U`.
    pub potential: T,
    /// Tip position.
    pub tip_position: Vector3<T>,
    /// Tip rotation.
    pub tip_rotation: Matrix3<T>,
    /// `J` (6×n).
    pub jacobian: DMatrix<T>,
    /// `J̇` (6×n).
    pub jacobian_dot: DMatrix<T>,
}

impl SpatialDynamics {
    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of coordinates `n`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints' names and types, in order (fixed joints merged).
    pub fn joints(&self) -> &[(String, JointType)] {
        &self.joints
    }

    /// The expression graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The symbolic parameters, in the shared order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// The parameters' model values, in order: the default `params` of
    /// [`SpatialDynamics::evaluate`].
    pub fn default_parameters(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// The route of [`Output::ForwardDynamics`]: the one of fewer operations on this graph.
    pub fn forward_route(&self) -> ForwardRoute {
        self.forward
    }

    /// The operations of both forward-dynamics routes (q̈ and the pivots), composite rigid
    /// bodies with `L D Lᵀ` first.
    pub fn forward_counts(&self) -> [(ForwardRoute, OpCount); 2] {
        self.forward_counts
    }

    /// The nodes of q̈ and of the pivots of one forward-dynamics route (as
    /// [`Output::ForwardDynamics`] and [`Output::ForwardPivots`], which hold the cheaper one).
    pub fn forward_program(&self, route: ForwardRoute) -> (&[Id], &[Id]) {
        let k = usize::from(route == ForwardRoute::ArticulatedBody);
        let (x, d) = &self.forward_programs[k];
        (x, d)
    }

    /// The nodes of `∂τ/∂q` and `∂τ/∂q̇` (row-major) by the analytical derivatives of the
    /// recursive Newton–Euler algorithm in link frames, one of the routes
    /// [`Output::TauDq`] and [`Output::TauDqd`] choose from by operation count.
    pub fn analytic_derivatives(&self) -> (&[Id], &[Id]) {
        (&self.analytic.0, &self.analytic.1)
    }

    /// The nodes of one output (row-major for matrices).
    pub fn nodes(&self, quantity: Output) -> &[Id] {
        &self.outputs[&quantity]
    }

    /// The graph's symbol names, in order (parameters, `q`, `qd`, `qdd`).
    pub fn symbol_names(&self) -> Vec<&str> {
        (0..self.graph.symbol_count())
            .map(|k| self.graph.symbol_name(k))
            .collect()
    }

    /// The operations of the program computing `quantities` together, every shared
    /// intermediate once (see [`OpCount`]): `count(&[Output::M, Output::C, Output::G])`
    /// is the figure to compare with another system's `M`, `C`, `G`.
    pub fn count(&self, quantities: &[Output]) -> OpCount {
        let nodes: Vec<Id> = quantities
            .iter()
            .flat_map(|q| self.nodes(*q).iter().copied())
            .collect();
        self.graph.count(&nodes)
    }

    /// Every output at `(params, q, q̇, q̈)`, in `f64`, with every input and output checked to
    /// be finite.
    pub fn evaluate(
        &self,
        params: &[f64],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<Evaluation<f64>, Error> {
        for (argument, values) in [("params", params), ("q", q), ("qd", qd), ("qdd", qdd)] {
            if let Some((index, value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::NonFinite {
                    argument,
                    index,
                    value: *value,
                });
            }
        }
        let e = self.evaluate_generic(params, q, qd, qdd)?;
        let checks: [(&'static str, bool); 12] = [
            ("M", e.m.iter().all(|v| v.is_finite())),
            ("C", e.c.iter().all(|v| v.is_finite())),
            ("G", e.g.iter().all(|v| v.is_finite())),
            ("D", e.d.iter().all(|v| v.is_finite())),
            ("tau", e.tau.iter().all(|v| v.is_finite())),
            ("christoffel", e.christoffel.iter().all(|v| v.is_finite())),
            ("T", e.kinetic.is_finite()),
            ("U", e.potential.is_finite()),
            ("tip_position", e.tip_position.iter().all(|v| v.is_finite())),
            ("tip_rotation", e.tip_rotation.iter().all(|v| v.is_finite())),
            ("J", e.jacobian.iter().all(|v| v.is_finite())),
            ("Jdot", e.jacobian_dot.iter().all(|v| v.is_finite())),
        ];
        if let Some((output, _)) = checks.iter().find(|(_, ok)| !ok) {
            return Err(Error::NonFiniteResult { output });
        }
        Ok(e)
    }

    /// The symbol values `(params, q, q̇, q̈)` in the graph's order, lengths checked.
    pub fn symbol_values<T: Copy>(
        &self,
        params: &[T],
        q: &[T],
        qd: &[T],
        qdd: &[T],
    ) -> Result<Vec<T>, Error> {
        let n = self.dof();
        for (argument, values, expected) in [
            ("params", params, self.parameters.len()),
            ("q", q, n),
            ("qd", qd, n),
            ("qdd", qdd, n),
        ] {
            if values.len() != expected {
                return Err(Error::Length {
                    argument,
                    expected,
                    got: values.len(),
                });
            }
        }
        Ok([params, q, qd, qdd].concat())
    }

    /// Every output in any real field (dual numbers give exact derivatives), lengths checked.
    pub fn evaluate_generic<T: RealField + Copy>(
        &self,
        params: &[T],
        q: &[T],
        qd: &[T],
        qdd: &[T],
    ) -> Result<Evaluation<T>, Error> {
        let values = self.symbol_values(params, q, qd, qdd)?;
        let n = self.dof();
        let mut all = Vec::new();
        let mut ranges = HashMap::new();
        for quantity in Output::ALL {
            let nodes = self.nodes(quantity);
            ranges.insert(quantity, all.len()..all.len() + nodes.len());
            all.extend_from_slice(nodes);
        }
        let v = self
            .graph
            .eval(&all, &values)
            .expect("the symbol count is checked above");
        let get = |q: Output| &v[ranges[&q].clone()];
        let matrix = |q: Output| {
            let (r, c) = q.shape(n);
            DMatrix::from_row_slice(r, c, get(q))
        };
        let vector = |q: Output| DVector::from_column_slice(get(q));
        Ok(Evaluation {
            m: matrix(Output::M),
            c: vector(Output::C),
            g: vector(Output::G),
            d: vector(Output::D),
            tau: vector(Output::Tau),
            christoffel: matrix(Output::Christoffel),
            kinetic: get(Output::T)[0],
            potential: get(Output::U)[0],
            tip_position: Vector3::from_column_slice(get(Output::TipPosition)),
            tip_rotation: Matrix3::from_row_slice(get(Output::TipRotation)),
            jacobian: matrix(Output::Jacobian),
            jacobian_dot: matrix(Output::JacobianDot),
        })
    }
}

type V3 = [Id; 3];
type M3 = [[Id; 3]; 3];

/// Small symbolic linear algebra on a graph.
struct La<'a> {
    g: &'a mut Graph,
}

impl La<'_> {
    fn num_v(&mut self, v: [f64; 3]) -> V3 {
        v.map(|x| self.g.num(x))
    }

    fn num_m(&mut self, m: &Matrix3<f64>) -> M3 {
        std::array::from_fn(|i| std::array::from_fn(|j| self.g.num(m[(i, j)])))
    }

    fn zero_v(&mut self) -> V3 {
        self.num_v([0.0; 3])
    }

    fn add(&mut self, a: V3, b: V3) -> V3 {
        std::array::from_fn(|i| self.g.add(a[i], b[i]))
    }

    fn sub(&mut self, a: V3, b: V3) -> V3 {
        std::array::from_fn(|i| self.g.sub(a[i], b[i]))
    }

    fn scale(&mut self, s: Id, a: V3) -> V3 {
        a.map(|x| self.g.mul(s, x))
    }

    fn dot(&mut self, a: V3, b: V3) -> Id {
        let t: Vec<Id> = (0..3).map(|i| self.g.mul(a[i], b[i])).collect();
        self.g.sum(&t)
    }

    fn cross(&mut self, a: V3, b: V3) -> V3 {
        std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let x = self.g.mul(a[j], b[k]);
            let y = self.g.mul(a[k], b[j]);
            self.g.sub(x, y)
        })
    }

    /// `R v`.
    fn mv(&mut self, r: &M3, v: V3) -> V3 {
        std::array::from_fn(|i| {
            let t: Vec<Id> = (0..3).map(|j| self.g.mul(r[i][j], v[j])).collect();
            self.g.sum(&t)
        })
    }

    /// `Rᵀ v`.
    fn mtv(&mut self, r: &M3, v: V3) -> V3 {
        std::array::from_fn(|i| {
            let t: Vec<Id> = (0..3).map(|j| self.g.mul(r[j][i], v[j])).collect();
            self.g.sum(&t)
        })
    }

    fn mm(&mut self, a: &M3, b: &M3) -> M3 {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let t: Vec<Id> = (0..3).map(|k| self.g.mul(a[i][k], b[k][j])).collect();
                self.g.sum(&t)
            })
        })
    }
}

/// One movable joint and its link, symbolic.
struct Body {
    prismatic: bool,
    /// The fixed origin rotation `R₀ᵢ` (numeric).
    r0: Matrix3<f64>,
    /// The origin translation `tᵢ` (numbers or length symbols).
    t: V3,
    /// The unit axis (numeric).
    axis: [f64; 3],
    mass: Id,
    /// First moment `h = m c`.
    h: V3,
    /// Inertia about the link origin `J = I + m(|c|² E − c cᵀ)`, symmetric.
    j: M3,
    /// The centre of mass `c` in the link frame.
    c: V3,
    damping: Id,
}

/// The frame of link `i` in its parent's frame.
#[derive(Clone, Copy)]
struct Local {
    r: M3,
    p: V3,
}

/// The six entries of a symmetric 3×3 matrix in [`SYM`]'s order.
type Sym6 = [Id; 6];

/// The (row, column) of each stored entry of a symmetric matrix: xx, yy, zz, xy, xz, yz.
const SYM: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// The position in [`SYM`] of entry `(a, b)` or `(b, a)`.
fn sym(a: usize, b: usize) -> usize {
    match (a.min(b), a.max(b)) {
        (0, 0) => 0,
        (1, 1) => 1,
        (2, 2) => 2,
        (0, 1) => 3,
        (0, 2) => 4,
        _ => 5,
    }
}

/// An articulated (or rigid) spatial inertia `[[A, B], [Bᵀ, C]]` in a link frame, angular part
/// first, about the frame's origin: `A`, `C` symmetric (stored in full), `B` general; a rigid
/// body has `A = J`, `B = [h×]`, `C = m E`.
#[derive(Clone, Copy)]
struct Artic {
    a: M3,
    b: M3,
    c: M3,
}

/// A composite rigid body in a link frame: mass, first moment `h = Σ m c` and rotational
/// inertia `J` about the frame's origin.
#[derive(Clone, Copy)]
struct Composite {
    m: Id,
    h: V3,
    j: Sym6,
}

struct Builder {
    g: Graph,
    bodies: Vec<Body>,
    /// `g·û` in the base frame, `None` without gravity.
    gravity: Option<V3>,
    tip: (Matrix3<f64>, V3),
    q: Vec<Id>,
    qd: Vec<Id>,
    qdd: Vec<Id>,
}

impl Builder {
    fn la(&mut self) -> La<'_> {
        La { g: &mut self.g }
    }

    /// Child frames in parent frames at `q` (or at `q = 0`).
    fn locals(&mut self, at_zero: bool) -> Vec<Local> {
        (0..self.bodies.len())
            .map(|i| {
                let (prismatic, r0, t, a) = {
                    let b = &self.bodies[i];
                    (b.prismatic, b.r0, b.t, b.axis)
                };
                let q = if at_zero { self.g.zero() } else { self.q[i] };
                if prismatic {
                    let ra: [f64; 3] = (r0 * Vector3::from(a)).into();
                    let ra = self.la().num_v(ra);
                    let d = self.la().scale(q, ra);
                    let p = self.la().add(t, d);
                    let r = self.la().num_m(&r0);
                    Local { r, p }
                } else {
                    let (c, s) = if at_zero {
                        (self.g.one(), self.g.zero())
                    } else {
                        (self.g.cos(q), self.g.sin(q))
                    };
                    // Rot(a, q) = a aᵀ + c (E − a aᵀ) + s [a]×, numeric coefficients.
                    let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
                    let rot: M3 = std::array::from_fn(|r| {
                        std::array::from_fn(|k| {
                            let aa = a[r] * a[k];
                            let e = if r == k { 1.0 } else { 0.0 };
                            let fixed = self.g.num(aa);
                            let cc = self.g.num(e - aa);
                            let sc = self.g.num(cross[r][k]);
                            let x = self.g.mul(cc, c);
                            let y = self.g.mul(sc, s);
                            let xy = self.g.add(x, y);
                            self.g.add(fixed, xy)
                        })
                    });
                    let r0 = self.la().num_m(&r0);
                    let r = self.la().mm(&r0, &rot);
                    Local { r, p: t }
                }
            })
            .collect()
    }

    /// Base-frame poses `(Rᵢ, oᵢ)` of every link.
    fn poses(&mut self, locals: &[Local]) -> Vec<(M3, V3)> {
        let mut r = self.la().num_m(&Matrix3::identity());
        let mut o = self.la().zero_v();
        let mut out = Vec::new();
        for l in locals {
            let d = self.la().mv(&r, l.p);
            o = self.la().add(o, d);
            r = self.la().mm(&r, &l.r);
            out.push((r, o));
        }
        out
    }

    /// The recursive Newton–Euler pass (see the crate documentation), without damping.
    fn rnea(&mut self, locals: &[Local], qd: &[Id], qdd: &[Id], gravity: bool) -> Vec<Id> {
        self.rnea_pass(locals, qd, qdd, gravity).0
    }

    /// [`Builder::rnea`] with what it computes on the way, per link in its own frame: the
    /// angular velocity and acceleration and the (classical) acceleration of the origin,
    /// `[ωᵢ, ω̇ᵢ, v̇ᵢ]`, and the force on the subchain `i…n` about the origin, `(nᵢ, fᵢ)`.
    #[allow(clippy::type_complexity)]
    fn rnea_pass(
        &mut self,
        locals: &[Local],
        qd: &[Id],
        qdd: &[Id],
        gravity: bool,
    ) -> (Vec<Id>, Vec<[V3; 3]>, Vec<(V3, V3)>) {
        let n = self.bodies.len();
        let mut states = Vec::with_capacity(n);
        let mut w = self.la().zero_v();
        let mut wd = self.la().zero_v();
        let mut vd = match (gravity, self.gravity) {
            (true, Some(g)) => g.map(|x| self.g.neg(x)),
            _ => self.la().zero_v(),
        };
        let mut forces = Vec::with_capacity(n);
        for i in 0..n {
            let l = locals[i];
            let (prismatic, a) = (self.bodies[i].prismatic, self.bodies[i].axis);
            let a = self.la().num_v(a);
            let wbar = self.la().mtv(&l.r, w);
            let wdp = self.la().mtv(&l.r, wd);
            // v̇ᵢ₋₁ + ω̇ᵢ₋₁ × p + ωᵢ₋₁ × (ωᵢ₋₁ × p), in the parent frame.
            let t1 = self.la().cross(wd, l.p);
            let t2 = self.la().cross(w, l.p);
            let t3 = self.la().cross(w, t2);
            let s = self.la().add(vd, t1);
            let s = self.la().add(s, t3);
            let mut vdi = self.la().mtv(&l.r, s);
            let aqd = self.la().scale(qd[i], a);
            let aqdd = self.la().scale(qdd[i], a);
            let wxa = self.la().cross(wbar, aqd);
            let (wi, wdi) = if prismatic {
                let two = self.g.num(2.0);
                let c = self.la().scale(two, wxa);
                let c = self.la().add(aqdd, c);
                vdi = self.la().add(vdi, c);
                (wbar, wdp)
            } else {
                let wi = self.la().add(wbar, aqd);
                let c = self.la().add(aqdd, wxa);
                (wi, self.la().add(wdp, c))
            };
            let (m, h, j) = (self.bodies[i].mass, self.bodies[i].h, self.bodies[i].j);
            // F = m v̇ + ω̇ × h + ω × (ω × h)
            let f1 = self.la().scale(m, vdi);
            let f2 = self.la().cross(wdi, h);
            let wh = self.la().cross(wi, h);
            let f3 = self.la().cross(wi, wh);
            let f = self.la().add(f1, f2);
            let f = self.la().add(f, f3);
            // N = J ω̇ + ω × J ω + h × v̇
            let n1 = self.la().mv(&j, wdi);
            let jw = self.la().mv(&j, wi);
            let n2 = self.la().cross(wi, jw);
            let n3 = self.la().cross(h, vdi);
            let nn = self.la().add(n1, n2);
            let nn = self.la().add(nn, n3);
            forces.push((f, nn));
            states.push([wi, wdi, vdi]);
            w = wi;
            wd = wdi;
            vd = vdi;
        }
        let mut tau = vec![self.g.zero(); n];
        let mut f = self.la().zero_v();
        let mut nm = self.la().zero_v();
        let zero = self.la().zero_v();
        let mut subchain = vec![(zero, zero); n];
        for i in (0..n).rev() {
            let (fi, ni) = forces[i];
            if i + 1 < n {
                let l = locals[i + 1];
                let rf = self.la().mv(&l.r, f);
                let rn = self.la().mv(&l.r, nm);
                let pf = self.la().cross(l.p, rf);
                f = self.la().add(fi, rf);
                let s = self.la().add(ni, rn);
                nm = self.la().add(s, pf);
            } else {
                f = fi;
                nm = ni;
            }
            subchain[i] = (nm, f);
            let a = self.bodies[i].axis;
            let a = self.la().num_v(a);
            tau[i] = if self.bodies[i].prismatic {
                self.la().dot(a, f)
            } else {
                self.la().dot(a, nm)
            };
        }
        (tau, states, subchain)
    }

    /// The composite bodies `Iᶜᵢ` of links `i…n` in link frames, from the tip:
    /// `Iᶜᵢ = Iᵢ + ⁱXᵢ₊₁ Iᶜᵢ₊₁` (see [`Builder::across_joint`]).
    fn composites(&mut self, locals: &[Local]) -> Vec<Composite> {
        let n = self.bodies.len();
        let mut composites: Vec<Composite> = Vec::with_capacity(n);
        for i in (0..n).rev() {
            let b = &self.bodies[i];
            let own = Composite {
                m: b.mass,
                h: b.h,
                j: SYM.map(|(a, c)| b.j[a][c]),
            };
            let c = match composites.last() {
                None => own,
                Some(child) => {
                    let child = *child;
                    let moved = self.across_joint(i + 1, &locals[i + 1], child);
                    Composite {
                        m: self.g.add(own.m, moved.m),
                        h: self.la().add(own.h, moved.h),
                        j: std::array::from_fn(|k| self.g.add(own.j[k], moved.j[k])),
                    }
                }
            };
            composites.push(c);
        }
        composites.reverse();
        composites
    }

    /// The mass matrix by the composite rigid body algorithm (see the crate documentation),
    /// row-major, its upper triangle mirrored.
    fn crba(&mut self, locals: &[Local]) -> Vec<Id> {
        let n = self.bodies.len();
        let composites = self.composites(locals);
        // Column j: the force Fⱼ = Iᶜⱼ Sⱼ, carried to the base.
        let mut m = vec![self.g.zero(); n * n];
        for j in 0..n {
            let Composite { m: mass, h, j: s } = composites[j];
            let a = self.bodies[j].axis;
            let a = self.la().num_v(a);
            let (mut f, mut nm) = if self.bodies[j].prismatic {
                (self.la().scale(mass, a), self.la().cross(h, a))
            } else {
                let jm: M3 = std::array::from_fn(|r| std::array::from_fn(|c| s[sym(r, c)]));
                (self.la().cross(a, h), self.la().mv(&jm, a))
            };
            for i in (0..=j).rev() {
                if i < j {
                    let l = locals[i + 1];
                    f = self.la().mv(&l.r, f);
                    let rn = self.la().mv(&l.r, nm);
                    let pf = self.la().cross(l.p, f);
                    nm = self.la().add(rn, pf);
                }
                let a = self.bodies[i].axis;
                let a = self.la().num_v(a);
                let x = if self.bodies[i].prismatic {
                    self.la().dot(a, f)
                } else {
                    self.la().dot(a, nm)
                };
                m[i * n + j] = x;
                m[j * n + i] = x;
            }
        }
        m
    }

    /// A composite body of link frame `k` (whose frame is `local` in its parent's) in the
    /// parent's frame: `m' = m`, `h' = R h + m p`, and with `hᵣ = R h`, `u = hᵣ + h'`,
    /// `J'ₐₐ = (R J Rᵀ)ₐₐ + Σ_{b≠a} p_b u_b`, `J'ₐᵦ = (R J Rᵀ)ₐᵦ − pₐ h'ᵦ − pᵦ hᵣₐ`.
    fn across_joint(&mut self, k: usize, local: &Local, c: Composite) -> Composite {
        let (prismatic, r0, axis) = {
            let b = &self.bodies[k];
            (b.prismatic, b.r0, b.axis)
        };
        // R J Rᵀ: about a coordinate axis the joint's rotation in its plane first, then the
        // fixed R₀ (free for a signed permutation); else the whole R.
        let coordinate = axis.iter().filter(|x| **x == 0.0).count() == 2;
        let jr = if prismatic || !coordinate {
            self.rotate_sym(&local.r, c.j)
        } else {
            let kk = axis.iter().position(|x| *x != 0.0).expect("a nonzero axis");
            let q = self.q[k];
            let (cq, sq) = (self.g.cos(q), self.g.sin(q));
            let sq = if axis[kk] < 0.0 { self.g.neg(sq) } else { sq };
            let j = self.rotate_sym_axis(kk, cq, sq, c.j);
            let r0 = self.la().num_m(&r0);
            self.rotate_sym(&r0, j)
        };
        let p = local.p;
        let hr = self.la().mv(&local.r, c.h);
        let mp = self.la().scale(c.m, p);
        let h = self.la().add(hr, mp);
        let u = self.la().add(hr, h);
        let pu: V3 = std::array::from_fn(|b| self.g.mul(p[b], u[b]));
        let j = std::array::from_fn(|k| {
            let (a, b) = SYM[k];
            if a == b {
                let (x, y) = ((a + 1) % 3, (a + 2) % 3);
                let s = self.g.add(pu[x], pu[y]);
                self.g.add(jr[k], s)
            } else {
                let x = self.g.mul(p[a], h[b]);
                let y = self.g.mul(p[b], hr[a]);
                let s = self.g.add(x, y);
                self.g.sub(jr[k], s)
            }
        });
        Composite { m: c.m, h, j }
    }

    /// `R J Rᵀ` of a symmetric `J` (its six entries, [`SYM`]'s order): `A = R J`, then
    /// `(A Rᵀ)ₐᵦ` for `a ≤ b`.
    fn rotate_sym(&mut self, r: &M3, j: Sym6) -> Sym6 {
        let jm: M3 = std::array::from_fn(|a| std::array::from_fn(|b| j[sym(a, b)]));
        let a = self.la().mm(r, &jm);
        SYM.map(|(x, y)| {
            let t: Vec<Id> = (0..3).map(|k| self.g.mul(a[x][k], r[y][k])).collect();
            self.g.sum(&t)
        })
    }

    /// `Rot(e_k, q) J Rot(e_k, q)ᵀ` from `c = cos q`, `s = sin q`, in the plane `(u, v)` of
    /// the axis (`u = k + 1`, `v = k + 2` cyclically): with `e = J_uu − J_vv` and
    /// `t = s² e + 2cs J_uv`, `J'_uu = J_uu − t`, `J'_vv = J_vv + t`,
    /// `J'_uv = cs e + (1 − 2s²) J_uv`, `J'_uk = c J_uk − s J_vk`, `J'_vk = s J_uk + c J_vk`,
    /// `J'_kk = J_kk`: 8 multiplications after the joint's shared `s²`, `cs`.
    fn rotate_sym_axis(&mut self, k: usize, c: Id, s: Id, j: Sym6) -> Sym6 {
        let (u, v) = ((k + 1) % 3, (k + 2) % 3);
        let g = &mut self.g;
        let ss = g.mul(s, s);
        let cs = g.mul(c, s);
        let two = g.num(2.0);
        let s2 = g.mul(two, cs);
        let two_ss = g.mul(two, ss);
        let one = g.one();
        let c2 = g.sub(one, two_ss);
        let (juu, jvv, juv) = (j[sym(u, u)], j[sym(v, v)], j[sym(u, v)]);
        let (juk, jvk) = (j[sym(u, k)], j[sym(v, k)]);
        let e = g.sub(juu, jvv);
        let x = g.mul(ss, e);
        let y = g.mul(s2, juv);
        let t = g.add(x, y);
        let mut out = j;
        out[sym(u, u)] = g.sub(juu, t);
        out[sym(v, v)] = g.add(jvv, t);
        let x = g.mul(cs, e);
        let y = g.mul(c2, juv);
        out[sym(u, v)] = g.add(x, y);
        let x = g.mul(c, juk);
        let y = g.mul(s, jvk);
        out[sym(u, k)] = g.sub(x, y);
        let x = g.mul(s, juk);
        let y = g.mul(c, jvk);
        out[sym(v, k)] = g.add(x, y);
        out
    }

    /// `q̈ = M⁻¹ (τ − b)` by `M = L D Lᵀ` on the graph (`m` row-major, its lower triangle
    /// read; `b` the bias forces): `wₖ = Lⱼₖ dₖ`, `dⱼ = Mⱼⱼ − Σₖ Lⱼₖ wₖ`,
    /// `Lᵢⱼ = (Mᵢⱼ − Σₖ Lᵢₖ wₖ) / dⱼ` (k < j < i), then `L y = τ − b`, `z = D⁻¹ y`, `Lᵀ q̈ = z`.
    /// The constructors drop the structural zeros of `M` and of their fill-in. Returns q̈ and
    /// the pivots `dⱼ`.
    fn ldlt_forward(&mut self, m: &[Id], bias: &[Id], tau: &[Id]) -> (Vec<Id>, Vec<Id>) {
        let n = bias.len();
        let g = &mut self.g;
        let zero = g.zero();
        let mut l = vec![zero; n * n];
        let mut d = vec![zero; n];
        let mut r = vec![zero; n];
        for j in 0..n {
            let w: Vec<Id> = (0..j).map(|k| g.mul(l[j * n + k], d[k])).collect();
            let t: Vec<Id> = (0..j).map(|k| g.mul(l[j * n + k], w[k])).collect();
            let s = g.sum(&t);
            d[j] = g.sub(m[j * n + j], s);
            r[j] = g.recip(d[j]);
            for i in j + 1..n {
                let t: Vec<Id> = (0..j).map(|k| g.mul(l[i * n + k], w[k])).collect();
                let s = g.sum(&t);
                let e = g.sub(m[i * n + j], s);
                l[i * n + j] = g.mul(e, r[j]);
            }
        }
        let mut y = vec![zero; n];
        for i in 0..n {
            let t: Vec<Id> = (0..i).map(|k| g.mul(l[i * n + k], y[k])).collect();
            let s = g.sum(&t);
            let rhs = g.sub(tau[i], bias[i]);
            y[i] = g.sub(rhs, s);
        }
        let mut x = vec![zero; n];
        for i in (0..n).rev() {
            let z = g.mul(y[i], r[i]);
            let t: Vec<Id> = (i + 1..n).map(|k| g.mul(l[k * n + i], x[k])).collect();
            let s = g.sum(&t);
            x[i] = g.sub(z, s);
        }
        (x, d)
    }

    /// The motion transform of link `i`'s frame: `(Rᵀ ω, Rᵀ (u + ω × p))` of a spatial motion
    /// `(ω, u)` of the parent (angular part first, linear part at the origin).
    fn motion_to_child(&mut self, l: &Local, (w, u): (V3, V3)) -> (V3, V3) {
        let wc = self.la().mtv(&l.r, w);
        let wp = self.la().cross(w, l.p);
        let s = self.la().add(u, wp);
        (wc, self.la().mtv(&l.r, s))
    }

    /// `m × x` of spatial motions: `(ω × xω, ω × xᵤ + u × xω)`.
    fn cross_motion(&mut self, (w, u): (V3, V3), (xw, xu): (V3, V3)) -> (V3, V3) {
        let a = self.la().cross(w, xw);
        let b = self.la().cross(w, xu);
        let c = self.la().cross(u, xw);
        (a, self.la().add(b, c))
    }

    /// `m ×* f` of a motion and a force: `(ω × n + u × f, ω × f)`.
    fn cross_force(&mut self, (w, u): (V3, V3), (fnn, ff): (V3, V3)) -> (V3, V3) {
        let a = self.la().cross(w, fnn);
        let b = self.la().cross(u, ff);
        let c = self.la().cross(w, ff);
        (self.la().add(a, b), c)
    }

    /// `I v = (A ω + B u, Bᵀ ω + C u)` of an articulated inertia `[[A, B], [Bᵀ, C]]`.
    fn inertia_times(&mut self, i: &Artic, (w, u): (V3, V3)) -> (V3, V3) {
        let aw = self.la().mv(&i.a, w);
        let bu = self.la().mv(&i.b, u);
        let btw = self.la().mtv(&i.b, w);
        let cu = self.la().mv(&i.c, u);
        (self.la().add(aw, bu), self.la().add(btw, cu))
    }

    /// A force of link frame `i` in its parent's frame: `(R n + p × R f, R f)`.
    fn force_to_parent(&mut self, l: &Local, (fnn, ff): (V3, V3)) -> (V3, V3) {
        let rf = self.la().mv(&l.r, ff);
        let rn = self.la().mv(&l.r, fnn);
        let pf = self.la().cross(l.p, rf);
        (self.la().add(rn, pf), rf)
    }

    /// An articulated inertia of link frame `i` (`l` its frame in the parent's) in the parent's
    /// frame, `Xᵀ I X`: with `Aᵣ = R A Rᵀ`, `Bᵣ = R B Rᵀ`, `Cᵣ = R C Rᵀ`, `P = [p×]` and
    /// `K = P Bᵣᵀ`, `C' = Cᵣ`, `B' = Bᵣ + P Cᵣ`, `A' = Aᵣ + K + Kᵀ − P Cᵣ P`.
    fn inertia_to_parent(&mut self, l: &Local, i: &Artic) -> Artic {
        let to6 = |m: &M3| SYM.map(|(a, b)| m[a][b]);
        let from6 =
            |s: Sym6| -> M3 { std::array::from_fn(|a| std::array::from_fn(|b| s[sym(a, b)])) };
        let ar = from6(self.rotate_sym(&l.r, to6(&i.a)));
        let cr = from6(self.rotate_sym(&l.r, to6(&i.c)));
        let rb = self.la().mm(&l.r, &i.b);
        let rt: M3 = std::array::from_fn(|a| std::array::from_fn(|b| l.r[b][a]));
        let br = self.la().mm(&rb, &rt);
        let p = l.p;
        let pm: M3 = {
            let g = &mut self.g;
            let z = g.zero();
            let n: V3 = p.map(|x| g.neg(x));
            [[z, n[2], p[1]], [p[2], z, n[0]], [n[1], p[0], z]]
        };
        let pc = self.la().mm(&pm, &cr);
        let b2: M3 =
            std::array::from_fn(|a| std::array::from_fn(|b| self.g.add(br[a][b], pc[a][b])));
        let brt: M3 = std::array::from_fn(|a| std::array::from_fn(|b| br[b][a]));
        let k = self.la().mm(&pm, &brt);
        let pcp: Sym6 = SYM.map(|(a, b)| {
            let t: Vec<Id> = (0..3).map(|c| self.g.mul(pc[a][c], pm[c][b])).collect();
            self.g.sum(&t)
        });
        let a2: Sym6 = std::array::from_fn(|e| {
            let (a, b) = SYM[e];
            let kk = self.g.add(k[a][b], k[b][a]);
            let s = self.g.add(ar[a][b], kk);
            self.g.sub(s, pcp[e])
        });
        Artic {
            a: from6(a2),
            b: b2,
            c: cr,
        }
    }

    /// Forward dynamics by the articulated body algorithm in link frames (spatial vectors with
    /// the angular part first, about each frame's origin): from the base `vᵢ = Xᵢ vᵢ₋₁ + Sᵢ q̇ᵢ`,
    /// `cᵢ = vᵢ × Sᵢ q̇ᵢ`, `pᵢ = vᵢ ×* Iᵢ vᵢ`; from the tip `Uᵢ = Iᴬᵢ Sᵢ`, `Dᵢ = Sᵢᵀ Uᵢ`,
    /// `uᵢ = τᵢ − bᵢ q̇ᵢ − Sᵢᵀ pᴬᵢ`, `Iᵃ = Iᴬᵢ − Uᵢ Uᵢᵀ / Dᵢ`, `pᵃ = pᴬᵢ + Iᵃ cᵢ + Uᵢ uᵢ / Dᵢ`
    /// carried into the parent (`Xᵀ Iᵃ X`, `X* pᵃ`); from the base `a' = Xᵢ aᵢ₋₁ + cᵢ`
    /// (`a₀ = (0, −g)`), `q̈ᵢ = (uᵢ − Uᵢᵀ a') / Dᵢ`, `aᵢ = a' + Sᵢ q̈ᵢ`. Returns q̈ and the
    /// pivots `Dᵢ`.
    fn aba_forward(&mut self, locals: &[Local], tau: &[Id]) -> (Vec<Id>, Vec<Id>) {
        let n = self.bodies.len();
        let zero = self.g.zero();
        let z3 = [zero; 3];
        let mut subspace = Vec::with_capacity(n);
        let mut c = Vec::with_capacity(n);
        let mut pa = Vec::with_capacity(n);
        let mut ia = Vec::with_capacity(n);
        let mut v = (z3, z3);
        for (i, local) in locals.iter().enumerate() {
            let a = self.bodies[i].axis;
            let a = self.la().num_v(a);
            let s = if self.bodies[i].prismatic {
                (z3, a)
            } else {
                (a, z3)
            };
            let qd = self.qd[i];
            let vj = (self.la().scale(qd, s.0), self.la().scale(qd, s.1));
            let vx = self.motion_to_child(local, v);
            v = (self.la().add(vx.0, vj.0), self.la().add(vx.1, vj.1));
            c.push(self.cross_motion(v, vj));
            let b = &self.bodies[i];
            let (m, h, j) = (b.mass, b.h, b.j);
            let hm: M3 = {
                let g = &mut self.g;
                let nh: V3 = h.map(|x| g.neg(x));
                [
                    [zero, nh[2], h[1]],
                    [h[2], zero, nh[0]],
                    [nh[1], h[0], zero],
                ]
            };
            let rigid = Artic {
                a: j,
                b: hm,
                c: [[m, zero, zero], [zero, m, zero], [zero, zero, m]],
            };
            let iv = self.inertia_times(&rigid, v);
            pa.push(self.cross_force(v, iv));
            ia.push(rigid);
            subspace.push(s);
        }
        let mut u_vec = vec![(z3, z3); n];
        let mut d = vec![zero; n];
        let mut r = vec![zero; n];
        let mut u = vec![zero; n];
        for i in (0..n).rev() {
            let s = subspace[i];
            let ui = self.inertia_times(&ia[i], s);
            let d1 = self.la().dot(s.0, ui.0);
            let d2 = self.la().dot(s.1, ui.1);
            d[i] = self.g.add(d1, d2);
            r[i] = self.g.recip(d[i]);
            let sp1 = self.la().dot(s.0, pa[i].0);
            let sp2 = self.la().dot(s.1, pa[i].1);
            let sp = self.g.add(sp1, sp2);
            let (damping, qd) = (self.bodies[i].damping, self.qd[i]);
            let bq = self.g.mul(damping, qd);
            let t = self.g.sub(tau[i], bq);
            u[i] = self.g.sub(t, sp);
            u_vec[i] = ui;
            if i == 0 {
                continue;
            }
            let ud = (self.la().scale(r[i], ui.0), self.la().scale(r[i], ui.1));
            let outer = |g: &mut Graph, x: V3, y: V3| -> M3 {
                std::array::from_fn(|a| std::array::from_fn(|b| g.mul(x[a], y[b])))
            };
            let (oa, ob, oc) = (
                outer(&mut self.g, ui.0, ud.0),
                outer(&mut self.g, ui.0, ud.1),
                outer(&mut self.g, ui.1, ud.1),
            );
            let cur = &ia[i];
            let sub_sym = |g: &mut Graph, x: &M3, o: &M3| -> M3 {
                let s6: Sym6 = SYM.map(|(a, b)| g.sub(x[a][b], o[a][b]));
                std::array::from_fn(|a| std::array::from_fn(|b| s6[sym(a, b)]))
            };
            let art = Artic {
                a: sub_sym(&mut self.g, &cur.a, &oa),
                b: std::array::from_fn(|a| {
                    std::array::from_fn(|b| self.g.sub(cur.b[a][b], ob[a][b]))
                }),
                c: sub_sym(&mut self.g, &cur.c, &oc),
            };
            let ic = self.inertia_times(&art, c[i]);
            let uu = (self.la().scale(u[i], ud.0), self.la().scale(u[i], ud.1));
            let pnew = (
                {
                    let x = self.la().add(pa[i].0, ic.0);
                    self.la().add(x, uu.0)
                },
                {
                    let x = self.la().add(pa[i].1, ic.1);
                    self.la().add(x, uu.1)
                },
            );
            let moved = self.inertia_to_parent(&locals[i], &art);
            let pf = self.force_to_parent(&locals[i], pnew);
            let parent = &ia[i - 1];
            let sum = |g: &mut Graph, x: &M3, y: &M3| -> M3 {
                std::array::from_fn(|a| std::array::from_fn(|b| g.add(x[a][b], y[a][b])))
            };
            let next = Artic {
                a: sum(&mut self.g, &parent.a, &moved.a),
                b: sum(&mut self.g, &parent.b, &moved.b),
                c: sum(&mut self.g, &parent.c, &moved.c),
            };
            ia[i - 1] = next;
            pa[i - 1] = (
                self.la().add(pa[i - 1].0, pf.0),
                self.la().add(pa[i - 1].1, pf.1),
            );
        }
        let mut acc = match self.gravity {
            Some(g) => (z3, g.map(|x| self.g.neg(x))),
            None => (z3, z3),
        };
        let mut qdd = vec![zero; n];
        for i in 0..n {
            let ax = self.motion_to_child(&locals[i], acc);
            let ap = (self.la().add(ax.0, c[i].0), self.la().add(ax.1, c[i].1));
            let d1 = self.la().dot(u_vec[i].0, ap.0);
            let d2 = self.la().dot(u_vec[i].1, ap.1);
            let ua = self.g.add(d1, d2);
            let e = self.g.sub(u[i], ua);
            qdd[i] = self.g.mul(e, r[i]);
            let s = subspace[i];
            let sq = (self.la().scale(qdd[i], s.0), self.la().scale(qdd[i], s.1));
            acc = (self.la().add(ap.0, sq.0), self.la().add(ap.1, sq.1));
        }
        (qdd, d)
    }

    /// `∂τ/∂q` and `∂τ/∂q̇` (row-major, `∂τ/∂q̇` with the damping on its diagonal) by the
    /// analytical derivatives of the recursive Newton–Euler algorithm (Carpentier and Mansard
    /// 2018), in link frames with spatial vectors (angular part first, about each frame's
    /// origin). Turning joint `j` moves the subchain `j…n` rigidly, so every quantity of it
    /// varies as its cross product with `Sⱼ`, except through the parent's velocity `v̄ⱼ` and
    /// acceleration `āⱼ`, which stay: with `uⱼ = Sⱼ × v̄ⱼ`, `Xⱼ = Sⱼ × āⱼ − uⱼ × v̄ⱼ`, the
    /// composite inertia `Iᶜᵢ`, its rate of change `Bᶜᵢ = vᵢ ×* Iᶜᵢ − Iᶜᵢ vᵢ× + İᶜᵢ` (`İᶜᵢ`
    /// the time derivative of its entries in frame `i`), the subchain's momentum `hᶜᵢ` and
    /// force `fᶜᵢ` (the RNEA's):
    ///
    /// ```text
    /// ∂τᵢ/∂qⱼ = −Sᵢ·(Iᶜᵢ Xⱼ + Bᶜᵢ uⱼ + uⱼ ×* hᶜᵢ) = −(αᵢ·Xⱼ + γᵢ·uⱼ)           (j ≤ i)
    /// ∂τᵢ/∂q̇ⱼ = Sᵢ·(Bᶜᵢ Sⱼ − 2 Iᶜᵢ uⱼ + Sⱼ ×* hᶜᵢ) = γᵢ·Sⱼ − 2 αᵢ·uⱼ            (j ≤ i)
    /// ∂τᵢ/∂qⱼ = Sᵢ·Dⱼ,  Dⱼ = Sⱼ ×* fᶜⱼ − Iᶜⱼ Xⱼ − Bᶜⱼ uⱼ − uⱼ ×* hᶜⱼ              (j > i)
    /// ∂τᵢ/∂q̇ⱼ = Sᵢ·Eⱼ,  Eⱼ = γⱼ + 2 Sⱼ ×* hᶜⱼ − 2 Iᶜⱼ uⱼ                        (j > i)
    /// ```
    ///
    /// with the forces `αᵢ = Iᶜᵢ Sᵢ` and `γᵢ = −Iᶜᵢ (vᵢ × Sᵢ) + vᵢ ×* αᵢ + İᶜᵢ Sᵢ − Sᵢ ×* hᶜᵢ`
    /// (`Sᵢ·(Bᶜᵢ m + m ×* hᶜᵢ) = γᵢ·m`). `αⱼ`, `γⱼ`, `Dⱼ`, `Eⱼ` are carried from frame `j`
    /// towards the base and paired there with each ancestor's `Sᵢ`, `uᵢ`, `Xᵢ`: `O(n²)`
    /// force transforms and products of six-vectors, against forward mode's whole
    /// Newton–Euler pass per coordinate.
    fn rnea_derivatives(&mut self, locals: &[Local]) -> (Vec<Id>, Vec<Id>) {
        let n = self.bodies.len();
        let (qd, qdd) = (self.qd.clone(), self.qdd.clone());
        let (_, states, subchain) = self.rnea_pass(locals, &qd, &qdd, true);
        let composites = self.composites(locals);
        let zero = self.g.zero();
        let z3 = [zero; 3];
        // İᶜᵢ from the tip: the child's rate and the change `s ×* Iᶜ − Iᶜ s×` of its
        // composite under the joint's motion `s = Sᵢ₊₁ q̇ᵢ₊₁`, carried across the joint.
        let mut rates = vec![zero; 9 * n];
        for i in (0..n.saturating_sub(1)).rev() {
            let a = self.bodies[i + 1].axis;
            let a = self.la().num_v(a);
            let aq = self.la().scale(qd[i + 1], a);
            let s = if self.bodies[i + 1].prismatic {
                (z3, aq)
            } else {
                (aq, z3)
            };
            let change = self.inertia_rate(s, &composites[i + 1]);
            let r = &rates[9 * (i + 1)..9 * (i + 2)];
            let child = Composite {
                m: zero,
                h: std::array::from_fn(|k| self.g.add(r[k], change.h[k])),
                j: std::array::from_fn(|k| self.g.add(r[3 + k], change.j[k])),
            };
            let moved = self.across_joint(i + 1, &locals[i + 1], child);
            rates[9 * i..9 * i + 3].copy_from_slice(&moved.h);
            rates[9 * i + 3..9 * i + 9].copy_from_slice(&moved.j);
        }
        let from6 =
            |s: &[Id]| -> M3 { std::array::from_fn(|a| std::array::from_fn(|b| s[sym(a, b)])) };
        let cross_matrix = |g: &mut Graph, h: V3| -> M3 {
            let nh: V3 = h.map(|x| g.neg(x));
            [
                [zero, nh[2], h[1]],
                [h[2], zero, nh[0]],
                [nh[1], h[0], zero],
            ]
        };
        let mut rigid = Vec::with_capacity(n);
        let mut rate = Vec::with_capacity(n);
        for (i, c) in composites.iter().enumerate() {
            let b = cross_matrix(&mut self.g, c.h);
            rigid.push(Artic {
                a: from6(&c.j),
                b,
                c: [[c.m, zero, zero], [zero, c.m, zero], [zero, zero, c.m]],
            });
            let r = &rates[9 * i..9 * i + 9];
            let b = cross_matrix(&mut self.g, [r[0], r[1], r[2]]);
            rate.push(Artic {
                a: from6(&r[3..]),
                b,
                c: [[zero; 3]; 3],
            });
        }
        // Spatial velocities vᵢ = (ωᵢ, velocity of the origin), accelerations
        // aᵢ = (ω̇ᵢ, v̇ᵢ − ωᵢ × vᵢ), the parent's in frame i (v̄ᵢ = vᵢ − Sᵢ q̇ᵢ,
        // āᵢ = aᵢ − Sᵢ q̈ᵢ − vᵢ × Sᵢ q̇ᵢ), the subspaces and each link's momentum.
        let mut subspace = Vec::with_capacity(n);
        let mut v = Vec::with_capacity(n);
        let mut u = Vec::with_capacity(n);
        let mut x = Vec::with_capacity(n);
        let mut momentum = Vec::with_capacity(n);
        let mut abars = Vec::with_capacity(n);
        let mut origin = z3;
        for i in 0..n {
            let l = locals[i];
            let a = self.bodies[i].axis;
            let a = self.la().num_v(a);
            let s = if self.bodies[i].prismatic {
                (z3, a)
            } else {
                (a, z3)
            };
            let [w, wd, vd] = states[i];
            let w_parent = if i == 0 { z3 } else { states[i - 1][0] };
            let wp = self.la().cross(w_parent, l.p);
            let o = self.la().add(origin, wp);
            let mut o = self.la().mtv(&l.r, o);
            let sq = (self.la().scale(qd[i], s.0), self.la().scale(qd[i], s.1));
            let vbar_w = self.la().mtv(&l.r, w_parent);
            let vbar = (vbar_w, o);
            o = self.la().add(o, sq.1);
            origin = o;
            let vi = (w, o);
            let wo = self.la().cross(w, o);
            let acc_lin: V3 = std::array::from_fn(|k| self.g.sub(vd[k], wo[k]));
            let ai = (wd, acc_lin);
            let c = self.cross_motion(vi, sq);
            let sqdd = (self.la().scale(qdd[i], s.0), self.la().scale(qdd[i], s.1));
            let abar: (V3, V3) = {
                let g = &mut self.g;
                let part = |g: &mut Graph, t: V3, x: V3, y: V3| -> V3 {
                    std::array::from_fn(|k| {
                        let d = g.sub(t[k], x[k]);
                        g.sub(d, y[k])
                    })
                };
                (part(g, ai.0, sqdd.0, c.0), part(g, ai.1, sqdd.1, c.1))
            };
            let ui = self.cross_motion(s, vbar);
            let sa = self.cross_motion(s, abar);
            let uv = self.cross_motion(ui, vbar);
            let xi = (self.la().sub(sa.0, uv.0), self.la().sub(sa.1, uv.1));
            let body = {
                let b = &self.bodies[i];
                let hm = cross_matrix(&mut self.g, b.h);
                Artic {
                    a: b.j,
                    b: hm,
                    c: [
                        [b.mass, zero, zero],
                        [zero, b.mass, zero],
                        [zero, zero, b.mass],
                    ],
                }
            };
            momentum.push(self.inertia_times(&body, vi));
            subspace.push(s);
            v.push(vi);
            u.push(ui);
            x.push(xi);
            abars.push(abar);
        }
        // The subchains' momenta hᶜᵢ, from the tip.
        let mut hc = momentum.clone();
        for i in (0..n.saturating_sub(1)).rev() {
            let moved = self.force_to_parent(&locals[i + 1], hc[i + 1]);
            hc[i] = (
                self.la().add(hc[i].0, moved.0),
                self.la().add(hc[i].1, moved.1),
            );
        }
        let two = self.g.num(2.0);
        let mut dq = vec![zero; n * n];
        let mut dqd = vec![zero; n * n];
        for j in 0..n {
            let (s, vj, uj) = (subspace[j], v[j], u[j]);
            let (ic, id) = (rigid[j], rate[j]);
            let alpha = self.inertia_times(&ic, s);
            // γ = −Iᶜ (v × S) + v ×* α + İᶜ S − S ×* hᶜ with v × S = v̄ × S = −u.
            let iu = self.inertia_times(&ic, uj);
            let va = self.cross_force(vj, alpha);
            let is = self.inertia_times(&id, s);
            let sh = self.cross_force(s, hc[j]);
            let rest = self.add6(va, is);
            let gamma = {
                let t0 = self.add6(iu, rest);
                self.sub6(t0, sh)
            };
            // D = S ×* fᶜ − Iᶜ X − Bᶜ u − u ×* hᶜ, where
            // Iᶜ X + Bᶜ u = Iᶜ (X − v × u) + v ×* (Iᶜ u) + İᶜ u and X − v × u = S × (ā − q̇ u).
            let sf = self.cross_force(s, subchain[j]);
            let viu = self.cross_force(vj, iu);
            let xvu = {
                let qu = (self.la().scale(qd[j], uj.0), self.la().scale(qd[j], uj.1));
                let d = self.sub6(abars[j], qu);
                self.cross_motion(s, d)
            };
            let ixvu = self.inertia_times(&ic, xvu);
            let idu = self.inertia_times(&id, uj);
            let uh = self.cross_force(uj, hc[j]);
            let dj = {
                let t0 = self.sub6(sf, ixvu);
                let t1 = self.sub6(t0, viu);
                let t2 = self.sub6(t1, idu);
                self.sub6(t2, uh)
            };
            // E = γ + 2 (S ×* hᶜ − Iᶜ u) = v ×* α + İᶜ S + S ×* hᶜ − Iᶜ u
            let ej = {
                let t0 = self.add6(rest, sh);
                self.sub6(t0, iu)
            };
            let mut carried = [alpha, gamma, dj, ej];
            for i in (0..=j).rev() {
                let [alpha, gamma, dj, ej] = carried;
                let (si, ui, xi) = (subspace[i], u[i], x[i]);
                let ax = self.dot6(xi, alpha);
                let gu = self.dot6(ui, gamma);
                let s = self.g.add(ax, gu);
                dq[j * n + i] = self.g.neg(s);
                let gs = self.dot6(si, gamma);
                let au = self.dot6(ui, alpha);
                let au2 = self.g.mul(two, au);
                dqd[j * n + i] = self.g.sub(gs, au2);
                if i < j {
                    dq[i * n + j] = self.dot6(si, dj);
                    dqd[i * n + j] = self.dot6(si, ej);
                }
                if i > 0 {
                    carried = carried.map(|f| self.force_to_parent(&locals[i], f));
                }
            }
        }
        for i in 0..n {
            let damping = self.bodies[i].damping;
            dqd[i * n + i] = self.g.add(dqd[i * n + i], damping);
        }
        (dq, dqd)
    }

    /// The change of a rigid inertia `(m, h, J)` moved with the spatial velocity `(σ, t)`,
    /// `s ×* I − I s×` (an inertia of no mass): `ḣ = σ × h + m t`,
    /// `J̇ = [σ×] J − J [σ×] + 2 (h·t) E − t hᵀ − h tᵀ`.
    fn inertia_rate(&mut self, (sigma, t): (V3, V3), c: &Composite) -> Composite {
        let zero = self.g.zero();
        let sh = self.la().cross(sigma, c.h);
        let mt = self.la().scale(c.m, t);
        let h = self.la().add(sh, mt);
        let jm: M3 = std::array::from_fn(|a| std::array::from_fn(|b| c.j[sym(a, b)]));
        let cm: M3 = {
            let g = &mut self.g;
            let n: V3 = sigma.map(|x| g.neg(x));
            [
                [zero, n[2], sigma[1]],
                [sigma[2], zero, n[0]],
                [n[1], sigma[0], zero],
            ]
        };
        let a = self.la().mm(&cm, &jm);
        let ht = self.la().dot(c.h, t);
        let two = self.g.num(2.0);
        let ht2 = self.g.mul(two, ht);
        let j = SYM.map(|(x, y)| {
            let g = &mut self.g;
            let r = g.add(a[x][y], a[y][x]);
            let th = g.mul(t[x], c.h[y]);
            let ht = g.mul(c.h[x], t[y]);
            let s = g.add(th, ht);
            let r = g.sub(r, s);
            if x == y { g.add(r, ht2) } else { r }
        });
        Composite { m: zero, h, j }
    }

    /// `m·f` of a motion and a force.
    fn dot6(&mut self, (w, u): (V3, V3), (fnn, ff): (V3, V3)) -> Id {
        let a = self.la().dot(w, fnn);
        let b = self.la().dot(u, ff);
        self.g.add(a, b)
    }

    fn add6(&mut self, a: (V3, V3), b: (V3, V3)) -> (V3, V3) {
        (self.la().add(a.0, b.0), self.la().add(a.1, b.1))
    }

    fn sub6(&mut self, a: (V3, V3), b: (V3, V3)) -> (V3, V3) {
        (self.la().sub(a.0, b.0), self.la().sub(a.1, b.1))
    }

    /// `T = Σ ½ mᵢ vᵢ·vᵢ + vᵢ·(ωᵢ × hᵢ) + ½ ωᵢ·Jᵢ ωᵢ`, link velocities in link frames.
    fn kinetic(&mut self, locals: &[Local]) -> Id {
        let mut w = self.la().zero_v();
        let mut v = self.la().zero_v();
        let half = self.g.num(0.5);
        let mut terms = Vec::new();
        for (i, l) in locals.iter().enumerate() {
            let a = self.bodies[i].axis;
            let a = self.la().num_v(a);
            let qdi = self.qd[i];
            let aqd = self.la().scale(qdi, a);
            let wp = self.la().cross(w, l.p);
            let s = self.la().add(v, wp);
            v = self.la().mtv(&l.r, s);
            w = self.la().mtv(&l.r, w);
            if self.bodies[i].prismatic {
                v = self.la().add(v, aqd);
            } else {
                w = self.la().add(w, aqd);
            }
            let (m, h, j) = (self.bodies[i].mass, self.bodies[i].h, self.bodies[i].j);
            let vv = self.la().dot(v, v);
            let mvv = self.g.mul(m, vv);
            let jw = self.la().mv(&j, w);
            let wjw = self.la().dot(w, jw);
            let quad = self.g.add(mvv, wjw);
            terms.push(self.g.mul(half, quad));
            let wh = self.la().cross(w, h);
            terms.push(self.la().dot(v, wh));
        }
        self.g.sum(&terms)
    }

    /// `−Σ g·(mᵢ oᵢ + Rᵢ hᵢ)`, the absolute potential energy.
    fn potential(&mut self, poses: &[(M3, V3)]) -> Id {
        let Some(gv) = self.gravity else {
            return self.g.zero();
        };
        let mut terms = Vec::new();
        for (i, (r, o)) in poses.iter().enumerate() {
            let (m, h) = (self.bodies[i].mass, self.bodies[i].h);
            let mo = self.la().scale(m, *o);
            let rh = self.la().mv(r, h);
            let p = self.la().add(mo, rh);
            let d = self.la().dot(gv, p);
            terms.push(self.g.neg(d));
        }
        self.g.sum(&terms)
    }
}

/// Where a parameter symbol would go: a symbol (default value = the model value) unless the
/// value is a structural zero or the option makes it a number.
/// Its name is the kind's letter (`g`, `m`, `c`, `I`, `b`, `p`), the 1-based joint number or
/// `t` for the tip, and the component.
fn parameter(
    g: &mut Graph,
    params: &mut Vec<Parameter>,
    (kind, joint, component): (ParameterKind, Option<usize>, &'static str),
    value: f64,
    symbolic: bool,
) -> Id {
    if !symbolic || value == 0.0 {
        return g.num(value);
    }
    let letter = match kind {
        ParameterKind::Gravity => "g",
        ParameterKind::Mass => "m",
        ParameterKind::Com => "c",
        ParameterKind::Inertia => "I",
        ParameterKind::Damping => "b",
        ParameterKind::Length => "p",
    };
    let number = match (kind, joint) {
        (ParameterKind::Gravity, _) => String::new(),
        (_, Some(j)) => (j + 1).to_string(),
        (_, None) => "t".into(),
    };
    let name = format!("{letter}{number}{component}");
    params.push(Parameter {
        name: name.clone(),
        kind,
        joint,
        component,
        value,
    });
    g.symbol(&name)
}

/// What [`derivative_routes`] builds on: the symbols, `τ`, the bias forces, `M`, its
/// partials `∂M/∂qₖ` (`dm[k]`, row-major), the Christoffel matrix and the damping coefficients.
struct DerivativeInputs<'a> {
    q: &'a [Id],
    qd: &'a [Id],
    qdd: &'a [Id],
    tau: &'a [Id],
    bias: &'a [Id],
    m: &'a [Id],
    dm: &'a [Vec<Id>],
    christoffel: &'a [Id],
    damping: &'a [Id],
    /// `∂τ/∂q` and `∂τ/∂q̇` by [`Builder::rnea_derivatives`].
    analytic: (&'a [Id], &'a [Id]),
}

/// `∂τ/∂q` and `∂τ/∂q̇` (row-major), each by the route whose program, together with `τ` and
/// `M` (what `ArmDerivatives` computes with them), has fewer operations on this graph:
///
/// * `∂τ/∂q`: forward-mode derivatives of the RNEA pass `τ` (seed `qₖ ↦ 1`, column `k`), or
///   `∂τ/∂qₖ = (∂M/∂qₖ) q̈ + ∂b/∂qₖ`, the mass matrix's partials (shared with the Christoffel
///   matrix) and forward mode on the cheaper bias pass `b = τ(q, q̇, 0)`;
/// * `∂τ/∂q̇`: forward mode (seed `q̇ₖ ↦ 1`), or `2 Cₘ(q, q̇) + diag(b)`: with
///   `cⱼ = Σᵢₖ Γᵢₖⱼ q̇ᵢ q̇ₖ` and `Γ` symmetric in `i, k`, `∂cⱼ/∂q̇ₗ = 2 Σᵢ Γᵢₗⱼ q̇ᵢ = 2 Cₘⱼₗ`;
/// * either: the analytical derivatives of the RNEA ([`Builder::rnea_derivatives`]).
///
/// All routes of each are the same functions (the tests compare them with dual numbers);
/// the choice is deterministic, the first route on a tie.
fn derivative_routes(g: &mut Graph, x: DerivativeInputs<'_>) -> (Vec<Id>, Vec<Id>) {
    let n = x.q.len();
    let mut forward_q = vec![g.zero(); n * n];
    let mut forward_qd = vec![g.zero(); n * n];
    let mut split_q = vec![g.zero(); n * n];
    for k in 0..n {
        for (j, d) in g.partials(x.tau, x.q[k]).into_iter().enumerate() {
            forward_q[j * n + k] = d;
        }
        for (j, d) in g.partials(x.tau, x.qd[k]).into_iter().enumerate() {
            forward_qd[j * n + k] = d;
        }
        let db = g.partials(x.bias, x.q[k]);
        for j in 0..n {
            let terms: Vec<Id> = (0..n)
                .map(|i| g.mul(x.dm[k][j * n + i], x.qdd[i]))
                .collect();
            let dmq = g.sum(&terms);
            split_q[j * n + k] = g.add(dmq, db[j]);
        }
    }
    let two = g.num(2.0);
    let christoffel_qd: Vec<Id> = (0..n * n)
        .map(|e| {
            let c2 = g.mul(two, x.christoffel[e]);
            if e / n == e % n {
                g.add(c2, x.damping[e / n])
            } else {
                c2
            }
        })
        .collect();
    let base: Vec<Id> = [x.tau, x.m].concat();
    let cost =
        |g: &Graph, dq: &[Id], dqd: &[Id]| g.count(&[base.as_slice(), dq, dqd].concat()).total();
    let dq_routes = [forward_q.as_slice(), &split_q, x.analytic.0];
    let dqd_routes = [forward_qd.as_slice(), &christoffel_qd, x.analytic.1];
    let mut best = (dq_routes[0], dqd_routes[0]);
    let mut least = cost(g, best.0, best.1);
    for dq in dq_routes {
        for dqd in dqd_routes {
            let c = cost(g, dq, dqd);
            if c < least {
                (best, least) = ((dq, dqd), c);
            }
        }
    }
    (best.0.to_vec(), best.1.to_vec())
}

/// Derives the structured equations of motion of `model` (fixed joints merged first).
pub fn derive(model: &SpatialModel, options: &Options) -> Result<SpatialDynamics, Error> {
    model.validate().map_err(Error::InvalidModel)?;
    let merged = model.merge_fixed();
    let inertial = !options.numeric;
    let lengths = options.symbolic_lengths && !options.numeric;
    let mut g = Graph::new();
    let mut params = Vec::new();
    let magnitude = Vector3::from(merged.gravity).norm();
    let gsym = (magnitude > 0.0).then(|| {
        parameter(
            &mut g,
            &mut params,
            (ParameterKind::Gravity, None, ""),
            magnitude,
            inertial,
        )
    });
    let mut bodies = Vec::new();
    for (i, joint) in merged.joints.iter().enumerate() {
        let l = &joint.link;
        let mut p = |g: &mut Graph, kind, component, value| {
            parameter(g, &mut params, (kind, Some(i), component), value, inertial)
        };
        let mass = p(&mut g, ParameterKind::Mass, "", l.mass);
        let c: Vec<Id> = ["x", "y", "z"]
            .iter()
            .zip(l.com)
            .map(|(x, v)| p(&mut g, ParameterKind::Com, *x, v))
            .collect();
        let inertia: Vec<Id> = ["xx", "yy", "zz", "xy", "xz", "yz"]
            .iter()
            .zip(l.inertia.values())
            .map(|(x, v)| p(&mut g, ParameterKind::Inertia, *x, v))
            .collect();
        let damping = p(&mut g, ParameterKind::Damping, "", joint.damping);
        let t: Vec<Id> = ["x", "y", "z"]
            .iter()
            .zip(joint.origin.xyz)
            .map(|(x, v)| {
                parameter(
                    &mut g,
                    &mut params,
                    (ParameterKind::Length, Some(i), *x),
                    v,
                    lengths,
                )
            })
            .collect();
        // h = m c; J = I + m(|c|² E − c cᵀ): Jₓₓ = Iₓₓ + m(c_y² + c_z²), Jₓᵧ = Iₓᵧ − m cₓ c_y, …
        let h = [0, 1, 2].map(|a| g.mul(mass, c[a]));
        let j: M3 = std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                if a == b {
                    let (u, v) = ((a + 1) % 3, (a + 2) % 3);
                    let hu = g.mul(h[u], c[u]);
                    let hv = g.mul(h[v], c[v]);
                    let s = g.add(hu, hv);
                    g.add(inertia[sym(a, a)], s)
                } else {
                    let (a, b) = (a.min(b), a.max(b));
                    let hc = g.mul(h[a], c[b]);
                    g.sub(inertia[sym(a, b)], hc)
                }
            })
        });
        bodies.push(Body {
            prismatic: joint.kind == JointType::Prismatic,
            r0: joint.origin.rotation(),
            t: [t[0], t[1], t[2]],
            axis: joint.axis,
            mass,
            h,
            j,
            c: [c[0], c[1], c[2]],
            damping,
        });
    }
    let tip_t: Vec<Id> = ["x", "y", "z"]
        .iter()
        .zip(merged.tip.xyz)
        .map(|(x, v)| {
            parameter(
                &mut g,
                &mut params,
                (ParameterKind::Length, None, *x),
                v,
                lengths,
            )
        })
        .collect();
    let gravity = gsym.map(|gs| {
        let u = Vector3::from(merged.gravity) / magnitude;
        [0, 1, 2].map(|a| {
            if options.numeric {
                g.num(merged.gravity[a])
            } else {
                let ua = g.num(u[a]);
                g.mul(ua, gs)
            }
        })
    });
    let n = bodies.len();
    let q: Vec<Id> = (1..=n).map(|k| g.symbol(&format!("q{k}"))).collect();
    let qd: Vec<Id> = (1..=n).map(|k| g.symbol(&format!("qd{k}"))).collect();
    let qdd: Vec<Id> = (1..=n).map(|k| g.symbol(&format!("qdd{k}"))).collect();
    let mut b = Builder {
        g,
        bodies,
        gravity,
        tip: (merged.tip.rotation(), [tip_t[0], tip_t[1], tip_t[2]]),
        q,
        qd,
        qdd,
    };
    let locals = b.locals(false);
    let zeros = vec![b.g.zero(); n];
    let mut outputs = HashMap::new();

    let m = b.crba(&locals);
    let (qd, qdd) = (b.qd.clone(), b.qdd.clone());
    let c = b.rnea(&locals, &qd, &zeros, false);
    let gvec = b.rnea(&locals, &zeros, &zeros, true);
    let d: Vec<Id> = (0..n)
        .map(|i| {
            let damping = b.bodies[i].damping;
            b.g.mul(damping, qd[i])
        })
        .collect();
    let tau: Vec<Id> = b
        .rnea(&locals, &qd, &qdd, true)
        .into_iter()
        .zip(&d)
        .map(|(t, d)| b.g.add(t, *d))
        .collect();

    // Christoffel symbols from ∂M/∂qₖ.
    let dm: Vec<Vec<Id>> = (0..n)
        .map(|k| {
            let qk = b.q[k];
            b.g.partials(&m, qk)
        })
        .collect();
    let half = b.g.num(0.5);
    let mut christoffel = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let mut terms = Vec::new();
            for k in 0..n {
                let s = b.g.add(dm[k][i * n + j], dm[j][i * n + k]);
                let gamma = b.g.sub(s, dm[i][j * n + k]);
                terms.push(b.g.mul(gamma, qd[k]));
            }
            let sum = b.g.sum(&terms);
            christoffel.push(b.g.mul(half, sum));
        }
    }

    let kinetic = b.kinetic(&locals);
    let poses = b.poses(&locals);
    let u_now = b.potential(&poses);
    let zero_locals = b.locals(true);
    let zero_poses = b.poses(&zero_locals);
    let u_zero = b.potential(&zero_poses);
    let potential = b.g.sub(u_now, u_zero);

    // Tip pose and the geometric Jacobian.
    let (rn, on) = *poses.last().expect("at least one movable joint");
    let (tip_r, tip_t) = b.tip;
    let tip_r = b.la().num_m(&tip_r);
    let rt = b.la().mm(&rn, &tip_r);
    let to_tip = b.la().mv(&rn, tip_t);
    let pt = b.la().add(on, to_tip);
    let mut jac = vec![b.g.zero(); 6 * n];
    for (k, (r, o)) in poses.iter().enumerate() {
        let a = b.bodies[k].axis;
        let a = b.la().num_v(a);
        let z = b.la().mv(r, a);
        let (lin, ang) = if b.bodies[k].prismatic {
            (z, b.la().zero_v())
        } else {
            let no = o.map(|x| b.g.neg(x));
            let arm = b.la().add(pt, no);
            (b.la().cross(z, arm), z)
        };
        for row in 0..3 {
            jac[row * n + k] = lin[row];
            jac[(row + 3) * n + k] = ang[row];
        }
    }
    let seeds: HashMap<Id, Id> = b.q.iter().copied().zip(qd.iter().copied()).collect();
    let jac_dot = b.g.derivatives(&jac, &seeds);

    // What only generated code uses, built last so that the printed outputs' nodes keep
    // their numbers: the bias forces, the COM positions `oᵢ + Rᵢ cᵢ` and the joint positions
    // `oᵢ + Rᵢ tᵢ₊₁` (joint frame i + 1 at any qᵢ₊₁), then the tip.
    let bias: Vec<Id> = b
        .rnea(&locals, &qd, &zeros, true)
        .into_iter()
        .zip(&d)
        .map(|(t, d)| b.g.add(t, *d))
        .collect();
    let mut coms = Vec::with_capacity(3 * n);
    let mut joint_positions = Vec::with_capacity(3 * n);
    for (i, (r, o)) in poses.iter().enumerate() {
        let c = b.bodies[i].c;
        let rc = b.la().mv(r, c);
        coms.extend(b.la().add(*o, rc));
        let next = match b.bodies.get(i + 1) {
            Some(next) => {
                let t = next.t;
                let rt = b.la().mv(r, t);
                b.la().add(*o, rt)
            }
            None => pt,
        };
        joint_positions.extend(next);
    }

    // ∂τ/∂q and ∂τ/∂q̇, stored row-major, each by the cheapest of three routes on this graph
    // (see `derivative_routes`).
    let analytic = b.rnea_derivatives(&locals);
    let (dtau_dq, dtau_dqd) = derivative_routes(
        &mut b.g,
        DerivativeInputs {
            q: &b.q.clone(),
            qd: &qd,
            qdd: &qdd,
            tau: &tau,
            bias: &bias,
            m: &m,
            dm: &dm,
            christoffel: &christoffel,
            damping: &b.bodies.iter().map(|x| x.damping).collect::<Vec<_>>(),
            analytic: (&analytic.0, &analytic.1),
        },
    );

    // Forward dynamics, τ in the q̈ symbols' places: both routes, the cheaper one kept.
    let qdd_slots = b.qdd.clone();
    let ldlt = b.ldlt_forward(&m, &bias, &qdd_slots);
    let aba = b.aba_forward(&locals, &qdd_slots);
    let cost = |g: &Graph, (x, d): &(Vec<Id>, Vec<Id>)| g.count(&[x.as_slice(), d].concat());
    let forward_counts = [
        (ForwardRoute::CompositeLdlt, cost(&b.g, &ldlt)),
        (ForwardRoute::ArticulatedBody, cost(&b.g, &aba)),
    ];
    let (forward, (qdd_out, pivots)) = if forward_counts[1].1.total() < forward_counts[0].1.total()
    {
        (ForwardRoute::ArticulatedBody, aba.clone())
    } else {
        (ForwardRoute::CompositeLdlt, ldlt.clone())
    };
    let forward_programs = [ldlt, aba];

    if b.g.has_non_finite() {
        return Err(Error::Overflow);
    }
    outputs.insert(Output::ForwardDynamics, qdd_out);
    outputs.insert(Output::ForwardPivots, pivots);
    outputs.insert(Output::TauDq, dtau_dq);
    outputs.insert(Output::TauDqd, dtau_dqd);
    outputs.insert(Output::Bias, bias);
    outputs.insert(Output::ComPositions, coms);
    outputs.insert(Output::JointPositions, joint_positions);
    outputs.insert(Output::M, m);
    outputs.insert(Output::C, c);
    outputs.insert(Output::G, gvec);
    outputs.insert(Output::D, d);
    outputs.insert(Output::Tau, tau);
    outputs.insert(Output::Christoffel, christoffel);
    outputs.insert(Output::T, vec![kinetic]);
    outputs.insert(Output::U, vec![potential]);
    outputs.insert(Output::TipPosition, pt.to_vec());
    outputs.insert(Output::TipRotation, rt.iter().flatten().copied().collect());
    outputs.insert(Output::Jacobian, jac);
    outputs.insert(Output::JacobianDot, jac_dot);
    Ok(SpatialDynamics {
        name: merged.name.clone(),
        graph: b.g,
        parameters: params,
        joints: merged
            .joints
            .iter()
            .map(|j| (j.name.clone(), j.kind))
            .collect(),
        outputs,
        forward,
        forward_counts,
        forward_programs,
        analytic,
    })
}
