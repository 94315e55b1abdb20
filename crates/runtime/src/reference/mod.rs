//! Hand-written implementations of [`ArmDynamics`](crate::ArmDynamics), the baselines that tests
//! and benchmarks compare generated code with.
//!
//! * [`TwoLinkClosedForm`]: the lecture's closed-form two-link arm, term by term.
//! * [`Rnea`]: any planar `N`-link chain by the recursive Newton–Euler algorithm, O(N) per
//!   inverse-dynamics call.
//!
//! Both use relative joint angles and the crate's conventions, and neither allocates.

mod rnea;
mod two_link;

pub use rnea::Rnea;
pub use two_link::{TwoLinkClosedForm, TwoLinkParams};
