//! The documented large movement of the lecture's two-link arm in a horizontal plane.
//!
//! Uno, Kawato & Suzuki (1989) model the arm moving in a horizontal plane, so gravity does no
//! work on it: here that is the lecture's arm (`models/two_link.toml`, generated as
//! [`TwoLinkArm`]) with `g = 0`.
//!
//! [`TwoLinkArm`] is the generated module of `models/two_link.toml` that `armdyn-generated`
//! commits for review (`generated/committed/two_link.rs`, which that crate's `fresh` test keeps
//! byte for byte equal to a fresh derivation), included here so that this crate links the arm
//! without running a derivation in its build.
//! Read the plane from above with the shoulder at the origin, `−y` straight ahead
//! (`q = 0` is the arm stretched forward) and `+x` to the right: a right arm, its elbow
//! pointing outward and back ([`Elbow::Negative`]).
//!
//! The movement [`side_to_front`] goes from [`SIDE`] `= (0.65, 0)` m, the hand out to the
//! right at shoulder level with the elbow slightly bent (0.65 of the 0.794 m reach), to
//! [`FRONT`] `= (−0.1, −0.45)` m, in front of the body just inside the shoulder, in
//! [`DURATION`] `= 0.6` s: a distance of 0.875 m across the workspace, in the spirit of
//! Uno et al.'s T7 → T8 (a target to the side with the arm nearly stretched to one in front of
//! the body). The coordinates are this crate's choice for the lecture arm, not the paper's.

use armdyn_plan::{Elbow, TwoLinkIk};
use armdyn_runtime::nalgebra::Vector2;

use crate::{ReachError, ReachProblem};

/// The generated code of `models/two_link.toml` (`generated/committed/two_link.rs`).
#[allow(missing_docs, clippy::all)]
mod two_link {
    include!("../../../generated/committed/two_link.rs");
}

pub use two_link::{TwoLinkArm, TwoLinkArmParams};

/// Start of the documented movement: hand to the side, `(0.65, 0)` m.
pub const SIDE: [f64; 2] = [0.65, 0.0];
/// End of the documented movement: hand in front of the body, `(−0.1, −0.45)` m.
pub const FRONT: [f64; 2] = [-0.1, -0.45];
/// Duration of the documented movement, seconds.
pub const DURATION: f64 = 0.6;

/// The lecture's arm in a horizontal plane: the generated [`TwoLinkArm`] with the model's
/// values and `g = 0`.
pub fn horizontal_arm() -> TwoLinkArm<f64> {
    TwoLinkArm::new(TwoLinkArmParams {
        g: 0.0,
        ..TwoLinkArmParams::default()
    })
}

/// The documented movement from [`SIDE`] to [`FRONT`] in [`DURATION`] on [`horizontal_arm`],
/// elbow branch [`Elbow::Negative`].
///
/// # Errors
/// None in practice (the targets are reachable); the signature is that of
/// [`ReachProblem::two_link`].
pub fn side_to_front() -> Result<ReachProblem<TwoLinkArm<f64>, TwoLinkIk, 2>, ReachError> {
    ReachProblem::two_link(
        horizontal_arm(),
        Vector2::from(SIDE),
        Vector2::from(FRONT),
        DURATION,
        Elbow::Negative,
    )
}
