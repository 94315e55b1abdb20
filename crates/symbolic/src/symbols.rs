//! The symbols of a derivation: parameters, joint velocities and joint accelerations.
//!
//! Joint angles `q₁ … qₙ` appear only inside trigonometric factors (see [`crate::trig`]); every
//! other symbol is a polynomial variable with an index [`Var`]. The order is fixed: `g`, then
//! for each link `m, l, r, I, b`, then `q̇₁ … q̇ₙ`, then `q̈₁ … q̈ₙ`.

use armdyn_model::Model;
use serde::Serialize;

use crate::print::{Syntax, subscript};
use crate::trig::Var;

/// The physical quantity a parameter stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParameterKind {
    /// Link mass `mᵢ` (kg).
    Mass,
    /// Link length `lᵢ` (m).
    Length,
    /// Distance `rᵢ` of the link's centre of mass from its proximal joint (m).
    Com,
    /// Moment of inertia `Iᵢ` about the link's centre of mass (kg·m²).
    Inertia,
    /// Viscous damping `bᵢ` at the link's joint (N·m·s/rad).
    Damping,
    /// Gravitational acceleration `g` along −y (m/s²).
    Gravity,
}

impl ParameterKind {
    /// The letter used for the quantity in printed equations.
    pub fn letter(self) -> &'static str {
        match self {
            ParameterKind::Mass => "m",
            ParameterKind::Length => "l",
            ParameterKind::Com => "r",
            ParameterKind::Inertia => "I",
            ParameterKind::Damping => "b",
            ParameterKind::Gravity => "g",
        }
    }
}

/// What a polynomial variable stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A model parameter; `link` is 0-based, `None` for gravity.
    Param {
        /// The quantity.
        quantity: ParameterKind,
        /// 0-based link index, `None` for gravity.
        link: Option<usize>,
    },
    /// The joint velocity `q̇ⱼ` (0-based `j`).
    Velocity(usize),
    /// The joint acceleration `q̈ⱼ` (0-based `j`).
    Acceleration(usize),
}

/// The symbol table of a derivation for an `n`-link model.
#[derive(Clone, Debug)]
pub struct Symbols {
    n: usize,
    kinds: Vec<Kind>,
    values: Vec<f64>,
}

const PER_LINK: [ParameterKind; 5] = [
    ParameterKind::Mass,
    ParameterKind::Length,
    ParameterKind::Com,
    ParameterKind::Inertia,
    ParameterKind::Damping,
];

impl Symbols {
    /// The symbols of `model`, with the model's parameter values kept alongside.
    pub fn new(model: &Model) -> Symbols {
        let n = model.links.len();
        let mut kinds = vec![Kind::Param {
            quantity: ParameterKind::Gravity,
            link: None,
        }];
        let mut values = vec![model.gravity];
        for (i, link) in model.links.iter().enumerate() {
            for quantity in PER_LINK {
                kinds.push(Kind::Param {
                    quantity,
                    link: Some(i),
                });
                values.push(match quantity {
                    ParameterKind::Mass => link.mass,
                    ParameterKind::Length => link.length,
                    ParameterKind::Com => link.com,
                    ParameterKind::Inertia => link.inertia,
                    ParameterKind::Damping => link.damping,
                    ParameterKind::Gravity => model.gravity,
                });
            }
        }
        kinds.extend((0..n).map(Kind::Velocity));
        kinds.extend((0..n).map(Kind::Acceleration));
        values.extend(std::iter::repeat_n(0.0, 2 * n));
        Symbols { n, kinds, values }
    }

    /// Number of links (degrees of freedom).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of polynomial variables.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Whether there are no variables (never: gravity is always present).
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The kind of variable `v`.
    pub fn kind(&self, v: Var) -> Kind {
        self.kinds[v as usize]
    }

    /// All variables in order.
    pub fn vars(&self) -> impl Iterator<Item = (Var, Kind)> + '_ {
        self.kinds.iter().enumerate().map(|(i, k)| (i as Var, *k))
    }

    /// The gravity variable `g`.
    pub fn gravity(&self) -> Var {
        0
    }

    /// The parameter `quantity` of 0-based link `i`.
    pub fn param(&self, quantity: ParameterKind, i: usize) -> Var {
        let offset = PER_LINK.iter().position(|q| *q == quantity).unwrap_or(0);
        (1 + 5 * i + offset) as Var
    }

    /// The joint velocity `q̇ⱼ` (0-based).
    pub fn velocity(&self, j: usize) -> Var {
        (1 + 5 * self.n + j) as Var
    }

    /// The joint acceleration `q̈ⱼ` (0-based).
    pub fn acceleration(&self, j: usize) -> Var {
        (1 + 6 * self.n + j) as Var
    }

    /// Whether `v` is a joint velocity.
    pub fn is_velocity(&self, v: Var) -> bool {
        matches!(self.kind(v), Kind::Velocity(_))
    }

    /// Whether `v` is a joint acceleration.
    pub fn is_acceleration(&self, v: Var) -> bool {
        matches!(self.kind(v), Kind::Acceleration(_))
    }

    /// Whether `v` is a parameter of the given quantity.
    pub fn is_quantity(&self, v: Var, quantity: ParameterKind) -> bool {
        matches!(self.kind(v), Kind::Param { quantity: q, .. } if q == quantity)
    }

    /// Whether `v` is a model parameter.
    pub fn is_param(&self, v: Var) -> bool {
        matches!(self.kind(v), Kind::Param { .. })
    }

    /// The plain ASCII name of `v`: `g`, `m1`, `l1`, `r1`, `I1`, `b1`, `qd1`, `qdd1`.
    pub fn name(&self, v: Var) -> String {
        match self.kind(v) {
            Kind::Param { quantity, link } => match link {
                Some(i) => format!("{}{}", quantity.letter(), i + 1),
                None => quantity.letter().to_string(),
            },
            Kind::Velocity(j) => format!("qd{}", j + 1),
            Kind::Acceleration(j) => format!("qdd{}", j + 1),
        }
    }

    /// The name of parameter `v` as a field of the generated `…Params` struct (and in its
    /// `NAMES`): [`name`](Self::name) in lower case, `g`, `m1`, `l1`, `r1`, `i1`, `b1`.
    pub fn field_name(&self, v: Var) -> String {
        self.name(v).to_lowercase()
    }

    /// The model's parameters as `(field name, value)` pairs in the table's order: `g`, then
    /// per link `m l r i b`: the generated `…Params`' `NAMES` with the model's values.
    pub fn named_values(&self) -> Vec<(String, f64)> {
        self.vars()
            .filter(|(_, kind)| matches!(kind, Kind::Param { .. }))
            .map(|(v, _)| (self.field_name(v), self.values[v as usize]))
            .collect()
    }

    /// The ASCII name of the joint angle `qⱼ` (0-based): `q1`, `q2`, ….
    pub fn angle_name(j: usize) -> String {
        format!("q{}", j + 1)
    }

    /// The model's value of every variable (velocities and accelerations are 0).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// A full variable vector: the model's parameters with the given velocities and
    /// accelerations.
    pub fn state_values(&self, qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let mut v = self.values.clone();
        let base = 1 + 5 * self.n;
        v[base..base + self.n].copy_from_slice(&qd[..self.n]);
        v[base + self.n..base + 2 * self.n].copy_from_slice(&qdd[..self.n]);
        v
    }
}

/// How a joint coordinate enters the canonical form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coordinate {
    /// An angle: it appears only inside `cos` and `sin` (the `k`-th entry of an [`Angle`](crate::Angle)).
    Angle,
    /// A displacement: the polynomial variable `v`.
    Var(Var),
}

/// The role of a polynomial variable in a derivation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A model parameter.
    Param,
    /// A joint coordinate kept as a polynomial variable (a prismatic displacement), 0-based.
    Coordinate(usize),
    /// The joint velocity `q̇ⱼ`, 0-based.
    Velocity(usize),
    /// The joint acceleration `q̈ⱼ`, 0-based.
    Acceleration(usize),
}

/// What the printers and the Euler–Lagrange step need of a symbol table: the planar
/// [`Symbols`] and the spatial [`SpatialSymbols`](crate::spatial::SpatialSymbols).
pub trait SymbolTable {
    /// Number of joint coordinates.
    fn n(&self) -> usize;
    /// Number of polynomial variables.
    fn var_count(&self) -> usize;
    /// What variable `v` is.
    fn role(&self, v: Var) -> Role;
    /// The plain ASCII name of `v` (SymPy, JSON, Symbolica).
    fn name(&self, v: Var) -> String;
    /// The printed name of `v` in `syntax`.
    fn display_name(&self, v: Var, syntax: Syntax) -> String;
    /// The printed name of the coordinate `qⱼ` (0-based) inside `cos`/`sin`.
    fn coordinate_name(&self, j: usize, syntax: Syntax) -> String;
    /// How coordinate `j` (0-based) enters the canonical form.
    fn coordinate(&self, j: usize) -> Coordinate;
    /// Whether `v` is a link mass (the printers group mass-matrix entries by it).
    fn is_mass(&self, v: Var) -> bool;
    /// Sort key of a parameter among the factors of a printed product.
    fn sort_key(&self, v: Var) -> (String, usize);
    /// The joint velocity `q̇ⱼ` (0-based).
    fn velocity(&self, j: usize) -> Var;
    /// The joint acceleration `q̈ⱼ` (0-based).
    fn acceleration(&self, j: usize) -> Var;
    /// The model's value of every variable (0 for coordinates, velocities, accelerations).
    fn values(&self) -> &[f64];

    /// Whether `v` is a model parameter.
    fn is_param(&self, v: Var) -> bool {
        self.role(v) == Role::Param
    }
    /// Whether `v` is a joint velocity or acceleration.
    fn is_rate(&self, v: Var) -> bool {
        matches!(self.role(v), Role::Velocity(_) | Role::Acceleration(_))
    }
    /// Whether `v` is a joint velocity.
    fn is_velocity_var(&self, v: Var) -> bool {
        matches!(self.role(v), Role::Velocity(_))
    }
    /// Whether `v` is a joint acceleration.
    fn is_acceleration_var(&self, v: Var) -> bool {
        matches!(self.role(v), Role::Acceleration(_))
    }
}

impl SymbolTable for Symbols {
    fn n(&self) -> usize {
        self.n
    }

    fn var_count(&self) -> usize {
        self.kinds.len()
    }

    fn role(&self, v: Var) -> Role {
        match self.kind(v) {
            Kind::Param { .. } => Role::Param,
            Kind::Velocity(j) => Role::Velocity(j),
            Kind::Acceleration(j) => Role::Acceleration(j),
        }
    }

    fn name(&self, v: Var) -> String {
        Symbols::name(self, v)
    }

    fn display_name(&self, v: Var, syntax: Syntax) -> String {
        match syntax {
            Syntax::Sympy => Symbols::name(self, v),
            Syntax::Unicode => match self.kind(v) {
                Kind::Param { quantity, link } => match link {
                    Some(i) => format!("{}{}", quantity.letter(), subscript(i + 1)),
                    None => quantity.letter().to_string(),
                },
                Kind::Velocity(j) => format!("θ\u{307}{}", subscript(j + 1)),
                Kind::Acceleration(j) => format!("θ\u{308}{}", subscript(j + 1)),
            },
            Syntax::Latex => match self.kind(v) {
                Kind::Param { quantity, link } => {
                    let letter = match quantity {
                        ParameterKind::Inertia => "\\mathcal{I}",
                        q => q.letter(),
                    };
                    match link {
                        Some(i) => format!("{letter}_{{{}}}", i + 1),
                        None => letter.to_string(),
                    }
                }
                Kind::Velocity(j) => format!("\\dot{{\\theta}}_{{{}}}", j + 1),
                Kind::Acceleration(j) => format!("\\ddot{{\\theta}}_{{{}}}", j + 1),
            },
        }
    }

    fn coordinate_name(&self, j: usize, syntax: Syntax) -> String {
        match syntax {
            Syntax::Sympy => Symbols::angle_name(j),
            Syntax::Unicode => format!("θ{}", subscript(j + 1)),
            Syntax::Latex => format!("\\theta_{{{}}}", j + 1),
        }
    }

    fn coordinate(&self, _j: usize) -> Coordinate {
        Coordinate::Angle
    }

    fn is_mass(&self, v: Var) -> bool {
        self.is_quantity(v, ParameterKind::Mass)
    }

    fn sort_key(&self, v: Var) -> (String, usize) {
        match self.kind(v) {
            Kind::Param { quantity, link } => {
                (quantity.letter().to_lowercase(), link.map_or(0, |l| l + 1))
            }
            Kind::Velocity(j) | Kind::Acceleration(j) => (String::new(), j),
        }
    }

    fn velocity(&self, j: usize) -> Var {
        Symbols::velocity(self, j)
    }

    fn acceleration(&self, j: usize) -> Var {
        Symbols::acceleration(self, j)
    }

    fn values(&self) -> &[f64] {
        Symbols::values(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_values_are_gravity_then_five_per_link_in_field_names() {
        let model = Model::from_toml_str(
            "gravity = 3.5\n\
             [[links]]\nmass = 2.0\nlength = 1.5\ncom = 0.5\ninertia = 0.1\ndamping = 0.2\n\
             [[links]]\nmass = 1.0\nlength = 0.8\ncom = 0.4\ninertia = 0.05\n",
            "two.toml",
        )
        .unwrap();
        let named = Symbols::new(&model).named_values();
        let want = [
            ("g", 3.5),
            ("m1", 2.0),
            ("l1", 1.5),
            ("r1", 0.5),
            ("i1", 0.1),
            ("b1", 0.2),
            ("m2", 1.0),
            ("l2", 0.8),
            ("r2", 0.4),
            ("i2", 0.05),
            ("b2", 0.0),
        ];
        let got: Vec<(&str, f64)> = named.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        assert_eq!(got, want);
    }
}
