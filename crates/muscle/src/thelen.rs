//! The Thelen (2003) musculotendon as OpenSim 4.6's `Thelen2003Muscle` computes it, with its
//! default constants, and [`Musculotendon`], either family behind one type.
//!
//! Thelen, D. G. (2003), "Adjustment of muscle mechanics model parameters to simulate dynamic
//! contractions in older adults", J. Biomech. Eng. 125:70–77, in OpenSim's form:
//!
//! * tendon `f̃ᵀ(ε)`, `ε = l̃ᵀ − 1`: zero for `ε ≤ 0`, an exponential toe
//!   `F_toe (exp(k_toe ε / ε_toe) − 1) / (exp(k_toe) − 1)` up to `ε_toe`, then linear
//!   `k_lin (ε − ε_toe) + F_toe`, with `k_toe = 3`, `F_toe = 0.33` and `ε_toe`, `k_lin` from the
//!   tendon strain at peak isometric force `ε₀` (OpenSim's exact expressions; 0.04 by default);
//! * active fibre force–length `f̃_act(l̃) = exp(−(l̃ − 1)² / γ)`, `γ = 0.45`;
//! * passive `f̃_pas(l̃) = (exp(k_pe (l̃ − 1) / ε₀ᴹ) − 1) / (exp(k_pe) − 1)` for `l̃ > 1`, else 0,
//!   `k_pe = 5`, `ε₀ᴹ = 0.6`;
//! * force–velocity given as the fibre velocity of the active force `F = a f̃_act f̃_v`
//!   (Thelen's eqs. 6–7): `ṽ = (0.25 + 0.75 a)(F − a f̃_act) / b` with
//!   `b = a f̃_act + F / A_f` (shortening, `F ≤ a f̃_act`) or
//!   `b = (2 + 2/A_f)(a f̃_act F_len − F) / (F_len − 1)` (lengthening), `A_f = 0.25`,
//!   `F_len = 1.4`, extended linearly below `F = 0` and above `0.95 a f̃_act F_len` (OpenSim's
//!   `fv_linear_extrap_threshold`);
//! * pennation of constant width `h = lᴹ_opt sin α_opt`; the fibre is clamped to its minimum
//!   length `h / sin α_max` (`α_max = acos 0.1`; zero without pennation);
//! * activation clamped to `[a_min, 1]`, `a_min = 0.01`, wherever the force uses it.
//!
//! Conventions against OpenSim: the fibre velocity is positive when lengthening (as OpenSim's
//! `getFiberVelocity`); the state of the elastic tendon is the **normalized** fibre length
//! `l̃ᴹ = lᴹ / lᴹ_opt` (OpenSim's state is `lᴹ` in metres) and its rate is
//! `dl̃ᴹ/dt = v_max ṽᴹ`; `v_max` is in optimal fibre lengths per second as OpenSim's
//! `max_contraction_velocity`. OpenSim's `Thelen2003Muscle` has only the elastic tendon. The
//! rigid tendon here is the one OpenSim's (deprecated)
//! `calcInextensibleTendonActiveFiberForce` computes for the active part, plus the passive
//! part along the tendon: with `lᴹ = √((lᴹᵀ − lᵀ_slack)² + h²)`, `cos α = (lᴹᵀ − lᵀ_slack)/lᴹ`,
//! `ṽᴹ = vᴹᵀ cos α / (v_max lᴹ_opt)`, `Fᵀ = Fᴹ_max (a f̃_act f̃_v(ṽᴹ) + f̃_pas) cos α`, where
//! `f̃_v` inverts the force–velocity law above in closed form (each branch is a ratio of
//! affine functions of `F`; OpenSim inverts it by Newton's method to `|Δṽ| < 10⁻⁶` and clamps
//! `f̃_v ≥ 0`, as here). Thelen's model has no fibre damping: `fiber_damping` is not used.
//! Unlike De Groote's rigid tendon, the force is projected with the angle at the state,
//! `cos α`, as OpenSim does.

use nalgebra::RealField;

use crate::c;
use crate::musculotendon::{
    ElasticTendonRate, MuscleError, MusculotendonDeGroote2016, MusculotendonParams, RigidFiber,
    RigidTendonState, finite,
};

/// The constants of OpenSim's `Thelen2003Muscle`, with its defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thelen2003Curves {
    /// Tendon strain at peak isometric force `ε₀` (`FmaxTendonStrain`, 0.04).
    pub fmax_tendon_strain: f64,
    /// Passive fibre strain at peak isometric force `ε₀ᴹ` (`FmaxMuscleStrain`, 0.6).
    pub fmax_muscle_strain: f64,
    /// Width `γ` of the active force–length curve (`KshapeActive`, 0.45).
    pub kshape_active: f64,
    /// Exponential shape `k_pe` of the passive curve (`KshapePassive`, 5).
    pub kshape_passive: f64,
    /// Force–velocity shape `A_f` (`Af`, 0.25).
    pub af: f64,
    /// Lengthening force limit `F_len` (`Flen`, 1.4).
    pub flen: f64,
    /// Fraction of `a f̃_act F_len` beyond which the force–velocity law is linear (0.95).
    pub fv_linear_extrap_threshold: f64,
    /// Activation floor `a_min` (`minimum_activation`, 0.01).
    pub minimum_activation: f64,
    /// Largest pennation angle `α_max`, rad (`maximum_pennation_angle`, acos 0.1).
    pub maximum_pennation_angle: f64,
}

impl Default for Thelen2003Curves {
    fn default() -> Self {
        Thelen2003Curves {
            fmax_tendon_strain: 0.04,
            fmax_muscle_strain: 0.6,
            kshape_active: 0.45,
            kshape_passive: 5.0,
            af: 0.25,
            flen: 1.4,
            fv_linear_extrap_threshold: 0.95,
            minimum_activation: 0.01,
            maximum_pennation_angle: 0.1f64.acos(),
        }
    }
}

impl Thelen2003Curves {
    /// Tendon force–length `f̃ᵀ(l̃ᵀ)` (zero when slack; toe, then linear).
    pub fn tendon<T: RealField + Copy>(&self, normalized_tendon_length: T) -> T {
        let x = normalized_tendon_length - T::one();
        let e0 = self.fmax_tendon_strain;
        let t1 = 3.0f64.exp();
        let e_toe = 99.0 * e0 * t1 / (166.0 * t1 - 67.0);
        let k_lin = 0.67 / (e0 - e_toe);
        let (k_toe, f_toe) = (3.0f64, 0.33f64);
        if x > c(e_toe) {
            c::<T>(k_lin) * (x - c(e_toe)) + c(f_toe)
        } else if x > T::zero() {
            c::<T>(f_toe / (k_toe.exp() - 1.0)) * ((c::<T>(k_toe / e_toe) * x).exp() - T::one())
        } else {
            T::zero()
        }
    }

    /// Active fibre force–length `exp(−(l̃ − 1)² / γ)`.
    pub fn active<T: RealField + Copy>(&self, l: T) -> T {
        let d = l - T::one();
        (-(d * d) / c(self.kshape_active)).exp()
    }

    /// Passive fibre force–length, zero up to optimal length.
    pub fn passive<T: RealField + Copy>(&self, l: T) -> T {
        if l > T::one() {
            let k = self.kshape_passive;
            ((c::<T>(k / self.fmax_muscle_strain) * (l - T::one())).exp() - T::one())
                / c(k.exp() - 1.0)
        } else {
            T::zero()
        }
    }

    /// `(b(F), ∂b/∂F)` of Thelen's eq. 7 at the active force `F`, for `a f̃_act = afl`.
    fn b<T: RealField + Copy>(&self, afl: T, f: T) -> (T, T) {
        let af = self.af;
        if f <= afl {
            (afl + f / c(af), c(1.0 / af))
        } else {
            let k = (2.0 + 2.0 / af) / (self.flen - 1.0);
            (c::<T>(k) * (afl * c(self.flen) - f), c(-k))
        }
    }

    /// The normalized fibre velocity `ṽ` (lengthening positive) at which a fibre of activation
    /// `a` (clamped to `[a_min, 1]`) and active force–length value `f̃_act` develops the active
    /// force `F = a f̃_act f̃_v` (OpenSim's `calcdlceN`; linear beyond `0` and
    /// `0.95 a f̃_act F_len`).
    pub fn fiber_velocity<T: RealField + Copy>(&self, a: T, fal: T, force: T) -> T {
        let a = self.clamp_activation(a);
        let afl = a * fal;
        let k = c::<T>(0.25) + c::<T>(0.75) * a;
        let upper = afl * c(self.flen * self.fv_linear_extrap_threshold);
        if force > T::zero() && force < upper {
            let (b, _) = self.b(afl, force);
            k * (force - afl) / b
        } else {
            let f0 = if force <= T::zero() { T::zero() } else { upper };
            let (b, db) = self.b(afl, f0);
            let v0 = k * (f0 - afl) / b;
            let slope = k / b - k * (f0 - afl) / (b * b) * db;
            v0 + slope * (force - f0)
        }
    }

    /// The force–velocity multiplier `f̃_v ≥ 0` at the normalized fibre velocity `ṽ`: the exact
    /// inverse of [`fiber_velocity`](Self::fiber_velocity) divided by `a f̃_act`, clamped at 0
    /// as OpenSim's `calcfvInv` does. Needs `a f̃_act > 0`.
    pub fn force_velocity<T: RealField + Copy>(&self, a: T, fal: T, v: T) -> T {
        let a = self.clamp_activation(a);
        let afl = a * fal;
        let k = c::<T>(0.25) + c::<T>(0.75) * a;
        let af = c::<T>(self.af);
        let flen = c::<T>(self.flen);
        let ke = c::<T>((2.0 + 2.0 / self.af) / (self.flen - 1.0));
        let upper = afl * c(self.flen * self.fv_linear_extrap_threshold);
        // Velocities at the ends of the curved part: F = 0 gives ṽ = −k; F = upper gives v_hi.
        let v_hi = k * (upper - afl) / (ke * (afl * flen - upper));
        let force = if v <= -k {
            // ṽ = −k + slope F, slope = k (1 + 1/A_f) / (a f̃_act).
            let slope = k * (T::one() + T::one() / af) / afl;
            (v + k) / slope
        } else if v <= T::zero() {
            // v (a f̃_act + F/A_f) = k (F − a f̃_act).
            afl * (k + v) / (k - v / af)
        } else if v < v_hi {
            // v kₑ (a f̃_act F_len − F) = k (F − a f̃_act).
            afl * (k + v * ke * flen) / (k + v * ke)
        } else {
            let (b, db) = self.b(afl, upper);
            let slope = k / b - k * (upper - afl) / (b * b) * db;
            upper + (v - v_hi) / slope
        };
        let fv = force / afl;
        if fv > T::zero() { fv } else { T::zero() }
    }

    /// `a` clamped to `[a_min, 1]`.
    pub fn clamp_activation<T: RealField + Copy>(&self, a: T) -> T {
        let lo = c::<T>(self.minimum_activation);
        if a < lo {
            lo
        } else if a > T::one() {
            T::one()
        } else {
            a
        }
    }
}

/// A Thelen (2003) musculotendon: its parameters (`fiber_damping` unused) and constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MusculotendonThelen2003 {
    pub params: MusculotendonParams,
    pub curves: Thelen2003Curves,
}

impl MusculotendonThelen2003 {
    /// The musculotendon with OpenSim's default constants.
    pub fn new(params: MusculotendonParams) -> Self {
        MusculotendonThelen2003 {
            params,
            curves: Thelen2003Curves::default(),
        }
    }

    /// The fibre's minimum length, m, as OpenSim's `MuscleFixedWidthPennationModel`:
    /// `h / sin α_max` (zero for a fibre without pennation), or `0.01 lᴹ_opt` when `α_max = 0`.
    pub fn minimum_fiber_length(&self) -> f64 {
        let p = &self.params;
        let h = p.optimal_fiber_length * p.optimal_pennation_angle.sin();
        let max = self.curves.maximum_pennation_angle;
        if max > 1e-14 {
            h / max.sin()
        } else {
            0.01 * p.optimal_fiber_length
        }
    }

    /// Rigid tendon (see the module docs): `Fᵀ = Fᴹ_max (a f̃_act f̃_v(ṽᴹ) + f̃_pas) cos α`.
    ///
    /// # Errors
    ///
    /// [`MuscleError::ShorterThanTendon`] when the fibre is not longer than its minimum length
    /// along the path (OpenSim gives no active force there), and non-finite inputs.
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
        } = RigidFiber::new(p, length, velocity, activation, self.minimum_fiber_length())?;
        let k = &self.curves;
        let a = k.clamp_activation(activation);
        let fal = k.active(l);
        let normalized = a * fal * k.force_velocity(a, fal, v) + k.passive(l);
        let fiber_force = finite("fibre force", c::<T>(p.max_isometric_force) * normalized)?;
        Ok(RigidTendonState {
            fiber_length,
            cos_pennation,
            normalized_fiber_velocity: v,
            fiber_force,
            tendon_force: fiber_force * cos_pennation,
        })
    }

    /// Elastic tendon, OpenSim's `calcFiberVelocityInfo`: the state is `l̃ᴹ` (clamped to the
    /// minimum fibre length), `sin α = h / lᴹ`, `lᵀ = lᴹᵀ − lᴹ cos α`, `Fᵀ = Fᴹ_max f̃ᵀ(l̃ᵀ)`,
    /// and the fibre velocity is the force–velocity law at the active force
    /// `f̃ᵀ / cos α − f̃_pas` (zero while the clamped fibre would shorten further).
    ///
    /// # Errors
    ///
    /// [`MuscleError::FiberTooShort`] for a fibre without pennation and without length, and
    /// non-finite inputs or results.
    pub fn elastic_tendon<T: RealField + Copy>(
        &self,
        length: T,
        normalized_fiber_length: T,
        activation: T,
    ) -> Result<ElasticTendonRate<T>, MuscleError> {
        let p = &self.params;
        let length = finite("length", length)?;
        let l_state = finite("normalized fibre length", normalized_fiber_length)?;
        let activation = finite("activation", activation)?;
        let l_opt = c::<T>(p.optimal_fiber_length);
        let min = c::<T>(self.minimum_fiber_length());
        let mut fiber_length = l_state * l_opt;
        let clamped = fiber_length <= min;
        if clamped {
            fiber_length = min;
        }
        if fiber_length <= T::zero() {
            return Err(MuscleError::FiberTooShort {
                fiber: format!("{l_state}"),
                sin_alpha: "0".to_string(),
            });
        }
        let sin_alpha = l_opt * c::<T>(p.optimal_pennation_angle.sin()) / fiber_length;
        let cos_alpha = (T::one() - sin_alpha * sin_alpha).sqrt();
        let normalized_tendon_length =
            (length - fiber_length * cos_alpha) / c(p.tendon_slack_length);
        let k = &self.curves;
        let l = fiber_length / l_opt;
        let tendon = k.tendon(normalized_tendon_length);
        let active = tendon / cos_alpha - k.passive(l);
        let v = k.fiber_velocity(activation, k.active(l), active);
        let v = if clamped && v <= T::zero() {
            T::zero()
        } else {
            v
        };
        let rate = finite("fibre length rate", c::<T>(p.max_contraction_velocity) * v)?;
        let tendon_force = finite("tendon force", c::<T>(p.max_isometric_force) * tendon)?;
        Ok(ElasticTendonRate {
            normalized_tendon_length,
            tendon_force,
            normalized_fiber_length_rate: rate,
        })
    }

    /// The normalized fibre length at which the elastic-tendon musculotendon of length `lᴹᵀ` is
    /// in static equilibrium at activation `a` (`f̃_v = 1`), by bisection on
    /// `f̃ᵀ(l̃ᵀ) − cos α (a f̃_act + f̃_pas)` between the minimum fibre length and the whole
    /// path.
    ///
    /// # Errors
    ///
    /// [`MuscleError::ShorterThanTendon`] when no fibre length balances the tendon.
    pub fn equilibrium_fiber_length(
        &self,
        length: f64,
        activation: f64,
    ) -> Result<f64, MuscleError> {
        let p = &self.params;
        let length = finite("length", length)?;
        let activation = finite("activation", activation)?;
        let k = &self.curves;
        let a = k.clamp_activation(activation);
        let h = p.optimal_fiber_length * p.optimal_pennation_angle.sin();
        let imbalance = |l: f64| {
            let lm = l * p.optimal_fiber_length;
            let along = (lm * lm - h * h).max(0.0).sqrt();
            let cos_alpha = along / lm;
            k.tendon((length - along) / p.tendon_slack_length)
                - cos_alpha * (a * k.active(l) + k.passive(l))
        };
        let mut lo = self
            .minimum_fiber_length()
            .max(1e-9 * p.optimal_fiber_length + h)
            / p.optimal_fiber_length;
        let mut hi = ((length * length + h * h).sqrt()) / p.optimal_fiber_length;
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
}

/// A musculotendon of either family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Musculotendon {
    /// [`MusculotendonDeGroote2016`].
    DeGroote2016(MusculotendonDeGroote2016),
    /// [`MusculotendonThelen2003`].
    Thelen2003(MusculotendonThelen2003),
}

impl From<MusculotendonDeGroote2016> for Musculotendon {
    fn from(m: MusculotendonDeGroote2016) -> Self {
        Musculotendon::DeGroote2016(m)
    }
}

impl From<MusculotendonThelen2003> for Musculotendon {
    fn from(m: MusculotendonThelen2003) -> Self {
        Musculotendon::Thelen2003(m)
    }
}

impl Musculotendon {
    /// The parameters.
    pub fn params(&self) -> &MusculotendonParams {
        match self {
            Musculotendon::DeGroote2016(m) => &m.params,
            Musculotendon::Thelen2003(m) => &m.params,
        }
    }

    /// Whether the rigid-tendon force is affine in the activation,
    /// `F(a) = F(0) + a (F(1) − F(0))` (De Groote; Thelen's force–velocity law depends on `a`
    /// and its activation is floored at `a_min`).
    pub fn affine_in_activation(&self) -> bool {
        matches!(self, Musculotendon::DeGroote2016(_))
    }

    /// The rigid-tendon state (see each family's `rigid_tendon`).
    ///
    /// # Errors
    ///
    /// As the family's.
    pub fn rigid_tendon<T: RealField + Copy>(
        &self,
        length: T,
        velocity: T,
        activation: T,
    ) -> Result<RigidTendonState<T>, MuscleError> {
        match self {
            Musculotendon::DeGroote2016(m) => m.rigid_tendon(length, velocity, activation),
            Musculotendon::Thelen2003(m) => m.rigid_tendon(length, velocity, activation),
        }
    }

    /// The elastic-tendon rate (see each family's `elastic_tendon`).
    ///
    /// # Errors
    ///
    /// As the family's.
    pub fn elastic_tendon<T: RealField + Copy>(
        &self,
        length: T,
        normalized_fiber_length: T,
        activation: T,
    ) -> Result<ElasticTendonRate<T>, MuscleError> {
        match self {
            Musculotendon::DeGroote2016(m) => {
                m.elastic_tendon(length, normalized_fiber_length, activation)
            }
            Musculotendon::Thelen2003(m) => {
                m.elastic_tendon(length, normalized_fiber_length, activation)
            }
        }
    }

    /// The static-equilibrium normalized fibre length (see each family's).
    ///
    /// # Errors
    ///
    /// As the family's.
    pub fn equilibrium_fiber_length(
        &self,
        length: f64,
        activation: f64,
    ) -> Result<f64, MuscleError> {
        match self {
            Musculotendon::DeGroote2016(m) => m.equilibrium_fiber_length(length, activation),
            Musculotendon::Thelen2003(m) => m.equilibrium_fiber_length(length, activation),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form inverse inverts OpenSim's force–velocity law on every branch.
    #[test]
    fn force_velocity_inverts_the_fibre_velocity_law() {
        let k = Thelen2003Curves::default();
        for &(a, fal) in &[(0.5, 0.9), (1.0, 1.0), (0.05, 0.3), (0.001, 0.8)] {
            let afl = k.clamp_activation(a) * fal;
            for i in 0..200 {
                let f = afl * (-0.3 + 2.0 * i as f64 / 199.0);
                let v = k.fiber_velocity(a, fal, f);
                let back = k.force_velocity(a, fal, v) * afl;
                assert!(
                    (back - f.max(0.0)).abs() < 1e-12,
                    "a {a} fal {fal} F {f}: {back}"
                );
            }
        }
        // Isometric at F = a f̃_act; the tendon reaches unit force at ε₀.
        assert_eq!(k.fiber_velocity(0.5, 0.9, 0.45), 0.0);
        assert!((k.tendon(1.04_f64) - 1.0).abs() < 1e-12);
        assert_eq!(k.tendon(0.99_f64), 0.0);
    }
}
