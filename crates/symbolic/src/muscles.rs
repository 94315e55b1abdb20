//! Muscle paths in closed form: every muscle's length `l(q)`, its moment arms
//! `rⱼ = −∂l/∂qⱼ` and the muscles' joint torque `τ_muscles = Σᵢ rᵢ Fᵢ`, printed after the
//! equations of motion (Unicode, LaTeX, SymPy, JSON).
//!
//! * Constant and polynomial paths are polynomials in the joint angles:
//!   `l = a₀ + Σⱼ (a₁ⱼ + a₂ⱼ dⱼ) dⱼ`, `dⱼ = qⱼ − a₃ⱼ` (a constant path is `a₁ = −r`,
//!   `a₂ = a₃ = 0`), so `rⱼ = −a₁ⱼ − 2 a₂ⱼ dⱼ`.
//! * A geometric path (points fixed in links or in the ground) has `l = Σₛ √Sₛ` with
//!   `Sₛ = ‖pₛ₊₁ − pₛ‖²` in the canonical trigonometric form (the link lengths `lᵢ` symbolic,
//!   the attachment coordinates exact rationals), and exactly
//!   `rⱼ = Σₛ (−½ ∂Sₛ/∂qⱼ) / √Sₛ`.
//!
//! No Symbolica is needed: the squares and derivatives are canonical-form arithmetic.

use armdyn_model::{Model, MusclePathSpec, MuscleSpec, PointFrame};
use num_traits::One;
use serde_json::{Value, json};
use thiserror::Error;

use crate::derive::Dynamics;
use crate::equations::{self, Format};
use crate::kinematics::Kinematics;
use crate::print::{Grouping, Printer, Syntax, format_float};
use crate::spatial::exact;
use crate::symbols::Symbols;
use crate::trig::{Monomial, Rational, Trig, TrigPoly};

/// A muscle that cannot be written in closed form.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MuscleEquationError {
    /// A path value without an exact rational form (not finite, or beyond ±10¹⁸).
    #[error("muscle {muscle}: the path value {value} has no exact form")]
    Inexact {
        /// The muscle.
        muscle: String,
        /// The value.
        value: f64,
    },
    /// A path that does not fit the model (validation refuses these; here for specs built
    /// in code).
    #[error("muscle {muscle}: {message}")]
    Mismatch {
        /// The muscle.
        muscle: String,
        /// What is wrong.
        message: String,
    },
}

/// One muscle's length in closed form.
#[derive(Clone, Debug, PartialEq)]
pub enum PathFormula {
    /// `l = a₀ + Σⱼ (a₁ⱼ + a₂ⱼ dⱼ) dⱼ`, `dⱼ = qⱼ − a₃ⱼ`.
    Polynomial {
        /// `a₀`, m.
        a0: f64,
        /// `a₁ⱼ`, m/rad.
        a1: Vec<f64>,
        /// `a₂ⱼ`, m/rad².
        a2: Vec<f64>,
        /// `a₃ⱼ`, rad.
        a3: Vec<f64>,
    },
    /// `l = Σₛ √Sₛ`.
    Segments {
        /// `Sₛ = ‖pₛ₊₁ − pₛ‖²`, one per segment.
        squares: Vec<TrigPoly>,
        /// `−½ ∂Sₛ/∂qⱼ`, indexed `[s][j]`, so that `rⱼ = Σₛ (−½ ∂Sₛ/∂qⱼ)/√Sₛ`.
        half_slopes: Vec<Vec<TrigPoly>>,
    },
}

/// One muscle's equations.
#[derive(Clone, Debug, PartialEq)]
pub struct MuscleEquation {
    /// The muscle's name.
    pub name: String,
    /// Its length.
    pub path: PathFormula,
}

impl MuscleEquation {
    /// `l(q)` at the model's values.
    pub fn length(&self, symbols: &Symbols, q: &[f64]) -> f64 {
        match &self.path {
            PathFormula::Polynomial { a0, a1, a2, a3 } => {
                a0 + (0..q.len())
                    .map(|j| {
                        let d = q[j] - a3[j];
                        (a1[j] + a2[j] * d) * d
                    })
                    .sum::<f64>()
            }
            PathFormula::Segments { squares, .. } => {
                let vars = symbols.state_values(&vec![0.0; q.len()], &vec![0.0; q.len()]);
                squares.iter().map(|s| s.eval(&vars, q).sqrt()).sum()
            }
        }
    }

    /// The moment arms `rⱼ = −∂l/∂qⱼ` at the model's values.
    pub fn moment_arms(&self, symbols: &Symbols, q: &[f64]) -> Vec<f64> {
        match &self.path {
            PathFormula::Polynomial { a1, a2, a3, .. } => (0..q.len())
                .map(|j| -a1[j] - 2.0 * a2[j] * (q[j] - a3[j]))
                .collect(),
            PathFormula::Segments {
                squares,
                half_slopes,
            } => {
                let vars = symbols.state_values(&vec![0.0; q.len()], &vec![0.0; q.len()]);
                (0..q.len())
                    .map(|j| {
                        squares
                            .iter()
                            .zip(half_slopes)
                            .map(|(s, h)| h[j].eval(&vars, q) / s.eval(&vars, q).sqrt())
                            .sum()
                    })
                    .collect()
            }
        }
    }
}

/// The closed forms of `muscles` on `model` (whose symbols are `symbols`).
///
/// # Errors
///
/// A path value without an exact form, or a path that does not fit the model.
pub fn muscle_equations(
    model: &Model,
    symbols: &Symbols,
    muscles: &[MuscleSpec],
) -> Result<Vec<MuscleEquation>, MuscleEquationError> {
    let n = symbols.n();
    let kin = Kinematics::new(symbols, model.angles);
    let mut out = Vec::with_capacity(muscles.len());
    for m in muscles {
        let mismatch = |message: String| MuscleEquationError::Mismatch {
            muscle: m.name.clone(),
            message,
        };
        let path = match &m.path {
            MusclePathSpec::Constant {
                length,
                moment_arms,
            } => PathFormula::Polynomial {
                a0: *length,
                a1: moment_arms.iter().map(|r| -r).collect(),
                a2: vec![0.0; moment_arms.len()],
                a3: vec![0.0; moment_arms.len()],
            },
            MusclePathSpec::Polynomial { a0, a1, a2, a3 } => PathFormula::Polynomial {
                a0: *a0,
                a1: a1.clone(),
                a2: a2.clone(),
                a3: a3.clone(),
            },
            MusclePathSpec::SpatialPoints(_) => {
                return Err(mismatch(
                    "its path has points of a spatial chain (three coordinates); this planar \
                     derivation takes planar points"
                        .into(),
                ));
            }
            MusclePathSpec::Points(points) => {
                let rational = |x: f64| {
                    exact(x).ok_or(MuscleEquationError::Inexact {
                        muscle: m.name.clone(),
                        value: x,
                    })
                };
                let mut at = Vec::with_capacity(points.len());
                for p in points {
                    let (x, y) = (rational(p.at[0])?, rational(p.at[1])?);
                    let point = match p.frame {
                        PointFrame::Ground => (TrigPoly::constant(n, x), TrigPoly::constant(n, y)),
                        PointFrame::Link(i) if i < n => {
                            let angle = &kin.link_angles[i];
                            let sin = |c: Rational| {
                                TrigPoly::term(n, c, Trig::Sin(angle.clone()), Monomial::default())
                            };
                            let cos = |c: Rational| {
                                TrigPoly::term(n, c, Trig::Cos(angle.clone()), Monomial::default())
                            };
                            // p = Jᵢ + x (sin φ, −cos φ) + y (cos φ, sin φ).
                            let j = &kin.joints[i];
                            (
                                j.x.add(&sin(x)).add(&cos(y)),
                                j.y.add(&cos(-x)).add(&sin(y)),
                            )
                        }
                        PointFrame::Link(i) => {
                            return Err(mismatch(format!(
                                "a point in link {} of a model of {n} links",
                                i + 1
                            )));
                        }
                    };
                    at.push(point);
                }
                if at.len() < 2 {
                    return Err(mismatch("a geometric path needs two points".into()));
                }
                let squares: Vec<TrigPoly> = at
                    .windows(2)
                    .map(|w| {
                        let dx = w[1].0.sub(&w[0].0);
                        let dy = w[1].1.sub(&w[0].1);
                        dx.mul(&dx).add(&dy.mul(&dy))
                    })
                    .collect();
                let half = -Rational::one() / Rational::from(2);
                let half_slopes = squares
                    .iter()
                    .map(|s| (0..n).map(|j| s.derivative_angle(j).scale(half)).collect())
                    .collect();
                PathFormula::Segments {
                    squares,
                    half_slopes,
                }
            }
        };
        if let PathFormula::Polynomial { a1, a2, a3, .. } = &path
            && (a1.len() != n || a2.len() != n || a3.len() != n)
        {
            return Err(mismatch(format!(
                "a path without one value per joint ({n})"
            )));
        }
        out.push(MuscleEquation {
            name: m.name.clone(),
            path,
        });
    }
    Ok(out)
}

/// Names in one syntax.
struct Names {
    syntax: Syntax,
}

impl Names {
    fn of(&self, letter: &str, muscle: &str, joint: Option<usize>) -> String {
        match (self.syntax, joint) {
            (Syntax::Unicode, None) => format!("{letter}_{muscle}"),
            (Syntax::Unicode, Some(j)) => format!("{letter}_{muscle},{}", j + 1),
            (Syntax::Latex, None) => format!("{letter}_{{\\mathrm{{{}}}}}", latex_name(muscle)),
            (Syntax::Latex, Some(j)) => {
                format!("{letter}_{{\\mathrm{{{}}},{}}}", latex_name(muscle), j + 1)
            }
            (Syntax::Sympy, None) => format!("{letter}_{muscle}"),
            (Syntax::Sympy, Some(j)) => format!("{letter}_{muscle}_{}", j + 1),
        }
    }

    fn sqrt(&self, inner: &str) -> String {
        match self.syntax {
            Syntax::Unicode => format!("√({inner})"),
            Syntax::Latex => format!("\\sqrt{{{inner}}}"),
            Syntax::Sympy => format!("sqrt({inner})"),
        }
    }

    fn times(&self) -> &'static str {
        match self.syntax {
            Syntax::Unicode => "·",
            Syntax::Latex => " \\cdot ",
            Syntax::Sympy => "*",
        }
    }

    fn square(&self, inner: &str) -> String {
        match self.syntax {
            Syntax::Unicode => format!("{inner}²"),
            Syntax::Latex => format!("{inner}^{{2}}"),
            Syntax::Sympy => format!("{inner}**2"),
        }
    }

    fn minus(&self) -> &'static str {
        match self.syntax {
            Syntax::Unicode => "−",
            _ => "-",
        }
    }

    fn number(&self, x: f64) -> String {
        match self.syntax {
            // Full round-trip precision, so that the script evaluates the model's path.
            Syntax::Sympy => format!("{x:?}"),
            _ => format_float(x),
        }
    }

    /// `t₁ + t₂ − t₃` from signed terms; `0` for none.
    fn sum(&self, terms: &[(bool, String)]) -> String {
        let mut out = String::new();
        for (k, (negative, body)) in terms.iter().enumerate() {
            match (k, negative) {
                (0, false) => {}
                (0, true) => out.push_str(self.minus()),
                (_, false) => out.push_str(" + "),
                (_, true) => out.push_str(&format!(" {} ", self.minus())),
            }
            out.push_str(body);
        }
        if out.is_empty() { "0".into() } else { out }
    }
}

fn latex_name(name: &str) -> String {
    name.replace('_', "\\_")
}

/// `(length, [moment arm per joint])` of one muscle in `syntax`.
fn formulas(
    p: &Printer<'_>,
    names: &Names,
    m: &MuscleEquation,
    n: usize,
    numeric: bool,
) -> (String, Vec<String>) {
    let show = |e: &TrigPoly| {
        if numeric {
            p.numeric(e)
        } else {
            p.expr(e, Grouping::ByTrig)
        }
    };
    match &m.path {
        PathFormula::Polynomial { a0, a1, a2, a3 } => {
            let d = |j: usize| {
                let q = p.angle_var(j);
                if a3[j] == 0.0 {
                    q
                } else {
                    let sign = if a3[j] < 0.0 {
                        " + ".to_string()
                    } else {
                        format!(" {} ", names.minus())
                    };
                    format!("({q}{sign}{})", names.number(a3[j].abs()))
                }
            };
            let mut length = Vec::new();
            if *a0 != 0.0 {
                length.push((*a0 < 0.0, names.number(a0.abs())));
            }
            for j in 0..n {
                if a1[j] != 0.0 {
                    let body = format!("{}{}{}", names.number(a1[j].abs()), names.times(), d(j));
                    length.push((a1[j] < 0.0, body));
                }
                if a2[j] != 0.0 {
                    let body = format!(
                        "{}{}{}",
                        names.number(a2[j].abs()),
                        names.times(),
                        names.square(&d(j))
                    );
                    length.push((a2[j] < 0.0, body));
                }
            }
            let arms = (0..n)
                .map(|j| {
                    let mut r = Vec::new();
                    if a1[j] != 0.0 {
                        r.push((a1[j] > 0.0, names.number(a1[j].abs())));
                    }
                    if a2[j] != 0.0 {
                        let body = format!(
                            "{}{}{}",
                            names.number(2.0 * a2[j].abs()),
                            names.times(),
                            d(j)
                        );
                        r.push((a2[j] > 0.0, body));
                    }
                    names.sum(&r)
                })
                .collect();
            (names.sum(&length), arms)
        }
        PathFormula::Segments {
            squares,
            half_slopes,
        } => {
            let roots: Vec<String> = squares.iter().map(|s| names.sqrt(&show(s))).collect();
            let length = names.sum(&roots.iter().map(|r| (false, r.clone())).collect::<Vec<_>>());
            let arms = (0..n)
                .map(|j| {
                    let terms: Vec<(bool, String)> = half_slopes
                        .iter()
                        .zip(&roots)
                        .filter(|(h, _)| !h[j].is_zero())
                        .map(|(h, root)| {
                            let body = match names.syntax {
                                Syntax::Latex => format!("\\frac{{{}}}{{{root}}}", show(&h[j])),
                                _ => format!("({})/{root}", show(&h[j])),
                            };
                            (false, body)
                        })
                        .collect();
                    names.sum(&terms)
                })
                .collect();
            (length, arms)
        }
    }
}

/// The muscle lines in `syntax`: each muscle's `l`, then its moment arms, then `τ_muscles`.
fn lines(d: &Dynamics, muscles: &[MuscleEquation], syntax: Syntax, numeric: bool) -> Vec<String> {
    let p = Printer::new(&d.symbols, syntax);
    let names = Names { syntax };
    let n = d.symbols.n();
    let eq = if syntax == Syntax::Latex {
        " &= "
    } else {
        " = "
    };
    let mut out = Vec::new();
    for m in muscles {
        let (l, arms) = formulas(&p, &names, m, n, numeric);
        out.push(format!("{}{eq}{l}", names.of("l", &m.name, None)));
        for (j, r) in arms.iter().enumerate() {
            let dl = match syntax {
                Syntax::Unicode => format!(" = −∂l_{}/∂{}", m.name, p.angle_var(j)),
                Syntax::Latex => format!(
                    " = -\\frac{{\\partial l_{{\\mathrm{{{}}}}}}}{{\\partial {}}}",
                    latex_name(&m.name),
                    p.angle_var(j)
                ),
                Syntax::Sympy => String::new(),
            };
            out.push(format!("{}{dl}{eq}{r}", names.of("r", &m.name, Some(j))));
        }
    }
    for j in 0..n {
        let terms: Vec<(bool, String)> = muscles
            .iter()
            .map(|m| {
                (
                    false,
                    format!(
                        "{}{}{}",
                        names.of("r", &m.name, Some(j)),
                        names.times(),
                        names.of("F", &m.name, None)
                    ),
                )
            })
            .collect();
        let tau = match syntax {
            Syntax::Unicode => format!("τ_muscles,{}", j + 1),
            Syntax::Latex => format!("\\tau_{{\\mathrm{{muscles}},{}}}", j + 1),
            Syntax::Sympy => format!("tau_muscles_{}", j + 1),
        };
        out.push(format!("{tau}{eq}{}", names.sum(&terms)));
    }
    out
}

/// [`equations::render`] followed by the muscles' lengths, moment arms and joint torque (in
/// JSON: a `"muscles"` array of `{"name", "l", "r": [one per joint]}` and `"tau_muscles"`,
/// SymPy strings; the forces are the symbols `F_<name>`).
pub fn render_with_muscles(
    d: &Dynamics,
    muscles: &[MuscleEquation],
    format: Format,
    numeric: bool,
) -> String {
    let base = equations::render(d, format, numeric);
    if muscles.is_empty() {
        return base;
    }
    match format {
        Format::Unicode => {
            let mut out = base;
            out.push_str(
                "\nmuscles: lengths l(θ), moment arms r = −∂l/∂θ, tendon forces F (in tension); \
                 they drive the arm with Q = τ_muscles\n",
            );
            out.push_str(&lines(d, muscles, Syntax::Unicode, numeric).join("\n"));
            out.push('\n');
            out
        }
        Format::Latex => {
            let block = vec![lines(d, muscles, Syntax::Latex, numeric)];
            base + equations::latex_block(&format!("{} muscles", d.model.name), block).as_str()
        }
        Format::Sympy => {
            let mut out = base;
            let forces: Vec<String> = muscles.iter().map(|m| format!("F_{}", m.name)).collect();
            out.push_str(&format!(
                "\n# Muscles: lengths l, moment arms r = -dl/dq, tendon forces F.\nfrom sympy import sqrt\n{} = symbols('{}')\n",
                forces.join(", "),
                forces.join(" ")
            ));
            out.push_str(&lines(d, muscles, Syntax::Sympy, numeric).join("\n"));
            out.push('\n');
            let n = d.symbols.n();
            out.push_str(&format!(
                "tau_muscles = Matrix([{}])\n",
                (1..=n)
                    .map(|j| format!("tau_muscles_{j}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            out
        }
        Format::Json => {
            let mut v = equations::to_json(d);
            if let Some(map) = v.as_object_mut() {
                map.insert("muscles".into(), muscles_json(d, muscles));
                let all = lines(d, muscles, Syntax::Sympy, false);
                let n = d.symbols.n();
                let tau: Vec<Value> = all[all.len() - n..]
                    .iter()
                    .map(|l| json!(l.split_once(" = ").map_or("", |(_, r)| r)))
                    .collect();
                map.insert("tau_muscles".into(), Value::Array(tau));
            }
            serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
        }
    }
}

fn muscles_json(d: &Dynamics, muscles: &[MuscleEquation]) -> Value {
    let p = Printer::new(&d.symbols, Syntax::Sympy);
    let names = Names {
        syntax: Syntax::Sympy,
    };
    let n = d.symbols.n();
    Value::Array(
        muscles
            .iter()
            .map(|m| {
                let (l, r) = formulas(&p, &names, m, n, false);
                json!({ "name": m.name, "force": format!("F_{}", m.name), "l": l, "r": r })
            })
            .collect(),
    )
}
