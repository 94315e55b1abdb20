//! Simulation of an arm: the ODE `ẋ = (q̇, FD(q, q̇, τ(t, q, q̇)))`, its integration and the
//! recorded rows.

use core::convert::Infallible;
use core::fmt;

use core::cell::Cell;

use armdyn_runtime::nalgebra::{SMatrix, SVector};
use armdyn_runtime::{
    ArmDerivatives, ArmDynamics, DynamicsError, HandKinematics, InverseDerivatives,
    TorqueDerivatives, TorqueInput, linalg,
};
use thiserror::Error;

use crate::driver::End;
use crate::energy::EnergyBalance;
use crate::ode::{self, Dopri5Params, FixedScheme, Observer, OdeError, OdeSystem, Stats};
use crate::options::{Method, OptionsError, SimOptions};
use crate::radau::{self, ImplicitSystem, Radau5Params, SecondOrderJacobian};

/// One recorded row of a simulation, in SI units and radians, of an arm whose hand moves in
/// `D` dimensions (2 for planar arms, the default; 3 for spatial ones).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize, const D: usize = 2> {
    /// Time.
    pub t: f64,
    /// Joint angles `q`.
    pub q: SVector<f64, N>,
    /// Joint velocities `q̇`.
    pub qd: SVector<f64, N>,
    /// Joint accelerations `q̈ = FD(q, q̇, τ)`.
    pub qdd: SVector<f64, N>,
    /// Applied torques `τ(t, q, q̇)`.
    pub tau: SVector<f64, N>,
    /// Kinetic energy `½ q̇ᵀ M(q) q̇`.
    pub kinetic: f64,
    /// Potential energy `U(q)` (zero hanging down).
    pub potential: f64,
    /// Total energy `T + U`.
    pub total: f64,
    /// Hand position: `(x, y)` for planar arms, `(x, y, z)` for spatial ones.
    pub hand: SVector<f64, D>,
}

impl<const N: usize, const D: usize> Sample<N, D> {
    /// The row of the motion `(t, q, q̇, q̈)` under the torques `τ` on `arm`: with the energies
    /// `T = ½ q̇ᵀ M(q) q̇`, `U(q)`, `T + U` and the hand position `H(q)`. The simulator records
    /// these; planned and recorded motions (with `τ` from inverse dynamics) use the same rows.
    pub fn of<A: ArmDynamics<f64, N> + HandKinematics<f64, N, D> + ?Sized>(
        arm: &A,
        t: f64,
        q: SVector<f64, N>,
        qd: SVector<f64, N>,
        qdd: SVector<f64, N>,
        tau: SVector<f64, N>,
    ) -> Sample<N, D> {
        let kinetic = arm.kinetic_energy(&q, &qd);
        let potential = arm.potential_energy(&q);
        Sample {
            t,
            q,
            qd,
            qdd,
            tau,
            kinetic,
            potential,
            total: kinetic + potential,
            hand: arm.hand_position(&q),
        }
    }
}

/// The recorded rows of a simulation and the work it took.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<const N: usize, const D: usize = 2> {
    /// One row per output time, in time order.
    pub samples: Vec<Sample<N, D>>,
    /// Steps and right-hand-side evaluations of the integrator.
    pub stats: Stats,
    /// Forward-dynamics evaluations made for the rows themselves (`q̈` at each output time).
    pub output_evaluations: u64,
    /// Where the implicit method ran, and its Jacobian (`None` for explicit runs).
    pub implicit: Option<ImplicitRun>,
}

/// Where the implicit method ([`Method::Radau5`], or [`Method::Auto`] after it detected
/// stiffness) took over, and where its Jacobian came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImplicitRun {
    /// The time from which it ran (`t0` for [`Method::Radau5`]).
    pub from: f64,
    /// How `∂q̈/∂(q, q̇)` was obtained.
    pub jacobian: JacobianSource,
}

/// How the implicit method obtained the Jacobian `∂q̈/∂q`, `∂q̈/∂q̇` of the accelerations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum JacobianSource {
    /// In closed form: the arm's [`ArmDerivatives`] (`∂q̈/∂x = M⁻¹ (∂τ/∂x − ∂ID/∂x)`) and the
    /// input's [`TorqueInput::torque_derivatives`].
    Analytic,
    /// The arm's derivatives in closed form, the input's `∂τ/∂(q, q̇)` by forward differences
    /// of `τ` (the input has no closed-form derivatives).
    AnalyticArm,
    /// Forward differences of `q̈` (2N evaluations of forward dynamics per Jacobian): the arm
    /// has no [`ArmDerivatives`].
    FiniteDifferences,
}

impl JacobianSource {
    /// A short description, for summaries.
    pub fn describe(self) -> &'static str {
        match self {
            JacobianSource::Analytic => "analytic Jacobian (arm derivatives and the input's)",
            JacobianSource::AnalyticArm => {
                "Jacobian from the arm's analytic derivatives and the input's by finite \
                 differences (the input has no analytic Jacobian)"
            }
            JacobianSource::FiniteDifferences => {
                "Jacobian by finite differences (no analytic derivatives for this arm)"
            }
        }
    }
}

impl<const N: usize, const D: usize> Trajectory<N, D> {
    /// The rows' times.
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        self.samples.iter().map(|s| s.t)
    }

    /// The last row, if any.
    pub fn last(&self) -> Option<&Sample<N, D>> {
        self.samples.last()
    }

    /// The energy drift `max_t |E(t) − E(0)|` of the total energy `E = T + U` over the rows
    /// (0 without rows; NaN if an energy is NaN). Without torques or damping `E` is conserved
    /// and this is the integration error.
    pub fn energy_drift(&self) -> f64 {
        self.energy().drift()
    }

    /// The energy balance of the rows: the drift, and the energy that moves against which
    /// [`EnergyBalance::inaccurate`] judges it.
    pub fn energy(&self) -> EnergyBalance {
        EnergyBalance::of(&self.samples)
    }
}

/// Why a simulation stopped.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum FailureReason {
    /// Forward dynamics failed (non-finite state or torque, mass matrix not positive definite,
    /// non-finite model terms or accelerations).
    #[error("forward dynamics failed: {0}")]
    Dynamics(DynamicsError),
    /// A step produced a NaN or infinite state.
    #[error("the state is not finite")]
    NonFiniteState,
    /// The adaptive step size fell below the resolution of `t`.
    #[error("step size {h:e} underflowed")]
    StepSizeUnderflow {
        /// The step size.
        h: f64,
    },
    /// More steps were needed than allowed.
    #[error("more than {max} steps")]
    TooManySteps {
        /// The limit ([`SimOptions::max_steps`]).
        max: u64,
    },
}

/// Where and why a simulation stopped, with the rows recorded before.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure<const N: usize, const D: usize = 2> {
    /// The time at which the failure was detected (of the failed evaluation, or the last
    /// accepted time for step-size underflow and the step limit).
    pub t: f64,
    /// The joint angles there.
    pub q: SVector<f64, N>,
    /// The joint velocities there.
    pub qd: SVector<f64, N>,
    /// Why.
    pub reason: FailureReason,
    /// The rows recorded before the failure (all with times `≤ t`), and the work done. A
    /// streamed run ([`simulate_into`]) gave its rows to the sink and keeps none here.
    pub partial: Trajectory<N, D>,
    /// The number of rows recorded before the failure (kept in `partial` or given to the
    /// sink).
    pub rows: u64,
}

impl<const N: usize, const D: usize> fmt::Display for Failure<N, D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "simulation stopped at t = {} s with q = {:?}, q̇ = {:?}: {} ({} rows recorded before)",
            armdyn_model::seconds(self.t, armdyn_model::TIME_DIGITS),
            self.q.as_slice(),
            self.qd.as_slice(),
            self.reason,
            self.rows
        )
    }
}

/// Why [`simulate`] failed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SimError<const N: usize, const D: usize = 2> {
    /// The options or the initial state are invalid; nothing was simulated.
    #[error("invalid simulation options: {0}")]
    Options(#[from] OptionsError),
    /// The simulation started and stopped early; the failure keeps the rows recorded so far.
    #[error("{0}")]
    Failed(Box<Failure<N, D>>),
}

impl<const N: usize, const D: usize> SimError<N, D> {
    /// The rows recorded before the failure (none for invalid options).
    pub fn partial(&self) -> Option<&Trajectory<N, D>> {
        match self {
            SimError::Options(_) => None,
            SimError::Failed(f) => Some(&f.partial),
        }
    }
}

/// An arm driven by an input as an [`OdeSystem`] with state `x = [q q̇]` (an `N × 2` matrix,
/// columns `q` and `q̇`): `ẋ = [q̇ q̈]`, `q̈ = FD(q, q̇, τ(t, q, q̇))` by
/// [`ArmDynamics::try_forward_dynamics`].
#[derive(Clone, Copy, Debug)]
pub struct ArmSystem<'a, A, I> {
    /// The arm.
    pub arm: &'a A,
    /// The torque input.
    pub input: &'a I,
}

impl<A, I, const N: usize> OdeSystem<N, 2> for ArmSystem<'_, A, I>
where
    A: ArmDynamics<f64, N>,
    I: TorqueInput<f64, N>,
{
    type Error = DynamicsError;
    fn rhs(&self, t: f64, x: &SMatrix<f64, N, 2>) -> Result<SMatrix<f64, N, 2>, DynamicsError> {
        let q: SVector<f64, N> = x.column(0).into_owned();
        let qd: SVector<f64, N> = x.column(1).into_owned();
        let tau = self.input.torque(t, &q, &qd);
        let qdd = self.arm.try_forward_dynamics(&q, &qd, &tau)?;
        Ok(SMatrix::from_columns(&[qd, qdd]))
    }
}

/// Where [`simulate_into`] puts the rows: each [`Sample`] as it is computed, in time order.
///
/// `Vec<Sample<N>>` collects them (what [`simulate`] does); a CSV writer streams them to a
/// file, so that memory does not grow with the length of the run.
pub trait SampleSink<const N: usize, const D: usize = 2> {
    /// Why the sink refused a row; it stops the simulation.
    type Error;
    /// Takes the next row.
    ///
    /// # Errors
    ///
    /// Any `Self::Error`: the simulation stops at this row's time and returns it.
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), Self::Error>;
}

impl<const N: usize, const D: usize> SampleSink<N, D> for Vec<Sample<N, D>> {
    type Error = Infallible;
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), Infallible> {
        Vec::push(self, *sample);
        Ok(())
    }
}

impl<S: SampleSink<N, D> + ?Sized, const N: usize, const D: usize> SampleSink<N, D> for &mut S {
    type Error = S::Error;
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), S::Error> {
        (**self).push(sample)
    }
}

/// The work of a streamed simulation ([`simulate_into`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// Steps and right-hand-side evaluations of the integrator.
    pub stats: Stats,
    /// Forward-dynamics evaluations made for the rows themselves (`q̈` at each output time).
    pub output_evaluations: u64,
    /// Rows given to the sink.
    pub rows: u64,
    /// Where the implicit method ran, and its Jacobian (`None` for explicit runs).
    pub implicit: Option<ImplicitRun>,
}

/// Why [`simulate_into`] failed: the simulation, or the sink.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum StreamError<const N: usize, E, const D: usize = 2> {
    /// Invalid options, or a blow-up ([`SimError`]); the rows before it went to the sink
    /// ([`Failure::rows`] of them).
    #[error("{0}")]
    Sim(SimError<N, D>),
    /// The sink refused the row at time `t`, after taking `rows` rows; the run stopped there.
    #[error("at t = {} s, after {rows} rows: {error}", ::armdyn_model::seconds(*t, ::armdyn_model::TIME_DIGITS))]
    Sink {
        /// The refused row's time.
        t: f64,
        /// The rows the sink took before.
        rows: u64,
        /// The sink's error.
        error: E,
    },
}

/// Why recording stopped the integration.
enum Stop<E> {
    Dynamics(DynamicsError),
    Sink(E),
}

/// The arm's inverse-dynamics derivatives when it has them.
trait Partials<const N: usize> {
    fn partials(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> Option<InverseDerivatives<f64, N>>;
}

/// An arm without known derivatives: the implicit method differentiates numerically.
struct NoPartials;

impl<const N: usize> Partials<N> for NoPartials {
    fn partials(
        &self,
        _: &SVector<f64, N>,
        _: &SVector<f64, N>,
        _: &SVector<f64, N>,
    ) -> Option<InverseDerivatives<f64, N>> {
        None
    }
}

/// An arm with [`ArmDerivatives`].
struct WithPartials<'a, A>(&'a A);

impl<A: ArmDerivatives<f64, N>, const N: usize> Partials<N> for WithPartials<'_, A> {
    fn partials(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> Option<InverseDerivatives<f64, N>> {
        Some(self.0.inverse_dynamics_derivatives(q, qd, qdd))
    }
}

/// [`ArmSystem`] with the recorder's error type, its derivatives, and the weakest Jacobian
/// source used so far.
struct Recording<'a, A, I, P, E> {
    system: ArmSystem<'a, A, I>,
    partials: P,
    source: Cell<Option<JacobianSource>>,
    error: core::marker::PhantomData<fn() -> E>,
}

impl<A, I, P, E, const N: usize> OdeSystem<N, 2> for Recording<'_, A, I, P, E>
where
    A: ArmDynamics<f64, N>,
    I: TorqueInput<f64, N>,
{
    type Error = Stop<E>;
    fn rhs(&self, t: f64, x: &SMatrix<f64, N, 2>) -> Result<SMatrix<f64, N, 2>, Stop<E>> {
        self.system.rhs(t, x).map_err(Stop::Dynamics)
    }
}

impl<A, I, P, E> Recording<'_, A, I, P, E> {
    fn used(&self, source: JacobianSource) {
        let weakest = self.source.get().map_or(source, |s| s.max(source));
        self.source.set(Some(weakest));
    }
}

/// `∂τ/∂q`, `∂τ/∂q̇` of an input by forward differences of `τ`.
fn torque_differences<I: TorqueInput<f64, N>, const N: usize>(
    input: &I,
    t: f64,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> TorqueDerivatives<f64, N> {
    let tau = input.torque(t, q, qd);
    let mut d = TorqueDerivatives::<f64, N>::zero();
    for k in 0..N {
        let delta = radau::difference_step(q[k]);
        let mut qk = *q;
        qk[k] += delta;
        d.dtau_dq
            .set_column(k, &((input.torque(t, &qk, qd) - tau) / delta));
        let delta = radau::difference_step(qd[k]);
        let mut qdk = *qd;
        qdk[k] += delta;
        d.dtau_dqd
            .set_column(k, &((input.torque(t, q, &qdk) - tau) / delta));
    }
    d
}

/// `∂q̈/∂q = M⁻¹ (∂τ/∂q − ∂ID/∂q)`, `∂q̈/∂q̇ = M⁻¹ (∂τ/∂q̇ − ∂ID/∂q̇)` from the inverse
/// dynamics' derivatives `d` and the input's (in closed form, else by forward differences),
/// with where they came from.
fn structured_jacobian<I: TorqueInput<f64, N>, const N: usize>(
    d: &InverseDerivatives<f64, N>,
    input: &I,
    t: f64,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> Result<(SecondOrderJacobian<N>, JacobianSource), DynamicsError> {
    let (td, source) = match input.torque_derivatives(t, q, qd) {
        Some(td) => (td, JacobianSource::Analytic),
        None => (
            torque_differences(input, t, q, qd),
            JacobianSource::AnalyticArm,
        ),
    };
    let l = linalg::cholesky(&d.mass_matrix)
        .map_err(|e| DynamicsError::NotPositiveDefinite { pivot: e.pivot })?;
    Ok((
        SecondOrderJacobian {
            dqdd_dq: linalg::cholesky_solve(&l, &(td.dtau_dq - d.dtau_dq)),
            dqdd_dqd: linalg::cholesky_solve(&l, &(td.dtau_dqd - d.dtau_dqd)),
        },
        source,
    ))
}

/// The Jacobian of `q̈ = FD(q, q̇, τ(t, q, q̇))` that [`Method::Radau5`] uses for an arm with
/// [`ArmDerivatives`] ([`simulate_with_derivatives`]): by implicit differentiation of
/// `ID(q, q̇, q̈) = τ(t, q, q̇)`, `∂q̈/∂q = M⁻¹ (∂τ/∂q − ∂ID/∂q)` and `∂q̈/∂q̇ = M⁻¹ (∂τ/∂q̇ −
/// ∂ID/∂q̇)`, with the input's derivatives in closed form when it has them (else forward
/// differences of `τ`, as [`JacobianSource`] says).
///
/// # Errors
///
/// [`DynamicsError`] when forward dynamics fails at the state or `M(q)` is not positive
/// definite.
pub fn arm_jacobian<A, I, const N: usize>(
    arm: &A,
    input: &I,
    t: f64,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> Result<(SecondOrderJacobian<N>, JacobianSource), DynamicsError>
where
    A: ArmDerivatives<f64, N>,
    I: TorqueInput<f64, N>,
{
    let qdd = arm.try_forward_dynamics(q, qd, &input.torque(t, q, qd))?;
    let d = arm.inverse_dynamics_derivatives(q, qd, &qdd);
    structured_jacobian(&d, input, t, q, qd)
}

impl<A, I, P, E, const N: usize> ImplicitSystem<N, 2> for Recording<'_, A, I, P, E>
where
    A: ArmDynamics<f64, N>,
    I: TorqueInput<f64, N>,
    P: Partials<N>,
{
    type Jacobian = SecondOrderJacobian<N>;

    /// `∂q̈/∂q = M⁻¹ (∂τ/∂q − ∂ID/∂q)`, `∂q̈/∂q̇ = M⁻¹ (∂τ/∂q̇ − ∂ID/∂q̇)` (implicit
    /// differentiation of `ID(q, q̇, q̈) = τ(t, q, q̇)`), or forward differences of `q̈`.
    fn jacobian(
        &self,
        t: f64,
        x: &SMatrix<f64, N, 2>,
        fx: &SMatrix<f64, N, 2>,
        stats: &mut Stats,
    ) -> Result<SecondOrderJacobian<N>, Stop<E>> {
        let q: SVector<f64, N> = x.column(0).into_owned();
        let qd: SVector<f64, N> = x.column(1).into_owned();
        let qdd: SVector<f64, N> = fx.column(1).into_owned();
        if let Some(d) = self.partials.partials(&q, &qd, &qdd) {
            let (j, source) =
                structured_jacobian(&d, self.system.input, t, &q, &qd).map_err(Stop::Dynamics)?;
            self.used(source);
            return Ok(j);
        }
        self.used(JacobianSource::FiniteDifferences);
        let mut j = SecondOrderJacobian::<N> {
            dqdd_dq: SMatrix::zeros(),
            dqdd_dqd: SMatrix::zeros(),
        };
        for k in 0..2 * N {
            let (row, col) = (k % N, k / N);
            let delta = radau::difference_step(x[(row, col)]);
            let mut xk = *x;
            xk[(row, col)] += delta;
            stats.rhs_evaluations += 1;
            let fk = self.rhs(t, &xk)?;
            let column: SVector<f64, N> = (fk.column(1) - fx.column(1)) / delta;
            if col == 0 {
                j.dqdd_dq.set_column(row, &column);
            } else {
                j.dqdd_dqd.set_column(row, &column);
            }
        }
        Ok(j)
    }
}

/// Records a [`Sample`] at every output time into the sink and reports progress.
struct Recorder<'a, 'p, A, I, S, const D: usize> {
    arm: &'a A,
    input: &'a I,
    sink: S,
    rows: u64,
    evaluations: u64,
    t0: f64,
    span: f64,
    progress: Option<&'p dyn Fn(f64)>,
    reported: f64,
    dimension: core::marker::PhantomData<[(); D]>,
}

impl<A, I, S, const N: usize, const D: usize> Observer<N, 2, Stop<S::Error>>
    for Recorder<'_, '_, A, I, S, D>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    S: SampleSink<N, D>,
{
    fn output(&mut self, t: f64, x: &SMatrix<f64, N, 2>) -> Result<(), Stop<S::Error>> {
        let q: SVector<f64, N> = x.column(0).into_owned();
        let qd: SVector<f64, N> = x.column(1).into_owned();
        let tau = self.input.torque(t, &q, &qd);
        self.evaluations += 1;
        let qdd = self
            .arm
            .try_forward_dynamics(&q, &qd, &tau)
            .map_err(Stop::Dynamics)?;
        self.sink
            .push(&Sample::of(self.arm, t, q, qd, qdd, tau))
            .map_err(Stop::Sink)?;
        self.rows += 1;
        Ok(())
    }

    fn step_done(&mut self, t: f64) {
        if let Some(progress) = self.progress {
            let fraction = if self.span > 0.0 {
                ((t - self.t0) / self.span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            if fraction >= self.reported + 1e-3 {
                self.reported = fraction;
                progress(fraction);
            }
        }
    }
}

/// Simulates `arm` driven by `input` from `q(t0) = q0`, `q̇(t0) = qd0` to `t_end`, recording a
/// [`Sample`] at every output time of `options`.
///
/// The state `x = (q, q̇)` follows `ẋ = (q̇, M(q)⁻¹ (τ(t, q, q̇) − C − G − D))`, integrated with
/// [`Method::Rk4`], [`Method::Dopri5`] or [`Method::Dop853`] (outputs from their dense output),
/// [`Method::Dopri5Fixed`],
/// [`Method::Radau5`] or [`Method::Auto`]. The implicit method's Jacobian is here by finite
/// differences of the accelerations; [`simulate_with_derivatives`] uses an arm's
/// [`ArmDerivatives`]. Nothing is allocated per step except the recorded rows. The rows are
/// collected in memory; [`simulate_into`] streams them instead.
///
/// # Errors
///
/// * [`SimError::Options`] for invalid options, a non-finite initial state, or
///   [`MAX_COLLECTED_ROWS`](crate::MAX_COLLECTED_ROWS) or more output rows;
/// * [`SimError::Failed`] when the simulation blows up: forward dynamics fails (a NaN or
///   infinite state or torque, a mass matrix that is not positive definite), a state is not
///   finite, the adaptive step underflows, or [`SimOptions::max_steps`] is exceeded. The
///   [`Failure`] names the time, the state and the reason, and keeps the rows recorded so far.
pub fn simulate<A, I, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    options: &SimOptions<'_>,
) -> Result<Trajectory<N, D>, SimError<N, D>>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
{
    collect(options, |samples| {
        run(arm, input, NoPartials, q0, qd0, options, samples)
    })
}

/// [`simulate`] for an arm with [`ArmDerivatives`]: the implicit method's Jacobian is in
/// closed form, `∂q̈/∂x = M⁻¹ (∂τ/∂x − ∂ID/∂x)`, with the input's
/// [`TorqueInput::torque_derivatives`] where it has them ([`ImplicitRun::jacobian`] says).
///
/// # Errors
///
/// As [`simulate`].
pub fn simulate_with_derivatives<A, I, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    options: &SimOptions<'_>,
) -> Result<Trajectory<N, D>, SimError<N, D>>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
{
    collect(options, |samples| {
        run(arm, input, WithPartials(arm), q0, qd0, options, samples)
    })
}

fn collect<const N: usize, const D: usize>(
    options: &SimOptions<'_>,
    go: impl FnOnce(&mut Vec<Sample<N, D>>) -> Result<Run, StreamError<N, Infallible, D>>,
) -> Result<Trajectory<N, D>, SimError<N, D>> {
    let times = options.times()?;
    options.check_collected(&times)?;
    let mut samples = Vec::with_capacity(times.len() as usize);
    match go(&mut samples) {
        Ok(run) => Ok(Trajectory {
            samples,
            stats: run.stats,
            output_evaluations: run.output_evaluations,
            implicit: run.implicit,
        }),
        Err(StreamError::Sim(SimError::Failed(mut failure))) => {
            failure.partial.samples = samples;
            Err(SimError::Failed(failure))
        }
        Err(StreamError::Sim(e)) => Err(e),
        Err(StreamError::Sink { error, .. }) => match error {},
    }
}

/// [`simulate`] with every row given to `sink` as soon as it is computed, in time order,
/// instead of collected: memory does not depend on the number of rows, and the output grid
/// `t0 + k · dt` is computed on demand (up to 2⁵³ rows).
///
/// # Errors
///
/// * [`StreamError::Sim`] as [`simulate`] fails (but without a bound on the number of rows);
///   the [`Failure`] counts the rows given to the sink and keeps none;
/// * [`StreamError::Sink`] when the sink refuses a row: the run stops there.
pub fn simulate_into<A, I, S, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    options: &SimOptions<'_>,
    sink: S,
) -> Result<Run, StreamError<N, S::Error, D>>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    S: SampleSink<N, D>,
{
    run(arm, input, NoPartials, q0, qd0, options, sink)
}

/// [`simulate_into`] for an arm with [`ArmDerivatives`] (see [`simulate_with_derivatives`]).
///
/// # Errors
///
/// As [`simulate_into`].
pub fn simulate_into_with_derivatives<A, I, S, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    options: &SimOptions<'_>,
    sink: S,
) -> Result<Run, StreamError<N, S::Error, D>>
where
    A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    S: SampleSink<N, D>,
{
    run(arm, input, WithPartials(arm), q0, qd0, options, sink)
}

fn radau_params(
    rtol: f64,
    atol: f64,
    max_step: f64,
    initial_step: Option<f64>,
    max_steps: u64,
) -> Radau5Params {
    Radau5Params {
        max_step,
        initial_step,
        max_steps,
        ..Radau5Params::new(rtol, atol)
    }
}

#[allow(clippy::too_many_arguments)]
fn run<A, I, P, S, const N: usize, const D: usize>(
    arm: &A,
    input: &I,
    partials: P,
    q0: &SVector<f64, N>,
    qd0: &SVector<f64, N>,
    options: &SimOptions<'_>,
    sink: S,
) -> Result<Run, StreamError<N, S::Error, D>>
where
    A: ArmDynamics<f64, N> + HandKinematics<f64, N, D>,
    I: TorqueInput<f64, N>,
    P: Partials<N>,
    S: SampleSink<N, D>,
{
    let options_error = |e: OptionsError| StreamError::Sim(SimError::Options(e));
    let times = options.times().map_err(options_error)?;
    let x0 = SMatrix::<f64, N, 2>::from_columns(&[*q0, *qd0]);
    let system = Recording {
        system: ArmSystem { arm, input },
        partials,
        source: Cell::new(None),
        error: core::marker::PhantomData,
    };
    let mut recorder = Recorder {
        arm,
        input,
        sink,
        rows: 0,
        evaluations: 0,
        t0: options.t0,
        span: options.t_end - options.t0,
        progress: options.progress,
        reported: 0.0,
        dimension: core::marker::PhantomData,
    };
    let mut stats = Stats::default();
    let (t0, t_end) = (options.t0, options.t_end);
    let mut implicit_from = None;
    let c = options.controller;
    let dopri5_params = |rtol, atol, max_step, initial_step| Dopri5Params {
        rtol,
        atol,
        max_step,
        initial_step,
        safety: c.safety,
        min_factor: c.min_factor,
        max_factor: c.max_factor,
        beta: c.beta,
        max_steps: options.max_steps,
    };
    let result = match options.method {
        Method::Rk4 { dt } => ode::integrate_fixed_at(
            &system,
            FixedScheme::Rk4,
            t0,
            &x0,
            t_end,
            dt,
            &times,
            options.max_steps,
            &mut recorder,
            &mut stats,
        ),
        Method::Dopri5Fixed { dt } => ode::integrate_fixed_at(
            &system,
            FixedScheme::Dopri5,
            t0,
            &x0,
            t_end,
            dt,
            &times,
            options.max_steps,
            &mut recorder,
            &mut stats,
        ),
        Method::Dopri5 {
            rtol,
            atol,
            max_step,
            initial_step,
        } => ode::integrate_dopri5_at(
            &system,
            &dopri5_params(rtol, atol, max_step, initial_step),
            t0,
            &x0,
            t_end,
            &times,
            &mut recorder,
            &mut stats,
        ),
        Method::Dop853 {
            rtol,
            atol,
            max_step,
            initial_step,
        } => crate::dop853::integrate_dop853_at(
            &system,
            &Dopri5Params {
                max_step,
                initial_step,
                max_steps: options.max_steps,
                ..Dopri5Params::dop853(rtol, atol)
            },
            t0,
            &x0,
            t_end,
            &times,
            &mut recorder,
            &mut stats,
        ),
        Method::Radau5 {
            rtol,
            atol,
            max_step,
            initial_step,
        } => {
            implicit_from = Some(t0);
            radau::integrate_radau5_at(
                &system,
                &radau_params(rtol, atol, max_step, initial_step, options.max_steps),
                t0,
                &x0,
                t_end,
                &times,
                None,
                &mut recorder,
                &mut stats,
            )
        }
        Method::Auto {
            rtol,
            atol,
            max_step,
        } => {
            // Both methods' options are checked before any work.
            let radau = radau_params(rtol, atol, max_step, None, options.max_steps);
            match radau.validate() {
                Err(e) => Err(OdeError::Options(e)),
                Ok(()) => match ode::dopri5_until_stiff(
                    &system,
                    &dopri5_params(rtol, atol, max_step, None),
                    t0,
                    &x0,
                    t_end,
                    &times,
                    &mut recorder,
                    &mut stats,
                    true,
                ) {
                    Ok(End::Done(x)) => Ok(x),
                    Ok(End::Stopped { t, x, h, next }) => {
                        implicit_from = Some(t);
                        radau::integrate_radau5_at(
                            &system,
                            &Radau5Params {
                                initial_step: Some(h),
                                ..radau
                            },
                            t,
                            &x,
                            t_end,
                            &times,
                            Some(next),
                            &mut recorder,
                            &mut stats,
                        )
                    }
                    Err(e) => Err(e),
                },
            }
        }
    };
    let implicit = implicit_from.map(|from| ImplicitRun {
        from,
        jacobian: system
            .source
            .get()
            .unwrap_or(JacobianSource::FiniteDifferences),
    });
    let rows = recorder.rows;
    let partial = Trajectory {
        samples: Vec::new(),
        stats,
        output_evaluations: recorder.evaluations,
        implicit,
    };
    let (t, x, reason) = match result {
        Ok(_) => {
            if let Some(progress) = options.progress {
                progress(1.0);
            }
            return Ok(Run {
                stats,
                output_evaluations: recorder.evaluations,
                rows,
                implicit,
            });
        }
        Err(OdeError::Options(e)) => return Err(options_error(e)),
        Err(OdeError::Rhs {
            t,
            source: Stop::Sink(error),
            ..
        }) => return Err(StreamError::Sink { t, rows, error }),
        Err(OdeError::Rhs {
            t,
            x,
            source: Stop::Dynamics(source),
        }) => (t, x, FailureReason::Dynamics(source)),
        Err(OdeError::NonFiniteState { t, x }) => (t, x, FailureReason::NonFiniteState),
        Err(OdeError::StepSizeUnderflow { t, x, h }) => {
            (t, x, FailureReason::StepSizeUnderflow { h })
        }
        Err(OdeError::TooManySteps { t, x, max }) => (t, x, FailureReason::TooManySteps { max }),
    };
    Err(StreamError::Sim(SimError::Failed(Box::new(Failure {
        t,
        q: x.column(0).into_owned(),
        qd: x.column(1).into_owned(),
        reason,
        partial,
        rows,
    }))))
}
