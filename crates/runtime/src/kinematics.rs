//! Kinematics of arms, separate from their dynamics: [`HandKinematics`] in a task space of
//! dimension `D` (2 for planar arms, 3 for spatial chains) and [`TipPose`], the full pose and
//! geometric Jacobian of a spatial arm's tip frame.
//!
//! Everything that only needs where the hand is and how it moves (hand-space controllers,
//! inverse kinematics, straight-line planning, drawing) is generic over `D`, so planar and
//! spatial arms share it; [`ArmDynamics`] carries the dimension-free rest.

use nalgebra::{IsometryMatrix3, RealField, SMatrix, SVector};

use crate::ArmDynamics;

/// Positions and Jacobians of an `N`-joint arm's hand and links in a `D`-dimensional task space
/// (`D = 2`: the plane of a planar arm, `x` right and `y` up; `D = 3`: the base frame of a
/// spatial chain).
///
/// The "hand" is the end of the last link (a spatial chain's tip frame origin). Like
/// [`ArmDynamics`], no method may allocate.
pub trait HandKinematics<T: RealField + Copy, const N: usize, const D: usize> {
    /// The position of the hand `H(q)`; for planar arms `H(q) = Σᵢ lᵢ (sin φᵢ, −cos φᵢ)`.
    fn hand_position(&self, q: &SVector<T, N>) -> SVector<T, D>;

    /// The hand Jacobian `J(q) = ∂H/∂q` (D × N), so that the hand velocity is `Ḣ = J q̇`.
    fn hand_jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, D, N>;

    /// The time derivative of the hand Jacobian, `J̇(q, q̇) = Σₖ (∂J/∂qₖ) q̇ₖ`, so that the hand
    /// acceleration is `Ḧ = J q̈ + J̇ q̇`.
    fn hand_jacobian_dot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, D, N>;

    /// The centre of mass of every link; for planar arms element `i` is link `i`'s proximal
    /// joint plus `rᵢ (sin φᵢ, −cos φᵢ)`.
    fn com_positions(&self, q: &SVector<T, N>) -> [SVector<T, D>; N];

    /// The distal end of every link: element `i` is where link `i + 1` is attached (joint
    /// `i + 2` in 1-based numbering), and the last element is the hand. The base (joint 1) is
    /// not included; for planar arms it is the origin and element `i` is
    /// `Σₖ₍ₖ≤ᵢ₎ lₖ (sin φₖ, −cos φₖ)`.
    fn joint_positions(&self, q: &SVector<T, N>) -> [SVector<T, D>; N];
}

/// References to an arm have its kinematics too; every method forwards.
impl<T: RealField + Copy, const N: usize, const D: usize, A: HandKinematics<T, N, D> + ?Sized>
    HandKinematics<T, N, D> for &A
{
    fn hand_position(&self, q: &SVector<T, N>) -> SVector<T, D> {
        (**self).hand_position(q)
    }
    fn hand_jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, D, N> {
        (**self).hand_jacobian(q)
    }
    fn hand_jacobian_dot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, D, N> {
        (**self).hand_jacobian_dot(q, qd)
    }
    fn com_positions(&self, q: &SVector<T, N>) -> [SVector<T, D>; N] {
        (**self).com_positions(q)
    }
    fn joint_positions(&self, q: &SVector<T, N>) -> [SVector<T, D>; N] {
        (**self).joint_positions(q)
    }
}

/// The full pose of a spatial arm's tip frame and its geometric Jacobian, in the base frame.
///
/// The rows of the Jacobians follow the spatial conventions: 0–2 the linear velocity of the
/// tip frame's origin (x, y, z), 3–5 the angular velocity of the last link, so that
/// `[ṗ; ω] = J q̇` and `[p̈; ω̇] = J q̈ + J̇ q̇`. Rows 0–2 are
/// [`HandKinematics::hand_jacobian`] of a 3-D arm.
pub trait TipPose<T: RealField + Copy, const N: usize> {
    /// The tip frame in the base frame, `x_base = R(q) x_tip + p(q)`.
    fn tip_pose(&self, q: &SVector<T, N>) -> IsometryMatrix3<T>;

    /// The geometric Jacobian `J(q)` (6 × N) of the tip frame.
    fn tip_jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, 6, N>;

    /// `J̇(q, q̇) = Σₖ (∂J/∂qₖ) q̇ₖ` of [`tip_jacobian`](Self::tip_jacobian).
    fn tip_jacobian_dot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, 6, N>;
}

impl<T: RealField + Copy, const N: usize, A: TipPose<T, N> + ?Sized> TipPose<T, N> for &A {
    fn tip_pose(&self, q: &SVector<T, N>) -> IsometryMatrix3<T> {
        (**self).tip_pose(q)
    }
    fn tip_jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, 6, N> {
        (**self).tip_jacobian(q)
    }
    fn tip_jacobian_dot(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, 6, N> {
        (**self).tip_jacobian_dot(q, qd)
    }
}

/// A planar arm: dynamics and kinematics in the plane. Implemented for every type that has
/// both, so that code written for planar arms needs one bound.
pub trait PlanarArm<T: RealField + Copy, const N: usize>:
    ArmDynamics<T, N> + HandKinematics<T, N, 2>
{
}

impl<T: RealField + Copy, const N: usize, A: ArmDynamics<T, N> + HandKinematics<T, N, 2> + ?Sized>
    PlanarArm<T, N> for A
{
}

/// A spatial arm: dynamics, kinematics in 3-D and the tip pose. Implemented for every type that
/// has all three.
pub trait SpatialArm<T: RealField + Copy, const N: usize>:
    ArmDynamics<T, N> + HandKinematics<T, N, 3> + TipPose<T, N>
{
}

impl<
    T: RealField + Copy,
    const N: usize,
    A: ArmDynamics<T, N> + HandKinematics<T, N, 3> + TipPose<T, N> + ?Sized,
> SpatialArm<T, N> for A
{
}
