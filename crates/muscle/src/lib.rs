//! Hill-type musculotendon models and activation dynamics, as plain functions.
//!
//! Everything here is a closed-form function of its arguments, generic over the scalar
//! (`T: RealField + Copy`: `f64`, `f32`, dual numbers), without allocation, so generated arm
//! code and the runtime call the same functions:
//!
//! * [`curves`] — the characteristic curves of De Groote et al. (2016), "Evaluation of direct
//!   collocation optimal control problem formulations for solving the muscle redundancy
//!   problem", Ann. Biomed. Eng. 44:2922–2936, with the constants and inverses that
//!   `sympy.physics.biomechanics` defines for them (its `*DeGroote2016` classes);
//! * [`activation`] — first-order activation dynamics: De Groote et al. (2016), smoothed by a
//!   `tanh` switch, and the Thelen (2003) form whose time constant depends on the activation;
//! * [`musculotendon`] — the De Groote (2016) musculotendon with a rigid tendon (no state) or an
//!   elastic tendon (the normalized fibre length is a state, sympy's explicit fibre-length
//!   formulation), with constant-thickness pennation;
//! * [`thelen`] — the Thelen (2003) musculotendon as OpenSim 4.6's `Thelen2003Muscle` computes
//!   it (elastic tendon, and a rigid tendon from the same curves), and [`Musculotendon`],
//!   either family;
//! * [`paths`] — musculotendon lengths `l(q)` and moment arms `r = −∂l/∂q` (constant moment
//!   arms, MotorNet's polynomial paths) and [`geometric`] paths (straight segments between
//!   points fixed in the links, OpenSim's `GeometryPath` without wrapping) on planar arms, and
//!   [`spatial_path`]s on spatial chains;
//! * [`arm`] — a skeleton (any `armdyn_runtime::ArmDynamics`) driven by muscles: the state
//!   derivative from excitations;
//! * [`jacobian`] — the exact Jacobian `∂f/∂x` (dual numbers for the muscles, the
//!   skeleton's analytic derivatives), for implicit integration;
//! * [`simulate`] — forward simulation from constant or recorded excitations, streamed;
//! * [`static_optimization`] — OpenSim's static optimization: least `Σ a²` activations that
//!   produce a motion's torques, with reserve actuators;
//! * [`arm26`] — MotorNet's six-muscle, two-joint arm;
//! * [`from_model`] — the `[[muscles]]` of a model file (planar or spatial) as this crate's
//!   muscles.
//!
//! Sign conventions: lengths in metres, velocities positive when the fibre or the
//! musculotendon **lengthens**, forces in newtons and positive in tension. Normalized fibre
//! length `l̃ᴹ = lᴹ / lᴹ_opt`, normalized tendon length `l̃ᵀ = lᵀ / lᵀ_slack`, normalized
//! fibre velocity `ṽᴹ = vᴹ / vᴹ_max` with `vᴹ_max = v_max · lᴹ_opt` (`v_max` in optimal
//! fibre lengths per second, 10 by default).
//!
//! # Example
//!
//! MotorNet's arm26 at rest, every muscle at 5 % activation and excitation: the accelerations
//! and the muscles' joint torques.
//!
//! ```
//! use armdyn_muscle::arm26::arm26;
//! use armdyn_runtime::nalgebra::{SVector, Vector2};
//!
//! let arm = arm26();
//! let (q, qd) = (Vector2::new(2.4, 1.6), Vector2::zeros());
//! let a = SVector::<f64, 6>::repeat(0.05);
//! let rate = arm.rigid_tendon_rate(&q, &qd, &a, &a, &Vector2::zeros())?;
//! // τ·q̇ = −Σ F l̇: at rest the muscles do no work, and the activations stay put (e = a).
//! assert_eq!(rate.muscles.velocities, SVector::<f64, 6>::zeros());
//! assert_eq!(rate.activation_rate, SVector::<f64, 6>::zeros());
//! assert!(rate.muscles.forces.iter().all(|f| *f > 0.0));
//! # Ok::<(), armdyn_muscle::MuscleArmError>(())
//! ```

pub mod activation;
pub mod arm;
pub mod arm26;
pub mod curves;
pub mod from_model;
pub mod geometric;
pub mod jacobian;
pub mod musculotendon;
pub mod path_graph;
pub mod paths;
pub mod simulate;
pub mod spatial_path;
pub mod static_optimization;
pub mod thelen;

pub use activation::{DeGroote2016Activation, Thelen2003Activation};
pub use arm::{
    Activation, Muscle, MuscleArmError, MuscleArmRate, MuscleDrivenArm, MuscleForces,
    StateSizeError,
};
pub use curves::DeGroote2016Curves;
pub use from_model::{FromModelError, ModelMuscles, model_muscles, spatial_model_muscles};
pub use geometric::{GeometricPath, GeometricPathError, PathError};
pub use jacobian::JacobianError;
pub use musculotendon::{
    ElasticTendonRate, MuscleError, MusculotendonDeGroote2016, MusculotendonParams, ParamProblem,
    RigidTendonState,
};
pub use path_graph::{PathGraph, PathNodes, path_graph};
pub use paths::{ConstantMomentArms, MusclePath, Path, PolynomialPath};
pub use simulate::{
    ConstantExcitation, ExcitationError, ExcitationInput, ExcitationTable, Integrator,
    MuscleRunError, MuscleRunOptions, MuscleSample, Tendon, simulate_muscles,
};
pub use spatial_path::{SpatialGeometricPath, length_node};
pub use static_optimization::{StaticOptimization, StaticOptimizationError, StaticSolution};
pub use thelen::{Musculotendon, MusculotendonThelen2003, Thelen2003Curves};

use nalgebra::RealField;

/// The constant `c` in the scalar type `T`.
#[inline(always)]
pub(crate) fn c<T: RealField + Copy>(c: f64) -> T {
    nalgebra::convert::<f64, T>(c)
}
