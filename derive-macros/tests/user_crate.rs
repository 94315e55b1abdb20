//! A crate outside the workspace (`tests/fixtures/user_crate`) that depends on `armdyn` by path
//! and uses both forms of `arm_dynamics!` is built and run with cargo, and what it prints is
//! checked against the closed forms.
//!
//! Cost: this is a separate cargo build, in the workspace's target directory and with the
//! workspace's profile for dependencies, so cargo reuses what the workspace built — Symbolica above
//! all — and compiles only armdyn's own crates once more (cargo keeps path dependencies of another
//! workspace apart), which takes seconds. It runs in `cargo test --workspace` on purpose: it is the
//! one test that sees the macro as a user does, from another workspace, through the `armdyn` facade
//! alone.

use std::path::{Path, PathBuf};
use std::process::Command;

use armdyn::prelude::*;
use armdyn::runtime::reference::TwoLinkClosedForm;

/// The workspace's target directory, from the location of this test binary
/// (`<target>/debug/deps/user_crate-…`), else `<workspace>/target`.
fn target_dir(workspace: &Path) -> PathBuf {
    fn from_exe() -> Option<PathBuf> {
        let exe = std::env::current_exe().ok()?;
        let deps = exe.parent()?;
        if deps.file_name()? != "deps" {
            return None;
        }
        Some(deps.parent()?.parent()?.to_path_buf())
    }
    from_exe().unwrap_or_else(|| workspace.join("target"))
}

/// The numbers on the line of `output` that starts with `label`.
fn numbers(output: &str, label: &str) -> Vec<f64> {
    let line = output
        .lines()
        .find_map(|l| l.strip_prefix(label))
        .unwrap_or_else(|| panic!("no line `{label}` in the output:\n{output}"));
    line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse()
                .unwrap_or_else(|e| panic!("{s:?} in {line:?}: {e}"))
        })
        .collect()
}

fn assert_close(ours: &[f64], expected: &[f64], what: &str) {
    assert_eq!(
        ours.len(),
        expected.len(),
        "{what}: {ours:?} vs {expected:?}"
    );
    for (a, b) in ours.iter().zip(expected) {
        // Printed with 12 decimals.
        assert!((a - b).abs() < 1e-11, "{what}: {ours:?} vs {expected:?}");
    }
}

#[test]
fn a_user_crate_builds_and_runs_with_both_forms() {
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let fixture = workspace.join("tests/fixtures/user_crate");
    // The workspace's versions of every dependency (cargo drops the entries it does not need).
    std::fs::copy(workspace.join("Cargo.lock"), fixture.join("Cargo.lock"))
        .expect("copy Cargo.lock into the fixture");
    // A fresh derivation cache, so that the fixture's build derives for real when it compiles.
    let cache = tempfile::tempdir().unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["run", "--quiet", "--manifest-path"])
        .arg(fixture.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target_dir(&workspace))
        .env("ARMDYN_CACHE_DIR", cache.path())
        .env_remove("RUSTFLAGS")
        .output()
        .expect("run cargo");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the user crate failed ({}):\n{stdout}\n{stderr}",
        output.status
    );

    // The inline two-link arm: the lecture's M11 and the reference inverse dynamics.
    let (i1, i2, m1, m2) = (0.025, 0.075, 2.1, 1.65);
    let (l1, r1, r2) = (0.3384, 0.1692, 0.2277);
    let c2 = (-0.7f64).cos();
    let m11 = i1 + i2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2 + 2.0 * l1 * r2 * c2);
    assert_close(&numbers(&stdout, "two-link M11 = "), &[m11], "M11");
    let reference = TwoLinkClosedForm::<f64>::default();
    let tau = reference.inverse_dynamics(
        &Vector2::new(0.3, -0.7),
        &Vector2::new(1.1, 0.4),
        &Vector2::new(-0.5, 2.0),
    );
    assert_close(
        &numbers(&stdout, "two-link tau = "),
        &[tau[0], tau[1]],
        "tau",
    );

    // The model file: a point-mass double pendulum with absolute angles, released at rest:
    // M q̈ = −G with M = [[(m1+m2) l1², m2 l1 l2 cos(q1−q2)], [·, m2 l2²]].
    let (m1, m2, l1, l2, g) = (1.0, 2.0, 1.0, 0.5, 9.81);
    let (q1, q2) = (0.4f64, -1.2f64);
    let m = Matrix2::new(
        (m1 + m2) * l1 * l1,
        m2 * l1 * l2 * (q1 - q2).cos(),
        m2 * l1 * l2 * (q1 - q2).cos(),
        m2 * l2 * l2,
    );
    let gravity = Vector2::new((m1 + m2) * g * l1 * q1.sin(), m2 * g * l2 * q2.sin());
    let qdd = m.try_inverse().unwrap() * -gravity;
    assert_close(
        &numbers(&stdout, "pendulum qdd = "),
        &[qdd[0], qdd[1]],
        "qdd",
    );
    assert_close(&numbers(&stdout, "pendulum links = "), &[2.0], "links");
}

/// The `[profile…]` sections of a manifest, as (header, non-comment lines).
fn profile_sections(manifest: &str) -> Vec<(String, Vec<String>)> {
    let mut sections: Vec<(String, Vec<String>)> = Vec::new();
    let mut current: Option<usize> = None;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            current = line.starts_with("[profile.").then(|| {
                sections.push((line.to_string(), Vec::new()));
                sections.len() - 1
            });
        } else if let Some(i) = current
            && !line.is_empty()
            && !line.starts_with('#')
        {
            sections[i].1.push(line.to_string());
        }
    }
    sections
}

/// The fixture builds in the workspace's target directory; cargo reuses the workspace's
/// dependency builds only while both profiles for dependencies agree.
#[test]
fn the_fixture_uses_the_workspace_profile_for_dependencies() {
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
    let ours = profile_sections(&read(&workspace.join("Cargo.toml")));
    let fixture = profile_sections(&read(
        &workspace.join("tests/fixtures/user_crate/Cargo.toml"),
    ));
    // The dependency profile (`package."*"`, and any named package that is not an armdyn
    // crate) and the host's `build-override`.
    let headers = ours.iter().map(|(h, _)| h.as_str()).filter(|h| {
        *h == "[profile.dev.build-override]"
            || (h.starts_with("[profile.dev.package.")
                && !h.starts_with("[profile.dev.package.armdyn"))
    });
    for header in headers {
        let find = |s: &[(String, Vec<String>)]| s.iter().find(|(h, _)| h == header).cloned();
        let workspace_section = find(&ours).unwrap_or_else(|| panic!("no {header} in Cargo.toml"));
        assert_eq!(
            find(&fixture),
            Some(workspace_section),
            "{header} differs between Cargo.toml and tests/fixtures/user_crate/Cargo.toml"
        );
    }
}
