//! Printing canonical expressions as the lectures print them: Unicode, LaTeX and SymPy syntax.
//!
//! Printing never changes the mathematics; it only chooses how to group the canonical terms:
//! mass-matrix entries are collected by link mass (`m₂·(l₁² + r₂² + 2·l₁·r₂·cos(θ₂))`), other
//! expressions by their trigonometric and velocity factor (`g·sin(θ₁)·(l₁·m₂ + m₁·r₁)`).

use std::collections::BTreeMap;

use num_traits::{One, Signed};

use crate::symbols::{Kind, Quantity, Symbols};
use crate::trig::{Angle, Monomial, Rational, Trig, TrigPoly, Var};

/// Output syntax.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Syntax {
    /// Unicode mathematics as in the lectures: `θ̇₁`, `m₂·r₂²`, `cos(θ₁ + θ₂)`.
    Unicode,
    /// LaTeX, ready for a paper.
    Latex,
    /// SymPy (and Python) syntax: `m2*r2**2`, `cos(q1 + q2)`.
    Sympy,
}

/// How to group the terms of an expression for printing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grouping {
    /// Collect terms by link mass (used for mass-matrix entries).
    ByMass,
    /// Collect terms by trigonometric factor and velocity monomial, factoring out the common
    /// parameters (used for C, G and energies).
    ByTrig,
}

/// A product `coeff · Π factors` in a printed sum.
#[derive(Clone, Debug)]
struct Term {
    coeff: Rational,
    factors: Vec<Factor>,
}

#[derive(Clone, Debug)]
enum Factor {
    Var(Var, u32),
    Trig(Trig),
    Group(Vec<Term>),
}

/// Prints expressions over a model's [`Symbols`].
pub struct Printer<'a> {
    symbols: &'a Symbols,
    syntax: Syntax,
}

fn subscript(n: usize) -> String {
    const DIGITS: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    n.to_string()
        .chars()
        .map(|c| DIGITS[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

fn superscript(n: u32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    n.to_string()
        .chars()
        .map(|c| DIGITS[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

impl<'a> Printer<'a> {
    /// A printer for the given symbols and syntax.
    pub fn new(symbols: &'a Symbols, syntax: Syntax) -> Self {
        Printer { symbols, syntax }
    }

    /// The printed name of a polynomial variable.
    pub fn var(&self, v: Var) -> String {
        match self.syntax {
            Syntax::Sympy => self.symbols.name(v),
            Syntax::Unicode => match self.symbols.kind(v) {
                Kind::Param { quantity, link } => match link {
                    Some(i) => format!("{}{}", quantity.letter(), subscript(i + 1)),
                    None => quantity.letter().to_string(),
                },
                Kind::Velocity(j) => format!("θ\u{307}{}", subscript(j + 1)),
                Kind::Acceleration(j) => format!("θ\u{308}{}", subscript(j + 1)),
            },
            Syntax::Latex => match self.symbols.kind(v) {
                Kind::Param { quantity, link } => {
                    let letter = match quantity {
                        Quantity::Inertia => "\\mathcal{I}",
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

    /// The printed name of the joint angle `qⱼ` (0-based).
    pub fn angle_var(&self, j: usize) -> String {
        match self.syntax {
            Syntax::Sympy => Symbols::angle_name(j),
            Syntax::Unicode => format!("θ{}", subscript(j + 1)),
            Syntax::Latex => format!("\\theta_{{{}}}", j + 1),
        }
    }

    /// A name with a subscript index (1-based), e.g. `M₁₂`, `M_{12}` or `M12`.
    pub fn indexed(&self, name: &str, idx: &[usize]) -> String {
        let digits: String = idx.iter().map(|i| i.to_string()).collect();
        match self.syntax {
            Syntax::Sympy => format!("{name}{digits}"),
            Syntax::Unicode => format!(
                "{name}{}",
                idx.iter().map(|&i| subscript(i)).collect::<String>()
            ),
            Syntax::Latex => format!("{name}_{{{digits}}}"),
        }
    }

    fn angle(&self, a: &Angle) -> String {
        let mut out = String::new();
        for (j, &c) in a.0.iter().enumerate() {
            if c == 0 {
                continue;
            }
            if out.is_empty() {
                if c < 0 {
                    out.push('-');
                }
            } else {
                out.push_str(if c < 0 { self.minus() } else { " + " });
            }
            let mag = c.unsigned_abs();
            if mag != 1 {
                out.push_str(&mag.to_string());
                out.push_str(self.times_number());
            }
            out.push_str(&self.angle_var(j));
        }
        out
    }

    fn minus(&self) -> &'static str {
        match self.syntax {
            Syntax::Unicode => " − ",
            _ => " - ",
        }
    }

    fn times(&self) -> &'static str {
        match self.syntax {
            Syntax::Unicode => "·",
            Syntax::Latex => " \\cdot ",
            Syntax::Sympy => "*",
        }
    }

    /// The separator between a number and a symbol inside an angle (`2θ₁`, `2 \theta_{1}`).
    fn times_number(&self) -> &'static str {
        match self.syntax {
            Syntax::Unicode => "",
            Syntax::Latex => " ",
            Syntax::Sympy => "*",
        }
    }

    fn trig(&self, t: &Trig) -> String {
        let (name, a) = match t {
            Trig::One => return "1".to_string(),
            Trig::Cos(a) => ("cos", a),
            Trig::Sin(a) => ("sin", a),
        };
        match self.syntax {
            Syntax::Latex => format!("\\{name}\\left({}\\right)", self.angle(a)),
            _ => format!("{name}({})", self.angle(a)),
        }
    }

    fn power(&self, base: String, e: u32) -> String {
        if e == 1 {
            return base;
        }
        match self.syntax {
            Syntax::Unicode => format!("{base}{}", superscript(e)),
            Syntax::Latex => format!("{base}^{{{e}}}"),
            Syntax::Sympy => format!("{base}**{e}"),
        }
    }

    /// Prints `poly` with the given grouping.
    pub fn expr(&self, poly: &TrigPoly, grouping: Grouping) -> String {
        let terms = match grouping {
            Grouping::ByMass => self.group_by_mass(poly),
            Grouping::ByTrig => self.group_by_trig(poly),
        };
        self.sum(&terms)
    }

    /// Prints a generalized force `Qⱼ = Σₖ Mⱼₖ q̈ₖ + Cⱼ + Gⱼ (+ Dⱼ)` in the lectures' layout.
    pub fn generalized_force(&self, m_row: &[TrigPoly], rest: &[&TrigPoly]) -> String {
        let mut terms = Vec::new();
        for (k, mjk) in m_row.iter().enumerate() {
            if mjk.is_zero() {
                continue;
            }
            let acc = Factor::Var(self.symbols.acceleration(k), 1);
            let inner = self.group_by_mass(mjk);
            if let [single] = inner.as_slice() {
                let mut t = single.clone();
                t.factors.push(acc);
                terms.push(t);
            } else {
                terms.push(Term {
                    coeff: Rational::one(),
                    factors: vec![Factor::Group(inner), acc],
                });
            }
        }
        for part in rest {
            terms.extend(self.group_by_trig(part));
        }
        self.sum(&terms)
    }

    fn plain_terms(&self, poly: &TrigPoly) -> Vec<Term> {
        poly.terms()
            .map(|(t, m, c)| self.plain_term(*c, t, m))
            .collect()
    }

    fn plain_term(&self, c: Rational, t: &Trig, m: &Monomial) -> Term {
        let mut factors: Vec<Factor> = m.0.iter().map(|&(v, e)| Factor::Var(v, e)).collect();
        if *t != Trig::One {
            factors.push(Factor::Trig(t.clone()));
        }
        Term { coeff: c, factors }
    }

    fn mass_of(&self, m: &Monomial) -> Option<Var> {
        let masses: Vec<_> =
            m.0.iter()
                .filter(|(v, _)| self.symbols.is_quantity(*v, Quantity::Mass))
                .collect();
        match masses.as_slice() {
            [(v, 1)] => Some(*v),
            _ => None,
        }
    }

    fn group_by_mass(&self, poly: &TrigPoly) -> Vec<Term> {
        let mut loose = TrigPoly::zero(poly.n());
        let mut by_mass: BTreeMap<Var, TrigPoly> = BTreeMap::new();
        for (t, m, c) in poly.terms() {
            match self.mass_of(m) {
                Some(mass) => {
                    let rest = m.derivative(mass).map(|(_, r)| r).unwrap_or_default();
                    by_mass
                        .entry(mass)
                        .or_insert_with(|| TrigPoly::zero(poly.n()))
                        .add_term(*c, t.clone(), rest);
                }
                None => loose.add_term(*c, t.clone(), m.clone()),
            }
        }
        let mut terms = self.plain_terms(&loose);
        for (mass, inner) in by_mass {
            let inner_terms = self.plain_terms(&inner);
            match inner_terms.as_slice() {
                [single] => {
                    let mut t = single.clone();
                    t.factors.push(Factor::Var(mass, 1));
                    terms.push(t);
                }
                _ => terms.push(Term {
                    coeff: Rational::one(),
                    factors: vec![Factor::Var(mass, 1), Factor::Group(inner_terms)],
                }),
            }
        }
        terms
    }

    fn group_by_trig(&self, poly: &TrigPoly) -> Vec<Term> {
        // Key: the trigonometric factor and the velocity/acceleration part of the monomial.
        let mut groups: BTreeMap<(Monomial, Trig), Vec<(Rational, Monomial)>> = BTreeMap::new();
        for (t, m, c) in poly.terms() {
            let (params, motion): (Vec<_>, Vec<_>) =
                m.0.iter().partition(|(v, _)| self.symbols.is_param(*v));
            groups
                .entry((Monomial(motion), t.clone()))
                .or_default()
                .push((*c, Monomial(params)));
        }
        let mut terms = Vec::new();
        for ((motion, trig), members) in groups {
            let motion_factors = motion.0.iter().map(|&(v, e)| Factor::Var(v, e));
            if let [(c, params)] = members.as_slice() {
                let mut factors: Vec<Factor> =
                    params.0.iter().map(|&(v, e)| Factor::Var(v, e)).collect();
                if trig != Trig::One {
                    factors.push(Factor::Trig(trig));
                }
                factors.extend(motion_factors);
                terms.push(Term { coeff: *c, factors });
                continue;
            }
            // Common parameter factor: the minimum exponent of every shared variable.
            let mut common: Vec<(Var, u32)> = members[0].1.0.clone();
            for (_, p) in &members[1..] {
                common.retain_mut(|(v, e)| {
                    let d = p.degree_in(*v);
                    *e = (*e).min(d);
                    d > 0
                });
            }
            let inner: Vec<Term> = members
                .iter()
                .map(|(c, p)| {
                    let rest: Vec<(Var, u32)> =
                        p.0.iter()
                            .filter_map(|&(v, e)| {
                                let ce = common.iter().find(|(w, _)| *w == v).map_or(0, |x| x.1);
                                (e > ce).then_some((v, e - ce))
                            })
                            .collect();
                    self.plain_term(*c, &Trig::One, &Monomial(rest))
                })
                .collect();
            let mut factors: Vec<Factor> = common.iter().map(|&(v, e)| Factor::Var(v, e)).collect();
            if trig != Trig::One {
                factors.push(Factor::Trig(trig));
            }
            factors.push(Factor::Group(inner));
            factors.extend(motion_factors);
            terms.push(Term {
                coeff: Rational::one(),
                factors,
            });
        }
        terms
    }

    /// Sort key of a factor: parameters alphabetically, then trig, groups, velocities,
    /// accelerations.
    fn factor_rank(&self, f: &Factor) -> (u8, String, usize) {
        match f {
            Factor::Var(v, _) => match self.symbols.kind(*v) {
                Kind::Param { quantity, link } => (
                    0,
                    quantity.letter().to_lowercase(),
                    link.map_or(0, |l| l + 1),
                ),
                Kind::Velocity(j) => (3, String::new(), j),
                Kind::Acceleration(j) => (4, String::new(), j),
            },
            Factor::Trig(_) => (1, String::new(), 0),
            Factor::Group(_) => (2, String::new(), 0),
        }
    }

    fn sum(&self, terms: &[Term]) -> String {
        if terms.is_empty() {
            return "0".to_string();
        }
        let mut out = String::new();
        for (i, t) in terms.iter().enumerate() {
            let negative = t.coeff.is_negative();
            if i == 0 {
                if negative {
                    out.push('-');
                }
            } else {
                out.push_str(if negative { self.minus() } else { " + " });
            }
            out.push_str(&self.product(&t.coeff.abs(), &t.factors));
        }
        out
    }

    fn product(&self, coeff: &Rational, factors: &[Factor]) -> String {
        let mut sorted: Vec<&Factor> = factors.iter().collect();
        sorted.sort_by_key(|f| self.factor_rank(f));
        let mut parts: Vec<String> = sorted
            .iter()
            .map(|f| match f {
                Factor::Var(v, e) => self.power(self.var(*v), *e),
                Factor::Trig(t) => self.trig(t),
                Factor::Group(g) => {
                    let inner = self.sum(g);
                    match self.syntax {
                        Syntax::Latex => format!("\\left({inner}\\right)"),
                        _ => format!("({inner})"),
                    }
                }
            })
            .collect();
        let numer = *coeff.numer();
        let denom = *coeff.denom();
        if self.syntax == Syntax::Sympy {
            // `x*y/2` keeps SymPy exact; a bare `1/2` would be a Python float.
            if parts.is_empty() {
                return if denom == 1 {
                    numer.to_string()
                } else {
                    format!("Rational({numer}, {denom})")
                };
            }
            if numer != 1 {
                parts.insert(0, numer.to_string());
            }
            let body = parts.join(self.times());
            return if denom == 1 {
                body
            } else {
                format!("{body}/{denom}")
            };
        }
        let number = match (numer, denom, self.syntax) {
            (1, 1, _) => None,
            (n, 1, _) => Some(n.to_string()),
            (1, 2, Syntax::Unicode) => Some("½".to_string()),
            (n, d, Syntax::Latex) => Some(format!("\\frac{{{n}}}{{{d}}}")),
            (n, d, _) => Some(format!("({n}/{d})")),
        };
        if parts.is_empty() {
            return number.unwrap_or_else(|| "1".to_string());
        }
        if let Some(n) = number {
            parts.insert(0, n);
        }
        parts.join(self.times())
    }
}
