//! The [`Trajectory`] trait: what a controller follows.

use armdyn_runtime::nalgebra::SVector;

use crate::PlanError;

/// Desired position, velocity and acceleration at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const D: usize> {
    /// Position (`q_d`, or the hand position `x_d`).
    pub position: SVector<f64, D>,
    /// Velocity (`q̇_d`).
    pub velocity: SVector<f64, D>,
    /// Acceleration (`q̈_d`).
    pub acceleration: SVector<f64, D>,
}

impl<const D: usize> Sample<D> {
    /// At rest at `position`: zero velocity and acceleration.
    pub fn at_rest(position: SVector<f64, D>) -> Self {
        Sample {
            position,
            velocity: SVector::zeros(),
            acceleration: SVector::zeros(),
        }
    }
}

/// A reference motion `t ↦ (x(t), ẋ(t), ẍ(t))` on `[0, T]`, with `T = duration()`.
///
/// Outside `[0, T]` it is clamped and at rest: `sample(t)` for `t < 0` (or NaN) is the start
/// position with zero velocity and acceleration, for `t > T` the end position likewise. At
/// `t = 0` and `t = T` themselves it gives the one-sided limits from inside `[0, T]`, so a
/// profile whose acceleration jumps at the ends (the cubic: `q̈(0) = 2a₂`) shows that jump in
/// the rows at `t = 0` and `t = T`. Every joint-space plan implements `Trajectory<N>` and can
/// be handed to a controller.
pub trait Trajectory<const D: usize> {
    /// The duration `T` in seconds (`T ≥ 0`).
    fn duration(&self) -> f64;

    /// Position, velocity and acceleration at time `t`.
    fn sample(&self, t: f64) -> Sample<D>;

    /// As [`sample`](Self::sample), or why the reference has no exact sample at `t` (a hand
    /// path that inverse kinematics cannot follow there). The default never fails.
    ///
    /// # Errors
    /// Only for references that are computed, such as [`HandPlan`](crate::HandPlan).
    fn try_sample(&self, t: f64) -> Result<Sample<D>, PlanError> {
        Ok(self.sample(t))
    }
}

impl<const D: usize, P: Trajectory<D> + ?Sized> Trajectory<D> for &P {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn sample(&self, t: f64) -> Sample<D> {
        (**self).sample(t)
    }
    fn try_sample(&self, t: f64) -> Result<Sample<D>, PlanError> {
        (**self).try_sample(t)
    }
}

impl<const D: usize, P: Trajectory<D> + ?Sized> Trajectory<D> for Box<P> {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn sample(&self, t: f64) -> Sample<D> {
        (**self).sample(t)
    }
    fn try_sample(&self, t: f64) -> Result<Sample<D>, PlanError> {
        (**self).try_sample(t)
    }
}
