//! armdyn: equations of motion of arms (human limbs, robot manipulators), planar or spatial
//! serial chains with revolute and prismatic joints, derived symbolically: planar arms with the
//! Euler–Lagrange method (exact trigonometric polynomials, Symbolica), spatial chains by a
//! recursive Newton–Euler algorithm on an expression graph ([`spatial`]).
//!
//! [`arm_dynamics!`] derives an arm's equations at compile time and generates a type that
//! implements [`ArmDynamics`](runtime::ArmDynamics) (and, up to six joints,
//! [`ArmDerivatives`](runtime::ArmDerivatives)) with nalgebra's fixed-size types. The model is
//! written inline or read from a model file (relative to the crate's `CARGO_MANIFEST_DIR`);
//! the generated arms work with the simulator, planners and controllers re-exported here:
//!
//! ```
//! use armdyn::control::{ComputedTorque, Gains};
//! use armdyn::plan::{PointToPoint, Profile, Trajectory};
//! use armdyn::prelude::*;
//! use armdyn::runtime::reference::TwoLinkClosedForm;
//! use armdyn::sim::{Method, SimOptions, simulate};
//!
//! arm_dynamics! {
//!     /// A pendulum: one link of 1 kg, its centre of mass 0.5 m from the pivot.
//!     pub struct Pendulum {
//!         links: [{ name: rod, mass: 1.0, length: 1.0, com: 0.5, inertia: 0.02 }],
//!     }
//! }
//! arm_dynamics!(pub struct TwoLinkArm = "models/two_link.toml");
//!
//! // G(q) = m g r sin q, and (I + m r²) q̈ = τ − G at rest.
//! let pendulum = Pendulum::default();
//! let q = SVector::<f64, 1>::new(0.4);
//! assert!((pendulum.gravity(&q)[0] - 9.81 * 0.5 * 0.4f64.sin()).abs() < 1e-12);
//!
//! // The generated two-link arm is the lecture's closed form.
//! let arm = TwoLinkArm::default();
//! let (q, qd, qdd) = (Vector2::new(0.3, -0.7), Vector2::new(1.0, 0.5), Vector2::new(-2.0, 3.0));
//! let tau = arm.inverse_dynamics(&q, &qd, &qdd);
//! let closed = TwoLinkClosedForm::<f64>::default();
//! assert!((tau - closed.inverse_dynamics(&q, &qd, &qdd)).norm() < 1e-12);
//!
//! // Computed torque follows a minimum-jerk reach from rest: the tracking error obeys
//! // ë + 20 ė + 100 e = 0 from e = 0, so it stays at the integrator's error.
//! let plan = PointToPoint::new(Profile::Quintic, Vector2::new(0.2, 0.3), Vector2::new(0.9, 1.4), 1.0)?;
//! let controller = ComputedTorque::new(arm, &plan, Gains::critically_damped(10.0)?);
//! let options = SimOptions::new(Method::dopri5(1e-10, 1e-10), 1.0, 0.01);
//! let run = simulate(&arm, &controller, &plan.start(), &Vector2::zeros(), &options)?;
//! for s in &run.samples {
//!     assert!((s.q - plan.sample(s.t).position).norm() < 1e-6, "t = {}", s.t);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A model that arrives at run time (a URDF file, a model file, a shipped name) runs at the
//! speed of generated code through [`load`]: its equations are derived and compiled to native
//! code in-process ([`jit`], Cranelift; no C compiler, no rustc), and the arm it returns
//! implements the same traits. A URDF end to end: load it, evaluate τ, simulate a second,
//! print M:
//!
//! ```
//! use armdyn::prelude::*;
//! use armdyn::sim::{Method, SimOptions, simulate};
//! use armdyn::{LoadOptions, load};
//!
//! let options = LoadOptions { tip: Some("ee_link".into()), ..LoadOptions::default() };
//! let ur5 = load("crates/model/tests/data/ur5.urdf", &options)?;
//! assert_eq!(ur5.dof(), 6);
//! assert_eq!(ur5.parameters()[0].name, "g");
//! let arm = ur5.view::<6>()?;
//!
//! // τ = M q̈ + C + G + D at a state.
//! let q = SVector::<f64, 6>::from([0.1, -0.8, 1.2, -0.3, 0.5, 0.0]);
//! let (qd, qdd) = (SVector::repeat(0.2), SVector::repeat(-0.5));
//! let tau = arm.inverse_dynamics(&q, &qd, &qdd);
//! let m = arm.mass_matrix(&q);
//! assert!((tau - (m * qdd + arm.bias_forces(&q, &qd))).amax() < 1e-9);
//! // At rest τ is the gravity torque G = ∂U/∂q (central differences of the energy).
//! let rest = arm.inverse_dynamics(&q, &SVector::zeros(), &SVector::zeros());
//! for k in 0..6 {
//!     let e = SVector::<f64, 6>::from_fn(|i, _| if i == k { 1e-6 } else { 0.0 });
//!     let du = (arm.potential_energy(&(q + e)) - arm.potential_energy(&(q - e))) / 2e-6;
//!     assert!((rest[k] - du).abs() < 1e-6 * (1.0 + du.abs()), "joint {k}");
//! }
//!
//! // A second of motion without torque, from rest.
//! let run = simulate(&arm, &ZeroTorque, &q, &SVector::zeros(), &SimOptions::new(
//!     Method::dopri5(1e-8, 1e-8), 1.0, 0.01))?;
//! assert_eq!(run.samples.len(), 101);
//! let last = run.samples.last().unwrap();
//! // Energy is conserved (no damping in this URDF).
//! let e0 = arm.total_energy(&q, &SVector::zeros());
//! assert!((arm.total_energy(&last.q, &last.qd) - e0).abs() < 1e-5 * e0.abs().max(1.0));
//!
//! println!("M(q) = {m:.4}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With the `arms` feature, `load_any` gives every model the fastest arm it has (a planar
//! model the arm generated at build time for its structure, a spatial chain its compiled
//! equations) and hands it to an `ArmVisitor`, generic over the arm (the `armdyn` command-line
//! tool loads every model this way).
//!
//! A spatial chain can also be loaded at run time, from a URDF file or a model file, without
//! compiling code: [`SpatialChain::from_model`](runtime::reference::SpatialChain::from_model)
//! builds the runtime's recursive Newton–Euler arm of a [`SpatialModel`](model::SpatialModel),
//! and [`spatial::derive`] its equations as an expression graph. A double pendulum swinging
//! about y, each link a 1 m rod with its centre of mass halfway, and a massless hand frame fixed
//! to the end (the tip of the chain):
//!
//! ```
//! use armdyn::model::urdf::{Selection, import};
//! use armdyn::prelude::*;
//! use armdyn::runtime::reference::SpatialChain;
//! use armdyn::sim::{Method, SimOptions, simulate};
//!
//! let link = |name: &str| format!(
//!     r#"<link name="{name}"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
//!        <inertia ixx="0.08" iyy="0.08" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>"#
//! );
//! let urdf = format!(
//!     r#"<robot name="double_pendulum"><link name="base"/>{}{}
//!        <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
//!          <axis xyz="0 1 0"/></joint>
//!        <joint name="elbow" type="continuous"><parent link="upper"/><child link="lower"/>
//!          <origin xyz="0 0 -1"/><axis xyz="0 1 0"/></joint>
//!        <link name="hand"/>
//!        <joint name="wrist" type="fixed"><parent link="lower"/><child link="hand"/>
//!          <origin xyz="0 0 -1"/></joint></robot>"#,
//!     link("upper"),
//!     link("lower"),
//! );
//! let model = import(&urdf, "double_pendulum.urdf", &Selection::default())?.model;
//! let arm = SpatialChain::<f64, 2>::from_model(&model)?;
//!
//! // Gravity torques, G = ∂U/∂q with U = −g Σ mᵢ zᵢ: joint 2 carries ½ m g sin(q₁ + q₂),
//! // joint 1 that and (½ m + m) g sin q₁ (the lower link hangs from the end of the upper one).
//! let q = Vector2::new(0.4, -0.9);
//! let g = arm.gravity(&q);
//! let s12 = (q[0] + q[1]).sin();
//! assert!((g[1] - 0.5 * 9.81 * s12).abs() < 1e-12);
//! assert!((g[0] - (1.5 * 9.81 * q[0].sin() + 0.5 * 9.81 * s12)).abs() < 1e-12);
//! // The tip (the hand, its fixed joint merged) hangs 2 m below the base at q = 0.
//! let tip: IsometryMatrix3<f64> = arm.tip_pose(&Vector2::zeros());
//! assert!((tip.translation.vector - Vector3::new(0.0, 0.0, -2.0)).norm() < 1e-12);
//!
//! // The structured equations of the same model agree with the arm at this state.
//! let equations = armdyn::spatial::derive(&model, &Default::default())?;
//! let at = equations.evaluate(&equations.default_parameters(), q.as_slice(), &[0.0; 2], &[0.0; 2])?;
//! assert!((at.m.fixed_view::<2, 2>(0, 0) - arm.mass_matrix(&q)).norm() < 1e-12);
//!
//! // Without damping or torque the swing conserves T + U.
//! let options = SimOptions::new(Method::dopri5(1e-10, 1e-10), 2.0, 0.01);
//! let run = simulate(&arm, &ZeroTorque, &Vector2::new(1.0, 0.5), &Vector2::zeros(), &options)?;
//! assert!(run.energy_drift() < 1e-7, "{}", run.energy_drift());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The planar derivation (`armdyn-symbolic`, and Symbolica behind it) runs inside the compiler,
//! in the macro, or in the `armdyn` command-line tool; a crate that uses the generated code
//! links [`runtime`] (nalgebra) and the crates below, never Symbolica. The spatial engine
//! ([`spatial`]) needs no Symbolica and also runs in the user's program.
//!
//! # Which crate for what
//!
//! | here | crate | what it holds |
//! |------|-------|---------------|
//! | [`model`] | `armdyn-model` | [`Model`], [`Link`], [`AngleConvention`]: an arm's parameters, the TOML model files, validation |
//! | [`arm_dynamics!`] | `armdyn-macros` | the compile-time derivation of a model into a type |
//! | [`runtime`] | `armdyn-runtime` | the [`ArmDynamics`](runtime::ArmDynamics) trait (M, C, G, D, energies; inverse and forward dynamics), [`HandKinematics`](runtime::HandKinematics) (hand and links in 2-D or 3-D) and [`TipPose`](runtime::TipPose), [`ArmDerivatives`](runtime::ArmDerivatives) (∂τ/∂q, ∂τ/∂q̇, state-space A, B), torque inputs, the hand-written reference arms, nalgebra |
//! | [`spatial`] | `armdyn-spatial` | the equations of a spatial chain (URDF, DH or `[[joints]]` model) by a customized recursive Newton–Euler algorithm on an expression graph: evaluation, printers |
//! | [`sim`] | `armdyn-sim` | integration in time (RK4, Dormand–Prince 5(4) and DOP853, the implicit Radau IIA of order 5 for stiff arms, automatic switching), batches of runs, recorded samples, the trajectory CSV |
//! | [`plan`] | `armdyn-plan` | reference motions: cubic and quintic profiles, via-point splines, hand paths through inverse kinematics, [`Reference`](plan::Reference) |
//! | [`control`] | `armdyn-control` | joint PD, hand PD, computed torque; the torques that produce a planned or recorded motion |
//! | `reach` (feature `reach`, on by default) | `armdyn-reach` | optimal reaching: minimum jerk, minimum torque change, minimum torque (on the lecture's two-link arm as committed generated code) |
//! | `arms` (feature `arms`, off by default: its build script derives every shipped model with Symbolica) | `armdyn-generated` | the shipped models as generated types: the lectures' planar arms, `arms::spatial::{HumanArm, Scara, Puma560, Ur5, Panda}` |
//! | `draw` (feature `draw`, off by default: it pulls in plotters) | `armdyn-draw` | time-series and XY plots (PNG, SVG), arm animations (GIF, SVG) |
//!
//! Features: `derive` (on by default) lets [`arm_dynamics!`] run the derivation for models the
//! derivation cache does not hold; `reach` (on by default) re-exports `armdyn-reach` as `reach`;
//! `arms` (off by default) re-exports `armdyn-generated` as `arms`; `draw` (off by default)
//! re-exports `armdyn-draw` as `draw`.
//!
//! Not re-exported: `armdyn-symbolic` (the derivation with Symbolica, and its printers) and
//! `armdyn-codegen` (the code generator), which the macro and the CLI use at build time, and
//! the `armdyn` command-line tool (`armdyn-cli`).

#[cfg(feature = "arms")]
mod any;
mod load;

#[cfg(feature = "arms")]
pub use any::{AnyArm, ArmVisitor, Engine, load_any};
pub use armdyn_control as control;
#[cfg(feature = "draw")]
pub use armdyn_draw as draw;
#[cfg(feature = "arms")]
pub use armdyn_generated as arms;
/// Run-time compilation of the equations (Cranelift): what [`load`] returns.
pub use armdyn_jit as jit;
pub use armdyn_macros::arm_dynamics;
pub use armdyn_model as model;
pub use armdyn_model::{AngleConvention, DampingConvention, Link, Model, ModelError};
pub use armdyn_plan as plan;
#[cfg(feature = "reach")]
pub use armdyn_reach as reach;
pub use armdyn_runtime as runtime;
pub use armdyn_runtime::nalgebra;
pub use armdyn_sim as sim;
pub use armdyn_spatial as spatial;
pub use load::{Arm, LoadError, LoadOptions, Read, SHIPPED, UrdfOption, load, load_model, read};

/// What code that uses generated arms needs: the macro, the [`ArmDynamics`] and
/// [`HandKinematics`] traits (with their combinations [`PlanarArm`] and [`SpatialArm`], and
/// [`TipPose`]) and the nalgebra types of their signatures ([`IsometryMatrix3`] is what
/// [`TipPose::tip_pose`] returns).
///
/// [`ArmDynamics`]: crate::runtime::ArmDynamics
/// [`HandKinematics`]: crate::runtime::HandKinematics
/// [`PlanarArm`]: crate::runtime::PlanarArm
/// [`SpatialArm`]: crate::runtime::SpatialArm
/// [`TipPose`]: crate::runtime::TipPose
/// [`TipPose::tip_pose`]: crate::runtime::TipPose::tip_pose
/// [`IsometryMatrix3`]: crate::nalgebra::IsometryMatrix3
pub mod prelude {
    pub use crate::arm_dynamics;
    pub use crate::nalgebra::{
        IsometryMatrix3, Matrix2, Matrix3, RealField, SMatrix, SVector, Vector2, Vector3,
    };
    pub use crate::runtime::{
        ArmDerivatives, ArmDynamics, ConstantTorque, DynamicsError, HandKinematics, PlanarArm,
        SpatialArm, TipPose, TorqueInput, ZeroTorque,
    };
}
