//! The spatial Newton–Euler graphs against Pinocchio, closed forms and their own printers.
//!
//! One test binary for the crate's tests (`autotests = false` in Cargo.toml): each file in
//! `tests/` is a module here, so the code they share is compiled and linked once and their
//! tests share one pool of threads. `every_test_file_is_compiled` fails when a file is added
//! to `tests/` but not here.

#[path = "pinocchio.rs"]
mod pinocchio;
#[path = "printers.rs"]
mod printers;
#[path = "reference.rs"]
mod reference;
#[path = "values.rs"]
mod values;

/// Every `.rs` file in `tests/` is compiled: a module of this binary or a `[[test]]` of its own.
#[test]
fn every_test_file_is_compiled() {
    armdyn_test_support::assert_every_test_file_is_compiled(
        env!("CARGO_MANIFEST_DIR"),
        "spatial_all.rs",
        include_str!("spatial_all.rs"),
        include_str!("../Cargo.toml"),
    );
}
