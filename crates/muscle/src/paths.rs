//! Muscle paths: how a musculotendon's length `l(q)` and its moment arms follow from the joint
//! coordinates `q`.
//!
//! Sign convention (OpenSim's): the moment arm about joint `j` is `rⱼ = −∂l/∂qⱼ`, so a muscle
//! that shortens when `qⱼ` grows has a positive moment arm, and its tension `F` contributes the
//! joint torque `τⱼ = rⱼ F`. The musculotendon lengthens at `l̇ = (∂l/∂q)·q̇ = −r·q̇`, and the
//! muscle's power into the skeleton is `τ·q̇ = −F l̇` (positive while it shortens).
//! MotorNet's moment arms are `+∂l/∂q`; a path given as a length function (as MotorNet gives
//! its polynomials) needs no conversion.

use nalgebra::{RealField, SVector};

use crate::c;
use crate::geometric::{GeometricPath, PathError};
use crate::spatial_path::SpatialGeometricPath;

/// A musculotendon path over `N` joint coordinates.
pub trait MusclePath<const N: usize> {
    /// The musculotendon length `l(q)`, m.
    fn length<T: RealField + Copy>(&self, q: &SVector<T, N>) -> T;
    /// The moment arms `r(q) = −∂l/∂q`, m per rad (or dimensionless for a prismatic joint).
    fn moment_arms<T: RealField + Copy>(&self, q: &SVector<T, N>) -> SVector<T, N>;
    /// `Ok` where the length and the moment arms are defined at `q` (closed-form paths:
    /// everywhere; a geometric path fails where a segment has length zero).
    ///
    /// # Errors
    ///
    /// Why the path is undefined at `q`.
    fn check<T: RealField + Copy>(&self, _q: &SVector<T, N>) -> Result<(), PathError> {
        Ok(())
    }
    /// The length and the moment arms at `q` in one pass where the path allows (a geometric
    /// path computes its frames once), or why they are undefined ([`check`](Self::check)).
    ///
    /// # Errors
    ///
    /// Why the path is undefined at `q`.
    fn length_and_moment_arms<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
    ) -> Result<(T, SVector<T, N>), PathError> {
        self.check(q)?;
        Ok((self.length(q), self.moment_arms(q)))
    }
}

/// Constant moment arms (a table as in Selen, Franklin & Wolpert's arm models):
/// `l(q) = l₀ − Σⱼ rⱼ qⱼ`, so `−∂l/∂qⱼ = rⱼ` everywhere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantMomentArms<const N: usize> {
    /// The length at `q = 0`, m.
    pub length_at_zero: f64,
    /// The moment arm about each joint, m.
    pub moment_arms: [f64; N],
}

impl<const N: usize> MusclePath<N> for ConstantMomentArms<N> {
    fn length<T: RealField + Copy>(&self, q: &SVector<T, N>) -> T {
        let mut l = c::<T>(self.length_at_zero);
        for j in 0..N {
            l -= c::<T>(self.moment_arms[j]) * q[j];
        }
        l
    }

    fn moment_arms<T: RealField + Copy>(&self, _q: &SVector<T, N>) -> SVector<T, N> {
        SVector::from_fn(|j, _| c::<T>(self.moment_arms[j]))
    }
}

/// A path whose length is a quadratic in each joint coordinate, MotorNet's `arm26` form:
/// `l(q) = a₀ + Σⱼ (a₁ⱼ + a₂ⱼ dⱼ) dⱼ` with `dⱼ = qⱼ − a₃ⱼ`, so
/// `rⱼ = −∂l/∂qⱼ = −(a₁ⱼ + 2 a₂ⱼ dⱼ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolynomialPath<const N: usize> {
    /// `a₀`, m.
    pub a0: f64,
    /// `a₁ⱼ`, m/rad.
    pub a1: [f64; N],
    /// `a₂ⱼ`, m/rad².
    pub a2: [f64; N],
    /// `a₃ⱼ`, the joint offsets, rad.
    pub a3: [f64; N],
}

impl<const N: usize> MusclePath<N> for PolynomialPath<N> {
    fn length<T: RealField + Copy>(&self, q: &SVector<T, N>) -> T {
        let mut l = c::<T>(self.a0);
        for j in 0..N {
            let d = q[j] - c(self.a3[j]);
            l += (c::<T>(self.a1[j]) + c::<T>(self.a2[j]) * d) * d;
        }
        l
    }

    fn moment_arms<T: RealField + Copy>(&self, q: &SVector<T, N>) -> SVector<T, N> {
        SVector::from_fn(|j, _| {
            let d = q[j] - c(self.a3[j]);
            -(c::<T>(self.a1[j]) + c::<T>(2.0 * self.a2[j]) * d)
        })
    }
}

/// Any kind of path, so that one arm can mix them.
#[derive(Clone, Debug, PartialEq)]
pub enum Path<const N: usize> {
    /// [`ConstantMomentArms`].
    Constant(ConstantMomentArms<N>),
    /// [`PolynomialPath`].
    Polynomial(PolynomialPath<N>),
    /// [`GeometricPath`].
    Geometric(GeometricPath<N>),
    /// [`SpatialGeometricPath`].
    Spatial(SpatialGeometricPath<N>),
}

impl<const N: usize> MusclePath<N> for Path<N> {
    fn length<T: RealField + Copy>(&self, q: &SVector<T, N>) -> T {
        match self {
            Path::Constant(p) => p.length(q),
            Path::Polynomial(p) => p.length(q),
            Path::Geometric(p) => p.length(q),
            Path::Spatial(p) => p.length(q),
        }
    }

    fn moment_arms<T: RealField + Copy>(&self, q: &SVector<T, N>) -> SVector<T, N> {
        match self {
            Path::Constant(p) => p.moment_arms(q),
            Path::Polynomial(p) => p.moment_arms(q),
            Path::Geometric(p) => p.moment_arms(q),
            Path::Spatial(p) => p.moment_arms(q),
        }
    }

    fn check<T: RealField + Copy>(&self, q: &SVector<T, N>) -> Result<(), PathError> {
        match self {
            Path::Geometric(p) => p.check(q),
            Path::Spatial(p) => p.check(q),
            _ => Ok(()),
        }
    }

    fn length_and_moment_arms<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
    ) -> Result<(T, SVector<T, N>), PathError> {
        match self {
            Path::Constant(p) => Ok((p.length(q), p.moment_arms(q))),
            Path::Polynomial(p) => Ok((p.length(q), p.moment_arms(q))),
            Path::Geometric(p) => p.try_length_and_moment_arms(q),
            Path::Spatial(p) => p.try_length_and_moment_arms(q),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use num_dual::Dual64;

    /// The moment arms are minus the derivative of the length, computed here by forward-mode
    /// dual numbers on `length` alone.
    #[test]
    fn moment_arms_are_minus_the_derivative_of_length() {
        let paths = [
            Path::Polynomial(PolynomialPath {
                a0: 0.2859,
                a1: [0.0, -0.014],
                a2: [0.0, -4e-3],
                a3: [std::f64::consts::PI, 0.0],
            }),
            Path::Constant(ConstantMomentArms {
                length_at_zero: 0.3,
                moment_arms: [0.02, -0.035],
            }),
        ];
        for path in paths {
            for (q0, q1) in [(0.3, 1.2), (2.0, 0.1), (-0.5, 2.5)] {
                let q = Vector2::new(q0, q1);
                let r = path.moment_arms(&q);
                for j in 0..2 {
                    let mut qd = q.map(Dual64::from_re);
                    qd[j] = qd[j].derivative();
                    let dl = path.length(&qd).eps;
                    assert!(
                        (r[j] + dl).abs() < 1e-15,
                        "joint {j} at {q:?}: r {} vs −∂l/∂q {}",
                        r[j],
                        -dl
                    );
                }
                assert!(path.length(&q) > 0.0);
            }
        }
    }
}
