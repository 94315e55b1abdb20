//! armdyn: equations of motion of planar arms (human limbs, robot manipulators), derived
//! symbolically with the Euler–Lagrange method.
//!
//! This facade re-exports the model description layer. Derivation (`armdyn-symbolic`) runs at
//! build time or in the `armdyn` command-line tool; code that embeds the dynamics does not
//! depend on it.

pub use armdyn_model as model;
pub use armdyn_model::{AngleConvention, Link, Model, ModelError};
