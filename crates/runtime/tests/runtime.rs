//! The runtime's traits, reference engines, lanes and derivatives against closed forms and peers.
//!
//! One test binary for the crate's tests (`autotests = false` in Cargo.toml): each file in
//! `tests/` is a module here, so the code they share is compiled and linked once and their
//! tests share one pool of threads. `every_test_file_is_compiled` fails when a file is added
//! to `tests/` but not here.
//! The files with their own `[[test]]` in Cargo.toml (`no_allocation.rs`) install a counting
//! global allocator, of which a binary has one.

/// Helpers the test modules share.
mod common;

#[path = "chain_laws.rs"]
mod chain_laws;
#[path = "christoffel.rs"]
mod christoffel;
#[path = "closed_form_vs_rnea.rs"]
mod closed_form_vs_rnea;
#[path = "derivatives.rs"]
mod derivatives;
#[path = "dual_derivatives.rs"]
mod dual_derivatives;
#[path = "dual_numbers.rs"]
mod dual_numbers;
#[path = "interaction.rs"]
mod interaction;
#[path = "linearization.rs"]
mod linearization;
#[path = "non_finite.rs"]
mod non_finite;
#[path = "power_balance.rs"]
mod power_balance;
#[path = "single_precision.rs"]
mod single_precision;
#[path = "spatial_reference.rs"]
mod spatial_reference;
#[path = "trig.rs"]
mod trig;

/// Every `.rs` file in `tests/` is compiled: a module of this binary or a `[[test]]` of its own.
#[test]
fn every_test_file_is_compiled() {
    armdyn_test_support::assert_every_test_file_is_compiled(
        env!("CARGO_MANIFEST_DIR"),
        "runtime.rs",
        include_str!("runtime.rs"),
        include_str!("../Cargo.toml"),
    );
}
