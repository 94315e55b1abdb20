//! The armdyn command line, run as a user runs it.
//!
//! One test binary for the crate's tests (`autotests = false` in Cargo.toml): each file in
//! `tests/` is a module here, so the code they share is compiled and linked once and their
//! tests share one pool of threads. `every_test_file_is_compiled` fails when a file is added
//! to `tests/` but not here.

/// Helpers the test modules share.
mod common;

#[path = "batch.rs"]
mod batch;
#[path = "cli.rs"]
mod cli;
#[path = "compiled.rs"]
mod compiled;
#[path = "derive_muscles.rs"]
mod derive_muscles;
#[path = "force_field.rs"]
mod force_field;
#[path = "fuzz_eval.rs"]
mod fuzz_eval;
#[path = "identify.rs"]
mod identify;
#[path = "import.rs"]
mod import;
#[path = "io_safety.rs"]
mod io_safety;
#[path = "linearize_optimize.rs"]
mod linearize_optimize;
#[path = "muscle_models.rs"]
mod muscle_models;
#[path = "muscle_sizes.rs"]
mod muscle_sizes;
#[path = "muscles.rs"]
mod muscles;
#[path = "optimize_constraints.rs"]
mod optimize_constraints;
#[path = "optimize_ddp.rs"]
mod optimize_ddp;
#[path = "optimize_muscles.rs"]
mod optimize_muscles;
#[path = "pictures.rs"]
mod pictures;
#[path = "printing.rs"]
mod printing;
#[path = "regressor.rs"]
mod regressor;
#[path = "reliability.rs"]
mod reliability;
#[path = "spatial.rs"]
mod spatial;
#[path = "spatial_motion.rs"]
mod spatial_motion;
#[path = "spatial_muscles.rs"]
mod spatial_muscles;
#[path = "spatial_workflows.rs"]
mod spatial_workflows;
#[path = "sympy_scripts.rs"]
mod sympy_scripts;
#[path = "views.rs"]
mod views;
#[path = "workflows.rs"]
mod workflows;

/// Every `.rs` file in `tests/` is compiled: a module of this binary or a `[[test]]` of its own.
#[test]
fn every_test_file_is_compiled() {
    armdyn_test_support::assert_every_test_file_is_compiled(
        env!("CARGO_MANIFEST_DIR"),
        "commands.rs",
        include_str!("commands.rs"),
        include_str!("../Cargo.toml"),
    );
}
