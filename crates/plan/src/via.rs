//! Via points: a C² cubic spline through timed knots, at rest at both ends.

use armdyn_runtime::nalgebra::SVector;

use crate::error::check_finite;
use crate::{PlanError, Sample, Trajectory};

/// A piecewise-cubic motion through knots `(tᵢ, xᵢ)`, `t₀ = 0 < t₁ < … < tₙ₋₁ = T`.
///
/// The rule for the velocities `vᵢ` at the knots: a *clamped C² cubic spline*. `v₀ = vₙ₋₁ = 0`
/// (at rest at both ends), and the interior velocities make the acceleration continuous too,
/// i.e. they solve the tridiagonal system (with `hᵢ = tᵢ₊₁ − tᵢ`)
///
/// `hᵢ vᵢ₋₁ + 2(hᵢ₋₁ + hᵢ) vᵢ + hᵢ₋₁ vᵢ₊₁ = 3 (hᵢ (xᵢ₊₁ − xᵢ)/hᵢ₋₁ + hᵢ₋₁ (xᵢ − xᵢ₋₁)/hᵢ)`.
///
/// Each segment is the cubic Hermite interpolant of `(xᵢ, vᵢ)` and `(xᵢ₊₁, vᵢ₊₁)`, so the plan
/// passes every knot exactly with continuous velocity and acceleration. With two knots it is
/// the cubic [`PointToPoint`](crate::PointToPoint). The end accelerations are not zero (a cubic
/// has no freedom left for them).
#[derive(Debug, Clone, PartialEq)]
pub struct ViaPoints<const D: usize> {
    times: Vec<f64>,
    points: Vec<SVector<f64, D>>,
    velocities: Vec<SVector<f64, D>>,
}

impl<const D: usize> ViaPoints<D> {
    /// The spline through `knots`, given as `(time, position)`.
    ///
    /// # Errors
    /// [`PlanError::TooFewKnots`] for fewer than 2 knots, [`PlanError::StartNotAtZero`],
    /// [`PlanError::NonIncreasingTime`] (naming the knot), [`PlanError::NonFinite`] for a
    /// non-finite position.
    pub fn new(knots: &[(f64, SVector<f64, D>)]) -> Result<Self, PlanError> {
        let n = knots.len();
        if n < 2 {
            return Err(PlanError::TooFewKnots(n));
        }
        if knots[0].0 != 0.0 {
            return Err(PlanError::StartNotAtZero(knots[0].0));
        }
        for (i, (t, x)) in knots.iter().enumerate() {
            check_finite(x, || format!("knot {i}"))?;
            if i > 0 {
                let previous = knots[i - 1].0;
                if !(t.is_finite() && *t > previous) {
                    return Err(PlanError::NonIncreasingTime {
                        index: i,
                        time: *t,
                        previous,
                    });
                }
            }
        }
        let times: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let points: Vec<SVector<f64, D>> = knots.iter().map(|k| k.1).collect();
        let velocities = clamped_velocities(&times, &points);
        Ok(ViaPoints {
            times,
            points,
            velocities,
        })
    }

    /// The knot times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The knot positions.
    pub fn points(&self) -> &[SVector<f64, D>] {
        &self.points
    }

    /// The velocities at the knots chosen by the spline rule (zero at both ends).
    pub fn knot_velocities(&self) -> &[SVector<f64, D>] {
        &self.velocities
    }
}

/// Solves the clamped-spline system for the knot velocities by the Thomas algorithm (the
/// matrix is strictly diagonally dominant, so no pivoting is needed).
fn clamped_velocities<const D: usize>(t: &[f64], x: &[SVector<f64, D>]) -> Vec<SVector<f64, D>> {
    let n = t.len();
    let mut v = vec![SVector::zeros(); n];
    if n <= 2 {
        return v;
    }
    let m = n - 2; // interior unknowns v₁ … vₙ₋₂
    let mut c_prime = vec![0.0; m];
    let mut d_prime = vec![SVector::<f64, D>::zeros(); m];
    for k in 0..m {
        let i = k + 1;
        let h0 = t[i] - t[i - 1];
        let h1 = t[i + 1] - t[i];
        let a = h1; // coefficient of vᵢ₋₁
        let b = 2.0 * (h0 + h1);
        let c = h0; // coefficient of vᵢ₊₁
        let d = ((x[i + 1] - x[i]) * (h0 / h1) + (x[i] - x[i - 1]) * (h1 / h0)) * 3.0;
        if k == 0 {
            c_prime[k] = c / b;
            d_prime[k] = d / b;
        } else {
            let denom = b - a * c_prime[k - 1];
            c_prime[k] = c / denom;
            d_prime[k] = (d - d_prime[k - 1] * a) / denom;
        }
    }
    for k in (0..m).rev() {
        let next = if k + 1 < m {
            v[k + 2]
        } else {
            SVector::zeros()
        };
        v[k + 1] = d_prime[k] - next * c_prime[k];
    }
    v
}

impl<const D: usize> Trajectory<D> for ViaPoints<D> {
    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// At `t = 0` and `t = T` the one-sided values of the first and last segments (the end
    /// accelerations are not zero).
    fn sample(&self, t: f64) -> Sample<D> {
        let last = self.times.len() - 1;
        if t.is_nan() || t < 0.0 {
            return Sample::at_rest(self.points[0]);
        }
        if t > self.times[last] {
            return Sample::at_rest(self.points[last]);
        }
        // Segment i with tᵢ ≤ t < tᵢ₊₁ (the last segment for t = T).
        let i = (self.times.partition_point(|&ti| ti <= t) - 1).min(last - 1);
        let h = self.times[i + 1] - self.times[i];
        let u = (t - self.times[i]) / h;
        let (x0, x1) = (self.points[i], self.points[i + 1]);
        let (v0, v1) = (self.velocities[i] * h, self.velocities[i + 1] * h);
        let u2 = u * u;
        let u3 = u2 * u;
        let position = x0 * (2.0 * u3 - 3.0 * u2 + 1.0)
            + v0 * (u3 - 2.0 * u2 + u)
            + x1 * (3.0 * u2 - 2.0 * u3)
            + v1 * (u3 - u2);
        let velocity = (x0 * (6.0 * u2 - 6.0 * u)
            + v0 * (3.0 * u2 - 4.0 * u + 1.0)
            + x1 * (6.0 * u - 6.0 * u2)
            + v1 * (3.0 * u2 - 2.0 * u))
            / h;
        let acceleration = (x0 * (12.0 * u - 6.0)
            + v0 * (6.0 * u - 4.0)
            + x1 * (6.0 - 12.0 * u)
            + v1 * (6.0 * u - 2.0))
            / (h * h);
        Sample {
            position,
            velocity,
            acceleration,
        }
    }
}
