//! Hostile input must end in a clear error, promptly: non-finite linearizations, bad lock
//! settings, arguments checked before the Symbolica lock is waited for, output paths checked
//! before any work, a closed standard output, outputs that are never half-written, and
//! messages that name the right argument with readable numbers.
//!
//! Tests that must not wait for the lock point `ARMDYN_LOCK_DIR` at a private directory whose
//! lock file the test itself holds: a child that tried to derive would wait there (and give
//! up after `ARMDYN_LOCK_TIMEOUT`), never touching Symbolica.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command as StdCommand, Stdio};
use std::time::Duration;

use assert_cmd::Command;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

/// A bound that only a hang exceeds (a derivation may first queue for the shared lock).
const HANG: Duration = Duration::from_secs(900);

fn armdyn() -> Command {
    let mut c = Command::new(BIN);
    c.timeout(HANG);
    c
}

/// `(success, stdout, stderr)`.
fn run(c: &mut Command) -> (bool, String, String) {
    let out = c.output().expect("armdyn runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The per-user lock file armdyn uses in `dir`.
fn lock_file_in(dir: &Path) -> PathBuf {
    use std::os::unix::fs::MetadataExt;
    let uid = std::fs::metadata("/proc/self").unwrap().uid();
    dir.join(format!("armdyn-symbolica-uid{uid}.lock"))
}

/// A private lock directory whose lock this test holds (released when the guard drops).
struct HeldLock {
    dir: tempfile::TempDir,
    _file: File,
}

fn held_lock() -> HeldLock {
    let dir = tempfile::tempdir().unwrap();
    let file = File::create(lock_file_in(dir.path())).unwrap();
    file.try_lock().unwrap();
    std::fs::write(lock_file_in(dir.path()), "the reliability test\n").unwrap();
    HeldLock { dir, _file: file }
}

/// `armdyn` with the lock held elsewhere and a short wait bound.
fn locked_out(lock: &HeldLock) -> Command {
    let mut c = armdyn();
    c.env("ARMDYN_LOCK_DIR", lock.dir.path())
        .env("ARMDYN_LOCK_TIMEOUT", "0.5");
    c
}

fn assert_no_wait(stderr: &str) {
    assert!(
        !stderr.contains("waiting for Symbolica") && !stderr.contains("gave up"),
        "waited for the lock before checking the arguments: {stderr}"
    );
}

/// States whose linearization would overflow are refused at the argument, which is named
/// with the bound it exceeds (the bounds keep every shipped arm's linearization finite).
#[test]
fn linearizing_at_overflowing_states_fails_with_a_named_quantity() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["linearize", "two_link", "--tau", "1e308,1e308"],
            "--tau: entry 1 of `1e308,1e308`: `1e308` is beyond ±1e9 N·m",
        ),
        (
            &["linearize", "two_link", "--qd", "1e200,1e200"],
            "--qd: entry 1 of `1e200,1e200`: `1e200` is beyond ±1e6 rad/s",
        ),
        (
            &["linearize", "three_link", "--tau", "1e308,0,0"],
            "--tau: entry 1 of `1e308,0,0`: `1e308` is beyond ±1e9 N·m",
        ),
    ];
    for (args, expected) in cases {
        let (ok, out, err) = run(armdyn().args(*args));
        assert!(!ok, "{args:?} succeeded: {out}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?} printed a partial result: {out}");
    }
}

#[test]
fn linearizing_a_model_with_huge_values_ends() {
    let dir = tempfile::tempdir().unwrap();
    let model = |name: &str, gravity: &str, mass: &str| {
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &path,
            format!(
                "gravity = {gravity}\n[[links]]\nmass = {mass}\nlength = 0.5\ncom = 0.25\n\
                 inertia = 0.02\n[[links]]\nmass = 1\nlength = 0.5\ncom = 0.25\ninertia = 0.02\n"
            ),
        )
        .unwrap();
        path
    };
    for path in [
        model("heavy", "9.81", "1e308"),
        model("strong", "1e308", "1"),
    ] {
        let (ok, out, err) = run(armdyn().arg("linearize").arg(&path));
        // Refused by validation or by the linearization; either way an error, never a hang
        // and never a result with a non-finite entry.
        if ok {
            assert!(
                !out.contains("NaN") && !out.contains("inf"),
                "{}: {out}",
                path.display()
            );
        } else {
            assert!(
                err.contains("not finite") || err.contains(&path.display().to_string()),
                "{}: {err}",
                path.display()
            );
        }
    }
}

#[test]
fn linearize_checks_its_arguments_before_waiting_for_the_lock() {
    let lock = held_lock();
    let (ok, _, err) = run(locked_out(&lock).args(["linearize", "two_link", "--at", "nan,0"]));
    assert!(!ok);
    assert!(err.contains("--at"), "{err}");
    assert_no_wait(&err);
    let (ok, _, err) = run(locked_out(&lock).args(["linearize", "two_link", "--tau", "1,2,3"]));
    assert!(!ok);
    assert!(err.contains("--tau"), "{err}");
    assert_no_wait(&err);
}

#[test]
fn codegen_checks_its_output_before_waiting_for_the_lock() {
    let lock = held_lock();
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/arm.rs");
    let (ok, _, err) = run(locked_out(&lock)
        .args(["codegen", "two_link", "-o"])
        .arg(&missing));
    assert!(!ok);
    assert!(err.contains("does not exist"), "{err}");
    assert_no_wait(&err);
    let (ok, _, err) = run(locked_out(&lock)
        .args(["codegen", "two_link", "-o"])
        .arg(dir.path()));
    assert!(!ok);
    assert!(err.contains("is a directory"), "{err}");
    assert_no_wait(&err);
}

#[test]
fn a_short_lock_timeout_reports_its_real_duration() {
    let lock = held_lock();
    let (ok, _, err) = run(locked_out(&lock).args(["derive", "one_link"]));
    assert!(!ok);
    assert!(err.contains("giving up after 0.5 s"), "{err}");
    assert!(err.contains("gave up after 0.5 s"), "{err}");
    assert!(
        err.contains("the reliability test"),
        "holder not named: {err}"
    );
}

#[test]
fn invalid_lock_timeouts_are_rejected_with_the_variable_and_value() {
    let lock = held_lock();
    for value in ["1e20", "-1", "abc", "nan"] {
        let (ok, _, err) = run(locked_out(&lock)
            .env("ARMDYN_LOCK_TIMEOUT", value)
            .args(["derive", "one_link"]));
        assert!(!ok, "{value}");
        assert!(
            err.contains(&format!("ARMDYN_LOCK_TIMEOUT={value:?}")),
            "{value}: {err}"
        );
        assert!(!err.contains("panicked"), "{value}: {err}");
        assert_no_wait(&err);
    }
}

#[test]
fn optimize_checks_every_output_before_solving_and_overwrites_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let existing = dir.path().join("existing.csv");
    std::fs::write(&existing, "keep me\n").unwrap();
    let (ok, _, err) = run(armdyn()
        .args(["optimize", "--from", "0.3,0.2", "--to", "-0.1,0.4", "-o"])
        .arg(&existing)
        .arg("--compare")
        .arg(dir.path().join("bad.txt")));
    assert!(!ok);
    assert!(
        err.contains("--compare") && err.contains("unsupported extension"),
        "{err}"
    );
    assert!(!err.contains("iterations"), "solved before checking: {err}");
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me\n");
}

#[test]
fn outputs_into_missing_directories_are_refused_before_work() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing");
    for args in [
        vec!["simulate", "one_link", "--t-end", "0.1", "-o"],
        vec![
            "plan",
            "one_link",
            "--from",
            "0",
            "--to",
            "1",
            "--duration",
            "1",
            "-o",
        ],
        vec!["anthropometric", "--height", "1.8", "--mass", "75", "-o"],
    ] {
        let target = missing.join("out.csv");
        let (ok, out, err) = run(armdyn().args(&args).arg(&target));
        assert!(!ok, "{args:?}: {out}");
        assert!(
            err.contains("-o") && err.contains("does not exist"),
            "{args:?}: {err}"
        );
        assert!(
            !err.contains("simulated") && !err.contains("planned"),
            "{err}"
        );
    }
}

/// Runs `armdyn ARGS` through `sh` with standard output closed (`>&-`).
fn with_stdout_closed(args: &[&str]) -> (bool, String) {
    let out = StdCommand::new("sh")
        .arg("-c")
        .arg("exec \"$0\" \"$@\" >&-")
        .arg(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .expect("sh runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_closed_standard_output_is_an_error() {
    for args in [
        vec!["simulate", "one_link", "--t-end", "0.1"],
        vec!["models"],
        vec!["anthropometric", "--height", "1.8", "--mass", "75"],
        vec!["linearize", "one_link"],
    ] {
        let (ok, err) = with_stdout_closed(&args);
        assert!(!ok, "{args:?} succeeded with its output lost");
        assert!(err.contains("standard output is closed"), "{args:?}: {err}");
    }
    // With -o, standard output is not needed.
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("run.csv");
    let target_text = target.display().to_string();
    let (ok, err) =
        with_stdout_closed(&["simulate", "one_link", "--t-end", "0.1", "-o", &target_text]);
    assert!(ok, "{err}");
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("t,q1")
    );
}

/// Files in `dir` other than `keep`.
fn others(dir: &Path, keep: &[&Path]) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !keep.contains(&p.as_path()))
        .collect()
}

#[test]
fn outputs_replace_their_target_whole_and_leave_no_temporary_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("swing.csv");
    let gif = dir.path().join("swing.gif");
    std::fs::write(&gif, "old").unwrap();
    let (ok, _, err) = run(armdyn()
        .args(["simulate", "one_link", "--q0", "1", "--t-end", "1", "-o"])
        .arg(&csv));
    assert!(ok, "{err}");
    // A failing animation leaves the old target alone.
    let (ok, _, err) = run(armdyn()
        .arg("animate")
        .arg(&csv)
        .args(["--fps=-3", "-o"])
        .arg(&gif));
    assert!(!ok);
    assert!(err.contains("--fps"), "{err}");
    assert_eq!(std::fs::read_to_string(&gif).unwrap(), "old");
    let (ok, _, err) = run(armdyn().arg("animate").arg(&csv).arg("-o").arg(&gif));
    assert!(ok, "{err}");
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"), "not a GIF");
    assert_eq!(bytes.last(), Some(&0x3B), "GIF without its trailer");
    // The CSV's model file beside it is the run's output too (`run.csv.model.toml`).
    let model = std::path::PathBuf::from(format!("{}.model.toml", csv.display()));
    assert!(
        others(dir.path(), &[&csv, &gif, &model]).is_empty(),
        "{:?}",
        others(dir.path(), &[&csv, &gif, &model])
    );
}

#[test]
fn a_killed_animation_leaves_the_old_target_or_a_whole_gif() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("long.csv");
    let gif = dir.path().join("long.gif");
    let (ok, _, err) = run(armdyn()
        .args(["simulate", "two_link", "--q0", "2,0", "--t-end", "60", "-o"])
        .arg(&csv));
    assert!(ok, "{err}");
    std::fs::write(&gif, "old").unwrap();
    let mut child = StdCommand::new(BIN)
        .arg("animate")
        .arg(&csv)
        .args(["--model", "two_link", "--size", "800x600", "-o"])
        .arg(&gif)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = child.kill();
    let _ = child.wait();
    let bytes = std::fs::read(&gif).unwrap();
    if bytes != b"old" {
        // The run finished before it was killed: the whole animation.
        assert!(bytes.starts_with(b"GIF89a") && bytes.last() == Some(&0x3B));
    }
}

#[test]
fn anthropometric_blames_the_argument_that_is_out_of_range() {
    let (ok, _, err) = run(armdyn().args(["anthropometric", "--height", "1e308", "--mass", "75"]));
    assert!(!ok);
    assert!(err.contains("--height"), "{err}");
    assert!(!err.contains("--segments"), "{err}");
    assert!(err.contains("1e308"), "{err}");
    assert!(
        err.lines().all(|l| l.len() < 400),
        "a number printed in full: {err}"
    );
}

#[test]
fn a_model_file_that_is_not_utf8_is_located_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.toml");
    std::fs::write(
        &path,
        b"name = \"caf\xE9\"\n[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n",
    )
    .unwrap();
    let (ok, _, err) = run(armdyn()
        .args(["simulate"])
        .arg(&path)
        .args(["--t-end", "0.1"]));
    assert!(!ok);
    let shown = path.display().to_string();
    assert!(err.contains(&format!("{shown}:1:12: not UTF-8")), "{err}");
    assert_eq!(err.matches(&shown).count(), 1, "{err}");
}
