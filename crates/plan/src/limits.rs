//! Joint position limits: the box `lower ≤ q ≤ upper` that inverse kinematics stays in and
//! that a plan is checked against.

use armdyn_runtime::nalgebra::SVector;

use crate::{PlanError, Trajectory};

/// Position limits of `N` joints, `lowerⱼ ≤ qⱼ ≤ upperⱼ` (`±∞` for a joint without one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits<const N: usize> {
    lower: SVector<f64, N>,
    upper: SVector<f64, N>,
}

impl<const N: usize> Default for JointLimits<N> {
    fn default() -> Self {
        JointLimits::none()
    }
}

impl<const N: usize> JointLimits<N> {
    /// No limits.
    pub fn none() -> Self {
        JointLimits {
            lower: SVector::repeat(f64::NEG_INFINITY),
            upper: SVector::repeat(f64::INFINITY),
        }
    }

    /// The limits `lower ≤ q ≤ upper` (`None` for an unlimited side).
    ///
    /// # Errors
    /// [`PlanError::InvalidSetting`] for a NaN or infinite limit, or a lower limit above the
    /// upper one.
    pub fn new(lower: [Option<f64>; N], upper: [Option<f64>; N]) -> Result<Self, PlanError> {
        let mut limits = JointLimits::none();
        for j in 0..N {
            for (value, setting) in [(lower[j], "lower limit"), (upper[j], "upper limit")] {
                if let Some(v) = value
                    && !v.is_finite()
                {
                    return Err(PlanError::InvalidSetting {
                        setting,
                        value: v,
                        requirement: "must be finite",
                    });
                }
            }
            if let (Some(lo), Some(hi)) = (lower[j], upper[j])
                && lo > hi
            {
                return Err(PlanError::InvalidSetting {
                    setting: "upper limit",
                    value: hi,
                    requirement: "must not lie below the lower limit",
                });
            }
            limits.lower[j] = lower[j].unwrap_or(f64::NEG_INFINITY);
            limits.upper[j] = upper[j].unwrap_or(f64::INFINITY);
        }
        Ok(limits)
    }

    /// The lower limits (`−∞` where there is none).
    pub fn lower(&self) -> &SVector<f64, N> {
        &self.lower
    }

    /// The upper limits (`+∞` where there is none).
    pub fn upper(&self) -> &SVector<f64, N> {
        &self.upper
    }

    /// Whether any joint has a limit.
    pub fn is_limited(&self) -> bool {
        self.lower.iter().any(|v| v.is_finite()) || self.upper.iter().any(|v| v.is_finite())
    }

    /// `q` with each coordinate moved into its interval.
    pub fn clamp(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from_fn(|j, _| q[j].max(self.lower[j]).min(self.upper[j]))
    }

    /// The joint of `q` farthest beyond its limits, as `(joint, excess)`, if any is.
    pub fn worst(&self, q: &SVector<f64, N>) -> Option<(usize, f64)> {
        let mut worst = None;
        for j in 0..N {
            let excess = (self.lower[j] - q[j]).max(q[j] - self.upper[j]);
            if (excess > 0.0 || q[j].is_nan()) && worst.is_none_or(|(_, e)| excess > e) {
                worst = Some((j, excess));
            }
        }
        worst
    }

    /// Checks `trajectory` at `0, step, 2·step, …` and at its end: the sample and joint
    /// farthest beyond its limits, if any, as [`PlanError::JointLimit`].
    ///
    /// # Errors
    /// [`PlanError::JointLimit`] naming the joint, the time and the value;
    /// [`PlanError::InvalidSetting`] for a step that is not positive and finite.
    pub fn check<T: Trajectory<N> + ?Sized>(
        &self,
        trajectory: &T,
        step: f64,
    ) -> Result<(), PlanError> {
        if !self.is_limited() {
            return Ok(());
        }
        if !(step.is_finite() && step > 0.0) {
            return Err(PlanError::InvalidSetting {
                setting: "step",
                value: step,
                requirement: "must be positive and finite",
            });
        }
        let duration = trajectory.duration();
        let count = (duration / step).ceil().min(1e7) as usize;
        let mut worst: Option<(f64, usize, f64, f64)> = None;
        for k in 0..=count {
            let t = (k as f64 * step).min(duration);
            let q = trajectory.sample(t).position;
            if let Some((j, excess)) = self.worst(&q)
                && worst.is_none_or(|(_, _, _, e)| excess > e)
            {
                worst = Some((t, j, q[j], excess));
            }
        }
        match worst {
            None => Ok(()),
            Some((time, joint, value, _)) => Err(PlanError::JointLimit {
                joint,
                time,
                value,
                lower: self.lower[joint],
                upper: self.upper[joint],
            }),
        }
    }
}
