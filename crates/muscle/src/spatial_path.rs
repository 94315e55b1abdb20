//! Geometric muscle paths on a spatial chain (OpenSim's `GeometryPath` without wrapping): an
//! origin, via points and an insertion, each fixed in a link of the chain or in its base,
//! joined by straight segments.
//!
//! The chain is a [`SpatialModel`] in URDF semantics: the frame of movable joint `k` is
//! `Tₖ = Tₖ₋₁ · Oₖ · Motion(qₖ)` (`T₀` the base, `Oₖ` the fixed transform from the previous
//! movable joint's frame, fixed joints between them composed into it), the motion a rotation
//! `Rot(aₖ, qₖ) = cos qₖ E + sin qₖ [aₖ]ₓ + (1 − cos qₖ) aₖaₖᵀ` about the unit axis `aₖ` or a
//! translation `aₖ qₖ`. A point of a link fixed to joint `k`'s frame (the joint's own child link,
//! or a link attached to it by fixed joints) is at `p = tₖ + Rₖ x`, `x` its coordinates there;
//! a point of the base, or of a link fixed to the base, does not move.
//!
//! The length is `l(q) = Σₛ ‖dₛ‖`, `dₛ = pₛ₊₁ − pₛ`, and exactly
//! `∂l/∂qⱼ = Σₛ êₛ · (∂pₛ₊₁/∂qⱼ − ∂pₛ/∂qⱼ)`, `êₛ = dₛ/‖dₛ‖`, where a point distal to joint `j`
//! moves with it as `∂p/∂qⱼ = ωⱼ × (p − oⱼ)` (revolute: `ωⱼ` the joint's axis and `oⱼ` its
//! origin in the base frame) or `ωⱼ` (prismatic), and not at all otherwise; a segment with both
//! ends distal to joint `j` moves rigidly with it and adds exactly 0. The moment arm is
//! `rⱼ = −∂l/∂qⱼ` (OpenSim's sign, as [`crate::paths`]). A segment of zero length has no
//! direction: [`MusclePath::check`] reports it. Nothing allocates.

use nalgebra::{Isometry3, Matrix3, Point3, RealField, SVector, Vector3};

use armdyn_model::{JointType, PointFrame, SpatialModel, SpatialPathPoint};

use crate::c;
use crate::geometric::{GeometricPathError, MIN_SEGMENT_LENGTH, PathError};
use crate::paths::MusclePath;

/// One movable joint: its fixed transform from the previous movable joint's frame, its unit
/// axis and kind.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Step {
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
    axis: [f64; 3],
    prismatic: bool,
}

/// A path point in the frame of the movable joint it moves with (`None`: the base).
#[derive(Clone, Copy, Debug, PartialEq)]
struct ChainPoint {
    joint: Option<usize>,
    at: [f64; 3],
}

/// Straight segments between points fixed in the links of a spatial chain of `N` movable
/// joints.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialGeometricPath<const N: usize> {
    steps: [Step; N],
    points: Vec<ChainPoint>,
    /// The points as given.
    given: Vec<SpatialPathPoint>,
}

/// The frames of a posture: each movable joint's rotation `Rₖ` and position `tₖ` in the base
/// frame, its axis `ωₖ` and origin `oₖ` (before its own motion).
struct Frames<T: RealField + Copy, const N: usize> {
    rotation: [Matrix3<T>; N],
    translation: [Vector3<T>; N],
    axis: [Vector3<T>; N],
    origin: [Vector3<T>; N],
}

fn matrix<T: RealField + Copy>(m: &[[f64; 3]; 3]) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| c(m[i][j]))
}

fn vector<T: RealField + Copy>(v: &[f64; 3]) -> Vector3<T> {
    Vector3::new(c(v[0]), c(v[1]), c(v[2]))
}

impl<const N: usize> SpatialGeometricPath<N> {
    /// The path through `points` on `model`'s links.
    ///
    /// # Errors
    ///
    /// Fewer than two points, a point in a link the chain does not have, a value that is not
    /// finite, a movable joint without a direction, or a chain without `N` movable joints.
    pub fn on_model(
        model: &SpatialModel,
        points: Vec<SpatialPathPoint>,
    ) -> Result<SpatialGeometricPath<N>, GeometricPathError> {
        if model.dof() != N {
            return Err(GeometricPathError::Joints {
                got: model.dof(),
                want: N,
            });
        }
        if points.len() < 2 {
            return Err(GeometricPathError::TooFewPoints(points.len()));
        }
        // Per joint of the model: the movable joint whose frame its child link is fixed in,
        // and the transform from that frame to the link's.
        let mut placed: Vec<(Option<usize>, Isometry3<f64>)> =
            Vec::with_capacity(model.joints.len());
        let mut steps = Vec::with_capacity(N);
        let mut pending = Isometry3::identity();
        let mut last: Option<usize> = None;
        for (i, joint) in model.joints.iter().enumerate() {
            let origin = joint.origin.isometry();
            if joint.kind.is_movable() {
                let transform = pending * origin;
                let axis = Vector3::from(joint.axis);
                let norm = axis.norm();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(GeometricPathError::NoAxis(i + 1));
                }
                let axis = axis / norm;
                let r = transform.rotation.to_rotation_matrix();
                let t = transform.translation.vector;
                steps.push(Step {
                    rotation: std::array::from_fn(|a| std::array::from_fn(|b| r[(a, b)])),
                    translation: [t.x, t.y, t.z],
                    axis: [axis.x, axis.y, axis.z],
                    prismatic: joint.kind == JointType::Prismatic,
                });
                last = Some(steps.len() - 1);
                pending = Isometry3::identity();
            } else {
                pending *= origin;
            }
            placed.push((last, pending));
        }
        let steps: [Step; N] = steps.try_into().map_err(|_| GeometricPathError::Joints {
            got: model.dof(),
            want: N,
        })?;
        let mut chain_points = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if !p.at.iter().all(|x| x.is_finite()) {
                return Err(GeometricPathError::NotFinite(i + 1));
            }
            let x = Point3::from(p.at);
            let (joint, at) = match p.frame {
                PointFrame::Ground => (None, x),
                PointFrame::Link(j) => {
                    let Some((joint, transform)) = placed.get(j) else {
                        return Err(GeometricPathError::NoSuchLink {
                            point: i + 1,
                            link: j + 1,
                            joints: model.joints.len(),
                        });
                    };
                    (*joint, transform * x)
                }
            };
            chain_points.push(ChainPoint {
                joint,
                at: [at.x, at.y, at.z],
            });
        }
        Ok(SpatialGeometricPath {
            steps,
            points: chain_points,
            given: points,
        })
    }

    /// The points as given, origin first.
    pub fn points(&self) -> &[SpatialPathPoint] {
        &self.given
    }

    fn frames<T: RealField + Copy>(&self, q: &SVector<T, N>) -> Frames<T, N> {
        let mut f = Frames {
            rotation: [Matrix3::identity(); N],
            translation: [Vector3::zeros(); N],
            axis: [Vector3::zeros(); N],
            origin: [Vector3::zeros(); N],
        };
        let (mut r, mut t) = (Matrix3::<T>::identity(), Vector3::<T>::zeros());
        for (k, step) in self.steps.iter().enumerate() {
            let r0 = r * matrix::<T>(&step.rotation);
            let o = t + r * vector::<T>(&step.translation);
            let a = vector::<T>(&step.axis);
            let w = r0 * a;
            if step.prismatic {
                r = r0;
                t = o + w * q[k];
            } else {
                let (s, co) = q[k].sin_cos();
                let motion = Matrix3::identity() * co
                    + a.cross_matrix() * s
                    + a * a.transpose() * (T::one() - co);
                r = r0 * motion;
                t = o;
            }
            f.rotation[k] = r;
            f.translation[k] = t;
            f.axis[k] = w;
            f.origin[k] = o;
        }
        f
    }

    fn position<T: RealField + Copy>(&self, f: &Frames<T, N>, p: &ChainPoint) -> Vector3<T> {
        let x = vector::<T>(&p.at);
        match p.joint {
            None => x,
            Some(k) => f.translation[k] + f.rotation[k] * x,
        }
    }

    /// `∂p/∂qⱼ` of the point `p` (at `at`).
    fn velocity<T: RealField + Copy>(
        &self,
        f: &Frames<T, N>,
        p: &ChainPoint,
        at: &Vector3<T>,
        j: usize,
    ) -> Vector3<T> {
        match p.joint {
            Some(k) if j <= k => {
                if self.steps[j].prismatic {
                    f.axis[j]
                } else {
                    f.axis[j].cross(&(at - f.origin[j]))
                }
            }
            _ => Vector3::zeros(),
        }
    }

    /// Every point's position at `q` in the base frame, origin first.
    pub fn positions<T: RealField + Copy>(&self, q: &SVector<T, N>) -> Vec<Vector3<T>> {
        let f = self.frames(q);
        self.points.iter().map(|p| self.position(&f, p)).collect()
    }

    /// The length and the moment arms at `q`, or why they are undefined.
    ///
    /// # Errors
    ///
    /// A segment shorter than [`MIN_SEGMENT_LENGTH`], or a posture that is not finite.
    pub fn try_length_and_moment_arms<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
    ) -> Result<(T, SVector<T, N>), PathError> {
        let f = self.frames(q);
        let mut l = T::zero();
        let mut dl = SVector::<T, N>::zeros();
        let mut from = self.position(&f, &self.points[0]);
        for s in 0..self.points.len() - 1 {
            let to = self.position(&f, &self.points[s + 1]);
            let d = to - from;
            let n = d.norm();
            if !n.is_finite() {
                return Err(PathError::NotFinite);
            }
            if n <= c(MIN_SEGMENT_LENGTH) {
                return Err(PathError::ZeroSegment { segment: s });
            }
            l += n;
            let e = d / n;
            let (a, b) = (self.points[s].joint, self.points[s + 1].joint);
            for j in 0..N {
                // A segment whose ends both move with joint j turns (or slides) as a whole and
                // keeps its length: its part of ∂l/∂qⱼ is exactly 0.
                let moves = |k: Option<usize>| k.is_some_and(|k| j <= k);
                if moves(a) == moves(b) {
                    continue;
                }
                let v = self.velocity(&f, &self.points[s + 1], &to, j)
                    - self.velocity(&f, &self.points[s], &from, j);
                dl[j] += e.dot(&v);
            }
            from = to;
        }
        Ok((l, -dl))
    }
}

impl<const N: usize> MusclePath<N> for SpatialGeometricPath<N> {
    fn length<T: RealField + Copy>(&self, q: &SVector<T, N>) -> T {
        let f = self.frames(q);
        let mut from = self.position(&f, &self.points[0]);
        let mut l = T::zero();
        for p in &self.points[1..] {
            let to = self.position(&f, p);
            l += (to - from).norm();
            from = to;
        }
        l
    }

    /// The moment arms; zero where [`check`](MusclePath::check) fails.
    fn moment_arms<T: RealField + Copy>(&self, q: &SVector<T, N>) -> SVector<T, N> {
        self.try_length_and_moment_arms(q)
            .map_or_else(|_| SVector::zeros(), |(_, r)| r)
    }

    fn check<T: RealField + Copy>(&self, q: &SVector<T, N>) -> Result<(), PathError> {
        self.try_length_and_moment_arms(q).map(|_| ())
    }

    fn length_and_moment_arms<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
    ) -> Result<(T, SVector<T, N>), PathError> {
        self.try_length_and_moment_arms(q)
    }
}
