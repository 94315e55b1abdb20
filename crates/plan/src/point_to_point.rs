//! Point-to-point motion: cubic and quintic (minimum-jerk) time scaling of a straight segment.

use armdyn_runtime::nalgebra::SVector;

use crate::error::check_finite;
use crate::{PlanError, Sample, Trajectory};

/// A time-scaling profile `s(τ)` on `τ = t/T ∈ [0, 1]`, with `s(0) = 0`, `s(1) = 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Profile {
    /// `s = 3τ² − 2τ³`: zero velocity at both ends (the lecture's cubic). Peak velocity
    /// `1.5 D/T` at `τ = ½`, peak acceleration `6 D/T²` at the ends (where it jumps).
    Cubic,
    /// `s = 10τ³ − 15τ⁴ + 6τ⁵`, the minimum-jerk profile: zero velocity and acceleration at
    /// both ends. Peak velocity `1.875 D/T` at `τ = ½`, peak acceleration `(10/√3) D/T²` at
    /// `τ = (3 ∓ √3)/6`.
    Quintic,
}

impl Profile {
    /// `(s, ds/dτ, d²s/dτ²)` at `τ`, clamped to `[0, 1]`.
    pub fn eval(self, tau: f64) -> (f64, f64, f64) {
        let u = if tau.is_nan() {
            0.0
        } else {
            tau.clamp(0.0, 1.0)
        };
        match self {
            Profile::Cubic => (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u), 6.0 - 12.0 * u),
            Profile::Quintic => {
                let u2 = u * u;
                (
                    u2 * u * (10.0 + u * (-15.0 + 6.0 * u)),
                    30.0 * u2 * (1.0 - u) * (1.0 - u),
                    60.0 * u * (1.0 + u * (-3.0 + 2.0 * u)),
                )
            }
        }
    }

    /// `max ds/dτ`: the peak velocity is this times `D/T`.
    pub fn peak_velocity_factor(self) -> f64 {
        match self {
            Profile::Cubic => 1.5,
            Profile::Quintic => 1.875,
        }
    }

    /// `max |d²s/dτ²|`: the peak acceleration is this times `D/T²`.
    pub fn peak_acceleration_factor(self) -> f64 {
        match self {
            Profile::Cubic => 6.0,
            Profile::Quintic => 10.0 / 3f64.sqrt(),
        }
    }
}

/// Per-coordinate limits on velocity and, optionally, acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits<const D: usize> {
    /// Maximum `|ẋⱼ|` of each coordinate.
    pub velocity: SVector<f64, D>,
    /// Maximum `|ẍⱼ|` of each coordinate, if limited.
    pub acceleration: Option<SVector<f64, D>>,
}

impl<const D: usize> Limits<D> {
    /// Velocity limits only.
    pub fn velocity(velocity: SVector<f64, D>) -> Self {
        Limits {
            velocity,
            acceleration: None,
        }
    }

    /// The same velocity limit for every coordinate.
    pub fn uniform_velocity(velocity: f64) -> Self {
        Limits::velocity(SVector::repeat(velocity))
    }

    /// These limits with acceleration limits added.
    pub fn with_acceleration(mut self, acceleration: SVector<f64, D>) -> Self {
        self.acceleration = Some(acceleration);
        self
    }
}

/// Motion from `start` to `end` along the straight segment, `x(t) = x₀ + s(t/T) (x₁ − x₀)`.
///
/// In joint space (`D = N`) each joint moves with the same profile; in hand space (`D = 2`) the
/// hand moves along the straight line. Velocity `ẋ = s′ D/T`, acceleration `ẍ = s″ D/T²`, with
/// `D = x₁ − x₀`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointToPoint<const D: usize> {
    start: SVector<f64, D>,
    end: SVector<f64, D>,
    duration: f64,
    profile: Profile,
}

impl<const D: usize> PointToPoint<D> {
    /// The motion in the given duration `T > 0`.
    ///
    /// # Errors
    /// [`PlanError::InvalidDuration`] unless `T` is positive and finite;
    /// [`PlanError::NonFinite`] for a non-finite entry of `start` or `end`.
    pub fn new(
        profile: Profile,
        start: SVector<f64, D>,
        end: SVector<f64, D>,
        duration: f64,
    ) -> Result<Self, PlanError> {
        check_ends(&start, &end)?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PlanError::InvalidDuration(duration));
        }
        Ok(PointToPoint {
            start,
            end,
            duration,
            profile,
        })
    }

    /// The shortest motion that keeps every coordinate within its limits:
    /// `T = maxⱼ max(cᵥ|Dⱼ|/vⱼ, √(cₐ|Dⱼ|/aⱼ))` with the profile's peak factors `cᵥ`, `cₐ`
    /// ([`Profile::peak_velocity_factor`], [`Profile::peak_acceleration_factor`]). The
    /// limiting coordinate reaches its limit exactly. With no motion (`start = end`) the
    /// duration is zero and the plan is at rest.
    ///
    /// # Errors
    /// [`PlanError::InvalidLimit`] for a limit that is not positive (infinite is allowed:
    /// unlimited), [`PlanError::UnboundedMotion`] if only infinite limits apply to a moving
    /// coordinate, [`PlanError::NonFinite`] for a non-finite position.
    pub fn with_limits(
        profile: Profile,
        start: SVector<f64, D>,
        end: SVector<f64, D>,
        limits: &Limits<D>,
    ) -> Result<Self, PlanError> {
        check_ends(&start, &end)?;
        check_limits("velocity", &limits.velocity)?;
        if let Some(a) = &limits.acceleration {
            check_limits("acceleration", a)?;
        }
        let delta = end - start;
        let mut duration = 0.0f64;
        for j in 0..D {
            let d = delta[j].abs();
            duration = duration.max(profile.peak_velocity_factor() * d / limits.velocity[j]);
            if let Some(a) = &limits.acceleration {
                duration = duration.max((profile.peak_acceleration_factor() * d / a[j]).sqrt());
            }
        }
        if duration == 0.0 && delta.iter().any(|d| *d != 0.0) {
            return Err(PlanError::UnboundedMotion);
        }
        Ok(PointToPoint {
            start,
            end,
            duration,
            profile,
        })
    }

    /// The shortest motion whose speed `|ẋ|` (Euclidean norm, e.g. the hand's speed along a
    /// line) stays within `max_speed`, and `|ẍ|` within `max_acceleration` if given:
    /// `T = max(cᵥ|D|/v, √(cₐ|D|/a))`.
    ///
    /// # Errors
    /// As [`with_limits`](Self::with_limits).
    pub fn with_speed_limit(
        profile: Profile,
        start: SVector<f64, D>,
        end: SVector<f64, D>,
        max_speed: f64,
        max_acceleration: Option<f64>,
    ) -> Result<Self, PlanError> {
        check_ends(&start, &end)?;
        check_limits("velocity", &SVector::<f64, 1>::new(max_speed))?;
        let d = (end - start).norm();
        let mut duration = profile.peak_velocity_factor() * d / max_speed;
        if let Some(a) = max_acceleration {
            check_limits("acceleration", &SVector::<f64, 1>::new(a))?;
            duration = duration.max((profile.peak_acceleration_factor() * d / a).sqrt());
        }
        if duration == 0.0 && d != 0.0 {
            return Err(PlanError::UnboundedMotion);
        }
        Ok(PointToPoint {
            start,
            end,
            duration,
            profile,
        })
    }

    /// The start position.
    pub fn start(&self) -> SVector<f64, D> {
        self.start
    }

    /// The end position.
    pub fn end(&self) -> SVector<f64, D> {
        self.end
    }

    /// The time-scaling profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }
}

impl<const D: usize> Trajectory<D> for PointToPoint<D> {
    fn duration(&self) -> f64 {
        self.duration
    }

    /// At `t = 0` and `t = T` the one-sided values from inside `[0, T]`: the cubic's
    /// acceleration is `6D/T²` at `t = 0` and `−6D/T²` at `t = T`, not the zero of the rest
    /// outside.
    fn sample(&self, t: f64) -> Sample<D> {
        if t.is_nan() || t < 0.0 || self.duration == 0.0 {
            return Sample::at_rest(self.start);
        }
        if t > self.duration {
            return Sample::at_rest(self.end);
        }
        let big_t = self.duration;
        let (s, ds, dds) = self.profile.eval(t / big_t);
        let delta = self.end - self.start;
        // The end exactly, not `start + (end − start)` with its rounding.
        let position = if t == big_t {
            self.end
        } else {
            self.start + delta * s
        };
        Sample {
            position,
            velocity: delta * (ds / big_t),
            acceleration: delta * (dds / (big_t * big_t)),
        }
    }
}

fn check_ends<const D: usize>(
    start: &SVector<f64, D>,
    end: &SVector<f64, D>,
) -> Result<(), PlanError> {
    check_finite(start, || "start".into())?;
    check_finite(end, || "end".into())
}

fn check_limits<const D: usize>(kind: &'static str, v: &SVector<f64, D>) -> Result<(), PlanError> {
    match v.iter().position(|x| x.is_nan() || *x <= 0.0) {
        None => Ok(()),
        Some(index) => Err(PlanError::InvalidLimit {
            kind,
            index,
            value: v[index],
        }),
    }
}
