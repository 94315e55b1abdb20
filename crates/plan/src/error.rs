//! Errors of planning and inverse kinematics.

use crate::Sig;

/// A hand target in 2-D or 3-D, for messages: `(x, y)` or `(x, y, z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    coordinates: [f64; 3],
    dimension: usize,
}

impl Point {
    /// The point of a `D`-vector (`D` ≤ 3; further coordinates are left out).
    pub fn of<const D: usize>(v: &armdyn_runtime::nalgebra::SVector<f64, D>) -> Point {
        let mut coordinates = [0.0; 3];
        for (c, x) in coordinates.iter_mut().zip(v.iter()) {
            *c = *x;
        }
        Point {
            coordinates,
            dimension: D.min(3),
        }
    }

    /// The coordinates.
    pub fn coordinates(&self) -> &[f64] {
        &self.coordinates[..self.dimension]
    }
}

impl core::fmt::Display for Point {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let parts: Vec<String> = self
            .coordinates()
            .iter()
            .map(|c| {
                if c.is_finite() {
                    Sig(*c).to_string()
                } else {
                    ::armdyn_model::human(*c).to_string()
                }
            })
            .collect();
        write!(f, "({})", parts.join(", "))
    }
}

/// Why inverse kinematics found no joint angles for a hand target.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The target is farther from the base than the arm reaches (`|x| > Σ lᵢ`).
    #[error(
        "target ({}, {}) is {} m out of reach (max {} m)",
        Sig(*x), Sig(*y), Sig(*distance), Sig(*max_reach)
    )]
    OutOfReach {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// How far beyond the maximum reach the target is, `|x| − max_reach`.
        distance: f64,
        /// The maximum reach `Σ lᵢ`.
        max_reach: f64,
    },
    /// The target is closer to the base than the arm can fold (`|x| < min_reach`).
    #[error(
        "target ({}, {}) is {} m too close to the base (min reach {} m)",
        Sig(*x), Sig(*y), Sig(*distance), Sig(*min_reach)
    )]
    TooClose {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// How far inside the minimum reach the target is, `min_reach − |x|`.
        distance: f64,
        /// The minimum reach `max(0, 2 max lᵢ − Σ lᵢ)`.
        min_reach: f64,
    },
    /// Damped least squares stopped before the hand reached the target (the iteration
    /// limit).
    #[error(
        "inverse kinematics for target {target} did not converge: residual {} m after {iterations} iterations (tolerance {} m)",
        Sig(*residual), Sig(*tolerance)
    )]
    NotConverged {
        /// The target.
        target: Point,
        /// The remaining hand position error `|x − H(q)|`.
        residual: f64,
        /// Iterations done.
        iterations: usize,
        /// The requested tolerance.
        tolerance: f64,
    },
    /// Damped least squares came to rest short of the target: no step within the joint
    /// limits brings the hand closer (the target is beyond the reach of the arm, or of its
    /// joint limits, from the seed).
    #[error(
        "target {target} is out of reach{}: the hand gets no closer than {} m",
        if *limited { " within the joint limits" } else { "" },
        Sig(*distance)
    )]
    Unreachable {
        /// The target.
        target: Point,
        /// The remaining distance `|x − H(q)|` at the closest joint angles found, in metres.
        distance: f64,
        /// Whether the arm has joint limits.
        limited: bool,
    },
    /// The target has a NaN or infinite coordinate.
    #[error("target {target} is not finite")]
    NonFiniteTarget {
        /// The target.
        target: Point,
    },
    /// The seed has a NaN or infinite entry.
    #[error("seed q[{index}] = {} is not finite", ::armdyn_model::human(*value))]
    NonFiniteSeed {
        /// The entry's 0-based index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A link length is not positive and finite.
    #[error("link length l[{index}] = {} is not a positive finite number", ::armdyn_model::human(*value))]
    InvalidLength {
        /// The link's 0-based index.
        index: usize,
        /// Its length.
        value: f64,
    },
    /// A solver setting is out of range.
    #[error("{setting} = {} is invalid: {requirement}", ::armdyn_model::human(*value))]
    InvalidSetting {
        /// The setting's name.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
}

/// Why a plan could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The duration is not a positive finite number.
    #[error("duration {} s is not a positive finite number", ::armdyn_model::human(*.0))]
    InvalidDuration(f64),
    /// A position entry is NaN or infinite.
    #[error("{what}[{index}] = {} is not finite", ::armdyn_model::human(*value))]
    NonFinite {
        /// Which argument (e.g. "start", "end", "knot 3").
        what: String,
        /// The entry's 0-based index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A velocity or acceleration limit is not positive (or is NaN).
    #[error("{kind} limit [{index}] = {} is not positive", ::armdyn_model::human(*value))]
    InvalidLimit {
        /// "velocity" or "acceleration".
        kind: &'static str,
        /// The entry's 0-based index (0 for a speed limit).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Every limit of a coordinate that moves is infinite, so no duration follows from them.
    #[error("the limits do not bound the motion: every limit of a moving coordinate is infinite")]
    UnboundedMotion,
    /// A via-point plan needs a start and an end.
    #[error("a via-point plan needs at least 2 knots, got {0}")]
    TooFewKnots(usize),
    /// The first knot is not at `t = 0`.
    #[error("the first knot is at t = {} s; a via-point plan starts at t = 0", ::armdyn_model::human(*.0))]
    StartNotAtZero(f64),
    /// Knot times must increase strictly.
    #[error("knot {index} is at t = {} s, not after knot {} at t = {} s", ::armdyn_model::human(*time), .index - 1, ::armdyn_model::human(*previous))]
    NonIncreasingTime {
        /// The knot's 0-based index.
        index: usize,
        /// Its time.
        time: f64,
        /// The previous knot's time.
        previous: f64,
    },
    /// A hand-plan option is out of range.
    #[error("{setting} = {} is invalid: {requirement}", ::armdyn_model::human(*value))]
    InvalidSetting {
        /// The setting's name.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A joint leaves its limits.
    #[error(
        "q{} = {} at t = {} s is beyond its {} limit {}",
        .joint + 1, Sig(*value), Sig(*time), if *value < *lower { "lower" } else { "upper" },
        if *value < *lower { Sig(*lower) } else { Sig(*upper) }
    )]
    JointLimit {
        /// The joint's 0-based index.
        joint: usize,
        /// When (the sample where it is farthest beyond).
        time: f64,
        /// The joint coordinate there.
        value: f64,
        /// The lower limit.
        lower: f64,
        /// The upper limit.
        upper: f64,
    },
    /// Inverse kinematics failed at a time of the hand path.
    #[error("at t = {} s of the hand path: {source}", ::armdyn_model::human(*time))]
    Ik {
        /// The time on the path.
        time: f64,
        /// The inverse-kinematics error.
        source: IkError,
    },
}

/// The first non-finite entry of `v`, as a [`PlanError::NonFinite`] naming `what`.
pub(crate) fn check_finite<const D: usize>(
    v: &armdyn_runtime::nalgebra::SVector<f64, D>,
    what: impl FnOnce() -> String,
) -> Result<(), PlanError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(PlanError::NonFinite {
            what: what(),
            index,
            value: v[index],
        }),
    }
}
