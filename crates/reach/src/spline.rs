//! Clamped quintic B-splines: the joint-path parametrization of the optimizer and the
//! minimum-jerk via-point path.

use armdyn_plan::{Sample, Trajectory};
use armdyn_runtime::nalgebra::{DMatrix, DVector, SVector};

use crate::ReachError;

/// The spline degree.
pub(crate) const DEGREE: usize = 5;
/// Highest derivative that [`basis_derivatives`] returns.
pub(crate) const MAX_DERIVATIVE: usize = 4;

/// A clamped quintic B-spline `x(t) = Σᵢ Nᵢ,₅(t) cᵢ` on the knots `t₀ < t₁ < … < tₙ`.
///
/// The knot vector repeats `t₀` and `tₙ` six times and every interior knot once, so `x` is a
/// polynomial of degree five on each `[tⱼ, tⱼ₊₁]`, four times continuously differentiable at
/// the interior knots (C⁴), and has `n + 5` control points `cᵢ`. Clamping makes the ends
/// interpolate: `x(t₀) = c₀`, `ẋ(t₀) = 5 (c₁ − c₀)/(t₁ − t₀)`, and `ẍ(t₀)` depends on
/// `c₀, c₁, c₂` only (likewise at `tₙ`), so `c₀ = c₁ = c₂` means "at rest with zero
/// acceleration at `t₀`". Values and derivatives come from the Cox–de Boor recursion
/// (Piegl & Tiller, *The NURBS Book*, algorithm A2.3).
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticSpline<const D: usize> {
    knots: Vec<f64>,
    breaks: Vec<f64>,
    control: Vec<SVector<f64, D>>,
}

impl<const D: usize> QuinticSpline<D> {
    /// The spline with the given break points `t₀ < … < tₙ` and `n + 5` control points.
    ///
    /// # Errors
    /// [`ReachError::InvalidSetting`] for fewer than two break points, break points that do not
    /// increase strictly, or the wrong number of control points.
    pub fn new(breaks: Vec<f64>, control: Vec<SVector<f64, D>>) -> Result<Self, ReachError> {
        if breaks.len() < 2 {
            return Err(ReachError::InvalidSetting {
                setting: "spline break points",
                value: breaks.len() as f64,
                requirement: "must be at least 2",
            });
        }
        if let Some(i) = (1..breaks.len())
            .find(|&i| breaks[i].partial_cmp(&breaks[i - 1]) != Some(core::cmp::Ordering::Greater))
        {
            return Err(ReachError::InvalidSetting {
                setting: "spline break point",
                value: breaks[i],
                requirement: "break points must increase strictly",
            });
        }
        if control.len() != breaks.len() + DEGREE - 1 {
            return Err(ReachError::InvalidSetting {
                setting: "spline control points",
                value: control.len() as f64,
                requirement: "must be the number of break points plus 4",
            });
        }
        Ok(QuinticSpline {
            knots: clamped_knots(&breaks),
            breaks,
            control,
        })
    }

    /// The spline on `n` uniform intervals of `[0, T]`, with the given control points.
    pub(crate) fn uniform(duration: f64, intervals: usize, control: Vec<SVector<f64, D>>) -> Self {
        let breaks = uniform_breaks(duration, intervals);
        QuinticSpline {
            knots: clamped_knots(&breaks),
            breaks,
            control,
        }
    }

    /// The break points `t₀ < … < tₙ`.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// The control points `c₀ … cₙ₊₄`.
    pub fn control_points(&self) -> &[SVector<f64, D>] {
        &self.control
    }

    /// `[x, ẋ, ẍ, x⃛, x⁽⁴⁾]` at `t`, clamped to `[t₀, tₙ]` (the value there, with the one-sided
    /// derivatives of the end polynomial).
    pub fn derivatives(&self, t: f64) -> [SVector<f64, D>; MAX_DERIVATIVE + 1] {
        let (first, ders) = basis_at(&self.knots, &self.breaks, t);
        let mut out = [SVector::zeros(); MAX_DERIVATIVE + 1];
        for (k, row) in ders.iter().enumerate() {
            for (l, b) in row.iter().enumerate() {
                out[k] += self.control[first + l] * *b;
            }
        }
        out
    }
}

impl<const D: usize> Trajectory<D> for QuinticSpline<D> {
    fn duration(&self) -> f64 {
        self.breaks[self.breaks.len() - 1] - self.breaks[0]
    }

    /// The spline's value and derivatives on `[t₀, tₙ]`, the end points included (with the
    /// one-sided derivatives, which matter where the acceleration is not zero at an end, as
    /// for minimum torque); before `t₀` (or NaN) and after `tₙ` at rest at the end values.
    fn sample(&self, t: f64) -> Sample<D> {
        let (t0, tn) = (self.breaks[0], self.breaks[self.breaks.len() - 1]);
        if t.is_nan() || t < t0 {
            return Sample::at_rest(self.control[0]);
        }
        if t > tn {
            return Sample::at_rest(self.control[self.control.len() - 1]);
        }
        let [x, v, a, ..] = self.derivatives(t);
        Sample {
            position: x,
            velocity: v,
            acceleration: a,
        }
    }
}

/// `n + 1` uniform break points `kT/n`, the last one exactly `T`.
pub(crate) fn uniform_breaks(duration: f64, intervals: usize) -> Vec<f64> {
    (0..=intervals)
        .map(|k| {
            if k == intervals {
                duration
            } else {
                duration * k as f64 / intervals as f64
            }
        })
        .collect()
}

/// The knot vector: `t₀` and `tₙ` repeated `DEGREE + 1` times, interior break points once.
pub(crate) fn clamped_knots(breaks: &[f64]) -> Vec<f64> {
    let n = breaks.len() - 1;
    let mut knots = Vec::with_capacity(n + 1 + 2 * DEGREE);
    knots.extend(std::iter::repeat_n(breaks[0], DEGREE));
    knots.extend_from_slice(breaks);
    knots.extend(std::iter::repeat_n(breaks[n], DEGREE));
    knots
}

/// The index of the first non-zero basis function at `t` and the derivatives `0..=4` of the
/// six non-zero basis functions there (`t` clamped to the break points' range).
pub(crate) fn basis_at(
    knots: &[f64],
    breaks: &[f64],
    t: f64,
) -> (usize, [[f64; DEGREE + 1]; MAX_DERIVATIVE + 1]) {
    let n = breaks.len() - 1;
    let (t0, tn) = (breaks[0], breaks[n]);
    let u = if t.is_nan() { t0 } else { t.clamp(t0, tn) };
    // Interval j with breaks[j] ≤ u < breaks[j+1] (the last interval for u = tₙ).
    let j = (breaks.partition_point(|&b| b <= u).max(1) - 1).min(n - 1);
    let span = j + DEGREE;
    (j, basis_derivatives(knots, span, u))
}

/// Derivatives `0..=MAX_DERIVATIVE` of the basis functions `N_{span−5..=span, 5}` at `u`
/// (The NURBS Book, A2.3). Row `k` holds the `k`-th derivatives.
fn basis_derivatives(
    knots: &[f64],
    span: usize,
    u: f64,
) -> [[f64; DEGREE + 1]; MAX_DERIVATIVE + 1] {
    const P: usize = DEGREE;
    let mut ndu = [[0.0f64; P + 1]; P + 1];
    let mut left = [0.0f64; P + 1];
    let mut right = [0.0f64; P + 1];
    ndu[0][0] = 1.0;
    for j in 1..=P {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = [[0.0f64; P + 1]; MAX_DERIVATIVE + 1];
    for (j, d) in ders[0].iter_mut().enumerate() {
        *d = ndu[j][P];
    }
    let p = P as isize;
    for r in 0..=p {
        let mut a = [[0.0f64; P + 1]; 2];
        let (mut s1, mut s2) = (0usize, 1usize);
        a[0][0] = 1.0;
        for k in 1..=MAX_DERIVATIVE as isize {
            let mut d = 0.0;
            let rk = r - k;
            let pk = p - k;
            if r >= k {
                a[s2][0] = a[s1][0] / ndu[(pk + 1) as usize][rk as usize];
                d = a[s2][0] * ndu[rk as usize][pk as usize];
            }
            let j1 = if rk >= -1 { 1 } else { -rk };
            let j2 = if r - 1 <= pk { k - 1 } else { p - r };
            for j in j1..=j2 {
                let (ju, rkj) = (j as usize, (rk + j) as usize);
                a[s2][ju] = (a[s1][ju] - a[s1][ju - 1]) / ndu[(pk + 1) as usize][rkj];
                d += a[s2][ju] * ndu[rkj][pk as usize];
            }
            if r <= pk {
                let ku = k as usize;
                a[s2][ku] = -a[s1][ku - 1] / ndu[(pk + 1) as usize][r as usize];
                d += a[s2][ku] * ndu[r as usize][pk as usize];
            }
            ders[k as usize][r as usize] = d;
            core::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut factor = P as f64;
    for (k, row) in ders.iter_mut().enumerate().skip(1) {
        for d in row.iter_mut() {
            *d *= factor;
        }
        factor *= (P - k) as f64;
    }
    ders
}

/// The clamped quintic spline through `(tᵢ, xᵢ)` at rest (zero velocity and acceleration) at
/// both ends: `c₀ = c₁ = c₂ = x₀`, `cₙ₊₂ = cₙ₊₃ = cₙ₊₄ = xₙ`, and the `n − 1` interior control
/// points solve the interpolation conditions `x(tᵢ) = xᵢ`, `0 < i < n` (a banded system,
/// solved densely; it is small).
pub(crate) fn interpolate_at_rest<const D: usize>(
    breaks: Vec<f64>,
    points: &[SVector<f64, D>],
) -> Result<QuinticSpline<D>, ReachError> {
    let n = breaks.len() - 1;
    let knots = clamped_knots(&breaks);
    let mut control = vec![points[0]; n + DEGREE];
    for c in control.iter_mut().skip(n + 2) {
        *c = points[n];
    }
    let unknowns = n.saturating_sub(1);
    if unknowns > 0 {
        let mut a = DMatrix::<f64>::zeros(unknowns, unknowns);
        let mut b = DMatrix::<f64>::zeros(unknowns, D);
        for i in 1..n {
            let row = i - 1;
            let (first, ders) = basis_at(&knots, &breaks, breaks[i]);
            let mut rhs: SVector<f64, D> = points[i];
            for (l, value) in ders[0].iter().enumerate() {
                let c = first + l;
                if (3..=n + 1).contains(&c) {
                    a[(row, c - 3)] += value;
                } else {
                    rhs -= control[c] * *value;
                }
            }
            for d in 0..D {
                b[(row, d)] = rhs[d];
            }
        }
        // Checked before the factorization: non-finite knots would give a garbage solution.
        if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
            return Err(ReachError::NonFinite {
                what: "via-point interpolation system",
                iteration: 0,
            });
        }
        let solution = a.lu().solve(&b).ok_or(ReachError::SingularInterpolation)?;
        for i in 0..unknowns {
            control[i + 3] = SVector::<f64, D>::from_iterator(solution.row(i).iter().copied());
        }
    }
    QuinticSpline::new(breaks, control)
}

/// The bound on the SVD's iterations in [`least_squares`] (nalgebra's default is none).
const MAX_SVD_ITERATIONS: usize = 10_000;

/// Least-squares fit: the rows of `basis` (one per sample) times the unknowns should match
/// `targets`; solved by SVD. `None` if an entry is not finite (checked first: the SVD's
/// iteration would not end on NaN) or the SVD does not converge within
/// [`MAX_SVD_ITERATIONS`].
pub(crate) fn least_squares(basis: &DMatrix<f64>, targets: &DVector<f64>) -> Option<DVector<f64>> {
    if !basis.iter().chain(targets.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let svd = basis
        .clone()
        .try_svd(true, true, f64::EPSILON, MAX_SVD_ITERATIONS)?;
    svd.solve(targets, 1e-13 * svd.singular_values.max()).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn_runtime::nalgebra::Vector1;

    /// The basis functions sum to one, their derivatives to zero.
    #[test]
    fn partition_of_unity() {
        let breaks = vec![0.0, 0.3, 0.4, 1.0, 1.7];
        let knots = clamped_knots(&breaks);
        for &t in &[0.0, 0.1, 0.3, 0.35, 0.999, 1.2, 1.7] {
            let (_, ders) = basis_at(&knots, &breaks, t);
            assert!((ders[0].iter().sum::<f64>() - 1.0).abs() < 1e-14);
            for row in &ders[1..] {
                assert!(row.iter().sum::<f64>().abs() < 1e-8, "{row:?}");
            }
        }
    }

    /// With control points `cᵢ = Greville abscissa ξᵢ = (kᵢ₊₁ + … + kᵢ₊₅)/5` the spline is `t`
    /// itself (linear precision), so `ẋ = 1` and higher derivatives vanish.
    #[test]
    fn linear_precision() {
        let breaks = vec![0.0, 0.25, 0.6, 1.0];
        let knots = clamped_knots(&breaks);
        let control: Vec<Vector1<f64>> = (0..breaks.len() + 4)
            .map(|i| Vector1::new(knots[i + 1..=i + 5].iter().sum::<f64>() / 5.0))
            .collect();
        let s = QuinticSpline::new(breaks, control).unwrap();
        for &t in &[0.0, 0.1, 0.5, 0.77, 1.0] {
            let d = s.derivatives(t);
            assert!((d[0][0] - t).abs() < 1e-14);
            assert!((d[1][0] - 1.0).abs() < 1e-12);
            for x in &d[2..] {
                assert!(x[0].abs() < 1e-9, "{x}");
            }
        }
    }

    /// Derivatives agree with central differences of the value.
    #[test]
    fn derivatives_match_differences() {
        let breaks = vec![0.0, 0.2, 0.5, 0.9, 1.0];
        let control: Vec<Vector1<f64>> = [0.1, -0.3, 0.8, 0.2, 1.5, -0.4, 0.7, 0.0, 0.3]
            .iter()
            .map(|v| Vector1::new(*v))
            .collect();
        let s = QuinticSpline::new(breaks, control).unwrap();
        let h = 1e-5;
        for &t in &[0.1, 0.33, 0.7, 0.95] {
            let d = s.derivatives(t);
            let (plus, minus) = (s.derivatives(t + h), s.derivatives(t - h));
            for (k, exact) in d.iter().enumerate().skip(1) {
                let fd = (plus[k - 1][0] - minus[k - 1][0]) / (2.0 * h);
                let scale = 1.0 + exact[0].abs();
                assert!(
                    (fd - exact[0]).abs() < 1e-5 * scale,
                    "k = {k}: {fd} vs {}",
                    exact[0]
                );
            }
        }
    }

    /// A least-squares fit returns the exact solution of a consistent system, and refuses
    /// non-finite input before the SVD (whose unbounded iteration never ended on NaN).
    #[test]
    fn least_squares_solves_and_refuses_non_finite_input() {
        let basis = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let targets = DVector::from_vec(vec![2.0, -1.0, 1.0]);
        let x = least_squares(&basis, &targets).unwrap();
        assert!(
            (x[0] - 2.0).abs() < 1e-12 && (x[1] + 1.0).abs() < 1e-12,
            "{x}"
        );
        let mut nan = basis.clone();
        nan[(2, 1)] = f64::NAN;
        assert_eq!(least_squares(&nan, &targets), None);
        let inf = DVector::from_vec(vec![2.0, f64::INFINITY, 1.0]);
        assert_eq!(least_squares(&basis, &inf), None);
    }
}
