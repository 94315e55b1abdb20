//! Errors of the control crate.

/// Why gains or a motion were rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A gain is negative or not finite.
    #[error("gain {which}[{index}] = {value} is not a finite non-negative number")]
    InvalidGain {
        /// "kp" or "kd".
        which: &'static str,
        /// The entry's 0-based index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Too few samples for second-order derivatives.
    #[error("{got} samples are too few: second-order q̇ and q̈ need at least {need}")]
    TooFewSamples {
        /// How many were given.
        got: usize,
        /// How many are needed.
        need: usize,
    },
    /// Sample times must increase strictly.
    #[error(
        "row {row}: t = {} s is not after the previous row's t = {} s",
        ::armdyn_model::seconds_apart(*time, *previous)[0],
        ::armdyn_model::seconds_apart(*time, *previous)[1]
    )]
    NonIncreasingTime {
        /// The row's 0-based index.
        row: usize,
        /// Its time.
        time: f64,
        /// The previous row's time.
        previous: f64,
    },
    /// A time or angle is NaN or infinite.
    #[error("row {row}: {column} = {value} is not finite")]
    NonFinite {
        /// The row's 0-based index.
        row: usize,
        /// The column ("t", "q1", …, 1-based joints as in CSV headers).
        column: String,
        /// Its value.
        value: f64,
    },
    /// The reference has no exact sample at a time (a hand path that inverse kinematics
    /// cannot follow there).
    #[error("the reference cannot be followed: {0}")]
    Reference(#[from] armdyn_plan::PlanError),
}
