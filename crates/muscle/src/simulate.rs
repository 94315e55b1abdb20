//! Forward simulation of a muscle-driven arm from excitations.
//!
//! The state is stacked as `x = (q, q̇, a)` with rigid tendons (`M = 2N + K` entries) and
//! `x = (q, q̇, a, l̃ᴹ)` with elastic ones (`M = 2N + 2K`); `M` is a const parameter the caller
//! names (stable Rust cannot compute it from `N` and `K`) and [`simulate_muscles`] checks it.
//! Outputs are streamed to a sink at every output time, so a run's memory does not grow with
//! its length.

use nalgebra::{SMatrix, SVector};
use thiserror::Error;

use armdyn_runtime::{ArmDerivatives, ArmDynamics};
use armdyn_sim::TorqueTable;
use armdyn_sim::dop853::integrate_dop853;
use armdyn_sim::ode::{Dopri5Params, OdeError, OdeSystem, Stats, integrate_dopri5};
use armdyn_sim::radau::{DenseJacobian, ImplicitSystem, Radau5Params, integrate_radau5};

pub use crate::arm::Tendon;
use crate::arm::{MuscleArmError, MuscleDrivenArm, MuscleForces, StateSizeError, split_state};
use crate::paths::MusclePath;

/// Excitations `e(t) ∈ [0, 1]ᴷ`.
pub trait ExcitationInput<const K: usize> {
    /// The excitations at time `t`.
    fn at(&self, t: f64) -> SVector<f64, K>;
}

/// The same excitations at every time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantExcitation<const K: usize>(pub SVector<f64, K>);

impl<const K: usize> ExcitationInput<K> for ConstantExcitation<K> {
    fn at(&self, _t: f64) -> SVector<f64, K> {
        self.0
    }
}

/// Recorded excitations, linear between rows and held beyond the ends (as
/// [`TorqueTable`]), each in `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationTable<const K: usize>(TorqueTable<K>);

/// Why an [`ExcitationTable`] could not be built.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ExcitationError {
    /// No rows, or times that are not finite and strictly increasing.
    #[error("{0}")]
    Table(String),
    /// An excitation outside `[0, 1]` (0-based row and muscle).
    #[error("row {row}: the excitation of muscle {} is {value}, outside [0, 1]", muscle + 1)]
    OutOfRange {
        /// The row.
        row: usize,
        /// The muscle.
        muscle: usize,
        /// The value.
        value: f64,
    },
}

impl<const K: usize> ExcitationTable<K> {
    /// A table from `(t, e)` rows.
    ///
    /// # Errors
    ///
    /// No rows, times not strictly increasing, or an excitation outside `[0, 1]`.
    pub fn from_rows(rows: Vec<(f64, SVector<f64, K>)>) -> Result<Self, ExcitationError> {
        for (row, (_, e)) in rows.iter().enumerate() {
            if let Some(muscle) = e.iter().position(|x| !(0.0..=1.0).contains(x)) {
                return Err(ExcitationError::OutOfRange {
                    row,
                    muscle,
                    value: e[muscle],
                });
            }
        }
        TorqueTable::from_rows(rows)
            .map(ExcitationTable)
            .map_err(|e| ExcitationError::Table(e.to_string()))
    }
}

impl<const K: usize> ExcitationInput<K> for ExcitationTable<K> {
    fn at(&self, t: f64) -> SVector<f64, K> {
        self.0.at(t)
    }
}

/// The integrator of a muscle run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Dormand–Prince 5(4).
    Dopri5,
    /// Dormand–Prince 8(5,3).
    Dop853,
    /// Radau IIA order 5 (implicit, for elastic tendons), with the exact Jacobian of
    /// [`MuscleDrivenArm::state_jacobian`].
    Radau5,
}

/// How to run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleRunOptions {
    /// The integrator.
    pub integrator: Integrator,
    /// Relative and absolute tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// End time, s (> 0).
    pub t_end: f64,
    /// Output interval, s (> 0): outputs at `0, dt, 2dt, …` and at `t_end`.
    pub dt: f64,
}

/// The state and what the muscles do at one output time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuscleSample<const N: usize, const K: usize> {
    /// Time, s.
    pub t: f64,
    /// Joint coordinates.
    pub q: SVector<f64, N>,
    /// Joint rates.
    pub qd: SVector<f64, N>,
    /// Activations.
    pub activations: SVector<f64, K>,
    /// Normalized fibre lengths (elastic tendons; zero with rigid ones).
    pub fiber_lengths: SVector<f64, K>,
    /// Excitations at `t`.
    pub excitations: SVector<f64, K>,
    /// Lengths, velocities, forces, moment arms and torque of the muscles.
    pub muscles: MuscleForces<f64, N, K>,
}

/// Why a muscle run failed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MuscleRunError {
    /// The state size `M` does not match the arm and the tendon model.
    #[error(transparent)]
    StateSize(#[from] StateSizeError),
    /// An invalid option.
    #[error("invalid option: {0}")]
    Options(String),
    /// The muscles or the skeleton failed at a state.
    #[error("at t = {} s: {source}", ::armdyn_model::seconds(*t, ::armdyn_model::TIME_DIGITS))]
    State {
        /// The time.
        t: f64,
        /// What failed.
        #[source]
        source: MuscleArmError,
    },
    /// The integration failed (step size, step count, a non-finite state).
    #[error("the integration failed: {message}")]
    Integration {
        /// What happened, with the time reached.
        message: String,
    },
}

struct System<'a, A, P, X, const N: usize, const K: usize> {
    arm: &'a MuscleDrivenArm<A, P, N, K>,
    excitation: &'a X,
    tendon: Tendon,
}

impl<A, P, X, const N: usize, const K: usize> System<'_, A, P, X, N, K>
where
    A: ArmDynamics<f64, N>,
    P: MusclePath<N>,
    X: ExcitationInput<K>,
{
    fn sample<const M: usize>(
        &self,
        t: f64,
        x: &SMatrix<f64, M, 1>,
    ) -> Result<MuscleSample<N, K>, MuscleArmError> {
        let (q, qd, activations, fiber_lengths) = split_state(self.tendon, x);
        let (muscles, _) =
            self.arm
                .tendon_forces(self.tendon, &q, &qd, &activations, &fiber_lengths)?;
        Ok(MuscleSample {
            t,
            q,
            qd,
            activations,
            fiber_lengths,
            excitations: self.excitation.at(t),
            muscles,
        })
    }
}

impl<A, P, X, const N: usize, const K: usize, const M: usize> OdeSystem<M, 1>
    for System<'_, A, P, X, N, K>
where
    A: ArmDynamics<f64, N>,
    P: MusclePath<N>,
    X: ExcitationInput<K>,
{
    type Error = MuscleArmError;
    fn rhs(&self, t: f64, x: &SMatrix<f64, M, 1>) -> Result<SMatrix<f64, M, 1>, MuscleArmError> {
        let (q, qd, a, fiber) = split_state(self.tendon, x);
        let e = self.excitation.at(t);
        let rate = self
            .arm
            .tendon_rate(self.tendon, &q, &qd, &a, &fiber, &e, &SVector::zeros())?;
        let mut dx = SMatrix::<f64, M, 1>::zeros();
        for i in 0..N {
            dx[i] = qd[i];
            dx[N + i] = rate.qdd[i];
        }
        for i in 0..K {
            dx[2 * N + i] = rate.activation_rate[i];
            if self.tendon == Tendon::Elastic {
                dx[2 * N + K + i] = rate.fiber_length_rate[i];
            }
        }
        Ok(dx)
    }
}

impl<A, P, X, const N: usize, const K: usize, const M: usize> ImplicitSystem<M, 1>
    for System<'_, A, P, X, N, K>
where
    A: ArmDerivatives<f64, N>,
    P: MusclePath<N>,
    X: ExcitationInput<K>,
{
    type Jacobian = DenseJacobian<M>;
    fn jacobian(
        &self,
        t: f64,
        x: &SMatrix<f64, M, 1>,
        _fx: &SMatrix<f64, M, 1>,
        _stats: &mut Stats,
    ) -> Result<DenseJacobian<M>, MuscleArmError> {
        // The run checked the state size before it started.
        let (_, jac) = self
            .arm
            .checked_state_jacobian(self.tendon, x, &self.excitation.at(t))?;
        Ok(DenseJacobian(jac))
    }
}

struct Sink<'s, 'a, A, P, X, F, const N: usize, const K: usize> {
    system: &'s System<'a, A, P, X, N, K>,
    sink: F,
}

impl<A, P, X, F, const N: usize, const K: usize, const M: usize>
    armdyn_sim::ode::Observer<M, 1, MuscleArmError> for Sink<'_, '_, A, P, X, F, N, K>
where
    A: ArmDynamics<f64, N>,
    P: MusclePath<N>,
    X: ExcitationInput<K>,
    F: FnMut(&MuscleSample<N, K>),
{
    fn output(&mut self, t: f64, x: &SMatrix<f64, M, 1>) -> Result<(), MuscleArmError> {
        let sample = self.system.sample(t, x)?;
        (self.sink)(&sample);
        Ok(())
    }
}

/// Simulates the arm from `(q₀, q̇₀)` with activations `a₀` (default: the excitations at
/// `t = 0`) and, for elastic tendons, normalized fibre lengths `l̃ᴹ₀` (default: each
/// musculotendon in static equilibrium at `a₀`, see
/// [`MusculotendonDeGroote2016::equilibrium_fiber_length`](crate::MusculotendonDeGroote2016::equilibrium_fiber_length)),
/// calling `sink` at every output time. Returns the integrator's work.
///
/// # Errors
///
/// A state size `M` that does not fit, bad options or initial values, a state where the
/// muscles or skeleton fail (with its time), or a failed integration.
#[allow(clippy::too_many_arguments)]
pub fn simulate_muscles<A, P, X, F, const N: usize, const K: usize, const M: usize>(
    arm: &MuscleDrivenArm<A, P, N, K>,
    excitation: &X,
    tendon: Tendon,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    a0: Option<&SVector<f64, K>>,
    fiber0: Option<&SVector<f64, K>>,
    options: &MuscleRunOptions,
    sink: F,
) -> Result<Stats, MuscleRunError>
where
    A: ArmDynamics<f64, N>,
    P: MusclePath<N>,
    X: ExcitationInput<K>,
    F: FnMut(&MuscleSample<N, K>),
    A: ArmDerivatives<f64, N>,
{
    tendon.check_state_size(N, K, M)?;
    let o = options;
    if !(o.t_end.is_finite() && o.t_end > 0.0) {
        return Err(MuscleRunError::Options(format!(
            "the end time {} s is not positive and finite",
            armdyn_model::seconds(o.t_end, armdyn_model::TIME_DIGITS)
        )));
    }
    if !(o.dt.is_finite() && o.dt > 0.0) {
        return Err(MuscleRunError::Options(format!(
            "the output interval {} s is not positive and finite",
            armdyn_model::seconds(o.dt, armdyn_model::TIME_DIGITS)
        )));
    }
    let steps = (o.t_end / o.dt).ceil();
    if steps > 1e8 {
        return Err(MuscleRunError::Options(format!(
            "{steps} output rows are too many (t_end / dt > 1e8)"
        )));
    }
    let a0 = a0.copied().unwrap_or_else(|| excitation.at(0.0));
    if let Some(i) = a0.iter().position(|a| !(0.0..=1.0).contains(a)) {
        return Err(MuscleRunError::Options(format!(
            "the initial activation of muscle {} ({}) is {}, outside [0, 1]",
            i + 1,
            arm.muscles[i].name,
            a0[i]
        )));
    }
    let mut x0 = SMatrix::<f64, M, 1>::zeros();
    for i in 0..N {
        x0[i] = q0[i];
        x0[N + i] = qd0[i];
    }
    for i in 0..K {
        x0[2 * N + i] = a0[i];
    }
    if tendon == Tendon::Elastic {
        let fiber = match fiber0 {
            Some(f) => *f,
            None => {
                let mut f = SVector::<f64, K>::zeros();
                for (i, m) in arm.muscles.iter().enumerate() {
                    f[i] = m
                        .model
                        .equilibrium_fiber_length(m.path.length(q0), a0[i])
                        .map_err(|source| MuscleRunError::State {
                            t: 0.0,
                            source: MuscleArmError::Muscle {
                                index: i,
                                name: m.name.clone(),
                                source,
                            },
                        })?;
                }
                f
            }
        };
        for i in 0..K {
            x0[2 * N + K + i] = fiber[i];
        }
    }
    let times: Vec<f64> = (0..=steps as usize)
        .map(|k| (k as f64 * o.dt).min(o.t_end))
        .collect();
    let system = System {
        arm,
        excitation,
        tendon,
    };
    let mut observer = Sink {
        system: &system,
        sink,
    };
    let mut stats = Stats::default();
    let result = match o.integrator {
        Integrator::Dopri5 => integrate_dopri5(
            &system,
            &Dopri5Params::new(o.rtol, o.atol),
            0.0,
            &x0,
            o.t_end,
            &times,
            &mut observer,
            &mut stats,
        ),
        Integrator::Dop853 => integrate_dop853(
            &system,
            &Dopri5Params::dop853(o.rtol, o.atol),
            0.0,
            &x0,
            o.t_end,
            &times,
            &mut observer,
            &mut stats,
        ),
        Integrator::Radau5 => integrate_radau5(
            &system,
            &Radau5Params::new(o.rtol, o.atol),
            0.0,
            &x0,
            o.t_end,
            &times,
            &mut observer,
            &mut stats,
        ),
    };
    match result {
        Ok(_) => Ok(stats),
        Err(OdeError::Rhs { t, source, .. }) => Err(MuscleRunError::State { t, source }),
        Err(OdeError::Options(e)) => Err(MuscleRunError::Options(e.to_string())),
        Err(e) => Err(MuscleRunError::Integration {
            message: e.to_string(),
        }),
    }
}
