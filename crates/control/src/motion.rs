//! The torques that produce a given motion: inverse dynamics along a reference or along
//! recorded samples.

use armdyn_plan::Trajectory;
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::SVector;

use crate::ControlError;

/// One row of a motion and the torques it takes: `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionRow<const N: usize> {
    /// Time.
    pub t: f64,
    /// Joint angles.
    pub q: SVector<f64, N>,
    /// Joint velocities.
    pub qd: SVector<f64, N>,
    /// Joint accelerations.
    pub qdd: SVector<f64, N>,
    /// The torques that produce `q̈` at `(q, q̇)`.
    pub tau: SVector<f64, N>,
}

/// The inverse dynamics of a reference at the given times, with its exact derivatives:
/// `τ(t) = M(q_d) q̈_d + C(q_d, q̇_d) + G(q_d) + D(q̇_d)`.
///
/// # Errors
/// [`ControlError::NonFinite`] (column "t") for a non-finite time;
/// [`ControlError::Reference`] where the reference has no exact sample
/// ([`Trajectory::try_sample`]: a hand path that inverse kinematics cannot follow).
pub fn reference_torques<A, R, const N: usize>(
    arm: &A,
    reference: &R,
    times: &[f64],
) -> Result<Vec<MotionRow<N>>, ControlError>
where
    A: ArmDynamics<f64, N> + ?Sized,
    R: Trajectory<N> + ?Sized,
{
    times
        .iter()
        .enumerate()
        .map(|(row, &t)| {
            if !t.is_finite() {
                return Err(ControlError::NonFinite {
                    row,
                    column: "t".into(),
                    value: t,
                });
            }
            let s = reference.try_sample(t)?;
            Ok(MotionRow {
                t,
                q: s.position,
                qd: s.velocity,
                qdd: s.acceleration,
                tau: arm.inverse_dynamics(&s.position, &s.velocity, &s.acceleration),
            })
        })
        .collect()
}

/// Numerical `q̇` and `q̈` of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivatives<const N: usize> {
    /// Time.
    pub t: f64,
    /// Joint angles (as given).
    pub q: SVector<f64, N>,
    /// Velocity estimate.
    pub qd: SVector<f64, N>,
    /// Acceleration estimate.
    pub qdd: SVector<f64, N>,
}

/// Second-order finite-difference derivatives of samples `(tᵢ, qᵢ)` on any strictly increasing
/// grid (at least 4 samples).
///
/// The weights are those of the Lagrange interpolating polynomial through a stencil of
/// neighbouring samples, differentiated at `tᵢ` (Fornberg's algorithm):
///
/// * `q̇ᵢ` from the three samples `i − 1, i, i + 1` (central; on a uniform grid
///   `(qᵢ₊₁ − qᵢ₋₁)/2h`), and from `0, 1, 2` or `n − 3, n − 2, n − 1` at the ends (one-sided):
///   exact for quadratics, error `O(h²)`;
/// * `q̈ᵢ` from the four samples `i − 1, i, i + 1, i + 2` (`i − 2, …, i + 1` at the last interior
///   sample; `0…3` and `n − 4…n − 1` at the ends): exact for cubics, error `O(h²)` on any grid.
///   On a uniform grid the interior weights reduce to the central `(qᵢ₋₁ − 2qᵢ + qᵢ₊₁)/h²`
///   (the fourth weight vanishes).
///
/// Here `h` is the largest spacing. Rounding adds an error of order `ε |q| / h²` to `q̈`.
///
/// # Errors
/// [`ControlError::TooFewSamples`] for fewer than 4 samples,
/// [`ControlError::NonFinite`] naming the row and column ("t", "q1", …),
/// [`ControlError::NonIncreasingTime`] naming the row.
pub fn differentiate<const N: usize>(
    samples: &[(f64, SVector<f64, N>)],
) -> Result<Vec<Derivatives<N>>, ControlError> {
    let n = samples.len();
    if n < 4 {
        return Err(ControlError::TooFewSamples { got: n, need: 4 });
    }
    for (row, (t, q)) in samples.iter().enumerate() {
        if !t.is_finite() {
            return Err(ControlError::NonFinite {
                row,
                column: "t".into(),
                value: *t,
            });
        }
        if let Some(j) = q.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                row,
                column: format!("q{}", j + 1),
                value: q[j],
            });
        }
        if row > 0 && *t <= samples[row - 1].0 {
            return Err(ControlError::NonIncreasingTime {
                row,
                time: *t,
                previous: samples[row - 1].0,
            });
        }
    }
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let first_start = i.saturating_sub(1).min(n - 3);
        let second_start = i.saturating_sub(1).min(n - 4);
        let qd = apply(samples, &times, i, first_start, 3, 1);
        let qdd = apply(samples, &times, i, second_start, 4, 2);
        out.push(Derivatives {
            t: times[i],
            q: samples[i].1,
            qd,
            qdd,
        });
    }
    Ok(out)
}

/// `Σₖ wₖ q_{start+k}`, with the weights of derivative `order` at `tᵢ` over `len` samples from
/// `start`.
fn apply<const N: usize>(
    samples: &[(f64, SVector<f64, N>)],
    times: &[f64],
    i: usize,
    start: usize,
    len: usize,
    order: usize,
) -> SVector<f64, N> {
    let w = fornberg(times[i], &times[start..start + len], order);
    (0..len).fold(SVector::zeros(), |acc, k| acc + samples[start + k].1 * w[k])
}

/// Fornberg's weights of the `order`-th derivative at `z` for the nodes `x` (at most 4 nodes,
/// `order ≤ 2`): `f^(order)(z) ≈ Σₖ wₖ f(xₖ)`, exact for polynomials of degree `< x.len()`.
fn fornberg(z: f64, x: &[f64], order: usize) -> [f64; 4] {
    let n = x.len();
    // c[k][m]: weight of node k for derivative m.
    let mut c = [[0.0f64; 3]; 4];
    c[0][0] = 1.0;
    let mut c1 = 1.0;
    let mut c4 = x[0] - z;
    for i in 1..n {
        let mn = i.min(order);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - z;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for m in (1..=mn).rev() {
                    c[i][m] = c1 * (m as f64 * c[i - 1][m - 1] - c5 * c[i - 1][m]) / c2;
                }
                c[i][0] = -c1 * c5 * c[i - 1][0] / c2;
            }
            for m in (1..=mn).rev() {
                c[j][m] = (c4 * c[j][m] - m as f64 * c[j][m - 1]) / c3;
            }
            c[j][0] = c4 * c[j][0] / c3;
        }
        c1 = c2;
    }
    let mut w = [0.0; 4];
    for k in 0..n {
        w[k] = c[k][order];
    }
    w
}

/// The torques that produced recorded joint angles `(tᵢ, qᵢ)`: `q̇`, `q̈` by [`differentiate`]
/// (second-order finite differences), then `τᵢ = M(qᵢ) q̈ᵢ + C(qᵢ, q̇ᵢ) + G(qᵢ) + D(q̇ᵢ)`.
///
/// The torque error is that of the derivative estimates through `M` (and `∂C/∂q̇`, `∂D/∂q̇`):
/// `O(h²)` in the largest sample spacing `h`.
///
/// # Errors
/// As [`differentiate`].
pub fn recorded_torques<A, const N: usize>(
    arm: &A,
    samples: &[(f64, SVector<f64, N>)],
) -> Result<Vec<MotionRow<N>>, ControlError>
where
    A: ArmDynamics<f64, N> + ?Sized,
{
    Ok(differentiate(samples)?
        .into_iter()
        .map(|d| MotionRow {
            t: d.t,
            q: d.q,
            qd: d.qd,
            qdd: d.qdd,
            tau: arm.inverse_dynamics(&d.q, &d.qd, &d.qdd),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_grid_weights_are_the_classical_ones() {
        let h = 0.1;
        let w = fornberg(0.0, &[-h, 0.0, h], 1);
        assert!((w[0] + 5.0).abs() < 1e-12 && w[1].abs() < 1e-12 && (w[2] - 5.0).abs() < 1e-12);
        let w = fornberg(0.0, &[-h, 0.0, h, 2.0 * h], 2);
        for (a, b) in w.iter().zip([100.0, -200.0, 100.0, 0.0]) {
            assert!((a - b).abs() < 1e-9, "{w:?}");
        }
        // One-sided second-order first derivative: (−3f₀ + 4f₁ − f₂)/2h.
        let w = fornberg(0.0, &[0.0, h, 2.0 * h], 1);
        for (a, b) in w.iter().zip([-15.0, 20.0, -5.0]) {
            assert!((a - b).abs() < 1e-12, "{w:?}");
        }
    }
}
