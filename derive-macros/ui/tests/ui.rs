//! Compile-fail tests: every mistake in an `arm_dynamics!` invocation is a compile error at the
//! offending token, and all of them are reported together. The expected compiler output is in
//! `tests/ui/*.stderr` (regenerate with `TRYBUILD=overwrite cargo test -p armdyn-macros-ui
//! --test ui`, then read the diff).
//!
//! None of these reaches the derivation. trybuild builds its project in its own target
//! directory, `<target>/tests/trybuild`, from this package's dependencies: `armdyn-macros`
//! alone (the cases import the macro from it rather than through the `armdyn` facade, whose
//! runtime crates none of them needs) and without its `derive` feature, so the macro is built
//! there without `armdyn-symbolic` and Symbolica (a case that did reach the derivation would
//! fail with "not derived").

use std::path::PathBuf;

#[test]
fn ui() {
    stage_model_files();
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}

/// Copies the model files (`.toml`, `.urdf`) of the tests to where trybuild compiles them.
///
/// The file form resolves a relative path against `CARGO_MANIFEST_DIR` of the crate being
/// compiled, and for trybuild's cases that is trybuild's generated project,
/// `<target>/tests/trybuild/armdyn-macros-ui`, not this directory.
fn stage_model_files() {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|t| {
            if t.is_relative() {
                here.join("../..").join(t)
            } else {
                t
            }
        })
        .unwrap_or_else(|| here.join("../../target"));
    let project = target.join("tests/trybuild/armdyn-macros-ui/tests/ui");
    std::fs::create_dir_all(&project).unwrap();
    for entry in std::fs::read_dir(here.join("tests/ui")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml" || e == "urdf") {
            std::fs::copy(&path, project.join(path.file_name().unwrap())).unwrap();
        }
    }
}
