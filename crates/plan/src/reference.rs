//! References a controller follows: a joint or hand [`Path`] turned into one joint-space
//! [`Reference`], and the hand motion [`HandOf`] a joint reference makes.

use armdyn_runtime::HandKinematics;

use crate::{DlsIk, HandPlan, PlanError, PointToPoint, Sample, Trajectory, ViaPoints};

/// A path in `D` coordinates (joint angles, or the hand's `x, y`): point to point, or through
/// via points.
#[derive(Debug, Clone)]
pub enum Path<const D: usize> {
    /// A cubic or quintic point-to-point profile.
    PointToPoint(PointToPoint<D>),
    /// A C² cubic spline through via points.
    Via(ViaPoints<D>),
}

impl<const D: usize> From<PointToPoint<D>> for Path<D> {
    fn from(p: PointToPoint<D>) -> Self {
        Path::PointToPoint(p)
    }
}

impl<const D: usize> From<ViaPoints<D>> for Path<D> {
    fn from(p: ViaPoints<D>) -> Self {
        Path::Via(p)
    }
}

impl<const D: usize> Trajectory<D> for Path<D> {
    fn duration(&self) -> f64 {
        match self {
            Path::PointToPoint(p) => p.duration(),
            Path::Via(p) => p.duration(),
        }
    }
    fn sample(&self, t: f64) -> Sample<D> {
        match self {
            Path::PointToPoint(p) => p.sample(t),
            Path::Via(p) => p.sample(t),
        }
    }
}

/// A joint-space reference for an `N`-joint arm: a joint [`Path`], or a hand [`Path`] in `D`
/// dimensions mapped to the joints by damped-least-squares inverse kinematics ([`HandPlan`]).
#[derive(Debug, Clone)]
pub enum Reference<A, const N: usize, const D: usize = 2> {
    /// Planned in joint space.
    Joint(Path<N>),
    /// Planned in hand space.
    Hand(Box<HandPlan<A, DlsIk<A, N, D>, Path<D>, N, D>>),
}

impl<A: HandKinematics<f64, N, D>, const N: usize, const D: usize> Reference<A, N, D> {
    /// The hand path of a hand-space reference; `None` for a joint-space one.
    pub fn hand_path(&self) -> Option<&Path<D>> {
        match self {
            Reference::Joint(_) => None,
            Reference::Hand(plan) => Some(plan.path()),
        }
    }
}

impl<A: HandKinematics<f64, N, D>, const N: usize, const D: usize> Trajectory<N>
    for Reference<A, N, D>
{
    fn duration(&self) -> f64 {
        match self {
            Reference::Joint(p) => p.duration(),
            Reference::Hand(plan) => plan.duration(),
        }
    }
    fn sample(&self, t: f64) -> Sample<N> {
        match self {
            Reference::Joint(p) => p.sample(t),
            Reference::Hand(plan) => plan.sample(t),
        }
    }
    fn try_sample(&self, t: f64) -> Result<Sample<N>, PlanError> {
        match self {
            Reference::Joint(p) => Ok(p.sample(t)),
            Reference::Hand(plan) => plan.try_sample(t),
        }
    }
}

/// The hand motion of a joint-space reference `q_d(t)`: `x = H(q_d)`, `ẋ = J(q_d) q̇_d`,
/// `ẍ = J(q_d) q̈_d + J̇(q_d, q̇_d) q̇_d` — what a hand-space controller follows when the plan
/// was made in joint space.
#[derive(Debug, Clone, Copy)]
pub struct HandOf<A, R, const N: usize, const D: usize = 2> {
    /// The arm.
    pub arm: A,
    /// The joint reference.
    pub reference: R,
}

impl<A: HandKinematics<f64, N, D>, R: Trajectory<N>, const N: usize, const D: usize>
    HandOf<A, R, N, D>
{
    /// The hand motion of `reference` on `arm`.
    pub fn new(arm: A, reference: R) -> Self {
        HandOf { arm, reference }
    }

    fn hand(&self, s: Sample<N>) -> Sample<D> {
        let j = self.arm.hand_jacobian(&s.position);
        let jd = self.arm.hand_jacobian_dot(&s.position, &s.velocity);
        Sample {
            position: self.arm.hand_position(&s.position),
            velocity: j * s.velocity,
            acceleration: j * s.acceleration + jd * s.velocity,
        }
    }
}

impl<A: HandKinematics<f64, N, D>, R: Trajectory<N>, const N: usize, const D: usize> Trajectory<D>
    for HandOf<A, R, N, D>
{
    fn duration(&self) -> f64 {
        self.reference.duration()
    }
    fn sample(&self, t: f64) -> Sample<D> {
        self.hand(self.reference.sample(t))
    }
    fn try_sample(&self, t: f64) -> Result<Sample<D>, PlanError> {
        self.reference.try_sample(t).map(|s| self.hand(s))
    }
}
