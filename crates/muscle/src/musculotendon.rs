//! The De Groote et al. (2016) musculotendon, as `sympy.physics.biomechanics`'s
//! `MusculotendonDeGroote2016` formulates it, with constant-thickness pennation.
//!
//! Geometry: the fibre of length `lᴹ` meets the tendon at the pennation angle `α`, and its
//! thickness `h = lᴹ_opt sin α_opt` stays constant, so `lᴹ sin α = h` and the musculotendon
//! length along its path is `lᴹᵀ = lᵀ + lᴹ cos α`. The tendon force (the force the path
//! transmits, positive in tension) is `Fᵀ = Fᴹ cos α` (with a rigid tendon SymPy, and so
//! armdyn, projects with `cos α_opt` instead; see [`MusculotendonDeGroote2016::rigid_tendon`]).

use nalgebra::RealField;
use thiserror::Error;

use crate::c;
use crate::curves::DeGroote2016Curves;

/// The parameters of one musculotendon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MusculotendonParams {
    /// Peak isometric force Fᴹ_max, N (> 0).
    pub max_isometric_force: f64,
    /// Optimal fibre length lᴹ_opt, m (> 0).
    pub optimal_fiber_length: f64,
    /// Tendon slack length lᵀ_slack, m (> 0).
    pub tendon_slack_length: f64,
    /// Maximal fibre contraction velocity in optimal fibre lengths per second (> 0; 10 by
    /// default), so that `vᴹ_max = v_max · lᴹ_opt` m/s. (SymPy's `maximal_fiber_velocity` is
    /// `vᴹ_max` itself, in m/s; its `with_defaults` puts 10 there.)
    pub max_contraction_velocity: f64,
    /// Pennation angle at optimal fibre length α_opt, rad (in `[0, π/2)`; 0 by default).
    pub optimal_pennation_angle: f64,
    /// Fibre damping coefficient β of the rigid-tendon formulation (≥ 0; 0.1 by default).
    pub fiber_damping: f64,
}

impl MusculotendonParams {
    /// The parameters with the published defaults for `v_max`, `α_opt` and `β`.
    pub fn new(
        max_isometric_force: f64,
        optimal_fiber_length: f64,
        tendon_slack_length: f64,
    ) -> Self {
        MusculotendonParams {
            max_isometric_force,
            optimal_fiber_length,
            tendon_slack_length,
            max_contraction_velocity: 10.0,
            optimal_pennation_angle: 0.0,
            fiber_damping: 0.1,
        }
    }

    /// Every parameter that is out of its range, by name.
    pub fn problems(&self) -> Vec<ParamProblem> {
        let mut out = Vec::new();
        let mut check = |name: &'static str, value: f64, ok: bool, range: &'static str| {
            if !ok {
                out.push(ParamProblem { name, value, range });
            }
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        check(
            "max_isometric_force",
            self.max_isometric_force,
            positive(self.max_isometric_force),
            "> 0 N",
        );
        check(
            "optimal_fiber_length",
            self.optimal_fiber_length,
            positive(self.optimal_fiber_length),
            "> 0 m",
        );
        check(
            "tendon_slack_length",
            self.tendon_slack_length,
            positive(self.tendon_slack_length),
            "> 0 m",
        );
        check(
            "max_contraction_velocity",
            self.max_contraction_velocity,
            positive(self.max_contraction_velocity),
            "> 0 optimal fibre lengths per second",
        );
        let a = self.optimal_pennation_angle;
        check(
            "optimal_pennation_angle",
            a,
            a.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&a),
            "in [0, π/2) rad",
        );
        let b = self.fiber_damping;
        check("fiber_damping", b, b.is_finite() && b >= 0.0, "≥ 0");
        out
    }
}

/// A parameter out of its range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamProblem {
    /// The field's name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// The range it must lie in, with its unit.
    pub range: &'static str,
}

/// Why a musculotendon has no force at a state.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MuscleError {
    /// Rigid tendon: the path is not longer than the tendon, so the fibre has no length along it.
    #[error(
        "the musculotendon length {length} m is not longer than the tendon slack length {slack} m: the fibre has no length along the path"
    )]
    ShorterThanTendon { length: String, slack: String },
    /// Elastic tendon: the fibre is not longer than its thickness `lᴹ_opt sin α_opt`, so its
    /// pennation angle is undefined.
    #[error(
        "the normalized fibre length {fiber} is not above sin α_opt = {sin_alpha}: the pennation angle is undefined"
    )]
    FiberTooShort { fiber: String, sin_alpha: String },
    /// Elastic tendon: the explicit fibre-length formulation divides by `a · f̃ᴹ_act(l̃ᴹ)`,
    /// which is zero (SymPy's formulation needs a positive activation).
    #[error(
        "the activation times the active force–length value, {value}, is not positive: the elastic-tendon fibre velocity is undefined (keep the activation above 0)"
    )]
    NoActiveForce { value: String },
    /// A state or result that is not a finite number.
    #[error("the musculotendon {what} is not finite ({value})")]
    NotFinite { what: &'static str, value: String },
}

/// The rigid-tendon musculotendon at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidTendonState<T> {
    /// Fibre length lᴹ, m.
    pub fiber_length: T,
    /// cos α of the pennation angle.
    pub cos_pennation: T,
    /// Normalized fibre velocity ṽᴹ = vᴹ / vᴹ_max (positive lengthening).
    pub normalized_fiber_velocity: T,
    /// Fibre force Fᴹ = Fᴹ_max (a f̃ᴹ_act f̃ᴹ_v + f̃ᴹ_pas + β ṽᴹ), N.
    pub fiber_force: T,
    /// Tendon force Fᵀ = Fᴹ cos α_opt along the path, N (positive in tension; see
    /// [`MusculotendonDeGroote2016::rigid_tendon`] for the angle).
    pub tendon_force: T,
}

/// The elastic-tendon musculotendon at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticTendonRate<T> {
    /// Normalized tendon length l̃ᵀ = (lᴹᵀ − lᴹ cos α) / lᵀ_slack.
    pub normalized_tendon_length: T,
    /// Tendon force Fᵀ = Fᴹ_max f̃ᵀ(l̃ᵀ), N (slightly negative near slack length, unclipped).
    pub tendon_force: T,
    /// The state's rate, d l̃ᴹ/dt, 1/s.
    pub normalized_fiber_length_rate: T,
}

/// A rigid tendon's fibre at musculotendon length `lᴹᵀ` and lengthening velocity `v`: the
/// fibre's projection on the tendon `x = lᴹᵀ − lᵀ_s`, its length `lᴹ = √(x² + h²)` at the
/// constant thickness `h = lᴹ_opt sin α_opt`, `cos α = x / lᴹ`, and the normalized
/// `ṽᴹ = v cos α / (v_max lᴹ_opt)` and `l̃ᴹ = lᴹ / lᴹ_opt`.
pub(crate) struct RigidFiber<T> {
    pub activation: T,
    pub fiber_length: T,
    pub cos_pennation: T,
    pub v: T,
    pub l: T,
}

impl<T: RealField + Copy> RigidFiber<T> {
    /// # Errors
    ///
    /// Non-finite `length`, `velocity` or `activation` (checked in that order, and returned
    /// as given), and [`MuscleError::ShorterThanTendon`] when
    /// `x ≤ 0` or `lᴹ ≤ minimum_fiber_length` (m).
    pub(crate) fn new(
        p: &MusculotendonParams,
        length: T,
        velocity: T,
        activation: T,
        minimum_fiber_length: f64,
    ) -> Result<Self, MuscleError> {
        let length = finite("length", length)?;
        let velocity = finite("lengthening velocity", velocity)?;
        let activation = finite("activation", activation)?;
        let l_opt = c::<T>(p.optimal_fiber_length);
        let x = length - c(p.tendon_slack_length);
        let h = l_opt * c::<T>(p.optimal_pennation_angle.sin());
        let fiber_length = (x * x + h * h).sqrt();
        if x <= T::zero() || fiber_length <= c(minimum_fiber_length) {
            return Err(MuscleError::ShorterThanTendon {
                length: format!("{length}"),
                slack: format!("{}", p.tendon_slack_length),
            });
        }
        let cos_pennation = x / fiber_length;
        Ok(RigidFiber {
            activation,
            fiber_length,
            cos_pennation,
            v: velocity * cos_pennation / (c::<T>(p.max_contraction_velocity) * l_opt),
            l: fiber_length / l_opt,
        })
    }
}

/// A De Groote (2016) musculotendon: its parameters and curves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MusculotendonDeGroote2016 {
    pub params: MusculotendonParams,
    pub curves: DeGroote2016Curves,
}

/// `x` itself when finite, else [`MuscleError::NotFinite`] naming `what`.
pub(crate) fn finite<T: RealField + Copy>(what: &'static str, x: T) -> Result<T, MuscleError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(MuscleError::NotFinite {
            what,
            value: format!("{x}"),
        })
    }
}

impl MusculotendonDeGroote2016 {
    /// The musculotendon with the published curves.
    pub fn new(params: MusculotendonParams) -> Self {
        MusculotendonDeGroote2016 {
            params,
            curves: DeGroote2016Curves::default(),
        }
    }

    /// Rigid tendon (`lᵀ = lᵀ_slack`): with `x = lᴹᵀ − lᵀ_slack > 0`,
    /// `lᴹ = √(x² + h²)`, `cos α = x / lᴹ`, `vᴹ = vᴹᵀ cos α`, `ṽᴹ = vᴹ / (v_max lᴹ_opt)`,
    /// `Fᴹ = Fᴹ_max (a f̃ᴹ_act(lᴹ/lᴹ_opt) f̃ᴹ_v(ṽᴹ) + f̃ᴹ_pas(lᴹ/lᴹ_opt) + β ṽᴹ)` and
    /// `Fᵀ = Fᴹ cos α_opt`, for the musculotendon length `lᴹᵀ` (m), its lengthening rate `vᴹᵀ`
    /// (m/s) and the activation `a`.
    ///
    /// The tendon force projects the fibre force with the pennation angle at optimal length,
    /// `cos α_opt`, while the fibre velocity uses the angle at the state, `cos α`: that is how
    /// SymPy's `MusculotendonDeGroote2016` formulates its rigid tendon (the elastic formulation
    /// uses `cos α` for both). Without pennation (the default) the two agree.
    pub fn rigid_tendon<T: RealField + Copy>(
        &self,
        length: T,
        velocity: T,
        activation: T,
    ) -> Result<RigidTendonState<T>, MuscleError> {
        let p = &self.params;
        let RigidFiber {
            activation,
            fiber_length,
            cos_pennation,
            v,
            l,
        } = RigidFiber::new(p, length, velocity, activation, 0.0)?;
        let k = &self.curves;
        let normalized = activation * k.active.value(l) * k.velocity.value(v)
            + k.passive.value(l)
            + c::<T>(p.fiber_damping) * v;
        let fiber_force = finite("fibre force", c::<T>(p.max_isometric_force) * normalized)?;
        let tendon_force = fiber_force * c::<T>(p.optimal_pennation_angle.cos());
        Ok(RigidTendonState {
            fiber_length,
            cos_pennation,
            normalized_fiber_velocity: v,
            fiber_force,
            tendon_force,
        })
    }

    /// The normalized fibre length `l̃ᴹ` at which an elastic-tendon musculotendon of length
    /// `lᴹᵀ` is in static equilibrium at activation `a` (fibre at rest, `ṽᴹ = 0`):
    /// `f̃ᵀ(l̃ᵀ) = cos α (a f̃ᴹ_act(l̃ᴹ) f̃ᴹ_v(0) + f̃ᴹ_pas(l̃ᴹ))`, found by bisection between the
    /// fibre's thickness (`l̃ᴹ = sin α_opt`, the tendon at its longest) and the whole path
    /// (`lᵀ = 0`). This is how OpenSim initializes compliant-tendon muscles.
    ///
    /// # Errors
    ///
    /// [`MuscleError::ShorterThanTendon`] when even the slack tendon cannot be balanced (the
    /// path is so short that the tendon pushes at every fibre length), and non-finite inputs.
    pub fn equilibrium_fiber_length(
        &self,
        length: f64,
        activation: f64,
    ) -> Result<f64, MuscleError> {
        let p = &self.params;
        let length = finite("length", length)?;
        let activation = finite("activation", activation)?;
        let k = &self.curves;
        let sin_alpha = p.optimal_pennation_angle.sin();
        let imbalance = |l: f64| {
            let along = p.optimal_fiber_length * (l * l - sin_alpha * sin_alpha).sqrt();
            let cos_alpha = along / (p.optimal_fiber_length * l);
            let tendon = k.tendon.value((length - along) / p.tendon_slack_length);
            tendon
                - cos_alpha
                    * (activation * k.active.value(l) * k.velocity.value(0.0) + k.passive.value(l))
        };
        let mut lo = sin_alpha + 1e-9;
        let mut hi = ((length / p.optimal_fiber_length).powi(2) + sin_alpha * sin_alpha).sqrt();
        if !(imbalance(lo) > 0.0 && imbalance(hi) < 0.0) {
            return Err(MuscleError::ShorterThanTendon {
                length: format!("{length}"),
                slack: format!("{}", p.tendon_slack_length),
            });
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if imbalance(mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Elastic tendon, SymPy's explicit fibre-length formulation: the state is the normalized
    /// fibre length `l̃ᴹ`. With `lᴹ cos α = √((lᴹ_opt l̃ᴹ)² − h²)`,
    /// `l̃ᵀ = (lᴹᵀ − lᴹ cos α) / lᵀ_slack`, `f̃ᵀ = f̃ᵀ(l̃ᵀ)`, the fibre's force balance
    /// `f̃ᵀ / cos α = a f̃ᴹ_act(l̃ᴹ) f̃ᴹ_v(ṽᴹ) + f̃ᴹ_pas(l̃ᴹ)` (no damping) gives
    /// `ṽᴹ = (f̃ᴹ_v)⁻¹((f̃ᵀ / cos α − f̃ᴹ_pas) / (a f̃ᴹ_act))` and
    /// `d l̃ᴹ/dt = v_max ṽᴹ` (in optimal lengths per second), `Fᵀ = Fᴹ_max f̃ᵀ`.
    pub fn elastic_tendon<T: RealField + Copy>(
        &self,
        length: T,
        normalized_fiber_length: T,
        activation: T,
    ) -> Result<ElasticTendonRate<T>, MuscleError> {
        let p = &self.params;
        let length = finite("length", length)?;
        let l = finite("normalized fibre length", normalized_fiber_length)?;
        let activation = finite("activation", activation)?;
        let sin_alpha = c::<T>(p.optimal_pennation_angle.sin());
        if l <= sin_alpha {
            return Err(MuscleError::FiberTooShort {
                fiber: format!("{l}"),
                sin_alpha: format!("{sin_alpha}"),
            });
        }
        let l_opt = c::<T>(p.optimal_fiber_length);
        let along = l_opt * (l * l - sin_alpha * sin_alpha).sqrt();
        let cos_pennation = along / (l_opt * l);
        let k = &self.curves;
        let normalized_tendon_length = (length - along) / c(p.tendon_slack_length);
        let tendon = k.tendon.value(normalized_tendon_length);
        let drive = activation * k.active.value(l);
        if drive <= T::zero() {
            return Err(MuscleError::NoActiveForce {
                value: format!("{drive}"),
            });
        }
        let v = k
            .velocity
            .inverse((tendon / cos_pennation - k.passive.value(l)) / drive);
        let rate = finite("fibre length rate", c::<T>(p.max_contraction_velocity) * v)?;
        let tendon_force = finite("tendon force", c::<T>(p.max_isometric_force) * tendon)?;
        Ok(ElasticTendonRate {
            normalized_tendon_length,
            tendon_force,
            normalized_fiber_length_rate: rate,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn muscle() -> MusculotendonDeGroote2016 {
        MusculotendonDeGroote2016::new(MusculotendonParams::new(500.0, 0.1, 0.2))
    }

    /// At optimal fibre length, at rest and fully active, a muscle without pennation pulls with
    /// its active force–length value times F_max (no passive force at optimal length).
    #[test]
    fn isometric_force_at_optimal_length() {
        let m = muscle();
        let s = m.rigid_tendon(0.3_f64, 0.0, 1.0).unwrap();
        let k = DeGroote2016Curves::default();
        let want = 500.0 * k.active.value(1.0_f64) * k.velocity.value(0.0_f64);
        assert!((s.tendon_force - want).abs() < 1e-12 * want);
        assert_eq!(s.cos_pennation, 1.0);
    }

    /// Elastic tendon in equilibrium: at the fibre length where the tendon carries exactly the
    /// isometric fibre force, the fibre does not move.
    #[test]
    fn elastic_tendon_at_equilibrium_does_not_move() {
        let m = muscle();
        let k = DeGroote2016Curves::default();
        let (a, l) = (0.7_f64, 1.02_f64);
        // ṽ = 0 ⇒ f̃ᵀ = a f̃_act(l) f̃_v(0) + f̃_pas(l); invert the tendon for its length.
        let f = a * k.active.value(l) * k.velocity.value(0.0_f64) + k.passive.value(l);
        let length = 0.1 * l + 0.2 * k.tendon.inverse(f);
        let r = m.elastic_tendon(length, l, a).unwrap();
        assert!(
            r.normalized_fiber_length_rate.abs() < 1e-12,
            "{}",
            r.normalized_fiber_length_rate
        );
        assert!((r.tendon_force - 500.0 * f).abs() < 1e-9);
    }

    #[test]
    fn impossible_states_are_errors_not_nan() {
        let m = muscle();
        assert!(matches!(
            m.rigid_tendon(0.2_f64, 0.0, 0.5),
            Err(MuscleError::ShorterThanTendon { .. })
        ));
        assert!(matches!(
            m.rigid_tendon(f64::NAN, 0.0, 0.5),
            Err(MuscleError::NotFinite { .. })
        ));
        assert!(matches!(
            m.elastic_tendon(0.3_f64, 1.0, 0.0),
            Err(MuscleError::NoActiveForce { .. })
        ));
        let mut pennate = muscle();
        pennate.params.optimal_pennation_angle = 0.3;
        assert!(matches!(
            pennate.elastic_tendon(0.3_f64, 0.2, 0.5),
            Err(MuscleError::FiberTooShort { .. })
        ));
    }

    #[test]
    fn parameter_problems_are_named() {
        let mut p = MusculotendonParams::new(-1.0, 0.0, 0.2);
        p.optimal_pennation_angle = 2.0;
        let names: Vec<_> = p.problems().iter().map(|x| x.name).collect();
        assert_eq!(
            names,
            [
                "max_isometric_force",
                "optimal_fiber_length",
                "optimal_pennation_angle"
            ]
        );
        assert!(
            MusculotendonParams::new(1.0, 0.1, 0.2)
                .problems()
                .is_empty()
        );
    }
}
