//! Simulation of armdyn arms: the equations of motion of any
//! [`ArmDynamics`](armdyn_runtime::ArmDynamics) implementation, generated or hand-written,
//! integrated in time under a [`TorqueInput`](armdyn_runtime::TorqueInput).
//!
//! The state `x = (q, q̇)` follows
//!
//! ```text
//! ẋ = (q̇, q̈),   q̈ = M(q)⁻¹ (τ(t, q, q̇) − C(q, q̇) − G(q) − D(q̇))
//! ```
//!
//! integrated by
//!
//! * [`Method::Rk4`]: classical fixed-step Runge–Kutta, order 4;
//! * [`Method::Dopri5`]: the adaptive Dormand–Prince 5(4) pair of MATLAB's `ode45` and
//!   SciPy's `RK45`, with the mixed error norm and PI step-size controller of Hairer's DOPRI5,
//!   an automatic first step, and output at the requested times from its 4th-order continuous
//!   extension;
//! * [`Method::Dopri5Fixed`]: the 5th-order solution of that pair with a fixed step;
//! * [`Method::Radau5`]: the implicit, L-stable Radau IIA method of order 5 (Hairer's RADAU5,
//!   in [`radau`]) for stiff arms — high-gain control, heavy damping — with error control and
//!   its collocation polynomial as dense output; its Jacobian `∂q̈/∂(q, q̇)` is analytic for
//!   arms with [`ArmDerivatives`](armdyn_runtime::ArmDerivatives)
//!   ([`simulate_with_derivatives`]) and inputs with
//!   [`torque_derivatives`](armdyn_runtime::TorqueInput::torque_derivatives), finite
//!   differences otherwise ([`ImplicitRun::jacobian`] says which);
//! * [`Method::Auto`]: dopri5 with Hairer's stiffness detection, switching to radau5 where the
//!   problem turns stiff ([`ImplicitRun::from`] says when);
//! * [`Method::Dop853`]: Hairer's DOP853, the explicit Dormand–Prince method of order 8 with
//!   error estimators of orders 5 and 3 and a 7th-order continuous extension ([`dop853`]),
//!   for tight tolerances (the place of MATLAB's `ode113`).
//!
//! The integrators live in [`ode`], a small core for any fixed-size ODE that knows nothing
//! about arms. [`simulate`] records a [`Sample`] (state, acceleration, torque, energies, hand
//! position) at each output time, and on a blow-up returns a [`Failure`] that names the time,
//! the state and the reason and keeps the rows recorded so far. [`simulate_into`] gives each
//! row to a [`SampleSink`] as it is computed instead (a [`CsvRows`] writer streams them to a
//! file), so that a long run needs no more memory than a short one. [`Trajectory::write_csv`]
//! and [`Table`] write and read CSV; [`TorqueTable`] replays recorded torques.
//!
//! [`simulate_batch`] runs many simulations in parallel on a rayon pool (one per run of a
//! parameter study), each streaming into its own sink, with a [`RunReport`] per run.
//!
//! Nothing is allocated per integration step except the recorded rows, and nothing at all
//! when they are streamed.
//!
//! # Example
//!
//! The lecture's two-link arm released from `θ₁ = 180°`, `θ₂ = 1°` (nearly upright), 10 s with
//! `rtol = atol = 10⁻⁹`, written as CSV:
//!
//! ```
//! use armdyn_runtime::ZeroTorque;
//! use armdyn_runtime::nalgebra::Vector2;
//! use armdyn_runtime::reference::TwoLinkClosedForm;
//! use armdyn_sim::{Method, SimOptions, Table, simulate};
//!
//! let arm = TwoLinkClosedForm::<f64>::default();
//! let q0 = Vector2::new(180f64.to_radians(), 1f64.to_radians());
//! let options = SimOptions::new(Method::dopri5(1e-9, 1e-9), 10.0, 0.01);
//! let trajectory = simulate(&arm, &ZeroTorque, &q0, &Vector2::zeros(), &options)?;
//!
//! assert_eq!(trajectory.samples.len(), 1001);
//! let (first, last) = (&trajectory.samples[0], trajectory.last().unwrap());
//! assert_eq!(last.t, 10.0);
//! // No damping, no input: the total energy is conserved.
//! assert!((last.total - first.total).abs() < 1e-6 * first.total);
//!
//! let mut csv = Vec::new();
//! trajectory.write_csv(&mut csv)?;
//! let text = String::from_utf8(csv)?;
//! assert!(text.starts_with("t,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2,kinetic,potential,total,hand_x,hand_y\n"));
//! let table = Table::read(text.as_bytes(), "lecture.csv")?;
//! assert_eq!(table.joints(), 2);
//! assert_eq!(table.column("q1").unwrap()[1000], last.q[0]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod batch;
pub mod chains;
pub mod dop853;
mod driver;
pub mod energy;
pub mod lanes;
pub mod lines;
pub mod ode;
mod options;
pub mod radau;
mod simulate;
mod table;
mod torque_table;

pub use batch::{
    BatchError, BatchOptions, BatchReports, BatchRun, BatchSinks, Collect, Discard, Rejection,
    RunReport, RunStatus, RunSummary, SummaryOnly, simulate_batch,
};
pub use energy::EnergyBalance;
pub use ode::Stats;
pub use options::{Controller, MAX_COLLECTED_ROWS, Method, OptionsError, Output, SimOptions};
pub use simulate::{
    ArmSystem, Failure, FailureReason, ImplicitRun, JacobianSource, Run, Sample, SampleSink,
    SimError, StreamError, Trajectory, arm_jacobian, simulate, simulate_into,
    simulate_into_with_derivatives, simulate_with_derivatives,
};
pub use table::{CsvRows, ReadError, Table, WriteError, header, header_in, write_samples};
pub use torque_table::{TorqueTable, TorqueTableError};
