//! The runtime's reference `SpatialChain` of a spatial model, shared by the generated crate's
//! spatial test and its benches (`#[path]` module): `SpatialChain::from_model`, as the CLI
//! builds it.

use armdyn_model::SpatialModel;
use armdyn_runtime::reference::spatial::SpatialChain;

/// The reference chain of `model` (its fixed joints merged first); panics naming the model
/// when it does not have `N` movable joints or the runtime refuses a value.
pub fn chain<const N: usize>(model: &SpatialModel) -> SpatialChain<f64, N> {
    SpatialChain::from_model(model).unwrap_or_else(|e| panic!("{e}"))
}
