//! The generated arms against closed forms, reference engines, dual numbers and physical laws.
//!
//! One test binary for the crate's tests (`autotests = false` in Cargo.toml): each file in
//! `tests/` is a module here, so the code they share is compiled and linked once and their
//! tests share one pool of threads. `every_test_file_is_compiled` fails when a file is added
//! to `tests/` but not here.
//! The files with their own `[[test]]` in Cargo.toml (`no_allocation.rs`) install a counting
//! global allocator, of which a binary has one.

#[path = "chains.rs"]
mod chains;
#[path = "closed_form.rs"]
mod closed_form;
#[path = "derivatives.rs"]
mod derivatives;
#[path = "fresh.rs"]
mod fresh;
#[path = "lanes.rs"]
mod lanes;
#[path = "muscle_lanes.rs"]
mod muscle_lanes;
#[path = "muscles.rs"]
mod muscles;
#[path = "parameters.rs"]
mod parameters;
#[path = "regressors.rs"]
mod regressors;
#[path = "select.rs"]
mod select;
#[path = "spatial.rs"]
mod spatial;
#[path = "spatial_muscles.rs"]
mod spatial_muscles;

/// Every `.rs` file in `tests/` is compiled: a module of this binary or a `[[test]]` of its own.
#[test]
fn every_test_file_is_compiled() {
    armdyn_test_support::assert_every_test_file_is_compiled(
        env!("CARGO_MANIFEST_DIR"),
        "generated.rs",
        include_str!("generated.rs"),
        include_str!("../Cargo.toml"),
    );
}
