//! The characteristic curves of De Groote et al. (2016), with `sympy.physics.biomechanics`'s
//! constants.
//!
//! Each curve is a struct of its constants, whose [`Default`] holds the published values, with
//! `value` and (where the curve is invertible) `inverse`. None is clipped: the tendon curve
//! is slightly negative at and below slack length (`f̃ᵀ(1) ≈ −0.013`; it crosses zero at
//! `l̃ᵀ = c₁ + ln(c₂/c₀)/c₃ ≈ 1.0016`), as in the paper and in SymPy, so a slack tendon
//! pushes a little.

use nalgebra::RealField;

use crate::c;

/// Tendon force–length: `f̃ᵀ(l̃ᵀ) = c₀ · exp(c₃ (l̃ᵀ − c₁)) − c₂`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TendonForceLength {
    pub c0: f64,
    pub c1: f64,
    pub c2: f64,
    /// The stiffness constant; 33.93669377311689, which makes `f̃ᵀ(1.049) = 1` (a tendon
    /// strain of 4.9 % at peak isometric force).
    pub c3: f64,
}

impl Default for TendonForceLength {
    fn default() -> Self {
        TendonForceLength {
            c0: 0.2,
            c1: 0.995,
            c2: 0.25,
            c3: 33.93669377311689,
        }
    }
}

impl TendonForceLength {
    /// `f̃ᵀ(l̃ᵀ) = c₀ · exp(c₃ (l̃ᵀ − c₁)) − c₂`.
    pub fn value<T: RealField + Copy>(&self, l: T) -> T {
        c::<T>(self.c0) * (c::<T>(self.c3) * (l - c(self.c1))).exp() - c(self.c2)
    }

    /// The normalized tendon length of a normalized tendon force:
    /// `l̃ᵀ = ln((f̃ᵀ + c₂) / c₀) / c₃ + c₁` (defined for `f̃ᵀ > −c₂`).
    pub fn inverse<T: RealField + Copy>(&self, f: T) -> T {
        ((f + c(self.c2)) / c(self.c0)).ln() / c(self.c3) + c(self.c1)
    }
}

/// Passive fibre force–length: `f̃ᴹ_pas(l̃ᴹ) = (exp(c₁ (l̃ᴹ − 1) / c₀) − 1) / (exp(c₁) − 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberForceLengthPassive {
    /// The passive fibre strain at unit normalized force (0.6).
    pub c0: f64,
    /// The exponential shape factor (4).
    pub c1: f64,
}

impl Default for FiberForceLengthPassive {
    fn default() -> Self {
        FiberForceLengthPassive { c0: 0.6, c1: 4.0 }
    }
}

impl FiberForceLengthPassive {
    /// `f̃ᴹ_pas(l̃ᴹ) = (exp(c₁ (l̃ᴹ − 1) / c₀) − 1) / (exp(c₁) − 1)`.
    pub fn value<T: RealField + Copy>(&self, l: T) -> T {
        let c1 = c::<T>(self.c1);
        ((c1 * (l - T::one()) / c(self.c0)).exp() - T::one()) / (c1.exp() - T::one())
    }

    /// `l̃ᴹ = c₀ · ln((exp(c₁) − 1) f̃ᴹ_pas + 1) / c₁ + 1`.
    pub fn inverse<T: RealField + Copy>(&self, f: T) -> T {
        let c1 = c::<T>(self.c1);
        c::<T>(self.c0) * ((c1.exp() - T::one()) * f + T::one()).ln() / c1 + T::one()
    }
}

/// Active fibre force–length, a sum of three Gaussian-like bells:
/// `f̃ᴹ_act(l̃ᴹ) = Σₖ c₄ₖ · exp(−½ ((l̃ᴹ − c₄ₖ₊₁) / (c₄ₖ₊₂ + c₄ₖ₊₃ l̃ᴹ))²)`, `k = 0, 1, 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberForceLengthActive {
    /// `c₀ … c₁₁`: per bell its height, centre and the two width coefficients.
    pub c: [f64; 12],
}

impl Default for FiberForceLengthActive {
    /// SymPy's constants, the paper's except `c₁₀ = 0.354` (SymPy's value; the paper prints
    /// 0.353 in one table and 0.354 in another).
    fn default() -> Self {
        FiberForceLengthActive {
            c: [
                0.814, 1.06, 0.162, 0.0633, 0.433, 0.717, -0.0299, 0.2, 0.1, 1.0, 0.354, 0.0,
            ],
        }
    }
}

impl FiberForceLengthActive {
    /// `f̃ᴹ_act(l̃ᴹ)`, the sum of the three bells (not invertible).
    pub fn value<T: RealField + Copy>(&self, l: T) -> T {
        let half = c::<T>(0.5);
        let mut sum = T::zero();
        for k in 0..3 {
            let [h, centre, w0, w1] = [
                self.c[4 * k],
                self.c[4 * k + 1],
                self.c[4 * k + 2],
                self.c[4 * k + 3],
            ];
            let z = (l - c(centre)) / (c::<T>(w0) + c::<T>(w1) * l);
            sum += c::<T>(h) * (-half * z * z).exp();
        }
        sum
    }
}

/// Fibre force–velocity: `f̃ᴹ_v(ṽᴹ) = c₀ · ln(c₁ ṽᴹ + c₂ + √((c₁ ṽᴹ + c₂)² + 1)) + c₃`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberForceVelocity {
    pub c0: f64,
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
}

impl Default for FiberForceVelocity {
    // c₀ = −0.318 is De Groote's fitted constant, not −1/π.
    #[allow(clippy::approx_constant)]
    fn default() -> Self {
        FiberForceVelocity {
            c0: -0.318,
            c1: -8.149,
            c2: -0.374,
            c3: 0.886,
        }
    }
}

impl FiberForceVelocity {
    /// `f̃ᴹ_v(ṽᴹ) = c₀ · asinh(c₁ ṽᴹ + c₂) + c₃`, written as SymPy writes it (a logarithm).
    pub fn value<T: RealField + Copy>(&self, v: T) -> T {
        let x = c::<T>(self.c1) * v + c(self.c2);
        c::<T>(self.c0) * (x + (x * x + T::one()).sqrt()).ln() + c(self.c3)
    }

    /// `ṽᴹ = (sinh((f̃ᴹ_v − c₃) / c₀) − c₂) / c₁`.
    pub fn inverse<T: RealField + Copy>(&self, f: T) -> T {
        (((f - c(self.c3)) / c(self.c0)).sinh() - c(self.c2)) / c(self.c1)
    }
}

/// The four curves of De Groote et al. (2016), each with its constants.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DeGroote2016Curves {
    pub tendon: TendonForceLength,
    pub passive: FiberForceLengthPassive,
    pub active: FiberForceLengthActive,
    pub velocity: FiberForceVelocity,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Properties the paper states for its curves, independent of SymPy.
    #[test]
    fn the_curves_pass_through_their_published_points() {
        let k = DeGroote2016Curves::default();
        // Unit force at 4.9 % tendon strain; the curve crosses zero just below slack length.
        assert!((k.tendon.value(1.049_f64) - 1.0).abs() < 1e-3);
        assert!(k.tendon.value(1.0_f64) < 0.0 && k.tendon.value(1.002_f64) > 0.0);
        assert!(
            k.tendon
                .value(0.995_f64 + 1.25f64.ln() / 33.93669377311689)
                .abs()
                < 1e-15
        );
        // No passive force at optimal length, unit force at 60 % strain.
        assert_eq!(k.passive.value(1.0_f64), 0.0);
        assert!((k.passive.value(1.6_f64) - 1.0).abs() < 1e-15);
        // The active curve peaks near optimal length with a value near one.
        let peak = (0..2001)
            .map(|i| 0.5 + i as f64 * 1e-3)
            .map(|l| k.active.value(l))
            .fold(0.0, f64::max);
        assert!((peak - 1.0).abs() < 0.02, "peak {peak}");
        // Isometric: f̃ᵥ(0) ≈ 1; shortening at v_max gives (nearly) no force; lengthening more.
        assert!((k.velocity.value(0.0_f64) - 1.0).abs() < 3e-3);
        assert!(k.velocity.value(-1.0_f64).abs() < 0.02);
        assert!(k.velocity.value(0.5_f64) > 1.2);
    }

    #[test]
    fn inverses_invert() {
        let k = DeGroote2016Curves::default();
        for i in 0..50 {
            let l = 0.99 + i as f64 * 0.002;
            assert!((k.tendon.inverse(k.tendon.value(l)) - l).abs() < 1e-12);
            let lm = 0.6 + i as f64 * 0.02;
            assert!((k.passive.inverse(k.passive.value(lm)) - lm).abs() < 1e-12);
            let v = -1.0 + i as f64 * 0.04;
            assert!((k.velocity.inverse(k.velocity.value(v)) - v).abs() < 1e-12);
        }
    }
}
