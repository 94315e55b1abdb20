//! A spatial serial chain of revolute and prismatic joints, evaluated numerically by the
//! recursive Newton–Euler algorithm and its relatives (CRBA, ABA): the reference that spatial
//! equations of motion are checked against.
//!
//! # Description (URDF semantics)
//!
//! Joint `i` (0-based) sits in the frame of link `i − 1` (the base for `i = 0`), moved by the
//! fixed transform `origin` (`R₀ᵢ`, `tᵢ`): its joint frame is `(R_{i−1} R₀ᵢ, o_{i−1} + R_{i−1} tᵢ)`.
//! The joint moves link `i` relative to that frame about (revolute) or along (prismatic) the
//! unit `axis` `aᵢ`, given in the joint frame:
//!
//! * revolute: `Rᵢ = R_{i−1} R₀ᵢ Rot(aᵢ, qᵢ)`, `oᵢ = o_{i−1} + R_{i−1} tᵢ`;
//! * prismatic: `Rᵢ = R_{i−1} R₀ᵢ`, `oᵢ = o_{i−1} + R_{i−1} tᵢ + qᵢ R_{i−1} R₀ᵢ aᵢ`;
//!
//! so `q = 0` puts every link frame on its joint frame. Link `i` has mass `mᵢ`, centre of mass
//! `cᵢ` and inertia tensor `Iᵢ` about the centre of mass, both in link `i`'s frame. The tip is a
//! fixed frame on the last link. Joint `i` has viscous damping `Dᵢ = bᵢ q̇ᵢ`, and gravity is the
//! acceleration vector `g` in the base frame (`(0, −9.81, 0)` for the planar arms,
//! `(0, 0, −9.81)` for URDF).
//!
//! # Conventions of the results
//!
//! * Every vector and rotation is in the base frame.
//! * Geometric Jacobians are 6 × N: rows 0–2 the linear velocity of the named point, rows 3–5
//!   the angular velocity of its link, `(v; ω) = J q̇`.
//! * The potential energy `U(q) = −Σᵢ mᵢ g·pᵢ(q)`, with `pᵢ` link `i`'s centre of mass in the
//!   base frame, is reported relative to `q = 0`
//!   ([`potential_energy`](SpatialChain::potential_energy)) like the planar arms, and also
//!   absolute ([`potential_energy_absolute`](SpatialChain::potential_energy_absolute)).
//! * `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`: torques for revolute joints, forces for prismatic
//!   ones.
//!
//! # Spatial algebra
//!
//! Internally all spatial vectors are Plücker coordinates in the base frame at the base origin
//! `O` (Featherstone, "Rigid Body Dynamics Algorithms", 2008): a motion `(ω; v)` with `v` the
//! velocity of the body point at `O`, a force `(n; f)` with `n` the moment about `O`. Joint `i`'s
//! motion subspace is `Sᵢ = (âᵢ; oᵢ × âᵢ)` (revolute) or `(0; âᵢ)` (prismatic), `âᵢ` the axis in
//! the base frame. Since the base frame is inertial, the Newton–Euler equation of a body is
//! `f = I a + v ×* I v` in these coordinates, with no frame transforms between links.
//!
//! # Example
//!
//! ```
//! use armdyn_runtime::nalgebra::{IsometryMatrix3, Matrix3, SVector, Vector3};
//! use armdyn_runtime::reference::spatial::{JointKind, SpatialChain, SpatialJoint, SpatialLink};
//!
//! // A pendulum about x hanging along −z, URDF's gravity: τ = (I + m r²) q̈ + m g r sin q.
//! let joint = SpatialJoint {
//!     kind: JointKind::Revolute,
//!     origin: IsometryMatrix3::identity(),
//!     axis: Vector3::x(),
//!     damping: 0.0,
//! };
//! let link = SpatialLink {
//!     mass: 2.0,
//!     com: Vector3::new(0.0, 0.0, -0.5),
//!     inertia: Matrix3::identity() * 0.01,
//! };
//! let gravity = Vector3::new(0.0, 0.0, -9.81);
//! let tip = IsometryMatrix3::translation(0.0, 0.0, -1.0);
//! let chain = SpatialChain::new([joint], [link], gravity, tip)?;
//!
//! let q = SVector::from([0.3_f64]);
//! let tau = chain.inverse_dynamics(&q, &SVector::zeros(), &SVector::from([1.0]));
//! let expected = 0.01 + 2.0 * 0.25 + 2.0 * 9.81 * 0.5 * q[0].sin();
//! assert!((tau[0] - expected).abs() < 1e-12);
//! let p = chain.tip_pose(&q).translation.vector;
//! assert!((p - Vector3::new(0.0, q[0].sin(), -q[0].cos())).norm() < 1e-12);
//! # Ok::<(), armdyn_runtime::reference::spatial::ChainError>(())
//! ```

mod algebra;
mod dynamics;
#[cfg(feature = "model")]
mod from_model;
mod kinematics;

use core::fmt;

use nalgebra::{IsometryMatrix3, Matrix3, RealField, Vector3, convert};

#[cfg(feature = "model")]
pub use from_model::{ModelChainError, isometry};
pub use kinematics::Frames;

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about the axis by the angle `q`.
    Revolute,
    /// Translation along the axis by the distance `q`.
    Prismatic,
}

/// A joint: its kind, its fixed placement in the parent link's frame, its axis and damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialJoint<T: RealField + Copy> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame in the parent link's frame (URDF `origin`): `x_parent = R₀ x_joint + t`.
    pub origin: IsometryMatrix3<T>,
    /// The unit axis of rotation or translation, in the joint frame.
    pub axis: Vector3<T>,
    /// The viscous damping `b`: the joint's friction torque (or force) is `b q̇`.
    pub damping: T,
}

/// A link's inertial parameters, in the link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialLink<T: RealField + Copy> {
    /// The mass `m ≥ 0`.
    pub mass: T,
    /// The centre of mass, in the link frame.
    pub com: Vector3<T>,
    /// The inertia tensor about the centre of mass, in the link frame: symmetric, positive
    /// semi-definite, principal moments satisfying the triangle inequality.
    pub inertia: Matrix3<T>,
}

/// A spatial serial chain of `N` joints and links with a tip frame, evaluated by the recursive
/// Newton–Euler algorithm (see the [module documentation](self) for the conventions).
///
/// Nothing here allocates: every pass works on fixed-size arrays on the stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialChain<T: RealField + Copy, const N: usize> {
    joints: [SpatialJoint<T>; N],
    links: [SpatialLink<T>; N],
    gravity: Vector3<T>,
    tip: IsometryMatrix3<T>,
}

/// The part of a chain description that an error refers to (0-based indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChainPart {
    /// The whole chain.
    Chain,
    /// Joint `i`.
    Joint(usize),
    /// Link `i`.
    Link(usize),
    /// The gravity vector.
    Gravity,
    /// The tip frame.
    Tip,
}

impl fmt::Display for ChainPart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChainPart::Chain => f.write_str("the chain"),
            ChainPart::Joint(i) => write!(f, "joint {i}"),
            ChainPart::Link(i) => write!(f, "link {i}"),
            ChainPart::Gravity => f.write_str("gravity"),
            ChainPart::Tip => f.write_str("the tip frame"),
        }
    }
}

/// What is wrong with a chain description.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ChainProblem {
    /// The chain has no joint.
    NoJoints,
    /// The named field has a NaN or infinite entry.
    NonFinite(&'static str),
    /// The axis is not a unit vector (it may be zero).
    AxisNotUnit,
    /// The rotation of the named transform is not orthonormal with determinant +1.
    NotARotation(&'static str),
    /// The mass is negative.
    NegativeMass,
    /// The damping is negative.
    NegativeDamping,
    /// The inertia tensor is not symmetric.
    InertiaNotSymmetric,
    /// The inertia tensor is not positive semi-definite.
    InertiaNotPositiveSemidefinite,
    /// The principal moments violate the triangle inequality `I₁ + I₂ ≥ I₃`.
    TriangleInequality,
}

impl fmt::Display for ChainProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChainProblem::NoJoints => f.write_str("has no joint"),
            ChainProblem::NonFinite(field) => write!(f, "`{field}` is not finite"),
            ChainProblem::AxisNotUnit => f.write_str("`axis` is not a unit vector"),
            ChainProblem::NotARotation(field) => {
                write!(
                    f,
                    "`{field}` is not a rotation (orthonormal, determinant +1)"
                )
            }
            ChainProblem::NegativeMass => f.write_str("`mass` is negative"),
            ChainProblem::NegativeDamping => f.write_str("`damping` is negative"),
            ChainProblem::InertiaNotSymmetric => f.write_str("`inertia` is not symmetric"),
            ChainProblem::InertiaNotPositiveSemidefinite => {
                f.write_str("`inertia` is not positive semi-definite")
            }
            ChainProblem::TriangleInequality => f.write_str(
                "`inertia`'s principal moments violate the triangle inequality I₁ + I₂ ≥ I₃",
            ),
        }
    }
}

/// A chain description rejected by [`SpatialChain::new`]: where, and what is wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChainError {
    /// The part of the description.
    pub part: ChainPart,
    /// The problem.
    pub problem: ChainProblem,
}

impl fmt::Display for ChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.part, self.problem)
    }
}

impl std::error::Error for ChainError {}

impl<T: RealField + Copy, const N: usize> SpatialChain<T, N> {
    /// A chain from its joints, links, gravity vector (base frame) and tip frame (in the last
    /// link's frame), checked.
    ///
    /// Tolerances are relative, `√ε` of the scalar type (about `1.5e-8` for `f64`): the axis
    /// must have unit length, each rotation `R` must satisfy `RᵀR = 1` and `det R = 1`, each
    /// inertia tensor `I` must be symmetric, positive semi-definite and satisfy the triangle
    /// inequality (equivalently, `½ tr(I) 1 − I`, the second moment of the mass distribution,
    /// is positive semi-definite); masses and dampings must not be negative.
    ///
    /// # Errors
    ///
    /// The first problem found, in the order joints and links by index, gravity, tip.
    pub fn new(
        joints: [SpatialJoint<T>; N],
        links: [SpatialLink<T>; N],
        gravity: Vector3<T>,
        tip: IsometryMatrix3<T>,
    ) -> Result<Self, ChainError> {
        let fail = |part, problem| Err(ChainError { part, problem });
        if N == 0 {
            return fail(ChainPart::Chain, ChainProblem::NoJoints);
        }
        let tol = T::default_epsilon().sqrt();
        for i in 0..N {
            let (joint, link) = (&joints[i], &links[i]);
            let part = ChainPart::Joint(i);
            check_transform(&joint.origin, "origin", part, tol)?;
            if !all_finite(joint.axis.as_slice()) {
                return fail(part, ChainProblem::NonFinite("axis"));
            }
            if (joint.axis.norm() - T::one()).abs() > tol {
                return fail(part, ChainProblem::AxisNotUnit);
            }
            if !joint.damping.is_finite() {
                return fail(part, ChainProblem::NonFinite("damping"));
            }
            if joint.damping < T::zero() {
                return fail(part, ChainProblem::NegativeDamping);
            }
            let part = ChainPart::Link(i);
            if !link.mass.is_finite() {
                return fail(part, ChainProblem::NonFinite("mass"));
            }
            if link.mass < T::zero() {
                return fail(part, ChainProblem::NegativeMass);
            }
            if !all_finite(link.com.as_slice()) {
                return fail(part, ChainProblem::NonFinite("com"));
            }
            check_inertia(&link.inertia, tol).map_err(|problem| ChainError { part, problem })?;
        }
        if !all_finite(gravity.as_slice()) {
            return fail(ChainPart::Gravity, ChainProblem::NonFinite("gravity"));
        }
        check_transform(&tip, "tip", ChainPart::Tip, tol)?;
        Ok(SpatialChain {
            joints,
            links,
            gravity,
            tip,
        })
    }

    /// The joints.
    pub fn joints(&self) -> &[SpatialJoint<T>; N] {
        &self.joints
    }

    /// The links.
    pub fn links(&self) -> &[SpatialLink<T>; N] {
        &self.links
    }

    /// The gravitational acceleration `g`, in the base frame.
    pub fn gravity_vector(&self) -> Vector3<T> {
        self.gravity
    }

    /// The tip frame, in the last link's frame.
    pub fn tip(&self) -> IsometryMatrix3<T> {
        self.tip
    }
}

impl<const N: usize> SpatialChain<f64, N> {
    /// The same chain in another scalar type (e.g. `f32`, or dual numbers), unchecked: the
    /// description was checked in `f64`.
    pub fn cast<U: RealField + Copy>(&self) -> SpatialChain<U, N> {
        let iso = |x: &IsometryMatrix3<f64>| {
            IsometryMatrix3::from_parts(
                x.translation.vector.map(convert).into(),
                nalgebra::Rotation3::from_matrix_unchecked(x.rotation.matrix().map(convert)),
            )
        };
        SpatialChain {
            joints: self.joints.map(|j| SpatialJoint {
                kind: j.kind,
                origin: iso(&j.origin),
                axis: j.axis.map(convert),
                damping: convert(j.damping),
            }),
            links: self.links.map(|l| SpatialLink {
                mass: convert(l.mass),
                com: l.com.map(convert),
                inertia: l.inertia.map(convert),
            }),
            gravity: self.gravity.map(convert),
            tip: iso(&self.tip),
        }
    }
}

/// The transform from URDF's `origin`: translation `xyz`, then the rotation `rpy` as fixed-axis
/// X–Y–Z angles, `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn origin_xyz_rpy<T: RealField + Copy>(xyz: Vector3<T>, rpy: Vector3<T>) -> IsometryMatrix3<T> {
    IsometryMatrix3::from_parts(
        xyz.into(),
        nalgebra::Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z),
    )
}

fn all_finite<T: RealField + Copy>(values: &[T]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn check_transform<T: RealField + Copy>(
    x: &IsometryMatrix3<T>,
    field: &'static str,
    part: ChainPart,
    tol: T,
) -> Result<(), ChainError> {
    let r = x.rotation.matrix();
    if !all_finite(x.translation.vector.as_slice()) || !all_finite(r.as_slice()) {
        return Err(ChainError {
            part,
            problem: ChainProblem::NonFinite(field),
        });
    }
    let orthonormal = (r.transpose() * r - Matrix3::identity()).amax() <= tol;
    if !orthonormal || (r.determinant() - T::one()).abs() > tol {
        return Err(ChainError {
            part,
            problem: ChainProblem::NotARotation(field),
        });
    }
    Ok(())
}

/// Symmetric, positive semi-definite, and the second moment `Σ = ½ tr(I) 1 − I` positive
/// semi-definite (the triangle inequality of the principal moments), all to `tol` relative to
/// the largest entry.
fn check_inertia<T: RealField + Copy>(inertia: &Matrix3<T>, tol: T) -> Result<(), ChainProblem> {
    if !all_finite(inertia.as_slice()) {
        return Err(ChainProblem::NonFinite("inertia"));
    }
    let scale = inertia.amax();
    if (inertia - inertia.transpose()).amax() > tol * scale {
        return Err(ChainProblem::InertiaNotSymmetric);
    }
    let half: T = convert(0.5);
    if !positive_semidefinite(inertia, tol, scale) {
        return Err(ChainProblem::InertiaNotPositiveSemidefinite);
    }
    let second_moment = Matrix3::identity() * (half * inertia.trace()) - inertia;
    if !positive_semidefinite(&second_moment, tol, scale) {
        return Err(ChainProblem::TriangleInequality);
    }
    Ok(())
}

/// A symmetric 3 × 3 matrix is positive semi-definite iff all its principal minors are ≥ 0;
/// here the minors of order `k` may be down to `−tol · sᵏ`, with `s` the largest entry of `scale`.
fn positive_semidefinite<T: RealField + Copy>(a: &Matrix3<T>, tol: T, scale: T) -> bool {
    let diagonal = (0..3).all(|i| a[(i, i)] >= -tol * scale);
    let minor = |i: usize, j: usize| a[(i, i)] * a[(j, j)] - a[(i, j)] * a[(j, i)];
    let minors = [minor(0, 1), minor(0, 2), minor(1, 2)]
        .iter()
        .all(|&m| m >= -tol * scale * scale);
    diagonal && minors && a.determinant() >= -tol * scale * scale * scale
}
