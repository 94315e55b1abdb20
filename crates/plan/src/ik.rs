//! Inverse kinematics: hand position → joint angles.

use core::f64::consts::{PI, TAU};

use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector2};
use armdyn_runtime::{HandKinematics, PlanarArm};

use crate::{IkError, JointLimits, Point};

/// An inverse-kinematics solver: joint angles `q` with `H(q) = target` (a hand position in
/// `D` = 2 or 3 dimensions), chosen near `seed` (the previous solution along a path, which
/// keeps the branch continuous).
pub trait InverseKinematics<const N: usize, const D: usize = 2> {
    /// Joint angles that put the hand at `target`, near `seed`.
    ///
    /// # Errors
    /// An [`IkError`] when the target is out of reach or the solver does not converge.
    fn solve(
        &self,
        target: &SVector<f64, D>,
        seed: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, IkError>;
}

impl<const N: usize, const D: usize, S: InverseKinematics<N, D> + ?Sized> InverseKinematics<N, D>
    for &S
{
    fn solve(
        &self,
        target: &SVector<f64, D>,
        seed: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, IkError> {
        (**self).solve(target, seed)
    }
}

/// The link lengths `lᵢ = |pᵢ − pᵢ₋₁|` of a relative-angle arm, read from its joint positions
/// at `q = 0` (`p₀` the base at the origin).
pub fn link_lengths<A: PlanarArm<f64, N> + ?Sized, const N: usize>(arm: &A) -> [f64; N] {
    let points = arm.joint_positions(&SVector::zeros());
    let mut lengths = [0.0; N];
    let mut previous = Vector2::zeros();
    for (length, p) in lengths.iter_mut().zip(points.iter()) {
        *length = (p - previous).norm();
        previous = *p;
    }
    lengths
}

/// `(min, max)` reach of a planar chain: `max = Σ lᵢ`, `min = max(0, 2 maxᵢ lᵢ − Σ lᵢ)`.
fn reach(lengths: &[f64]) -> (f64, f64) {
    let total: f64 = lengths.iter().sum();
    let longest = lengths.iter().copied().fold(0.0, f64::max);
    ((2.0 * longest - total).max(0.0), total)
}

fn check_reach(target: &Vector2<f64>, min: f64, max: f64) -> Result<f64, IkError> {
    let (x, y) = (target.x, target.y);
    if !(x.is_finite() && y.is_finite()) {
        return Err(IkError::NonFiniteTarget {
            target: Point::of(target),
        });
    }
    let r = target.norm();
    // A relative slack of 1e-12 lets targets computed by forward kinematics at full stretch
    // through.
    let slack = 1e-12 * max;
    if r > max + slack {
        return Err(IkError::OutOfReach {
            x,
            y,
            distance: r - max,
            max_reach: max,
        });
    }
    if r < min - slack {
        return Err(IkError::TooClose {
            x,
            y,
            distance: min - r,
            min_reach: min,
        });
    }
    Ok(r)
}

fn check_lengths(lengths: &[f64]) -> Result<(), IkError> {
    match lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
        None => Ok(()),
        Some(index) => Err(IkError::InvalidLength {
            index,
            value: lengths[index],
        }),
    }
}

fn check_seed<const N: usize>(seed: &SVector<f64, N>) -> Result<(), IkError> {
    match seed.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(IkError::NonFiniteSeed {
            index,
            value: seed[index],
        }),
    }
}

/// The elbow branch of a two-link solution, by the sign of the elbow angle `q₂`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Elbow {
    /// `q₂ ≥ 0` (link 2 turned counter-clockwise from link 1).
    Positive,
    /// `q₂ ≤ 0` (link 2 turned clockwise from link 1).
    Negative,
}

/// Closed-form inverse kinematics of a two-link arm with lengths `l₁`, `l₂`.
///
/// With `r = |x|`, `cos q₂ = (r² − l₁² − l₂²)/(2 l₁ l₂)`, `q₂ = ±acos(·)` (one sign per
/// [`Elbow`] branch) and `q₁ = atan2(x, −y) − atan2(l₂ sin q₂, l₁ + l₂ cos q₂)`: the hand's
/// absolute direction (`(sin φ, −cos φ)` convention) minus the angle that link 2 adds.
/// Reachable targets satisfy `|l₁ − l₂| ≤ r ≤ l₁ + l₂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLinkIk {
    l1: f64,
    l2: f64,
}

impl TwoLinkIk {
    /// The solver for link lengths `l₁`, `l₂`.
    ///
    /// # Errors
    /// [`IkError::InvalidLength`] unless both are positive and finite.
    pub fn new(l1: f64, l2: f64) -> Result<Self, IkError> {
        check_lengths(&[l1, l2])?;
        Ok(TwoLinkIk { l1, l2 })
    }

    /// The solver for a two-link relative-angle arm, lengths from [`link_lengths`].
    ///
    /// # Errors
    /// [`IkError::InvalidLength`] for a zero or non-finite link.
    pub fn from_arm<A: PlanarArm<f64, 2> + ?Sized>(arm: &A) -> Result<Self, IkError> {
        let [l1, l2] = link_lengths(arm);
        TwoLinkIk::new(l1, l2)
    }

    /// The link lengths `(l₁, l₂)`.
    pub fn lengths(&self) -> (f64, f64) {
        (self.l1, self.l2)
    }

    /// `(min, max)` reach: `(|l₁ − l₂|, l₁ + l₂)`.
    pub fn reach(&self) -> (f64, f64) {
        ((self.l1 - self.l2).abs(), self.l1 + self.l2)
    }

    /// The solution on the given elbow branch, `q₁ ∈ (−π, π]`.
    ///
    /// # Errors
    /// [`IkError::OutOfReach`] / [`IkError::TooClose`] with the distance and the limit,
    /// [`IkError::NonFiniteTarget`].
    pub fn solve_branch(
        &self,
        target: &Vector2<f64>,
        elbow: Elbow,
    ) -> Result<Vector2<f64>, IkError> {
        let (min, max) = self.reach();
        let r = check_reach(target, min, max)?;
        let (l1, l2) = (self.l1, self.l2);
        let c2 = ((r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let q2 = match elbow {
            Elbow::Positive => c2.acos(),
            Elbow::Negative => -c2.acos(),
        };
        let q1 = target.x.atan2(-target.y) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
        Ok(Vector2::new(wrap(q1), q2))
    }

    /// Both solutions, `[positive elbow, negative elbow]` (equal at full stretch or fold).
    ///
    /// # Errors
    /// As [`solve_branch`](Self::solve_branch).
    pub fn solve_both(&self, target: &Vector2<f64>) -> Result<[Vector2<f64>; 2], IkError> {
        Ok([
            self.solve_branch(target, Elbow::Positive)?,
            self.solve_branch(target, Elbow::Negative)?,
        ])
    }
}

/// `a` wrapped to `(−π, π]`.
fn wrap(a: f64) -> f64 {
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}

/// `a + 2πk` nearest to `reference`.
fn nearest_turn(a: f64, reference: f64) -> f64 {
    a + TAU * ((reference - a) / TAU).round()
}

impl InverseKinematics<2> for TwoLinkIk {
    /// The branch nearest to the seed, each angle shifted by whole turns to lie nearest the
    /// seed's.
    fn solve(&self, target: &Vector2<f64>, seed: &Vector2<f64>) -> Result<Vector2<f64>, IkError> {
        check_seed(seed)?;
        let [a, b] = self.solve_both(target)?;
        let near = |q: Vector2<f64>| {
            Vector2::new(nearest_turn(q[0], seed[0]), nearest_turn(q[1], seed[1]))
        };
        let (a, b) = (near(a), near(b));
        Ok(if (a - seed).norm() <= (b - seed).norm() {
            a
        } else {
            b
        })
    }
}

/// Settings of [`DlsIk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsOptions {
    /// Initial damping `λ` in metres (Levenberg–Marquardt: divided by 2 after a step that
    /// reduces the error, multiplied by 10 after one that does not).
    pub damping: f64,
    /// Stop when the hand error `|x − H(q)|` is at most this, in metres.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
    /// Largest joint step per iteration (radians, infinity norm); keeps the solution on the
    /// seed's branch.
    pub max_step: f64,
}

impl Default for DlsOptions {
    /// `λ = 10⁻³ m`, tolerance `10⁻¹² m`, 200 iterations, steps of at most 0.3 rad.
    fn default() -> Self {
        DlsOptions {
            damping: 1e-3,
            tolerance: 1e-12,
            max_iterations: 200,
            max_step: 0.3,
        }
    }
}

/// Damped-least-squares (Levenberg–Marquardt) inverse kinematics for any arm whose hand
/// moves in `D` = 2 or 3 dimensions, within optional joint limits.
///
/// From the seed (moved into the limits), iterate `q ← clamp(q + Jᵀ (J Jᵀ + λ² I)⁻¹ (x − H(q)))`
/// with adaptive damping `λ`: a step that reduces `|x − H(q)|` is taken and `λ` halved, one
/// that does not is refused and `λ` multiplied by ten. Near the solution `λ → 0` and the step
/// is the minimum-norm Gauss–Newton step, so convergence is quadratic; near singularities the
/// damping keeps the step bounded. A joint at a limit that the step would push beyond it is
/// held there (its column of `J` taken out, the step recomputed for the others: a projected
/// Levenberg–Marquardt step). For a redundant arm (`N > D`) the solution is the one the
/// iteration reaches from the seed. When no step brings the hand closer the target is
/// reported as out of reach with the remaining distance ([`IkError::Unreachable`]).
///
/// Planar arms ([`DlsIk::new`]) refuse targets beyond the chain's reach (from
/// [`link_lengths`]) before iterating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsIk<A, const N: usize, const D: usize = 2> {
    arm: A,
    options: DlsOptions,
    min_reach: f64,
    max_reach: f64,
    limits: JointLimits<N>,
}

fn check_options(options: &DlsOptions) -> Result<(), IkError> {
    if !(options.damping.is_finite() && options.damping >= 0.0) {
        return Err(IkError::InvalidSetting {
            setting: "damping",
            value: options.damping,
            requirement: "must be finite and non-negative",
        });
    }
    if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
        return Err(IkError::InvalidSetting {
            setting: "tolerance",
            value: options.tolerance,
            requirement: "must be positive and finite",
        });
    }
    if options.max_step.is_nan() || options.max_step <= 0.0 {
        return Err(IkError::InvalidSetting {
            setting: "max_step",
            value: options.max_step,
            requirement: "must be positive",
        });
    }
    if options.max_iterations == 0 {
        return Err(IkError::InvalidSetting {
            setting: "max_iterations",
            value: 0.0,
            requirement: "must be at least 1",
        });
    }
    Ok(())
}

impl<A: PlanarArm<f64, N>, const N: usize> DlsIk<A, N, 2> {
    /// The solver for a planar `arm` with [`DlsOptions::default`].
    ///
    /// # Errors
    /// [`IkError::InvalidLength`] for a zero or non-finite link length.
    pub fn new(arm: A) -> Result<Self, IkError> {
        DlsIk::with_options(arm, DlsOptions::default())
    }

    /// The solver for a planar arm with the given options.
    ///
    /// # Errors
    /// [`IkError::InvalidLength`], or [`IkError::InvalidSetting`] for a negative or
    /// non-finite damping, a tolerance or maximum step that is not positive, or zero
    /// iterations.
    pub fn with_options(arm: A, options: DlsOptions) -> Result<Self, IkError> {
        let lengths = link_lengths(&arm);
        check_lengths(&lengths)?;
        check_options(&options)?;
        let (min_reach, max_reach) = reach(&lengths);
        Ok(DlsIk {
            arm,
            options,
            min_reach,
            max_reach,
            limits: JointLimits::none(),
        })
    }
}

impl<A: HandKinematics<f64, N, D>, const N: usize, const D: usize> DlsIk<A, N, D> {
    /// The solver for any arm, its joints kept within `limits`, without a reach check
    /// before iterating (an unreachable target ends in [`IkError::Unreachable`]).
    ///
    /// # Errors
    /// [`IkError::InvalidSetting`] as for [`DlsIk::with_options`].
    pub fn general(arm: A, options: DlsOptions, limits: JointLimits<N>) -> Result<Self, IkError> {
        check_options(&options)?;
        Ok(DlsIk {
            arm,
            options,
            min_reach: 0.0,
            max_reach: f64::INFINITY,
            limits,
        })
    }

    /// The same solver with its joints kept within `limits`.
    pub fn with_limits(mut self, limits: JointLimits<N>) -> Self {
        self.limits = limits;
        self
    }

    /// The arm.
    pub fn arm(&self) -> &A {
        &self.arm
    }

    /// The options.
    pub fn options(&self) -> &DlsOptions {
        &self.options
    }

    /// `(min, max)` reach of the chain checked before iterating (`(0, ∞)` when there is no
    /// check).
    pub fn reach(&self) -> (f64, f64) {
        (self.min_reach, self.max_reach)
    }

    /// The joint limits.
    pub fn limits(&self) -> &JointLimits<N> {
        &self.limits
    }

    /// The projected damped step from `q` towards `error`: joints at a limit that the step
    /// would push beyond it are held (their columns of `J` removed).
    fn step(&self, q: &SVector<f64, N>, error: &SVector<f64, D>, lambda: f64) -> SVector<f64, N> {
        let mut j = self.arm.hand_jacobian(q);
        let (lower, upper) = (self.limits.lower(), self.limits.upper());
        let mut step = SVector::zeros();
        for _ in 0..=N {
            let a = j * j.transpose() + SMatrix::<f64, D, D>::identity() * (lambda * lambda);
            step = match a.try_inverse() {
                Some(inv) => j.transpose() * (inv * error),
                None => SVector::zeros(),
            };
            let mut held = false;
            for k in 0..N {
                let outward =
                    (q[k] <= lower[k] && step[k] < 0.0) || (q[k] >= upper[k] && step[k] > 0.0);
                if outward && j.column(k).iter().any(|v| *v != 0.0) {
                    j.column_mut(k).fill(0.0);
                    held = true;
                }
            }
            if !held {
                break;
            }
        }
        step
    }
}

impl<A: HandKinematics<f64, N, D>, const N: usize, const D: usize> InverseKinematics<N, D>
    for DlsIk<A, N, D>
{
    fn solve(
        &self,
        target: &SVector<f64, D>,
        seed: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, IkError> {
        check_seed(seed)?;
        if target.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFiniteTarget {
                target: Point::of(target),
            });
        }
        if D == 2 && (self.min_reach > 0.0 || self.max_reach.is_finite()) {
            check_reach(
                &Vector2::new(target[0], target[1]),
                self.min_reach,
                self.max_reach,
            )?;
        }
        let o = &self.options;
        let mut q = self.limits.clamp(seed);
        let mut error = target - self.arm.hand_position(&q);
        let mut residual = error.norm();
        let mut lambda = o.damping;
        let mut iterations = 0;
        let mut stalled = false;
        while residual > o.tolerance && iterations < o.max_iterations {
            iterations += 1;
            let step = self.step(&q, &error, lambda);
            let largest = step.amax();
            let step = if largest > o.max_step {
                step * (o.max_step / largest)
            } else {
                step
            };
            let trial = self.limits.clamp(&(q + step));
            let trial_error = target - self.arm.hand_position(&trial);
            let trial_residual = trial_error.norm();
            if trial_residual < residual {
                q = trial;
                error = trial_error;
                residual = trial_residual;
                lambda *= 0.5;
            } else {
                // Refused: more damping (from at least 1 µm, so that λ = 0 can grow).
                lambda = (lambda * 10.0).max(1e-6);
                if lambda > 1e6 {
                    stalled = true;
                    break;
                }
            }
        }
        if residual <= o.tolerance {
            Ok(q)
        } else if stalled {
            Err(IkError::Unreachable {
                target: Point::of(target),
                distance: residual,
                limited: self.limits.is_limited(),
            })
        } else {
            Err(IkError::NotConverged {
                target: Point::of(target),
                residual,
                iterations,
                tolerance: o.tolerance,
            })
        }
    }
}
