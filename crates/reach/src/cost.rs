//! The criteria of optimal reaching and their weighted sums.

use core::fmt;

use crate::ReachError;

/// One optimality criterion of a reaching movement of duration `T`, with its discretization on
/// the `M + 1` uniform collocation points `tₖ = kT/M` (`Δt = T/M`), where the torques
/// `τₖ = M(qₖ) q̈ₖ + C(qₖ, q̇ₖ) + G(qₖ) + D(q̇ₖ)` come from inverse dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Criterion {
    /// Minimum torque change (Uno, Kawato & Suzuki 1989): `½ ∫₀ᵀ Σᵢ (dτᵢ/dt)² dt`,
    /// discretized on `M` uniform intervals of width `Δt` as `½ Σₖ |τₖ₊₁ − τₖ|² / Δt`
    /// (residuals `rₖ = (τₖ₊₁ − τₖ)/√Δt`), the midpoint rule for `τ̇`, second-order accurate.
    TorqueChange,
    /// Minimum torque: `½ ∫₀ᵀ Σᵢ τᵢ² dt`, discretized by the trapezoidal rule
    /// `½ Σₖ wₖ |τₖ|²` (`wₖ = Δt`, `Δt/2` at the ends; residuals `rₖ = √wₖ τₖ`).
    Torque,
    /// Minimum mechanical energy: `∫₀ᵀ Σᵢ |τᵢ q̇ᵢ| dt`, the work of every joint counted
    /// positive whether the actuator does it or absorbs it. `|p|` is smoothed to
    /// `√(p² + δ²) − δ` (δ = [`OptimizeOptions::energy_smoothing`](crate::OptimizeOptions),
    /// in W; the smoothed cost is below the exact one by at most `N δ T`), so that the cost is
    /// twice differentiable; trapezoidal rule over the collocation points.
    Energy,
    /// Minimum hand jerk: `½ ∫₀ᵀ |x⃛|² dt` of the hand `x = H(q)`, the jerk by third
    /// differences of the hand positions at the collocation points,
    /// `x⃛ ≈ (xₖ₊₃ − 3xₖ₊₂ + 3xₖ₊₁ − xₖ)/Δt³` (second order at `tₖ + 3Δt/2`), summed with
    /// weight `Δt` over `k = 0 … M − 3`. Its exact minimizer for a rest-to-rest reach is the
    /// straight line with the quintic profile ([`MinimumJerkPath`](crate::MinimumJerkPath)),
    /// which [`ReachProblem::minimum_jerk`](crate::ReachProblem::minimum_jerk) gives in closed
    /// form; this term is for weighted sums with the dynamic criteria and for joint-space
    /// problems.
    HandJerk,
    /// Minimum muscle activation (muscle-driven arms, [`optimize_muscles`](crate::optimize_muscles)):
    /// `(1/p) ∫₀ᵀ Σᵢ aᵢᵖ dt` over the muscles' activations `aᵢ ∈ [0, 1]` (`p` =
    /// [`MuscleOptions::exponent`](crate::MuscleOptions), 2 by default: `½ ∫ Σ a²`), trapezoidal
    /// rule; at each collocation point it is static optimization's cost.
    Activation,
    /// Minimum muscle force: `½ ∫₀ᵀ Σᵢ Fᵢ² dt` of the tendon forces, N, trapezoidal rule.
    MuscleForce,
    /// Minimum activation change: `½ ∫₀ᵀ Σᵢ ȧᵢ² dt`, discretized as
    /// `½ Σₖ |aₖ₊₁ − aₖ|² / Δt` (the midpoint rule, as [`TorqueChange`](Self::TorqueChange)).
    /// Alone it leaves a co-contraction that stays constant nearly free; combine it with
    /// [`Activation`](Self::Activation) for a unique optimum.
    ActivationChange,
}

impl Criterion {
    /// Every criterion.
    pub const ALL: [Criterion; 7] = [
        Criterion::Torque,
        Criterion::TorqueChange,
        Criterion::Energy,
        Criterion::HandJerk,
        Criterion::Activation,
        Criterion::MuscleForce,
        Criterion::ActivationChange,
    ];

    /// The criteria of muscle-driven arms, which need the muscles' activations.
    pub const MUSCLE: [Criterion; 3] = [
        Criterion::Activation,
        Criterion::MuscleForce,
        Criterion::ActivationChange,
    ];

    /// Whether the criterion is one of the muscles' ([`MUSCLE`](Self::MUSCLE)).
    pub fn is_muscle(self) -> bool {
        Criterion::MUSCLE.contains(&self)
    }

    /// The name used in cost expressions: `torque`, `torque-change`, `energy`, `hand-jerk`,
    /// `activation`, `muscle-force`, `activation-change`.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Torque => "torque",
            Criterion::TorqueChange => "torque-change",
            Criterion::Energy => "energy",
            Criterion::HandJerk => "hand-jerk",
            Criterion::Activation => "activation",
            Criterion::MuscleForce => "muscle-force",
            Criterion::ActivationChange => "activation-change",
        }
    }

    /// The criterion of a name of [`name`](Self::name) (also `jerk` for `hand-jerk`).
    pub fn from_name(name: &str) -> Option<Criterion> {
        match name {
            "jerk" => Some(Criterion::HandJerk),
            _ => Criterion::ALL.into_iter().find(|c| c.name() == name),
        }
    }

    /// The unit of the criterion's cost.
    pub fn unit(self) -> &'static str {
        match self {
            Criterion::Torque => "(N·m)²·s",
            Criterion::TorqueChange => "(N·m)²/s",
            Criterion::Energy => "J",
            Criterion::HandJerk => "m²/s⁵",
            Criterion::Activation => "s",
            Criterion::MuscleForce => "N²·s",
            Criterion::ActivationChange => "1/s",
        }
    }

    /// How many spline control points each end fixes: three (`q`, `q̇ = 0`, `q̈ = 0`) for the
    /// criteria with a derivative of the acceleration (torque change, jerk, and activation
    /// change, the muscles' counterpart of torque change), two (`q`, `q̇ = 0`) for the others,
    /// whose optimum has a jump of `q̈` (hence `τ`) at the ends.
    pub(crate) fn fixed_ends(self) -> usize {
        match self {
            Criterion::TorqueChange | Criterion::HandJerk | Criterion::ActivationChange => 3,
            Criterion::Torque
            | Criterion::Energy
            | Criterion::Activation
            | Criterion::MuscleForce => 2,
        }
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A weighted sum `Σ wᵢ Jᵢ` of distinct [`Criterion`]s, every weight positive and finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    terms: Vec<(Criterion, f64)>,
}

impl Cost {
    /// The weighted sum of `terms`.
    ///
    /// # Errors
    /// [`ReachError::InvalidCost`] for no terms, a weight that is not positive and finite, or a
    /// criterion given twice.
    pub fn new(terms: &[(Criterion, f64)]) -> Result<Cost, ReachError> {
        if terms.is_empty() {
            return Err(ReachError::InvalidCost("the cost has no terms".into()));
        }
        let mut sorted: Vec<(Criterion, f64)> = Vec::with_capacity(terms.len());
        for &(c, w) in terms {
            if !(w.is_finite() && w > 0.0) {
                return Err(ReachError::InvalidCost(format!(
                    "the weight of `{c}` is {}; weights must be positive and finite",
                    armdyn_model::human(w)
                )));
            }
            if sorted.iter().any(|(s, _)| *s == c) {
                return Err(ReachError::InvalidCost(format!("`{c}` is given twice")));
            }
            sorted.push((c, w));
        }
        sorted.sort_by_key(|(c, _)| *c);
        Ok(Cost { terms: sorted })
    }

    /// Parses `torque-change=1,energy=0.1` (a bare name has weight 1).
    ///
    /// # Errors
    /// [`ReachError::InvalidCost`] naming the term that is not `NAME` or `NAME=WEIGHT` with a
    /// known name and a positive weight, and as [`new`](Self::new).
    pub fn parse(text: &str) -> Result<Cost, ReachError> {
        let mut terms = Vec::new();
        for part in text.split(',') {
            let part = part.trim();
            let (name, weight) = match part.split_once('=') {
                Some((n, w)) => {
                    let w: f64 = w.trim().parse().map_err(|_| {
                        ReachError::InvalidCost(format!(
                            "`{part}`: the weight `{}` is not a number",
                            w.trim()
                        ))
                    })?;
                    (n.trim(), w)
                }
                None => (part, 1.0),
            };
            let criterion = Criterion::from_name(name).ok_or_else(|| {
                ReachError::InvalidCost(format!(
                    "`{part}`: unknown criterion `{name}`; the criteria are {}",
                    Criterion::ALL.map(Criterion::name).join(", ")
                ))
            })?;
            terms.push((criterion, weight));
        }
        Cost::new(&terms)
    }

    /// The terms, in the order of [`Criterion`].
    pub fn terms(&self) -> &[(Criterion, f64)] {
        &self.terms
    }

    /// The weight of `criterion` (0 if it is not a term).
    pub fn weight(&self, criterion: Criterion) -> f64 {
        self.terms
            .iter()
            .find(|(c, _)| *c == criterion)
            .map_or(0.0, |(_, w)| *w)
    }

    /// The single criterion of a cost with one term of weight 1.
    pub fn single(&self) -> Option<Criterion> {
        match self.terms.as_slice() {
            [(c, w)] if *w == 1.0 => Some(*c),
            _ => None,
        }
    }

    /// Whether a term is a muscle criterion.
    pub fn needs_muscles(&self) -> bool {
        self.terms.iter().any(|(c, _)| c.is_muscle())
    }

    /// Control points fixed at each end of the joint spline: the most any term needs.
    pub(crate) fn fixed_ends(&self) -> usize {
        self.terms
            .iter()
            .map(|(c, _)| c.fixed_ends())
            .max()
            .unwrap_or(2)
    }
}

impl From<Criterion> for Cost {
    fn from(c: Criterion) -> Cost {
        Cost {
            terms: vec![(c, 1.0)],
        }
    }
}

impl fmt::Display for Cost {
    /// `torque-change=1,energy=0.1`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (c, w)) in self.terms.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{c}={}", armdyn_model::human(*w))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_parse_and_print() {
        let c = Cost::parse("torque-change=1, energy=0.1").unwrap();
        assert_eq!(
            c.terms(),
            &[(Criterion::TorqueChange, 1.0), (Criterion::Energy, 0.1)]
        );
        assert_eq!(c.to_string(), "torque-change=1,energy=0.1");
        assert_eq!(c.fixed_ends(), 3);
        assert_eq!(
            Cost::parse("torque").unwrap().single(),
            Some(Criterion::Torque)
        );
        assert_eq!(Cost::parse("energy,torque=2").unwrap().fixed_ends(), 2);
        let m = Cost::parse("activation=1,torque-change=0.1").unwrap();
        assert!(m.needs_muscles() && !c.needs_muscles());
        assert_eq!(m.to_string(), "torque-change=0.1,activation=1");
        assert_eq!(Cost::parse("muscle-force").unwrap().fixed_ends(), 2);
        assert_eq!(Cost::parse("activation-change").unwrap().fixed_ends(), 3);
        for (bad, says) in [
            ("torque=0", "positive"),
            ("torque=-1", "positive"),
            ("torque=x", "not a number"),
            ("speed=1", "unknown criterion `speed`"),
            ("torque,torque=2", "twice"),
            ("torque=inf", "positive"),
        ] {
            let e = Cost::parse(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
