//! A skeleton driven by musculotendons: the state derivative `ẋ = f(x, e)` of a rigid-body arm
//! (any [`ArmDynamics`]) whose joint torques come from muscles.
//!
//! With rigid tendons the state is `x = (q, q̇, a)`: joint coordinates, their rates and one
//! activation per muscle. With elastic tendons it adds one normalized fibre length `l̃ᴹ` per
//! muscle. For excitations `e ∈ [0, 1]`:
//!
//! * `ȧᵢ = activation(aᵢ, eᵢ)`;
//! * `lᵢ = lᵢ(q)`, `rᵢ = −∂lᵢ/∂q`, `l̇ᵢ = −rᵢ·q̇`;
//! * `Fᵢ` the tendon force of musculotendon `i` at `(lᵢ, l̇ᵢ, aᵢ)` (rigid) or `(lᵢ, l̃ᴹᵢ, aᵢ)`
//!   (elastic, which also gives `dl̃ᴹᵢ/dt`);
//! * `τ = Σᵢ rᵢ Fᵢ + τ_ext` and `q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q) − D(q̇))`.

use nalgebra::{RealField, SMatrix, SVector};
use thiserror::Error;

use armdyn_runtime::{ArmDynamics, DynamicsError};

use crate::activation::{DeGroote2016Activation, Thelen2003Activation};
use crate::geometric::PathError;
use crate::musculotendon::MuscleError;
use crate::paths::MusclePath;
use crate::thelen::Musculotendon;

/// Rigid or elastic tendons.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tendon {
    /// No tendon state; fibre damping on.
    Rigid,
    /// The normalized fibre lengths are states (stiff: use
    /// [`Integrator::Radau5`](crate::simulate::Integrator::Radau5)).
    Elastic,
}

impl Tendon {
    /// The size of the stacked state `x = (q, q̇, a)` (rigid) or `(q, q̇, a, l̃ᴹ)` (elastic) of
    /// `n` joints and `k` muscles.
    pub fn state_size(self, n: usize, k: usize) -> usize {
        match self {
            Tendon::Rigid => 2 * n + k,
            Tendon::Elastic => 2 * n + 2 * k,
        }
    }

    /// `Ok` when a stacked state of `m` entries fits `n` joints and `k` muscles.
    ///
    /// # Errors
    ///
    /// [`StateSizeError`] otherwise.
    pub fn check_state_size(self, n: usize, k: usize, m: usize) -> Result<(), StateSizeError> {
        let want = self.state_size(n, k);
        if m == want {
            Ok(())
        } else {
            Err(StateSizeError {
                got: m,
                want,
                n,
                k,
                tendon: self,
            })
        }
    }
}

/// A stacked state whose size is not `2N + K` (rigid tendons) or `2N + 2K` (elastic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
#[error(
    "a state of {got} entries does not fit {n} joints and {k} muscles with {tendon:?} tendons ({want} entries)"
)]
pub struct StateSizeError {
    /// The state's size `M`.
    pub got: usize,
    /// The size that fits.
    pub want: usize,
    /// `N`.
    pub n: usize,
    /// `K`.
    pub k: usize,
    /// The tendons.
    pub tendon: Tendon,
}

/// The parts `(q, q̇, a, l̃ᴹ)` of a stacked state (`l̃ᴹ` zero for rigid tendons).
pub(crate) type StateParts<const N: usize, const K: usize> = (
    SVector<f64, N>,
    SVector<f64, N>,
    SVector<f64, K>,
    SVector<f64, K>,
);

/// Splits a stacked state of the size [`Tendon::state_size`] gives into its parts.
pub(crate) fn split_state<const N: usize, const K: usize, const M: usize>(
    tendon: Tendon,
    x: &SVector<f64, M>,
) -> StateParts<N, K> {
    let q = SVector::from_fn(|i, _| x[i]);
    let qd = SVector::from_fn(|i, _| x[N + i]);
    let a = SVector::from_fn(|i, _| x[2 * N + i]);
    let fiber = match tendon {
        Tendon::Rigid => SVector::zeros(),
        Tendon::Elastic => SVector::from_fn(|i, _| x[2 * N + K + i]),
    };
    (q, qd, a, fiber)
}

/// Musculotendon lengths, lengthening rates and moment arms (column `i` for muscle `i`).
type Geometry<T, const N: usize, const K: usize> = (SVector<T, K>, SVector<T, K>, SMatrix<T, N, K>);

/// An activation law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// [`DeGroote2016Activation`].
    DeGroote2016(DeGroote2016Activation),
    /// [`Thelen2003Activation`].
    Thelen2003(Thelen2003Activation),
}

impl Default for Activation {
    fn default() -> Self {
        Activation::DeGroote2016(DeGroote2016Activation::default())
    }
}

impl Activation {
    /// `ȧ(a, e)`, 1/s.
    pub fn rate<T: RealField + Copy>(&self, a: T, e: T) -> T {
        match self {
            Activation::DeGroote2016(law) => law.rate(a, e),
            Activation::Thelen2003(law) => law.rate(a, e),
        }
    }
}

/// One musculotendon on its path.
#[derive(Clone, Debug, PartialEq)]
pub struct Muscle<P> {
    /// Its name, for messages and outputs.
    pub name: String,
    /// Its force model (De Groote 2016 or Thelen 2003).
    pub model: Musculotendon,
    /// Its path over the skeleton.
    pub path: P,
}

/// Why the state derivative could not be computed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MuscleArmError {
    /// A muscle's force is undefined at this state.
    #[error("muscle {index} ({name}): {source}")]
    Muscle {
        /// 0-based index of the muscle.
        index: usize,
        /// Its name.
        name: String,
        /// What went wrong.
        #[source]
        source: MuscleError,
    },
    /// A muscle's path has no positive length at this state.
    #[error("muscle {index} ({name}): its path length {length} m is not positive at this posture")]
    PathLength {
        /// 0-based index of the muscle.
        index: usize,
        /// Its name.
        name: String,
        /// The length `l(q)`.
        length: String,
    },
    /// A muscle's path is undefined at this state (a segment of length zero).
    #[error("muscle {index} ({name}): {source}")]
    Path {
        /// 0-based index of the muscle.
        index: usize,
        /// Its name.
        name: String,
        /// What went wrong.
        #[source]
        source: PathError,
    },
    /// An excitation outside `[0, 1]` (or not a number).
    #[error("muscle {index} ({name}): the excitation {value} is outside [0, 1]")]
    Excitation {
        /// 0-based index of the muscle.
        index: usize,
        /// Its name.
        name: String,
        /// The excitation.
        value: String,
    },
    /// The skeleton's forward dynamics failed.
    #[error("the skeleton's forward dynamics: {0}")]
    Dynamics(#[from] DynamicsError),
}

/// What the muscles do at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleForces<T: RealField + Copy, const N: usize, const K: usize> {
    /// Musculotendon lengths `lᵢ(q)`, m.
    pub lengths: SVector<T, K>,
    /// Musculotendon lengthening rates `l̇ᵢ = −rᵢ·q̇`, m/s.
    pub velocities: SVector<T, K>,
    /// Tendon forces `Fᵢ` along the paths, N (positive in tension).
    pub forces: SVector<T, K>,
    /// Moment arms, column `i` holding `rᵢ = −∂lᵢ/∂q`, m.
    pub moment_arms: SMatrix<T, N, K>,
    /// The muscles' joint torques `Σᵢ rᵢ Fᵢ`, N·m.
    pub torque: SVector<T, N>,
}

/// The state derivative of a muscle-driven arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleArmRate<T: RealField + Copy, const N: usize, const K: usize> {
    /// `q̈`.
    pub qdd: SVector<T, N>,
    /// `ȧ`.
    pub activation_rate: SVector<T, K>,
    /// `dl̃ᴹ/dt` (elastic tendons; zero for rigid ones).
    pub fiber_length_rate: SVector<T, K>,
    /// What the muscles do at the state.
    pub muscles: MuscleForces<T, N, K>,
}

/// An arm `A` with `N` joints driven by `K` musculotendons on paths `P`.
#[derive(Clone, Debug, PartialEq)]
pub struct MuscleDrivenArm<A, P, const N: usize, const K: usize> {
    /// The rigid-body skeleton.
    pub skeleton: A,
    /// The muscles.
    pub muscles: [Muscle<P>; K],
    /// The activation law of every muscle.
    pub activation: Activation,
}

impl<A, P, const N: usize, const K: usize> MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
{
    fn geometry<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
    ) -> Result<Geometry<T, N, K>, MuscleArmError> {
        let mut lengths = SVector::<T, K>::zeros();
        let mut velocities = SVector::<T, K>::zeros();
        let mut arms = SMatrix::<T, N, K>::zeros();
        for (i, m) in self.muscles.iter().enumerate() {
            let (l, r) =
                m.path
                    .length_and_moment_arms(q)
                    .map_err(|source| MuscleArmError::Path {
                        index: i,
                        name: m.name.clone(),
                        source,
                    })?;
            if l <= T::zero() || !l.is_finite() {
                return Err(MuscleArmError::PathLength {
                    index: i,
                    name: m.name.clone(),
                    length: format!("{l}"),
                });
            }
            lengths[i] = l;
            velocities[i] = -r.dot(qd);
            arms.set_column(i, &r);
        }
        Ok((lengths, velocities, arms))
    }

    fn muscle_error(&self, index: usize, source: MuscleError) -> MuscleArmError {
        MuscleArmError::Muscle {
            index,
            name: self.muscles[index].name.clone(),
            source,
        }
    }

    fn check_excitations<T: RealField + Copy>(
        &self,
        e: &SVector<T, K>,
    ) -> Result<(), MuscleArmError> {
        for (i, &x) in e.iter().enumerate() {
            if !x.is_finite() || x < T::zero() || x > T::one() {
                return Err(MuscleArmError::Excitation {
                    index: i,
                    name: self.muscles[i].name.clone(),
                    value: format!("{x}"),
                });
            }
        }
        Ok(())
    }

    /// The muscles at `(q, q̇)` with each muscle's tendon force and fibre-length rate given by
    /// `per_muscle(i, muscle, lᵢ, l̇ᵢ)`.
    fn forces_by<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        per_muscle: impl Fn(usize, &Muscle<P>, T, T) -> Result<(T, T), MuscleError>,
    ) -> Result<(MuscleForces<T, N, K>, SVector<T, K>), MuscleArmError> {
        let (lengths, velocities, moment_arms) = self.geometry(q, qd)?;
        let mut forces = SVector::<T, K>::zeros();
        let mut rates = SVector::<T, K>::zeros();
        for (i, m) in self.muscles.iter().enumerate() {
            (forces[i], rates[i]) =
                per_muscle(i, m, lengths[i], velocities[i]).map_err(|e| self.muscle_error(i, e))?;
        }
        let torque = moment_arms * forces;
        let muscles = MuscleForces {
            lengths,
            velocities,
            forces,
            moment_arms,
            torque,
        };
        Ok((muscles, rates))
    }

    /// Rigid tendons: lengths, velocities, tendon forces, moment arms and joint torque at
    /// `(q, q̇, a)`.
    ///
    /// # Errors
    ///
    /// A path without positive length, or a musculotendon not longer than its tendon.
    pub fn rigid_tendon_forces<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
    ) -> Result<MuscleForces<T, N, K>, MuscleArmError> {
        let (muscles, _) = self.forces_by(q, qd, |i, m, l, v| {
            Ok((m.model.rigid_tendon(l, v, a[i])?.tendon_force, T::zero()))
        })?;
        Ok(muscles)
    }

    /// Elastic tendons: as [`rigid_tendon_forces`](Self::rigid_tendon_forces) with the
    /// normalized fibre lengths `l̃ᴹ` as states, and their rates.
    ///
    /// # Errors
    ///
    /// A path without positive length, a fibre not longer than its thickness, or a zero
    /// activation (the explicit formulation divides by it).
    pub fn elastic_tendon_forces<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
        fiber: &SVector<T, K>,
    ) -> Result<(MuscleForces<T, N, K>, SVector<T, K>), MuscleArmError> {
        self.forces_by(q, qd, |i, m, l, _| {
            let s = m.model.elastic_tendon(l, fiber[i], a[i])?;
            Ok((s.tendon_force, s.normalized_fiber_length_rate))
        })
    }

    /// [`rigid_tendon_forces`](Self::rigid_tendon_forces) or
    /// [`elastic_tendon_forces`](Self::elastic_tendon_forces) by `tendon` (`fiber` is not
    /// read for rigid tendons, whose fibre-length rates are zero).
    ///
    /// # Errors
    ///
    /// As the one called.
    pub fn tendon_forces<T: RealField + Copy>(
        &self,
        tendon: Tendon,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
        fiber: &SVector<T, K>,
    ) -> Result<(MuscleForces<T, N, K>, SVector<T, K>), MuscleArmError> {
        match tendon {
            Tendon::Rigid => Ok((self.rigid_tendon_forces(q, qd, a)?, SVector::zeros())),
            Tendon::Elastic => self.elastic_tendon_forces(q, qd, a, fiber),
        }
    }

    fn activation_rates<T: RealField + Copy>(
        &self,
        a: &SVector<T, K>,
        e: &SVector<T, K>,
    ) -> SVector<T, K> {
        SVector::from_fn(|i, _| self.activation.rate(a[i], e[i]))
    }
}

impl<A, P, const N: usize, const K: usize> MuscleDrivenArm<A, P, N, K>
where
    P: MusclePath<N>,
{
    /// `ẋ` for `x = (q, q̇, a)` (rigid tendons) or `x = (q, q̇, a, l̃ᴹ)` (elastic; `fiber`
    /// is not read for rigid ones) under excitations `e` and external joint torques `τ_ext`.
    ///
    /// # Errors
    ///
    /// An excitation outside `[0, 1]`, a muscle without force at the state (with elastic
    /// tendons also a zero activation), or a failure of the skeleton's forward dynamics.
    #[allow(clippy::too_many_arguments)]
    pub fn tendon_rate<T: RealField + Copy>(
        &self,
        tendon: Tendon,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
        fiber: &SVector<T, K>,
        e: &SVector<T, K>,
        external: &SVector<T, N>,
    ) -> Result<MuscleArmRate<T, N, K>, MuscleArmError>
    where
        A: ArmDynamics<T, N>,
    {
        self.check_excitations(e)?;
        let (muscles, fiber_length_rate) = self.tendon_forces(tendon, q, qd, a, fiber)?;
        let qdd = self
            .skeleton
            .try_forward_dynamics(q, qd, &(muscles.torque + external))?;
        Ok(MuscleArmRate {
            qdd,
            activation_rate: self.activation_rates(a, e),
            fiber_length_rate,
            muscles,
        })
    }

    /// Rigid tendons: `ẋ` for `x = (q, q̇, a)` under excitations `e` and external joint
    /// torques `τ_ext`.
    ///
    /// # Errors
    ///
    /// An excitation outside `[0, 1]`, a muscle without force at the state, or a failure of the
    /// skeleton's forward dynamics.
    pub fn rigid_tendon_rate<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
        e: &SVector<T, K>,
        external: &SVector<T, N>,
    ) -> Result<MuscleArmRate<T, N, K>, MuscleArmError>
    where
        A: ArmDynamics<T, N>,
    {
        self.tendon_rate(Tendon::Rigid, q, qd, a, &SVector::zeros(), e, external)
    }

    /// Elastic tendons: `ẋ` for `x = (q, q̇, a, l̃ᴹ)`.
    ///
    /// # Errors
    ///
    /// As [`rigid_tendon_rate`](Self::rigid_tendon_rate), and a zero activation.
    pub fn elastic_tendon_rate<T: RealField + Copy>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        a: &SVector<T, K>,
        fiber: &SVector<T, K>,
        e: &SVector<T, K>,
        external: &SVector<T, N>,
    ) -> Result<MuscleArmRate<T, N, K>, MuscleArmError>
    where
        A: ArmDynamics<T, N>,
    {
        self.tendon_rate(Tendon::Elastic, q, qd, a, fiber, e, external)
    }
}
