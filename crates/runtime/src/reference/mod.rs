//! Hand-written implementations of [`ArmDynamics`](crate::ArmDynamics), the baselines that tests
//! and benchmarks compare generated code with.
//!
//! * [`TwoLinkClosedForm`]: the lecture's closed-form two-link arm, term by term.
//! * [`Rnea`]: any planar `N`-link chain by the recursive Newton–Euler algorithm, O(N) per
//!   inverse-dynamics call.
//! * [`SpatialChain`]: any spatial serial chain of revolute and prismatic joints (URDF
//!   semantics) by the recursive Newton–Euler algorithm, with the CRBA mass matrix, its
//!   derivatives, the Christoffel matrix, Jacobians and the articulated-body algorithm: the
//!   oracle for spatial arms. See [`spatial`] for its conventions.
//!
//! The planar ones use relative joint angles and the crate's conventions; none allocates.

mod rnea;
pub mod spatial;
mod two_link;

pub use rnea::Rnea;
pub use spatial::{JointKind, SpatialChain, SpatialJoint, SpatialLink};
pub use two_link::{TwoLinkClosedForm, TwoLinkParams};
