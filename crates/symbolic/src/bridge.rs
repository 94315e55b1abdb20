//! The Euler–Lagrange step, computed with Symbolica.
//!
//! Everything in this module runs on the Symbolica worker thread (see [`crate::engine`]):
//! canonical polynomials are turned into Symbolica atoms, differentiated there the way the
//! lectures' SymPy script does it, and turned back into canonical form. No Symbolica value
//! leaves this module.

use std::collections::HashMap;

use num_traits::One;
use symbolica::atom::{Atom, AtomCore, AtomView, Symbol};
use symbolica::coefficient::CoefficientView;
use symbolica::{function, try_symbol};

use crate::limits::Reporter;
use crate::symbols::{Coordinate, ParameterKind, SymbolTable, Symbols};
use crate::trig::{Angle, Monomial, Rational, TooLarge, Trig, TrigPoly, Var};

/// A failure of the Euler–Lagrange step.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum BridgeError {
    /// The canonical form outgrew its exact coefficients or its term bound.
    TooLarge(TooLarge),
    /// Symbolica returned something outside the canonical form (a bug).
    Internal(String),
}

impl From<TooLarge> for BridgeError {
    fn from(e: TooLarge) -> Self {
        BridgeError::TooLarge(e)
    }
}

impl From<String> for BridgeError {
    fn from(e: String) -> Self {
        BridgeError::Internal(e)
    }
}

impl std::fmt::Display for BridgeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BridgeError::TooLarge(e) => write!(f, "{e}"),
            BridgeError::Internal(e) => write!(f, "{e}"),
        }
    }
}

/// The mapping between armdyn's variables and Symbolica symbols.
struct Bridge {
    n: usize,
    vars: Vec<Symbol>,
    /// The Symbolica symbol of each coordinate: an angle symbol, or a variable's symbol.
    coords: Vec<Symbol>,
    /// Each coordinate's velocity and acceleration variables.
    rates: Vec<(Var, Var)>,
    var_of: HashMap<Symbol, Var>,
    angle_of: HashMap<Symbol, usize>,
    /// The term bound of the canonical form.
    max_terms: usize,
}

impl Bridge {
    fn new(symbols: &dyn SymbolTable, max_terms: usize) -> Result<Bridge, String> {
        let n = symbols.n();
        let mut vars = Vec::with_capacity(symbols.var_count());
        let mut var_of = HashMap::new();
        for v in 0..symbols.var_count() {
            let v = v as Var;
            let s =
                try_symbol!(format!("armdyn::{}", symbols.name(v))).map_err(|e| e.to_string())?;
            var_of.insert(s, v);
            vars.push(s);
        }
        let mut coords = Vec::with_capacity(n);
        let mut angle_of = HashMap::new();
        for j in 0..n {
            match symbols.coordinate(j) {
                Coordinate::Angle => {
                    let s = try_symbol!(format!("armdyn::{}", Symbols::angle_name(j)))
                        .map_err(|e| e.to_string())?;
                    angle_of.insert(s, j);
                    coords.push(s);
                }
                Coordinate::Var(v) => coords.push(vars[v as usize]),
            }
        }
        let rates = (0..n)
            .map(|j| (symbols.velocity(j), symbols.acceleration(j)))
            .collect();
        Ok(Bridge {
            n,
            vars,
            coords,
            rates,
            var_of,
            angle_of,
            max_terms,
        })
    }

    fn var(&self, v: Var) -> Atom {
        Atom::var(self.vars[v as usize])
    }

    fn angle(&self, a: &Angle) -> Atom {
        let mut sum = Atom::num(0);
        for (k, &c) in a.0.iter().enumerate() {
            if c != 0 {
                sum += Atom::num(i64::from(c)) * Atom::var(self.coords[k]);
            }
        }
        sum
    }

    /// The Symbolica expression of a canonical polynomial.
    fn to_atom(&self, p: &TrigPoly) -> Atom {
        let mut terms = Vec::with_capacity(p.len());
        for (t, m, c) in p.terms() {
            let mut term = Atom::num((*c.numer(), *c.denom()));
            for &(v, e) in &m.0 {
                term *= self.var(v).pow(Atom::num(i64::from(e)));
            }
            term = match t {
                Trig::One => term,
                Trig::Cos(a) => term * function!(Symbol::COS, self.angle(a)),
                Trig::Sin(a) => term * function!(Symbol::SIN, self.angle(a)),
            };
            terms.push(term);
        }
        balanced_sum(terms)
    }

    fn rational(view: AtomView<'_>) -> Result<Rational, BridgeError> {
        match view {
            AtomView::Num(num) => match num.get_coeff_view() {
                CoefficientView::Natural(n, d, 0, _) => {
                    Ok(Rational::new(i128::from(n), i128::from(d)))
                }
                // A rational beyond 64 bits: read it from its decimal form `n` or `n/d`.
                CoefficientView::Large(..) => {
                    let text = view.to_string();
                    let (n, d) = text.split_once('/').unwrap_or((text.as_str(), "1"));
                    let digits = |s: &str| {
                        let s = s.trim();
                        let body = s.strip_prefix('-').unwrap_or(s);
                        !body.is_empty() && body.bytes().all(|b| b.is_ascii_digit())
                    };
                    if !digits(n) || !digits(d) {
                        return Err(format!("unsupported number `{view}` in a derivation").into());
                    }
                    match (n.trim().parse::<i128>(), d.trim().parse::<i128>()) {
                        (Ok(n), Ok(d)) if d != 0 => Ok(Rational::new(n, d)),
                        _ => Err(TooLarge::Coefficient.into()),
                    }
                }
                _ => Err(format!("unsupported number `{view}` in a derivation").into()),
            },
            _ => Err(format!("expected a number, found `{view}`").into()),
        }
    }

    /// The integer angle `Σ aₖ qₖ` of a trigonometric argument.
    fn linear_angle(&self, view: AtomView<'_>) -> Result<Angle, BridgeError> {
        let mut a = vec![0i32; self.n];
        let mut add_term = |t: AtomView<'_>| -> Result<(), BridgeError> {
            let (coeff, var) = match t {
                AtomView::Var(v) => (1, v.get_symbol()),
                AtomView::Num(_) if t.is_zero() => return Ok(()),
                AtomView::Mul(m) => {
                    let mut coeff = None;
                    let mut var = None;
                    for f in m.iter() {
                        match f {
                            AtomView::Num(_) => coeff = Some(Self::rational(f)?),
                            AtomView::Var(v) if var.is_none() => var = Some(v.get_symbol()),
                            _ => return Err(format!("non-linear angle `{view}`").into()),
                        }
                    }
                    let coeff = coeff.unwrap_or_else(Rational::one);
                    let var = var.ok_or_else(|| format!("constant term in angle `{view}`"))?;
                    if !coeff.is_integer() {
                        return Err(format!("non-integer angle coefficient in `{view}`").into());
                    }
                    let c = i32::try_from(*coeff.numer())
                        .map_err(|_| format!("angle coefficient too large in `{view}`"))?;
                    (c, var)
                }
                _ => return Err(format!("unsupported angle `{view}`").into()),
            };
            let k = *self
                .angle_of
                .get(&var)
                .ok_or_else(|| format!("`{view}` is not an angle over the joint coordinates"))?;
            a[k] += coeff;
            Ok(())
        };
        match view {
            AtomView::Add(sum) => {
                for t in sum.iter() {
                    add_term(t)?;
                }
            }
            other => add_term(other)?,
        }
        Ok(Angle(a))
    }

    /// The canonical form of a Symbolica expression built from armdyn's symbols, `sin`, `cos`,
    /// sums, products and non-negative integer powers.
    fn canonical(&self, view: AtomView<'_>) -> Result<TrigPoly, BridgeError> {
        let n = self.n;
        match view {
            AtomView::Num(_) => Ok(TrigPoly::constant(n, Self::rational(view)?)),
            AtomView::Var(v) => {
                let s = v.get_symbol();
                match self.var_of.get(&s) {
                    Some(&var) => Ok(TrigPoly::term(
                        n,
                        Rational::one(),
                        Trig::One,
                        Monomial::var(var, 1),
                    )),
                    None => Err(format!("unexpected symbol `{view}` outside sin/cos").into()),
                }
            }
            AtomView::Fun(f) => {
                let s = f.get_symbol();
                if f.get_nargs() != 1 || (s != Symbol::SIN && s != Symbol::COS) {
                    return Err(format!("unexpected function `{view}`").into());
                }
                let a = self.linear_angle(f.get(0))?;
                let (sign, t) = if s == Symbol::COS {
                    Trig::cos(a)
                } else {
                    match Trig::sin(a) {
                        Some(st) => st,
                        None => return Ok(TrigPoly::zero(n)),
                    }
                };
                Ok(TrigPoly::term(
                    n,
                    Rational::from(i128::from(sign)),
                    t,
                    Monomial::default(),
                ))
            }
            AtomView::Pow(p) => {
                let (base, exp) = p.get_base_exp();
                let e = Self::rational(exp)?;
                if !e.is_integer() || *e.numer() < 0 || *e.numer() > 64 {
                    return Err(format!("unsupported power `{view}`").into());
                }
                let b = self.canonical(base)?;
                let mut out = TrigPoly::constant(n, Rational::one());
                for _ in 0..*e.numer() {
                    out = out.try_mul(&b, self.max_terms)?;
                }
                Ok(out)
            }
            AtomView::Mul(m) => {
                let mut out = TrigPoly::constant(n, Rational::one());
                for f in m.iter() {
                    out = out.try_mul(&self.canonical(f)?, self.max_terms)?;
                }
                Ok(out)
            }
            AtomView::Add(a) => {
                // Accumulated in place: adding each summand costs its own size, so a sum of
                // N terms takes O(N log N), not the O(N²) of copying the partial sum each time.
                let mut out = TrigPoly::zero(n);
                for t in a.iter() {
                    out.try_add_scaled(&self.canonical(t)?, Rational::one())?;
                    if out.len() > self.max_terms {
                        return Err(TooLarge::Terms(self.max_terms).into());
                    }
                }
                Ok(out)
            }
        }
    }

    /// The total time derivative `dF/dt = Σₖ (∂F/∂qₖ) q̇ₖ + (∂F/∂q̇ₖ) q̈ₖ`, treating `q`, `q̇`
    /// and `q̈` as independent symbols (an angle inside `cos`/`sin` or a displacement alike).
    fn time_derivative(&self, f: &Atom) -> Atom {
        let mut out = Atom::num(0);
        for k in 0..self.n {
            let (qd, qdd) = self.rates[k];
            out = out
                + f.derivative(self.coords[k]) * self.var(qd)
                + f.derivative(self.vars[qd as usize]) * self.var(qdd);
        }
        out
    }

    /// `Qⱼ = d/dt ∂L/∂q̇ⱼ − ∂L/∂qⱼ + ∂R/∂q̇ⱼ` of `L = T − U` and `R`, in canonical form; the
    /// reporter hears `first_step + j + 1` after each force.
    fn forces(
        &self,
        kinetic: &Atom,
        potential: &Atom,
        dissipation: &Atom,
        reporter: &Reporter,
        first_step: usize,
    ) -> Result<Vec<TrigPoly>, BridgeError> {
        let lagrangian = kinetic - potential;
        let mut forces = Vec::with_capacity(self.n);
        for j in 0..self.n {
            let qd = self.vars[self.rates[j].0 as usize];
            let momentum = lagrangian.derivative(qd);
            let q = self.time_derivative(&momentum) - lagrangian.derivative(self.coords[j])
                + dissipation.derivative(qd);
            forces.push(self.canonical(q.as_view())?);
            reporter.report(first_step + j + 1, "generalized forces");
        }
        Ok(forces)
    }
}

/// `Σ terms`, added in a balanced tree: each level merges sums of equal size, so `N` terms take
/// `O(N log N)` where adding them one by one to a growing sum takes `O(N²)`.
fn balanced_sum(mut terms: Vec<Atom>) -> Atom {
    if terms.is_empty() {
        return Atom::num(0);
    }
    while terms.len() > 1 {
        let mut next = Vec::with_capacity(terms.len().div_ceil(2));
        let mut it = terms.into_iter();
        while let Some(a) = it.next() {
            next.push(match it.next() {
                Some(b) => a + b,
                None => a,
            });
        }
        terms = next;
    }
    terms.pop().unwrap_or_else(|| Atom::num(0))
}

/// What the Euler–Lagrange step needs: the kinematics in canonical form.
pub(crate) struct LagrangeInput {
    pub symbols: Symbols,
    pub com_x: Vec<TrigPoly>,
    pub com_y: Vec<TrigPoly>,
    pub link_angles: Vec<Angle>,
    pub hang_depths: Vec<TrigPoly>,
    /// For each joint, the link whose absolute rate is subtracted to get the joint's relative
    /// rate (`None` for the first joint or relative coordinates).
    pub joint_rates: Vec<Angle>,
}

/// The Euler–Lagrange step's results, in canonical form.
pub(crate) struct LagrangeOutput {
    /// `Qⱼ = d/dt ∂L/∂q̇ⱼ − ∂L/∂qⱼ + ∂R/∂q̇ⱼ`.
    pub forces: Vec<TrigPoly>,
    /// Kinetic energy `T`.
    pub kinetic: TrigPoly,
    /// Potential energy `U`, zero when hanging at `q = 0`.
    pub potential: TrigPoly,
    /// Rayleigh dissipation `R = ½ Σ bⱼ ωⱼ²`.
    pub dissipation: TrigPoly,
}

/// Forms `T`, `U`, `R` and the generalized forces with Symbolica.
pub(crate) fn euler_lagrange(
    input: &LagrangeInput,
    reporter: &Reporter,
) -> Result<LagrangeOutput, BridgeError> {
    let symbols = &input.symbols;
    let b = Bridge::new(symbols, usize::MAX)?;
    let n = b.n;
    let half = Atom::num((1, 2));

    // Kinetic energy T = Σ ½ mᵢ (ẋᵢ² + ẏᵢ²) + ½ Iᵢ φ̇ᵢ², with ẋ = Σₖ ∂x/∂qₖ q̇ₖ.
    let mut kinetic = Atom::num(0);
    for i in 0..n {
        let x = b.to_atom(&input.com_x[i]);
        let y = b.to_atom(&input.com_y[i]);
        let xd = b.time_derivative(&x);
        let yd = b.time_derivative(&y);
        let rate = b.to_atom(&rate_poly(symbols, &input.link_angles[i]));
        let m = b.var(symbols.param(ParameterKind::Mass, i));
        let inertia = b.var(symbols.param(ParameterKind::Inertia, i));
        kinetic = kinetic + &half * m * (&xd * &xd + &yd * &yd) + &half * inertia * (&rate * &rate);
    }
    // Canonical T: sin² + cos² collapses here, as `simplify(T)` does in the lecture.
    let kinetic_c = b.canonical(kinetic.as_view())?;
    let kinetic = b.to_atom(&kinetic_c);
    reporter.report(1, "kinetic energy");

    // Potential energy U = Σ mᵢ g (hᵢ + yᵢ), zero in the hanging configuration.
    let g = b.var(symbols.gravity());
    let mut potential = Atom::num(0);
    for i in 0..n {
        let m = b.var(symbols.param(ParameterKind::Mass, i));
        let h = b.to_atom(&input.hang_depths[i]);
        let y = b.to_atom(&input.com_y[i]);
        potential += m * &g * (h + y);
    }
    let potential_c = b.canonical(potential.as_view())?;
    let potential = b.to_atom(&potential_c);
    reporter.report(2, "potential energy");

    // Rayleigh dissipation R = ½ Σ bⱼ ωⱼ² over the damped rates ωⱼ (joint or link rates).
    let mut dissipation = Atom::num(0);
    for (j, rate) in input.joint_rates.iter().enumerate() {
        let bj = b.var(symbols.param(ParameterKind::Damping, j));
        let w = b.to_atom(&rate_poly(symbols, rate));
        dissipation += &half * bj * (&w * &w);
    }
    let dissipation_c = b.canonical(dissipation.as_view())?;
    reporter.report(3, "dissipation");

    // Qⱼ = d/dt ∂L/∂q̇ⱼ − ∂L/∂qⱼ + ∂R/∂q̇ⱼ.
    let forces = b.forces(&kinetic, &potential, &dissipation, reporter, 3)?;
    Ok(LagrangeOutput {
        forces,
        kinetic: kinetic_c,
        potential: potential_c,
        dissipation: dissipation_c,
    })
}

/// `Qⱼ = d/dt ∂L/∂q̇ⱼ − ∂L/∂qⱼ + ∂R/∂q̇ⱼ` of energies given in canonical form over `symbols`
/// (with Symbolica, on its thread), each polynomial of the result bounded by `max_terms`.
pub(crate) fn forces_of_energies(
    symbols: &dyn SymbolTable,
    energies: [&TrigPoly; 3],
    max_terms: usize,
    reporter: &Reporter,
    first_step: usize,
) -> Result<Vec<TrigPoly>, BridgeError> {
    let b = Bridge::new(symbols, max_terms)?;
    let [t, u, r] = energies.map(|e| b.to_atom(e));
    b.forces(&t, &u, &r, reporter, first_step)
}

/// The rate `Σₖ aₖ q̇ₖ` of an angle `Σₖ aₖ qₖ`, as a polynomial in the velocities.
pub(crate) fn rate_poly(symbols: &Symbols, a: &Angle) -> TrigPoly {
    let mut p = TrigPoly::zero(symbols.n());
    for (k, &c) in a.0.iter().enumerate() {
        p.add_term(
            Rational::from(i128::from(c)),
            Trig::One,
            Monomial::var(symbols.velocity(k), 1),
        );
    }
    p
}
