//! The [`ArmDynamics`] trait: the equations of motion of an `N`-joint arm, planar or spatial.
//!
//! The trait holds the dynamics only (`M`, `C`, the Christoffel matrix, `G`, `D`, the energies,
//! inverse and forward dynamics), which have the same shape in the plane and in space; the
//! positions and Jacobians of the hand and the links are in
//! [`HandKinematics`](crate::HandKinematics), generic over the task-space dimension. See the [crate documentation](crate) for the planar conventions
//! (gravity along −y, `q = 0` hanging down, relative joint angles) and the allocation guarantee.

use core::fmt;

use nalgebra::{RealField, SMatrix, SVector};

use crate::linalg;

/// The equations of motion `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)` of an `N`-joint arm, with
/// its energies, over the scalar `T`.
///
/// Nothing here depends on the dimension of the space the arm moves in: the same trait serves
/// planar arms (generated code, [`reference`](crate::reference)'s planar arms) and spatial
/// chains ([`SpatialChain`](crate::reference::spatial::SpatialChain)), so one simulator and the
/// joint-space controllers work on both. The hand's position and Jacobians are in
/// [`HandKinematics`](crate::HandKinematics). For spatial chains a coordinate may be a
/// prismatic joint's displacement and its "torque" a force; the formulas of the method docs
/// are written for the planar revolute arms.
///
/// Generated code implements the required methods; the provided ones (inverse and forward
/// dynamics, total energy) are built from them and may be overridden by fused versions that
/// compute the same values.
///
/// # Allocation
///
/// The provided methods allocate nothing: they combine fixed-size nalgebra values, and
/// [`forward_dynamics`](Self::forward_dynamics) factors `M` with a fixed-size Cholesky
/// decomposition ([`linalg::cholesky`]) on the stack. Implementations of the required methods
/// must not allocate either, so that every method of the trait is allocation-free and can run
/// in a real-time loop.
///
/// # Scalars
///
/// `T` is any `nalgebra::RealField + Copy`: `f64`, `f32`, or dual numbers, which give exact
/// derivatives of every quantity here (for linearization or gradient-based optimal control).
pub trait ArmDynamics<T: RealField + Copy, const N: usize> {
    /// The mass matrix `M(q)`, symmetric positive definite.
    ///
    /// `Mⱼₖ = ∂²T/∂q̇ⱼ∂q̇ₖ`, so that the kinetic energy is `T = ½ q̇ᵀ M(q) q̇`; equivalently
    /// `M = Σᵢ (mᵢ Jᵢᵀ Jᵢ + Iᵢ wᵢᵀ wᵢ)` with the Jacobian `Jᵢ = ∂pᵢ/∂q` (2 × N) of link `i`'s
    /// centre of mass `pᵢ` and the row `wᵢ = ∂φ̇ᵢ/∂q̇` (for relative angles `wᵢₖ = 1` for
    /// `k ≤ i`, else 0).
    fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N>;

    /// The Coriolis and centrifugal vector `C(q, q̇)`, quadratic in `q̇`:
    /// `Cⱼ = Σₖ Σᵢ Γᵢₖⱼ q̇ᵢ q̇ₖ` with the Christoffel symbols of the first kind
    /// `Γᵢₖⱼ = ½ (∂Mⱼₖ/∂qᵢ + ∂Mⱼᵢ/∂qₖ − ∂Mᵢₖ/∂qⱼ)`.
    ///
    /// It equals `d/dt(∂T/∂q̇) − ∂T/∂q − M q̈`, the velocity-dependent part of the
    /// Euler–Lagrange equations.
    fn coriolis(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N>;

    /// The Coriolis matrix in Christoffel form, `C(q, q̇)ⱼₖ = Σᵢ Γᵢₖⱼ q̇ᵢ` (see
    /// [`coriolis`](Self::coriolis) for `Γ`).
    ///
    /// It satisfies `C(q, q̇) q̇ = coriolis(q, q̇)`, and `Ṁ − 2 C` is skew-symmetric, the
    /// passivity property used by adaptive and passivity-based controllers.
    fn coriolis_matrix(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, N, N>;

    /// The gravity vector `G(q) = ∂U/∂q`.
    fn gravity(&self, q: &SVector<T, N>) -> SVector<T, N>;

    /// The damping torques `D(q̇) = ∂R/∂q̇` of the Rayleigh dissipation function
    /// `R = ½ Σᵢ bᵢ (φ̇ᵢ − φ̇ᵢ₋₁)²`; for relative angles `Dⱼ = bⱼ q̇ⱼ`.
    fn damping(&self, qd: &SVector<T, N>) -> SVector<T, N>;

    /// The kinetic energy `T = Σᵢ (½ mᵢ |ṗᵢ|² + ½ Iᵢ φ̇ᵢ²) = ½ q̇ᵀ M(q) q̇`, with `pᵢ` link `i`'s
    /// centre of mass.
    fn kinetic_energy(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> T;

    /// The potential energy `U = g Σᵢ mᵢ (yᵢ(q) − yᵢ(0))`, with `yᵢ` the height of link `i`'s
    /// centre of mass; zero when the arm hangs straight down (`q = 0`) and never negative.
    fn potential_energy(&self, q: &SVector<T, N>) -> T;

    /// Inverse dynamics: the joint torques `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)` that produce
    /// the accelerations `qdd`.
    fn inverse_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> SVector<T, N> {
        self.mass_matrix(q) * qdd + self.bias_forces(q, qd)
    }

    /// The bias forces `C(q, q̇) + G(q) + D(q̇)`: the torques needed for zero acceleration, i.e.
    /// `inverse_dynamics(q, q̇, 0)`.
    fn bias_forces(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        self.coriolis(q, qd) + self.gravity(q) + self.damping(qd)
    }

    /// `M(q)` and the bias forces `C(q, q̇) + G(q) + D(q̇)` together, as
    /// [`mass_matrix`](Self::mass_matrix) and [`bias_forces`](Self::bias_forces) give them;
    /// what forward dynamics needs. Generated spatial code overrides it with one program that
    /// computes the joints' sines, cosines and link rotations once for both.
    fn mass_matrix_and_bias_forces(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> (SMatrix<T, N, N>, SVector<T, N>) {
        (self.mass_matrix(q), self.bias_forces(q, qd))
    }

    /// Forward dynamics: the accelerations `q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q) − D(q̇))`.
    ///
    /// `M` is factored with a fixed-size Cholesky decomposition and the system solved by
    /// substitution; no inverse is formed and nothing is allocated.
    ///
    /// This never panics. If `M(q)` is not positive definite, which happens for a state with a
    /// NaN or for nonsensical parameters, every component of the result is NaN; use
    /// [`try_forward_dynamics`](Self::try_forward_dynamics) to get an error instead.
    fn forward_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> SVector<T, N> {
        let (m, bias) = self.mass_matrix_and_bias_forces(q, qd);
        match linalg::solve_spd(&m, &(tau - bias)) {
            Ok(qdd) => qdd,
            Err(_) => SVector::repeat(T::zero() / T::zero()),
        }
    }

    /// Forward dynamics like [`forward_dynamics`](Self::forward_dynamics), with checks.
    ///
    /// # Errors
    ///
    /// * [`DynamicsError::NonFiniteInput`] if an entry of `q`, `qd` or `tau` is NaN or infinite;
    /// * [`DynamicsError::NonFiniteModel`] if `M`, `C`, `G` or `D` has a non-finite entry at a
    ///   finite state (non-finite parameters, or overflow);
    /// * [`DynamicsError::NotPositiveDefinite`] if `M(q)` is not positive definite;
    /// * [`DynamicsError::NonFiniteResult`] if the accelerations overflow (`M` nearly singular).
    ///
    /// Never panics.
    fn try_forward_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>, DynamicsError> {
        let (m, bias) = self.mass_matrix_and_bias_forces(q, qd);
        forward_solve(q, qd, tau, &m, &bias).map(|(qdd, _)| qdd)
    }

    /// The total mechanical energy `T + U`. With `τ` applied, `d(T + U)/dt = q̇ᵀ (τ − D(q̇))`.
    fn total_energy(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> T {
        self.kinetic_energy(q, qd) + self.potential_energy(q)
    }
}

/// `q̈ = M⁻¹ (τ − bias)` from `M(q)` and the bias forces at `(q, q̇)`, with the checks of
/// [`ArmDynamics::try_forward_dynamics`] (in its order: the inputs, then `M` and the bias
/// forces, then the factorization and the result), and the Cholesky factor `L` of `M = L Lᵀ`,
/// for implementations that go on to solve with `M` (forward-dynamics derivatives).
///
/// # Errors
///
/// As [`ArmDynamics::try_forward_dynamics`].
pub fn forward_solve<T: RealField + Copy, const N: usize>(
    q: &SVector<T, N>,
    qd: &SVector<T, N>,
    tau: &SVector<T, N>,
    m: &SMatrix<T, N, N>,
    bias: &SVector<T, N>,
) -> Result<(SVector<T, N>, SMatrix<T, N, N>), DynamicsError> {
    check_finite(q, InputArgument::Position)?;
    check_finite(qd, InputArgument::Velocity)?;
    check_finite(tau, InputArgument::Torque)?;
    if !(all_finite(m.as_slice()) && all_finite(bias.as_slice())) {
        return Err(DynamicsError::NonFiniteModel);
    }
    let l =
        linalg::cholesky(m).map_err(|e| DynamicsError::NotPositiveDefinite { pivot: e.pivot })?;
    let qdd = linalg::cholesky_solve(&l, &(tau - bias));
    if all_finite(qdd.as_slice()) {
        Ok((qdd, l))
    } else {
        Err(DynamicsError::NonFiniteResult)
    }
}

fn all_finite<T: RealField + Copy>(values: &[T]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn check_finite<T: RealField + Copy, const N: usize>(
    v: &SVector<T, N>,
    argument: InputArgument,
) -> Result<(), DynamicsError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(DynamicsError::NonFiniteInput { argument, index }),
    }
}

/// The methods of an [`ArmDynamics`] implementation that forwards to another arm, for a
/// wrapper that changes some of the equations and keeps the rest (or none: a reference). Used
/// inside the `impl` block, over the scalar `T` and joint count `N` of the impl:
///
/// * `forward_arm_dynamics!(T, N, |w| &w.arm)`: every method, provided ones included (so a
///   fused [`mass_matrix_and_bias_forces`](ArmDynamics::mass_matrix_and_bias_forces) of the
///   inner arm is kept), to the arm that the expression gives (a reference to it) from `w`,
///   the wrapper (`self`);
/// * `forward_arm_dynamics!(T, N, |w| &w.arm, required)`: only the required methods (`M`, `C`,
///   the Christoffel matrix, `G`, `D`, the energies); the wrapper writes the provided ones it
///   changes, and the others are built from them.
///
/// ```
/// use armdyn_runtime::reference::TwoLinkClosedForm;
/// use armdyn_runtime::nalgebra::{SVector, Vector2};
/// use armdyn_runtime::{ArmDynamics, forward_arm_dynamics};
///
/// /// An arm with a constant torque offset on every joint: `τ = ID(q, q̇, q̈) + c`.
/// struct Offset<A> {
///     arm: A,
///     c: f64,
/// }
///
/// impl<A: ArmDynamics<f64, N>, const N: usize> ArmDynamics<f64, N> for Offset<A> {
///     forward_arm_dynamics!(f64, N, |w| &w.arm, required);
///     fn bias_forces(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
///         self.arm.bias_forces(q, qd).add_scalar(self.c)
///     }
/// }
///
/// let arm = TwoLinkClosedForm::<f64>::default();
/// let offset = Offset { arm: TwoLinkClosedForm::<f64>::default(), c: 0.5 };
/// let (q, qd, qdd) = (Vector2::new(0.3, -0.2), Vector2::new(1.0, 0.5), Vector2::new(0.1, 0.2));
/// assert_eq!(offset.mass_matrix(&q), arm.mass_matrix(&q));
/// // The provided methods use the wrapper's bias forces.
/// let tau = offset.inverse_dynamics(&q, &qd, &qdd);
/// assert!((tau - arm.inverse_dynamics(&q, &qd, &qdd).add_scalar(0.5)).norm() < 1e-12);
/// ```
#[macro_export]
macro_rules! forward_arm_dynamics {
    ($t:ty, $n:ident, |$s:ident| $to:expr) => {
        $crate::forward_arm_dynamics!(@required $t, $n, $s, $to);
        $crate::forward_arm_dynamics!(@provided $t, $n, $s, $to);
    };
    ($t:ty, $n:ident, |$s:ident| $to:expr, required) => {
        $crate::forward_arm_dynamics!(@required $t, $n, $s, $to);
    };
    (@required $t:ty, $n:ident, $s:ident, $to:expr) => {
        fn mass_matrix(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SMatrix<$t, $n, $n> {
            { let $s = self; $to }.mass_matrix(q)
        }
        fn coriolis(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.coriolis(q, qd)
        }
        fn coriolis_matrix(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SMatrix<$t, $n, $n> {
            { let $s = self; $to }.coriolis_matrix(q, qd)
        }
        fn gravity(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.gravity(q)
        }
        fn damping(
            &self,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.damping(qd)
        }
        fn kinetic_energy(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $t {
            { let $s = self; $to }.kinetic_energy(q, qd)
        }
        fn potential_energy(&self, q: &$crate::nalgebra::SVector<$t, $n>) -> $t {
            { let $s = self; $to }.potential_energy(q)
        }
    };
    (@provided $t:ty, $n:ident, $s:ident, $to:expr) => {
        fn inverse_dynamics(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
            qdd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.inverse_dynamics(q, qd, qdd)
        }
        fn bias_forces(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.bias_forces(q, qd)
        }
        fn mass_matrix_and_bias_forces(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> (
            $crate::nalgebra::SMatrix<$t, $n, $n>,
            $crate::nalgebra::SVector<$t, $n>,
        ) {
            { let $s = self; $to }.mass_matrix_and_bias_forces(q, qd)
        }
        fn forward_dynamics(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
            tau: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $crate::nalgebra::SVector<$t, $n> {
            { let $s = self; $to }.forward_dynamics(q, qd, tau)
        }
        fn try_forward_dynamics(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
            tau: &$crate::nalgebra::SVector<$t, $n>,
        ) -> ::core::result::Result<$crate::nalgebra::SVector<$t, $n>, $crate::DynamicsError> {
            { let $s = self; $to }.try_forward_dynamics(q, qd, tau)
        }
        fn total_energy(
            &self,
            q: &$crate::nalgebra::SVector<$t, $n>,
            qd: &$crate::nalgebra::SVector<$t, $n>,
        ) -> $t {
            { let $s = self; $to }.total_energy(q, qd)
        }
    };
}

/// References to an arm are arms too, so generic code can take `A: ArmDynamics` by value or by
/// reference. Every method forwards, overridden provided methods included.
impl<T: RealField + Copy, const N: usize, A: ArmDynamics<T, N> + ?Sized> ArmDynamics<T, N> for &A {
    forward_arm_dynamics!(T, N, |r| &**r);
}

/// Which argument of [`ArmDynamics::try_forward_dynamics`] was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InputArgument {
    /// The joint angles `q`.
    Position,
    /// The joint velocities `q̇`.
    Velocity,
    /// The joint torques `τ`.
    Torque,
}

impl fmt::Display for InputArgument {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InputArgument::Position => "q",
            InputArgument::Velocity => "q̇",
            InputArgument::Torque => "τ",
        })
    }
}

/// Why [`ArmDynamics::try_forward_dynamics`] could not compute accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum DynamicsError {
    /// An entry of the state or of the torques is NaN or infinite.
    NonFiniteInput {
        /// The argument holding the entry.
        argument: InputArgument,
        /// The entry's 0-based index.
        index: usize,
    },
    /// `M`, `C`, `G` or `D` has a non-finite entry although the state is finite.
    NonFiniteModel,
    /// The mass matrix is not positive definite; its Cholesky factorization broke down at the
    /// 0-based column `pivot`.
    NotPositiveDefinite {
        /// The column at which the factorization broke down.
        pivot: usize,
    },
    /// The accelerations are not finite (the mass matrix is nearly singular).
    NonFiniteResult,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::NonFiniteInput { argument, index } => {
                write!(f, "{argument}[{index}] is not finite")
            }
            DynamicsError::NonFiniteModel => {
                f.write_str("the dynamics terms M, C, G or D are not finite at a finite state")
            }
            DynamicsError::NotPositiveDefinite { pivot } => write!(
                f,
                "the mass matrix is not positive definite (Cholesky pivot {pivot} is not positive)"
            ),
            DynamicsError::NonFiniteResult => f.write_str("the accelerations are not finite"),
        }
    }
}

impl std::error::Error for DynamicsError {}
