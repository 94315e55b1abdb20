//! Outputs that are not regular files, outputs that are inputs, interrupted runs, unbounded
//! input lines, spatial chains too large to derive, and help that cannot be written.
//!
//! The device nodes are private ones made with `mknod` in a temporary directory (the tests
//! need root for that and skip the device cases otherwise); none of these runs derives with
//! Symbolica.
#![cfg(unix)]

use std::fs;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

/// `(exit code, stdout, stderr)` of `armdyn args…`.
fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN).args(args).output().expect("armdyn runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A character device node `dir/name` with the numbers of `/dev/<name>` (1,3 null; 1,7 full),
/// or `None` when this process may not make one.
fn device(dir: &Path, name: &str, minor: u32) -> Option<PathBuf> {
    let path = dir.join(name);
    let c = std::ffi::CString::new(s(&path)).unwrap();
    // SAFETY: mknod reads the NUL-terminated name.
    let made = unsafe { libc::mknod(c.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, minor)) };
    (made == 0).then_some(path)
}

const SWING: [&str; 6] = ["simulate", "one_link", "--q0", "1", "--t-end", "0.5"];

/// The CSV of the reference run on standard output.
fn swing_on_stdout() -> String {
    let (code, out, err) = run(&SWING);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("t,q1,"), "{out}");
    out
}

#[test]
fn a_device_output_is_written_in_place_with_no_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let Some(null) = device(dir.path(), "null", 3) else {
        eprintln!("skipped: mknod needs root");
        return;
    };
    let mut args = SWING.to_vec();
    args.extend(["-o", s(&null)]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let kind = fs::symlink_metadata(&null).unwrap().file_type();
    assert!(kind.is_char_device(), "the device was replaced: {kind:?}");
    assert_eq!(
        names(dir.path()),
        ["null"],
        "something was written beside it"
    );

    // A device that refuses the data (ENOSPC) is an error, not a success.
    let full = device(dir.path(), "full", 7).unwrap();
    let mut args = SWING.to_vec();
    args.extend(["-o", s(&full)]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("full") && err.contains("No space left"),
        "{err}"
    );
    assert!(
        fs::symlink_metadata(&full)
            .unwrap()
            .file_type()
            .is_char_device()
    );
    assert_eq!(names(dir.path()), ["full", "null"]);
}

#[test]
fn a_fifo_reader_gets_the_whole_csv() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: mkfifo reads the NUL-terminated name.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut text)
                .unwrap();
            text
        })
    };
    let mut args = SWING.to_vec();
    args.extend(["-o", s(&fifo)]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(reader.join().unwrap(), swing_on_stdout());
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(names(dir.path()), ["pipe"]);
}

#[test]
fn a_symlinked_output_is_followed_and_the_link_kept() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.csv");
    fs::write(&real, "old\n").unwrap();
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    let mut args = SWING.to_vec();
    args.extend(["-o", s(&link)]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read_to_string(&real).unwrap(), swing_on_stdout());
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let keep = |name: &str, from: PathBuf| {
        let path = dir.path().join(name);
        fs::copy(from, &path).unwrap();
        (path.clone(), fs::read(&path).unwrap())
    };
    let (urdf, urdf_bytes) = keep("robot.urdf", root.join("crates/model/tests/data/ur5.urdf"));
    let (model, model_bytes) = keep("m.toml", root.join("models/one_link.toml"));
    let tau = dir.path().join("tau.csv");
    fs::write(&tau, "t,tau1\n0,0\n1,0\n").unwrap();
    let runs = dir.path().join("runs.csv");
    fs::write(&runs, "run,q1\na,0.1\nb,0.2\n").unwrap();
    let motion = dir.path().join("mo.csv");
    let (code, _, err) = run(&[
        "plan",
        "one_link",
        "--from",
        "0",
        "--to",
        "1",
        "--duration",
        "1",
        "-o",
        s(&motion),
    ]);
    assert_eq!(code, 0, "{err}");
    // A second name of the model, through a hard link and through a symbolic link.
    let hard = dir.path().join("hard.toml");
    fs::hard_link(&model, &hard).unwrap();
    let soft = dir.path().join("soft.toml");
    std::os::unix::fs::symlink("m.toml", &soft).unwrap();

    let cases: Vec<(Vec<&str>, &Path)> = vec![
        (vec!["import", s(&urdf), "-o", s(&urdf)], &urdf),
        (vec!["simulate", s(&model), "-o", s(&model)], &model),
        (vec!["simulate", s(&model), "-o", s(&hard)], &model),
        (vec!["simulate", s(&model), "-o", s(&soft)], &model),
        (
            vec![
                "simulate",
                "one_link",
                "--torque-file",
                s(&tau),
                "-o",
                s(&tau),
            ],
            &tau,
        ),
        (
            vec!["simulate", "one_link", "--batch", s(&runs), "-o", s(&runs)],
            &runs,
        ),
        (
            vec![
                "simulate",
                "one_link",
                "--batch",
                s(&runs),
                "-o",
                "x.csv",
                "--summary",
                s(&runs),
            ],
            &runs,
        ),
        (
            vec![
                "inverse",
                "one_link",
                "--motion",
                s(&motion),
                "-o",
                s(&motion),
            ],
            &motion,
        ),
    ];
    for (args, input) in cases {
        let before = fs::read(input).unwrap();
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("is the same file as"), "{args:?}: {err}");
        assert_eq!(
            fs::read(input).unwrap(),
            before,
            "{args:?} changed its input"
        );
    }
    assert_eq!(fs::read(&urdf).unwrap(), urdf_bytes);
    assert_eq!(fs::read(&model).unwrap(), model_bytes);
}

/// Starts `armdyn args…` in `dir` with SIGINT and SIGTERM at their default actions, waits
/// until `ready(dir)` holds (the run is writing), sends `signal`, and returns the exit code
/// and standard error.
///
/// The dispositions are reset because the test may itself run with SIGINT ignored (a
/// background job of a shell without job control ignores SIGINT and SIGQUIT, and so do its
/// descendants), and armdyn keeps an inherited ignored signal ignored, as a shell expects
/// (`an_ignored_sigint_stays_ignored`).
fn interrupt(
    args: &[&str],
    dir: &Path,
    ready: impl Fn(&Path) -> bool,
    signal: i32,
) -> (i32, String) {
    interrupt_with(args, dir, ready, &[signal], libc::SIG_DFL)
}

/// As [`interrupt`], with the child's SIGINT disposition set to `sigint` (`SIG_DFL` or
/// `SIG_IGN`) before it starts, and `signals` sent in order: after each but the last the run
/// must still be running 300 ms later.
fn interrupt_with(
    args: &[&str],
    dir: &Path,
    ready: impl Fn(&Path) -> bool,
    signals: &[i32],
    sigint: libc::sighandler_t,
) -> (i32, String) {
    use std::os::unix::process::CommandExt;
    let mut command = Command::new(BIN);
    command
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SAFETY: `signal` is async-signal-safe, as the code between fork and exec must be.
    unsafe {
        command.pre_exec(move || {
            libc::signal(libc::SIGINT, sigint);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut child = command.spawn().unwrap();
    let start = Instant::now();
    while !ready(dir) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started writing"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    let (&signal, survived) = signals.split_last().expect("a signal to send");
    for &early in survived {
        // SAFETY: sends a signal to the child this test started.
        assert_eq!(unsafe { libc::kill(child.id() as i32, early) }, 0);
        std::thread::sleep(Duration::from_millis(300));
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended on signal {early}, which it should ignore: {status}");
        }
    }
    // SAFETY: sends a signal to the child this test started.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    // A run that outlives the signal would write without end: stop it and fail, not hang.
    let sent = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if sent.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the run did not end within 60 s of signal {signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn hidden(dir: &Path) -> bool {
    names(dir).iter().any(|n| n.starts_with('.'))
}

#[test]
fn an_interrupted_run_removes_its_temporary_file_and_keeps_the_old_output() {
    for (signal, code, name) in [
        (libc::SIGINT, 130, "SIGINT"),
        (libc::SIGTERM, 143, "SIGTERM"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("run.csv"), "old\n").unwrap();
        let args = [
            "simulate",
            "two_link",
            "--q0",
            "2,0",
            "--t-end",
            "100000",
            "--dt",
            "1e-4",
            "--max-rows",
            "10000000000",
            "-o",
            "run.csv",
        ];
        let (status, err) = interrupt(&args, dir.path(), hidden, signal);
        assert_eq!(status, code, "{err}");
        assert!(err.contains(&format!("interrupted by {name}")), "{err}");
        assert!(err.contains("run.csv"), "{err}");
        assert_eq!(names(dir.path()), ["run.csv"], "left behind");
        assert_eq!(
            fs::read_to_string(dir.path().join("run.csv")).unwrap(),
            "old\n"
        );
    }
}

/// A run started with SIGINT ignored (`nohup`-like, or a background job of a shell without
/// job control) leaves SIGINT ignored: it keeps running through it, and SIGTERM still ends it
/// cleanly with 143 and no temporary file left.
#[test]
fn an_ignored_sigint_stays_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "simulate",
        "two_link",
        "--q0",
        "2,0",
        "--t-end",
        "100000",
        "--dt",
        "1e-4",
        "--max-rows",
        "10000000000",
        "-o",
        "run.csv",
    ];
    let (status, err) = interrupt_with(
        &args,
        dir.path(),
        hidden,
        &[libc::SIGINT, libc::SIGTERM],
        libc::SIG_IGN,
    );
    assert_eq!(status, 143, "{err}");
    assert!(!err.contains("SIGINT"), "{err}");
    assert!(err.contains("interrupted by SIGTERM"), "{err}");
    assert!(
        names(dir.path()).is_empty(),
        "left behind: {:?}",
        names(dir.path())
    );
}

#[test]
fn an_interrupted_batch_removes_its_part_directory() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("runs.csv"), "run,q1\na,2\nb,2.5\n").unwrap();
    let args = [
        "simulate",
        "two_link",
        "--batch",
        "runs.csv",
        "--t-end",
        "100000",
        "--dt",
        "1e-4",
        "--max-rows",
        "10000000000",
        "-o",
        "long.csv",
    ];
    let (status, err) = interrupt(&args, dir.path(), hidden, libc::SIGINT);
    assert_eq!(status, 130, "{err}");
    assert!(err.contains("interrupted by SIGINT"), "{err}");
    assert_eq!(names(dir.path()), ["runs.csv"], "left behind");
}

#[test]
fn eval_refuses_a_line_without_end_promptly() {
    let zero = fs::File::open("/dev/zero").unwrap();
    let start = Instant::now();
    let out = Command::new(BIN)
        .args(["eval", "ur5"])
        .stdin(zero)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line 1: longer than 1048576 bytes"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(60));

    // The lines before the long one are answered: the UR5 at rest at q = 0 (stretched out
    // horizontally) holds its weight, so τ = G and M q̈ = 0.
    let mut child = Command::new(BIN)
        .args(["eval", "ur5"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input =
        b"{\"q\": [0,0,0,0,0,0], \"qd\": [0,0,0,0,0,0], \"qdd\": [0,0,0,0,0,0]}\n".to_vec();
    input.extend(std::iter::repeat_n(b' ', (1 << 20) + 10));
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        use std::io::Write;
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line 2: longer than"), "{err}");
    let answer: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().next().unwrap()).unwrap();
    let (tau, g) = (
        answer["tau"].as_array().unwrap(),
        answer["G"].as_array().unwrap(),
    );
    assert_eq!(tau, g);
}

/// A URDF chain of `n` revolute joints about z, each link 0.1 m along x with 1 kg.
fn urdf_chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\
             </inertial></link>\n<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
             <child link=\"l{i}\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 1 0\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

#[test]
fn a_spatial_chain_above_the_bound_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("chain.urdf");
    fs::write(&urdf, urdf_chain(200)).unwrap();
    for command in ["derive", "eval", "codegen"] {
        let start = Instant::now();
        let (code, _, err) = run(&[command, s(&urdf)]);
        assert_eq!(code, 2, "{command}: {err}");
        assert!(
            err.contains("200 movable joints, more than the bound of 100"),
            "{command}: {err}"
        );
        assert!(
            err.contains("--max-links 200 or --force"),
            "{command}: {err}"
        );
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{command} did work first"
        );
    }
    let (code, _, err) = run(&["derive", s(&urdf), "--max-links", "150"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("more than the bound of 150"), "{err}");
}

#[test]
fn help_that_cannot_be_written_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let Some(full) = device(dir.path(), "full", 7) else {
        // Not root: /dev/full itself.
        return help_to(Path::new("/dev/full"));
    };
    help_to(&full);
}

fn help_to(full: &Path) {
    for args in [
        &["--help"][..],
        &["derive", "--help"],
        &["--version"],
        &["simulate", "-h"],
    ] {
        let out = Command::new(BIN)
            .args(args)
            .stdout(fs::OpenOptions::new().write(true).open(full).unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("No space left"), "{args:?}: {err}");
    }
}

/// `armdyn derive two_link` with `env` set (and `XDG_CACHE_HOME`, `ARMDYN_LOCK_DIR` removed
/// unless set there): `(exit code, stderr)`. Each case fails before Symbolica is started.
fn derive_with(env: &[(&str, &Path)]) -> (i32, String) {
    let mut c = Command::new(BIN);
    c.args(["derive", "two_link"])
        .env_remove("XDG_CACHE_HOME")
        .env_remove("ARMDYN_LOCK_DIR")
        .env("ARMDYN_LOCK_TIMEOUT", "0");
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn an_unwritable_symbolica_cache_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let home = dir.path().join("home");
    fs::create_dir(&home).unwrap();
    fs::write(home.join(".cache"), "").unwrap();
    let (code, err) = derive_with(&[("HOME", &home), ("ARMDYN_LOCK_DIR", dir.path())]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("home/.cache (from HOME) is not a directory"),
        "{err}"
    );
    assert!(err.contains("set XDG_CACHE_HOME (or HOME)"), "{err}");
    assert!(
        !err.contains("thread permit: Not a directory"),
        "Symbolica aborted: {err}"
    );

    // XDG_CACHE_HOME wins over HOME, and a file where Symbolica's own directory goes is
    // named.
    let xdg = dir.path().join("xdg");
    fs::create_dir(&xdg).unwrap();
    fs::write(xdg.join("symbolica"), "").unwrap();
    let (code, err) = derive_with(&[
        ("HOME", &home),
        ("XDG_CACHE_HOME", &xdg),
        ("ARMDYN_LOCK_DIR", dir.path()),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("(from XDG_CACHE_HOME) cannot be used: ")
            && err.contains("xdg/symbolica is not a directory"),
        "{err}"
    );
}

#[test]
fn the_lock_file_is_private_and_never_followed() {
    let dir = tempfile::tempdir().unwrap();
    // A planted link under the lock's name: refused, its target untouched.
    let victim = dir.path().join("victim");
    fs::write(&victim, "precious\n").unwrap();
    // SAFETY: geteuid reads the effective user id.
    let uid = unsafe { libc::geteuid() };
    std::os::unix::fs::symlink(
        &victim,
        dir.path().join(format!("armdyn-symbolica-uid{uid}.lock")),
    )
    .unwrap();
    let (code, err) = derive_with(&[("ARMDYN_LOCK_DIR", dir.path())]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("symbolic link"), "{err}");
    assert_eq!(fs::read_to_string(&victim).unwrap(), "precious\n");

    // The default directory (in TMPDIR) must be this user's and closed to others.
    let tmp = tempfile::tempdir().unwrap();
    let open = tmp.path().join(format!("armdyn-uid{uid}"));
    fs::create_dir(&open).unwrap();
    fs::set_permissions(
        &open,
        <fs::Permissions as std::os::unix::fs::PermissionsExt>::from_mode(0o755),
    )
    .unwrap();
    let (code, err) = derive_with(&[("TMPDIR", tmp.path())]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("mode 0755") && err.contains("ARMDYN_LOCK_DIR"),
        "{err}"
    );
}

/// The long help of `armdyn args… --help`.
fn help(args: &[&str]) -> String {
    let mut all = args.to_vec();
    all.push("--help");
    let (code, out, err) = run(&all);
    assert_eq!(code, 0, "{err}");
    out
}

/// Every help text holds for spatial chains as well as for planar arms: the planar
/// conventions are stated as the planar ones, beside the spatial ones.
#[test]
fn help_texts_speak_of_both_kinds_of_arm() {
    let top = help(&[]);
    assert!(top.contains("spatial serial"), "{top}");
    for command in [
        "derive",
        "eval",
        "linearize",
        "simulate",
        "plan",
        "track",
        "inverse",
        "kinematics",
    ] {
        let text = help(&[command]);
        assert!(
            text.contains("Spatial") || text.contains("spatial"),
            "{command}"
        );
        for (k, line) in text.lines().enumerate() {
            if line.contains("hanging straight down") || line.contains("hangs straight down") {
                let around = text
                    .lines()
                    .skip(k.saturating_sub(3))
                    .take(4)
                    .collect::<String>();
                assert!(around.contains("lanar"), "{command}: {line}");
            }
        }
    }
    assert!(!help(&["kinematics"]).contains("CSV output"));
    for command in ["plan", "track", "inverse", "kinematics"] {
        assert!(!help(&[command]).contains("<X,Y>"), "{command}");
    }
    // --batch runs spatial chains too, on their compiled code.
    let simulate = help(&["simulate"])
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(simulate.contains("A spatial chain is compiled once and every run uses that code"));
    assert!(help(&["plot"]).contains("accelerations"));
    assert!(help(&["linearize"]).contains(".urdf"));
    // What runs compiled code, said where it is true.
    let flat = |args: &[&str]| help(args).split_whitespace().collect::<Vec<_>>().join(" ");
    let top = flat(&[]);
    for text in [
        "compiled to native code",
        "Planar arms run on arms generated at build time",
        "Optimal reaching of any planar or spatial arm",
    ] {
        assert!(top.contains(text), "{text:?} not in:\n{top}");
    }
    for text in ["without compiling code at run time", "of a two-link arm"] {
        assert!(!top.contains(text), "{text:?} in:\n{top}");
    }
    let simulate = flat(&["simulate"]);
    for text in [
        "run on their equations compiled to native code",
        "m, m/s for prismatic",
    ] {
        assert!(simulate.contains(text), "{text:?} not in:\n{simulate}");
    }
    assert!(flat(&["import"]).contains("rigid payload"));
}

#[test]
fn an_interrupted_animation_removes_its_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(&[
        "simulate",
        "two_link",
        "--q0",
        "2,0",
        "--t-end",
        "60",
        "-o",
        s(&dir.path().join("long.csv")),
    ]);
    assert_eq!(code, 0, "{err}");
    let before = names(dir.path());
    let args = ["animate", "long.csv", "--size", "800x600", "-o", "long.gif"];
    let (status, err) = interrupt(&args, dir.path(), hidden, libc::SIGTERM);
    assert_eq!(status, 143, "{err}");
    assert!(err.contains("nothing was written to long.gif"), "{err}");
    assert_eq!(names(dir.path()), before, "left behind");
}

#[test]
fn dev_stdout_is_written_through_its_descriptor() {
    // Standard output a pipe: /dev/stdout names no file to follow (`pipe:[…]`).
    let mut args = SWING.to_vec();
    args.extend(["-o", "/dev/stdout"]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out, swing_on_stdout());

    // Standard output a file opened for appending (`>> log.csv`): appended to, not replaced.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    fs::write(&log, "old\n").unwrap();
    let append = fs::OpenOptions::new().append(true).open(&log).unwrap();
    let status = Command::new(BIN)
        .args(&args)
        .stdout(append)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        fs::read_to_string(&log).unwrap(),
        format!("old\n{}", swing_on_stdout())
    );
    assert_eq!(names(dir.path()), ["log.csv"]);
}

/// Every line-oriented input file — batch plans, motion and torque recordings, excitation
/// recordings, plans to plot — is read with eval's limit: a line over 1 MiB is an input error
/// naming the file and the line, found without holding the file whole.
#[test]
fn line_oriented_files_refuse_a_line_over_a_mebibyte() {
    let dir = tempfile::tempdir().unwrap();
    let long = |name: &str, header: &str| {
        let path = dir.path().join(name);
        let mut text = format!("{header}\n").into_bytes();
        text.extend(std::iter::repeat_n(b'1', (1 << 20) + 1));
        text.push(b'\n');
        fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    let batch = long("runs.csv", "run,q1");
    let motion = long("motion.csv", "t,q1,q2");
    let torque = long("tau.csv", "t,tau1,tau2");
    let excitation = long("e.csv", "t,e1,e2,e3,e4,e5,e6");
    let out = dir.path().join("out");
    let out = out.display().to_string();
    let png = format!("{out}.png");
    let cases: [(&str, Vec<&str>); 5] = [
        (
            &batch,
            vec!["simulate", "two_link", "--batch", &batch, "--out-dir", &out],
        ),
        (
            &motion,
            vec!["inverse", "two_link", "--motion", &motion, "-o", &out],
        ),
        (
            &torque,
            vec!["simulate", "two_link", "--torque-file", &torque, "-o", &out],
        ),
        (
            &excitation,
            vec!["simulate", "arm26", "--excitation", &excitation, "-o", &out],
        ),
        (&motion, vec!["plot", &motion, "--kind", "time", "-o", &png]),
    ];
    for (file, args) in cases {
        let start = Instant::now();
        let r = Command::new(BIN).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(&format!(
                "{file}:2: longer than 1048576 bytes without a newline"
            )),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(start.elapsed() < Duration::from_secs(30));
    }
}
