//! First-order activation dynamics: the rate `ȧ` of the activation `a` driven by the neural
//! excitation `e ∈ [0, 1]`.

use nalgebra::RealField;

use crate::c;

/// De Groote et al. (2016), eq. (1)–(2), as `sympy.physics.biomechanics`'s
/// `FirstOrderActivationDeGroote2016`:
///
/// `ȧ = (f / (τ_a (½ + 1.5 a)) + (½ + 1.5 a)(1 − f) / τ_d) · (e − a)`,
/// `f = ½ tanh(b (e − a)) + ½`,
///
/// a smooth switch (sharpness `b`) between activation (`e > a`, time constant
/// `τ_a (½ + 1.5 a)`) and deactivation (`e < a`, `τ_d / (½ + 1.5 a)`). Neither `a` nor the
/// rate is clipped, as in the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeGroote2016Activation {
    /// Activation time constant τ_a, s (0.015).
    pub tau_a: f64,
    /// Deactivation time constant τ_d, s (0.060).
    pub tau_d: f64,
    /// Smoothing of the switch, b (10).
    pub b: f64,
}

impl Default for DeGroote2016Activation {
    fn default() -> Self {
        DeGroote2016Activation {
            tau_a: 0.015,
            tau_d: 0.060,
            b: 10.0,
        }
    }
}

impl DeGroote2016Activation {
    /// `ȧ(a, e)`, 1/s.
    pub fn rate<T: RealField + Copy>(&self, a: T, e: T) -> T {
        let half = c::<T>(0.5);
        let s = half + c::<T>(1.5) * a;
        let f = half * (c::<T>(self.b) * (e - a)).tanh() + half;
        (f / (c::<T>(self.tau_a) * s) + s * (T::one() - f) / c(self.tau_d)) * (e - a)
    }
}

/// Thelen (2003), eq. (1)–(2), the form MotorNet uses: `ȧ = (e − a) / τ(a, e)` with
/// `τ = τ_act (½ + 1.5 a)` when `e > a` and `τ = τ_deact / (½ + 1.5 a)` otherwise.
///
/// OpenSim and MotorNet keep the activation above a small minimum (0.01 and 0.001) by
/// clamping after each step; this is the unclamped law, which keeps `a` in `[0, 1]` by itself
/// for excitations in `[0, 1]` (the rate points towards `e`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thelen2003Activation {
    /// Activation time constant τ_act, s (0.015).
    pub tau_act: f64,
    /// Deactivation time constant τ_deact, s (0.050).
    pub tau_deact: f64,
}

impl Default for Thelen2003Activation {
    fn default() -> Self {
        Thelen2003Activation {
            tau_act: 0.015,
            tau_deact: 0.050,
        }
    }
}

impl Thelen2003Activation {
    /// `ȧ(a, e)`, 1/s.
    pub fn rate<T: RealField + Copy>(&self, a: T, e: T) -> T {
        let s = c::<T>(0.5) + c::<T>(1.5) * a;
        let tau = if e > a {
            c::<T>(self.tau_act) * s
        } else {
            c::<T>(self.tau_deact) / s
        };
        (e - a) / tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Far from the switch, `tanh` is ±1 to rounding and the De Groote law is the piecewise
    /// Thelen law with the same time constants.
    #[test]
    fn far_from_the_switch_both_laws_agree() {
        let dg = DeGroote2016Activation::default();
        let th = Thelen2003Activation {
            tau_act: dg.tau_a,
            tau_deact: dg.tau_d,
        };
        for (a, e) in [(0.1, 0.9), (0.8, 0.05), (0.0, 1.0), (1.0, 0.0)] {
            let (x, y): (f64, f64) = (dg.rate(a, e), th.rate(a, e));
            assert!((x - y).abs() <= 2e-6 * y.abs(), "a {a} e {e}: {x} vs {y}");
        }
    }

    #[test]
    fn activation_rises_towards_a_step_of_excitation_with_its_time_constant() {
        // From rest, e = 1: ȧ(0) = 1 / (τ_a · ½) (the switch is tanh(10) ≈ 1 − 4e−9 on).
        let dg = DeGroote2016Activation::default();
        assert!((dg.rate(0.0_f64, 1.0) - 1.0 / (0.015 * 0.5)).abs() < 1e-5);
        // At e = a nothing changes; the rate has the sign of e − a.
        assert_eq!(dg.rate(0.3_f64, 0.3), 0.0);
        assert!(dg.rate(0.3_f64, 0.31) > 0.0 && dg.rate(0.3_f64, 0.29) < 0.0);
        let th = Thelen2003Activation::default();
        assert!((th.rate(1.0_f64, 0.0) - (-1.0 / (0.05 / 2.0))).abs() < 1e-12);
    }
}
