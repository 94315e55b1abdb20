//! Spatial chains compiled to native code at run time (`armdyn-jit`): what the motion commands
//! run on, with the runtime's hand-written `SpatialChain` beside it for what only it has (the
//! joint frames of `kinematics`, the dual-number derivatives of `linearize`).

use armdyn_jit::{ArmError, ArmOptions, CompiledArm, CompiledSpatial};
use armdyn_model::SpatialModel;
use armdyn_runtime::reference::spatial::SpatialChain;

use crate::failure::Failure;

/// Which implementation of a spatial chain's equations a command runs on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// The model's equations compiled to native code when the command starts.
    #[default]
    Compiled,
    /// The runtime's hand-written recursive Newton–Euler chain (nothing compiled; slower, the
    /// reference the compiled code is tested against).
    Reference,
}

/// A spatial model's arm in both forms: compiled (unless the command asked for the reference
/// engine) and the numeric reference chain.
#[derive(Clone, Copy, Debug)]
pub struct SpatialArms<const N: usize> {
    /// The compiled equations.
    pub compiled: Option<CompiledArm<'static, N>>,
    /// The runtime's reference chain of the same model.
    pub chain: SpatialChain<f64, N>,
}

impl<const N: usize> SpatialArms<N> {
    /// The compiled arm.
    ///
    /// # Errors
    /// An internal error if the command asked for the reference engine.
    pub fn compiled(&self) -> Result<CompiledArm<'static, N>, Failure> {
        self.compiled
            .ok_or_else(|| Failure::failed("internal error: the spatial chain was not compiled"))
    }
}

/// The compiled equations of `model`, kept for the rest of the process (a command runs one
/// model; the code is freed when the process ends).
///
/// # Errors
/// An input error naming the model when it is too large to compile (with the estimate) or the
/// derivation refuses it; a failure when the code generator fails.
pub fn compile(model: &SpatialModel, origin: &str) -> Result<&'static CompiledSpatial, Failure> {
    let options = ArmOptions {
        derivatives: false,
        ..ArmOptions::default()
    };
    match CompiledSpatial::new(model, &options) {
        Ok(code) => Ok(Box::leak(Box::new(code))),
        Err(
            e
            @ (ArmError::Derive(_) | ArmError::Compile(armdyn_jit::CompileError::TooLarge { .. })),
        ) => Err(Failure::input(format!(
            "{origin}: model `{}`: {e}",
            model.name
        ))),
        Err(e) => Err(Failure::failed(format!(
            "{origin}: model `{}` could not be compiled: {e}",
            model.name
        ))),
    }
}
