//! Runtime of armdyn: the [`ArmDynamics`] and [`HandKinematics`] traits that generated
//! equations of motion implement, and what simulators and controllers need around them.
//!
//! armdyn derives the equations of motion of n-link arms symbolically and emits Rust code that
//! implements [`ArmDynamics`] (the dynamics, dimension-free) and [`HandKinematics`] (the hand
//! and links in a task space of dimension `D`: 2 for planar arms, 3 for spatial ones; spatial
//! arms add [`TipPose`]). Simulators, controllers and benchmarks are written generically over
//! these traits, so they run unchanged on generated code, on the hand-written
//! [`reference`](mod@reference) implementations and on spatial chains
//! ([`reference::spatial::SpatialChain`]).
//!
//! This crate depends on [`nalgebra`] (re-exported, so that generated code and its users
//! name the same version) and `num-dual` (the dual numbers of [`DualDerivatives`]); the feature `model` adds `armdyn-model` for
//! `SpatialChain::from_model`, the chain of a spatial model description.
//!
//! # Conventions
//!
//! * The arm moves in a vertical plane; gravity `g` points along −y; `q = 0` hangs straight down
//!   from the base at the origin.
//! * Link `i` (1-based in the formulas, 0-based in code) has mass `mᵢ`, length `lᵢ`, centre of
//!   mass at distance `rᵢ` from its proximal joint, moment of inertia `Iᵢ` about its centre of
//!   mass and viscous joint damping `bᵢ`.
//! * Joint angles are relative: link `i`'s absolute angle is `φᵢ = q₁ + … + qᵢ`, and the link
//!   points along `(sin φᵢ, −cos φᵢ)`.
//! * The equations of motion are
//!   `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)`
//!   with the mass matrix `M`, the Coriolis/centrifugal vector `C`, gravity `G` and damping
//!   `D` (for relative angles `Dⱼ = bⱼ q̇ⱼ`). Forward dynamics is `q̈ = M⁻¹ (τ − C − G − D)`.
//!
//! # Scalars
//!
//! Everything is generic over `T: nalgebra::RealField + Copy`: `f64`, `f32`, and dual numbers
//! (for example `num_dual::Dual64`) for exact derivatives of the dynamics.
//!
//! # Allocation
//!
//! Vectors and matrices are nalgebra's fixed-size types ([`SVector`](nalgebra::SVector),
//! [`SMatrix`](nalgebra::SMatrix)), stored inline. No method of [`ArmDynamics`] or
//! [`ArmDerivatives`] allocates on the heap: the provided ones (inverse and forward dynamics,
//! the Cholesky factorization of the mass matrix, energies, the forward-dynamics derivatives),
//! both reference implementations and [`linalg`] work on such values and fixed-size arrays
//! only, and implementations of the required methods, generated or hand-written, are expected
//! to keep that guarantee, so a simulation or control loop allocates nothing per step. The test
//! suites check this with a counting global allocator, here for the reference arms and in
//! `armdyn-generated` for every generated arm.
//!
//! The exceptions are the assembled state-space matrices, [`derivatives::state_space`] and
//! [`ForwardDerivatives::state_space`]: `A` is 2N × 2N and `B` 2N × N, sizes that stable Rust
//! cannot write as fixed-size types, so they are [`DMatrix`](nalgebra::DMatrix)es (two
//! allocations per call). Their blocks, the fields of [`ForwardDerivatives`], are fixed-size.
//! The [`linearization`] of arms whose size is known only at run time allocates too.
//!
//! # Example
//!
//! ```
//! use armdyn_runtime::ArmDynamics;
//! use armdyn_runtime::nalgebra::Vector2;
//! use armdyn_runtime::reference::TwoLinkClosedForm;
//!
//! let arm = TwoLinkClosedForm::<f64>::default();
//! let q = Vector2::new(0.3, -0.2);
//! let qd = Vector2::new(0.5, 1.0);
//! let qdd = Vector2::new(-1.0, 2.0);
//!
//! let tau = arm.inverse_dynamics(&q, &qd, &qdd);
//! let back = arm.forward_dynamics(&q, &qd, &tau);
//! assert!((back - qdd).norm() < 1e-12);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod derivatives;
pub mod dual;
pub mod dynamics;
pub mod input;
pub mod interaction;
pub mod kinematics;
pub mod lanes;
pub mod linalg;
pub mod linearization;
pub mod muscles;
pub mod params;
pub mod reference;
pub mod regressor;
pub mod trig;

pub use derivatives::{ArmDerivatives, ForwardDerivatives, InverseDerivatives};
pub use dual::DualDerivatives;
pub use dynamics::{ArmDynamics, DynamicsError, InputArgument};
pub use input::{ConstantTorque, TorqueDerivatives, TorqueInput, ZeroTorque};
pub use interaction::TorqueTerms;
pub use kinematics::{HandKinematics, PlanarArm, SpatialArm, TipPose};
pub use lanes::{IntoLanes, SimdDynamics};
pub use muscles::{
    ActivationPartials, MuscleJacobian, MusclePaths, Musculoskeletal, MusculoskeletalError,
    MusculotendonPartials, SimdMusculoskeletal, TendonCompliance,
};
pub use nalgebra;
pub use params::ParamsError;
pub use regressor::ArmRegressor;
