//! From a model to its equations of motion `Q = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`.

use armdyn_model::{DampingConvention, Model};
use num_traits::One;

use crate::bridge::{self, LagrangeInput};
use crate::engine::{self, EngineError};
use crate::kinematics::{Kinematics, Point};
use crate::limits::{self, DeriveOptions, Estimate, Reporter};
use crate::symbols::{ParameterKind, Symbols};
use crate::trig::{Angle, Monomial, Rational, Trig, TrigPoly};

/// A derivation failure.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum DeriveError {
    /// Symbolica could not be used.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The model has no links.
    #[error("model `{0}` has no links")]
    NoLinks(String),
    /// The model has more links than the bound allows; nothing was derived.
    #[error(
        "model `{model}` has {links} links, more than the bound of {max}: its derivation would take \
         about {} and {} (estimated){hint}",
        limits::show_seconds(estimate.seconds),
        limits::show_bytes(estimate.bytes)
    )]
    TooManyLinks {
        /// The model's name.
        model: String,
        /// Its number of links.
        links: usize,
        /// The bound.
        max: usize,
        /// The estimated cost.
        estimate: Estimate,
        /// How to raise the bound, starting with `; ` (empty when the caller says it).
        hint: String,
    },
    /// The bound's environment variable is not a number of links.
    #[error("{0}")]
    BadBound(String),
    /// A spatial chain has more movable joints than the bound allows; nothing was derived.
    #[error(
        "model `{model}` has {joints} joints, more than the bound of {max} of the canonical form; \
         raise the bound (SpatialOptions::max_joints) or use the structured form"
    )]
    TooManyJoints {
        /// The model's name.
        model: String,
        /// Its number of movable joints.
        joints: usize,
        /// The bound.
        max: usize,
    },
    /// The expanded equations outgrew the canonical form: a coefficient left the exact
    /// 128-bit rationals, or an expression grew beyond the term bound.
    #[error("model `{model}` is too large for the canonical form ({why}); use the structured form")]
    TooLarge {
        /// The model's name.
        model: String,
        /// What outgrew the form.
        why: String,
    },
    /// The spatial model breaks the rules of a valid model.
    #[error("model `{model}` is not a valid spatial chain: {problems}")]
    InvalidModel {
        /// The model's name.
        model: String,
        /// Every problem found, separated by `; `.
        problems: String,
    },
    /// Symbolica returned an expression outside the canonical trigonometric form (a bug).
    #[error("internal error in the derivation of `{model}`: {message}")]
    Internal {
        /// The model's name.
        model: String,
        /// What went wrong.
        message: String,
    },
}

/// The equations of motion of an arm, with every parameter kept symbolic.
///
/// `Q = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`, where `D = ∂R/∂q̇` is the damping torque of the
/// Rayleigh dissipation `R = ½ Σ bⱼ ωⱼ²`, with `ωⱼ` the relative rate of joint `j` or the
/// absolute rate of link `j` as the model's [`DampingConvention`] says.
#[derive(Clone, Debug)]
pub struct Dynamics {
    /// The model this was derived from; its values are the default parameter values.
    pub model: Model,
    /// The symbol table.
    pub symbols: Symbols,
    /// Generalized forces `Qⱼ = d/dt ∂L/∂q̇ⱼ − ∂L/∂qⱼ + ∂R/∂q̇ⱼ`.
    pub forces: Vec<TrigPoly>,
    /// Mass matrix `Mⱼₖ = ∂Qⱼ/∂q̈ₖ`, symmetric and positive definite.
    pub mass_matrix: Vec<Vec<TrigPoly>>,
    /// Coriolis and centrifugal vector `Cⱼ`, quadratic in `q̇`.
    pub coriolis: Vec<TrigPoly>,
    /// Christoffel-form matrix with `Cⱼₖ = Σᵢ cᵢⱼₖ q̇ᵢ`, `cᵢⱼₖ = ½(∂Mⱼₖ/∂qᵢ + ∂Mⱼᵢ/∂qₖ − ∂Mᵢₖ/∂qⱼ)`,
    /// so that `C q̇ = c` and `Ṁ − 2C` is skew-symmetric.
    pub coriolis_matrix: Vec<Vec<TrigPoly>>,
    /// Gravity vector `Gⱼ = ∂U/∂qⱼ`.
    pub gravity: Vec<TrigPoly>,
    /// Damping torque `Dⱼ = ∂R/∂q̇ⱼ`.
    pub damping: Vec<TrigPoly>,
    /// Kinetic energy `T`.
    pub kinetic: TrigPoly,
    /// Potential energy `U` (zero when hanging straight down).
    pub potential: TrigPoly,
    /// Rayleigh dissipation function `R`.
    pub dissipation: TrigPoly,
    /// Joint positions: the base, each following joint, and last the hand.
    pub joints: Vec<Point>,
    /// Centre-of-mass position of each link.
    pub coms: Vec<Point>,
    /// Hand position `H(q)` (the end of the last link).
    pub hand: Point,
    /// Hand Jacobian `J = ∂H/∂q` as rows `[∂Hx/∂q, ∂Hy/∂q]`, so that `Ḣ = J q̇`.
    pub jacobian: [Vec<TrigPoly>; 2],
    /// Its time derivative `J̇ = Σᵢ ∂J/∂qᵢ q̇ᵢ`, so that `Ḧ = J̇ q̇ + J q̈`.
    pub jacobian_dot: [Vec<TrigPoly>; 2],
}

/// Derives the equations of motion of `model` (Euler–Lagrange, with Symbolica).
///
/// Models with more than [`limits::DEFAULT_MAX_LINKS`] links are refused before any work (see
/// [`limits::estimate`]), unless the environment variable `ARMDYN_MAX_LINKS` raises the bound
/// (a number, or `none`); this is the bound of the `arm_dynamics!` macro and build scripts.
/// [`derive_with`] takes the bound and a progress callback as options instead.
///
/// Safe to call from any thread: Symbolica work is serialized through one worker thread and a
/// cross-process lock (see [`crate::engine`]).
pub fn derive(model: &Model) -> Result<Dynamics, DeriveError> {
    let max_links = limits::max_links_from_env().map_err(DeriveError::BadBound)?;
    let options = DeriveOptions {
        max_links,
        progress: None,
    };
    derive_with(model, &options).map_err(|e| match e {
        DeriveError::TooManyLinks {
            model,
            links,
            max,
            estimate,
            ..
        } => DeriveError::TooManyLinks {
            hint: format!(
                "; set {}={links} (or `none`) in the environment to derive it anyway",
                limits::MAX_LINKS_ENV
            ),
            model,
            links,
            max,
            estimate,
        },
        e => e,
    })
}

/// [`derive()`] with explicit options: the bound on the number of links (checked before any
/// work) and a progress callback, called after each of the `2n + 3` steps (the energies, each
/// generalized force, each row of the Christoffel matrix).
pub fn derive_with(model: &Model, options: &DeriveOptions) -> Result<Dynamics, DeriveError> {
    let n = model.links.len();
    if n == 0 {
        return Err(DeriveError::NoLinks(model.name.clone()));
    }
    if let Some(max) = options.max_links
        && n > max
    {
        return Err(DeriveError::TooManyLinks {
            model: model.name.clone(),
            links: n,
            max,
            estimate: limits::estimate(n),
            hint: String::new(),
        });
    }
    let reporter = Reporter::new(options.progress.clone(), 2 * n + 3);
    let engine_reporter = reporter.clone();
    let symbols = Symbols::new(model);
    let kin = Kinematics::new(&symbols, model.angles);
    // The damped rate ωⱼ of each joint as an angle over q: the link's absolute angle φⱼ, or
    // the joint's relative angle φⱼ − φⱼ₋₁.
    let joint_rates: Vec<Angle> = (0..n)
        .map(|j| {
            let phi = &kin.link_angles[j];
            match (model.damping, j) {
                (DampingConvention::Absolute, _) | (DampingConvention::Relative, 0) => phi.clone(),
                (DampingConvention::Relative, _) => Angle(
                    phi.0
                        .iter()
                        .zip(&kin.link_angles[j - 1].0)
                        .map(|(a, b)| a - b)
                        .collect(),
                ),
            }
        })
        .collect();
    let input = LagrangeInput {
        symbols: symbols.clone(),
        com_x: kin.coms.iter().map(|p| p.x.clone()).collect(),
        com_y: kin.coms.iter().map(|p| p.y.clone()).collect(),
        link_angles: kin.link_angles.clone(),
        hang_depths: kin.hang_depths.clone(),
        joint_rates,
    };
    let out = engine::run(move || bridge::euler_lagrange(&input, &engine_reporter))?
        .map_err(|e| bridge_error(&model.name, e))?;

    let split = split_forces(&symbols, &out.forces);
    let coriolis_matrix = christoffel(&symbols, &split.mass_matrix, &reporter, n + 3);
    let hand = kin.hand().clone();
    let jacobian = [
        (0..n)
            .map(|k| hand.x.derivative_angle(k))
            .collect::<Vec<_>>(),
        (0..n)
            .map(|k| hand.y.derivative_angle(k))
            .collect::<Vec<_>>(),
    ];
    let jacobian_dot = [
        jacobian[0]
            .iter()
            .map(|e| angle_rate(&symbols, e))
            .collect(),
        jacobian[1]
            .iter()
            .map(|e| angle_rate(&symbols, e))
            .collect(),
    ];
    Ok(Dynamics {
        model: model.clone(),
        symbols,
        forces: out.forces,
        mass_matrix: split.mass_matrix,
        coriolis: split.coriolis,
        coriolis_matrix,
        gravity: split.gravity,
        damping: split.damping,
        kinetic: out.kinetic,
        potential: out.potential,
        dissipation: out.dissipation,
        joints: kin.joints.clone(),
        coms: kin.coms.clone(),
        hand,
        jacobian,
        jacobian_dot,
    })
}

/// The derivation error of a failed Euler–Lagrange step of `model`.
pub(crate) fn bridge_error(model: &str, e: bridge::BridgeError) -> DeriveError {
    match e {
        bridge::BridgeError::TooLarge(why) => DeriveError::TooLarge {
            model: model.to_string(),
            why: why.to_string(),
        },
        bridge::BridgeError::Internal(message) => DeriveError::Internal {
            model: model.to_string(),
            message,
        },
    }
}

struct Split {
    mass_matrix: Vec<Vec<TrigPoly>>,
    coriolis: Vec<TrigPoly>,
    gravity: Vec<TrigPoly>,
    damping: Vec<TrigPoly>,
}

/// Splits `Qⱼ` into `Mⱼₖ = ∂Qⱼ/∂q̈ₖ`, `Dⱼ` (terms with a damping coefficient), `Gⱼ` (terms
/// free of `q̇` and `q̈`) and `Cⱼ` (the rest).
fn split_forces(symbols: &Symbols, forces: &[TrigPoly]) -> Split {
    let n = symbols.n();
    let mut split = Split {
        mass_matrix: Vec::with_capacity(n),
        coriolis: Vec::with_capacity(n),
        gravity: Vec::with_capacity(n),
        damping: Vec::with_capacity(n),
    };
    for q in forces {
        split.mass_matrix.push(
            (0..n)
                .map(|k| q.derivative_var(symbols.acceleration(k)))
                .collect(),
        );
        let has_acc = |m: &Monomial| m.contains_any(|v| symbols.is_acceleration(v));
        let has_vel = |m: &Monomial| m.contains_any(|v| symbols.is_velocity(v));
        let has_damping =
            |m: &Monomial| m.contains_any(|v| symbols.is_quantity(v, ParameterKind::Damping));
        split
            .damping
            .push(q.filter(|_, m| !has_acc(m) && has_damping(m)));
        split
            .gravity
            .push(q.filter(|_, m| !has_acc(m) && !has_vel(m)));
        split
            .coriolis
            .push(q.filter(|_, m| !has_acc(m) && has_vel(m) && !has_damping(m)));
    }
    split
}

/// `Σᵢ (∂e/∂qᵢ) q̇ᵢ`, the time derivative of an expression in `q` alone.
pub(crate) fn angle_rate(symbols: &Symbols, e: &TrigPoly) -> TrigPoly {
    let n = symbols.n();
    let mut out = TrigPoly::zero(n);
    for i in 0..n {
        let qd = TrigPoly::term(
            n,
            Rational::one(),
            Trig::One,
            Monomial::var(symbols.velocity(i), 1),
        );
        out.add_product(&e.derivative_angle(i), &qd, Rational::one());
    }
    out
}

/// Christoffel-form Coriolis matrix `Cⱼₖ = Σᵢ ½(∂Mⱼₖ/∂qᵢ + ∂Mⱼᵢ/∂qₖ − ∂Mᵢₖ/∂qⱼ) q̇ᵢ`.
fn christoffel(
    symbols: &Symbols,
    m: &[Vec<TrigPoly>],
    reporter: &Reporter,
    done_before: usize,
) -> Vec<Vec<TrigPoly>> {
    let n = symbols.n();
    let half = Rational::new(1, 2);
    (0..n)
        .map(|j| {
            let row: Vec<TrigPoly> = (0..n)
                .map(|k| {
                    let mut c = TrigPoly::zero(n);
                    for i in 0..n {
                        let mut cijk = m[j][k].derivative_angle(i);
                        cijk.add_assign(&m[j][i].derivative_angle(k));
                        cijk.add_scaled(&m[i][k].derivative_angle(j), -Rational::one());
                        let qd = TrigPoly::term(
                            n,
                            Rational::one(),
                            Trig::One,
                            Monomial::var(symbols.velocity(i), 1),
                        );
                        c.add_product(&cijk, &qd, half);
                    }
                    c
                })
                .collect();
            reporter.report(done_before + j + 1, "Christoffel matrix");
            row
        })
        .collect()
}

/// The equations of motion evaluated at one state, with the model's parameter values.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Evaluation {
    /// `M(q)`.
    #[serde(rename = "M")]
    pub mass_matrix: Vec<Vec<f64>>,
    /// `C(q, q̇)`.
    #[serde(rename = "C")]
    pub coriolis: Vec<f64>,
    /// `G(q)`.
    #[serde(rename = "G")]
    pub gravity: Vec<f64>,
    /// `D(q̇) = ∂R/∂q̇`.
    #[serde(rename = "D")]
    pub damping: Vec<f64>,
    /// `τ = M q̈ + C + G + D`.
    pub tau: Vec<f64>,
}

/// A state whose vectors do not have one entry per joint.
#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
#[error("`{name}` has {got} entries, but the model has {expected} joints")]
pub struct StateLengthError {
    /// Which vector (`q`, `qd` or `qdd`).
    pub name: &'static str,
    /// Its length.
    pub got: usize,
    /// The number of joints.
    pub expected: usize,
}

impl Dynamics {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.symbols.n()
    }

    /// The partial derivatives of the generalized forces `Qⱼ = Σₖ Mⱼₖ q̈ₖ + Cⱼ + Gⱼ + Dⱼ`:
    /// `(∂Q/∂q, ∂Q/∂q̇)`, entry `[j][k]` being `∂Qⱼ/∂qₖ` resp. `∂Qⱼ/∂q̇ₖ` (`∂Q/∂q̈ = M`).
    pub fn force_derivatives(&self) -> (Vec<Vec<TrigPoly>>, Vec<Vec<TrigPoly>>) {
        let n = self.dof();
        let by_q = self
            .forces
            .iter()
            .map(|f| (0..n).map(|k| f.derivative_angle(k)).collect())
            .collect();
        let by_qd = self
            .forces
            .iter()
            .map(|f| {
                (0..n)
                    .map(|k| f.derivative_var(self.symbols.velocity(k)))
                    .collect()
            })
            .collect();
        (by_q, by_qd)
    }

    /// Evaluates `M`, `C`, `G`, `D` and `τ = M q̈ + C + G + D` at `(q, q̇, q̈)` (radians,
    /// rad/s, rad/s²) with the model's parameter values.
    pub fn evaluate(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<Evaluation, StateLengthError> {
        let n = self.dof();
        for (name, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if v.len() != n {
                return Err(StateLengthError {
                    name,
                    got: v.len(),
                    expected: n,
                });
            }
        }
        let vars = self.symbols.state_values(qd, qdd);
        let ev = |p: &TrigPoly| p.eval(&vars, q);
        let mass_matrix: Vec<Vec<f64>> = self
            .mass_matrix
            .iter()
            .map(|r| r.iter().map(ev).collect())
            .collect();
        let coriolis: Vec<f64> = self.coriolis.iter().map(ev).collect();
        let gravity: Vec<f64> = self.gravity.iter().map(ev).collect();
        let damping: Vec<f64> = self.damping.iter().map(ev).collect();
        let tau = (0..n)
            .map(|j| {
                let inertial: f64 = (0..n).map(|k| mass_matrix[j][k] * qdd[k]).sum();
                inertial + coriolis[j] + gravity[j] + damping[j]
            })
            .collect();
        Ok(Evaluation {
            mass_matrix,
            coriolis,
            gravity,
            damping,
            tau,
        })
    }
}
