//! What armdyn's tests and benches share: counting global allocators, ([`sympy`]) the
//! subprocess runner of the SymPy baselines, ([`python_peer_or_skip`]) the check that a
//! test's Python peer is there, ([`spawn_python`], [`python_output`]) a reference script
//! run with its request on standard input, and ([`PythonSession`]) one interpreter that runs
//! several programs in turn, so that their imports (SymPy, SciPy) are paid once.
//!
//! A test file that checks that code allocates nothing installs one of them,
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: armdyn_test_support::ThreadCounting = armdyn_test_support::ThreadCounting;
//! ```
//!
//! and reads the count around the code: [`ThreadCounting`] counts the allocations of the
//! calling thread only ([`thread_allocations`], [`allocations_during`]), so the test harness's
//! own threads (output, timing) do not disturb the count; [`GlobalCounting`] counts every
//! thread's ([`global_allocations`]), for code that runs on a thread pool (a file with it
//! should hold one test only, so that no other test runs beside it). Both forward every call
//! unchanged to the system allocator.

pub mod sympy;

mod session;
pub use session::{PythonRun, PythonSession};

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Write as _;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

/// Whether `python3` can run `import {modules}` (e.g. `"sympy"`, `"scipy.integrate, numpy"`),
/// for a test that checks against a Python peer. Without the peer the test is to be skipped
/// (this prints a note and returns `false`), except under CI (`CI` set to anything but empty,
/// `false` or `0`): there a missing peer is a broken setup, and this panics, naming the pip
/// package to install and `purpose`, what the test checks.
///
/// The answer for each `modules` is asked of `python3` once per process (the tests of one
/// binary share it): importing SymPy alone takes most of a second.
pub fn python_peer_or_skip(modules: &str, pip: &str, purpose: &str) -> bool {
    static ANSWERS: OnceLock<Mutex<Vec<(String, bool)>>> = OnceLock::new();
    let answers = ANSWERS.get_or_init(|| Mutex::new(Vec::new()));
    // Held while python3 answers, so that tests asking at once start one interpreter.
    let mut answers = answers.lock().unwrap_or_else(|e| e.into_inner());
    let ok = match answers.iter().find(|(m, _)| m == modules) {
        Some(&(_, ok)) => ok,
        None => {
            let ok = Command::new("python3")
                .args(["-c", &format!("import {modules}")])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            answers.push((modules.to_string(), ok));
            ok
        }
    };
    drop(answers);
    if ok {
        return true;
    }
    let ci = std::env::var("CI").unwrap_or_default();
    assert!(
        ci.is_empty() || ci == "false" || ci == "0",
        "CI={ci} but python3 cannot import {modules}: install it (python3 -m pip install {pip}) \
         so that {purpose}"
    );
    println!("note: skipped, python3 cannot import {modules} (pip install {pip})");
    false
}

/// Starts `python3 script` with `input` written to its standard input (then closed) and both
/// outputs piped; [`python_output`] collects it, so that a test can work while it runs.
pub fn spawn_python(script: &str, input: &str) -> Child {
    let mut child = Command::new("python3")
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run python3 {script}: {e}"));
    child
        .stdin
        .take()
        .expect("a piped standard input")
        .write_all(input.as_bytes())
        .unwrap_or_else(|e| panic!("cannot write to python3 {script}: {e}"));
    child
}

/// The standard output of a [`spawn_python`] child; panics with its standard error, naming
/// `what` it is, when it fails.
pub fn python_output(child: Child, what: &str) -> Vec<u8> {
    let out = child.wait_with_output().expect("python3 finishes");
    assert!(
        out.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Counts the allocations (`alloc`, `alloc_zeroed`, `realloc`) of each thread.
pub struct ThreadCounting;

thread_local! {
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_thread() {
    let _ = THREAD_ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

/// The allocations of the calling thread so far (under [`ThreadCounting`]; 0 otherwise).
pub fn thread_allocations() -> u64 {
    THREAD_ALLOCATIONS.with(Cell::get)
}

/// The allocations of the calling thread while `f` runs (under [`ThreadCounting`]).
pub fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = thread_allocations();
    f();
    thread_allocations() - before
}

// SAFETY: every method forwards to the system allocator with the caller's arguments, so the
// `GlobalAlloc` contract holds exactly as it does for `System`; counting touches only a
// constant-initialized thread-local `Cell` without a destructor, which never allocates.
unsafe impl GlobalAlloc for ThreadCounting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_thread();
        // SAFETY: forwarded unchanged (see above).
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_thread();
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_thread();
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Counts the allocations (`alloc`, `alloc_zeroed`, `realloc`) of every thread together.
pub struct GlobalCounting;

static GLOBAL_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

/// The allocations of every thread so far (under [`GlobalCounting`]; 0 otherwise).
pub fn global_allocations() -> u64 {
    GLOBAL_ALLOCATIONS.load(Ordering::SeqCst)
}

// SAFETY: every call is forwarded unchanged to `System`, so the `GlobalAlloc` contract holds
// exactly as it does for `System`; counting is one atomic addition, which never allocates.
unsafe impl GlobalAlloc for GlobalCounting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        GLOBAL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        GLOBAL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        GLOBAL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Panics unless every `.rs` file directly in `<crate_root>/tests` is compiled: a module of the
/// crate's one aggregating test file `aggregator` (whose source `aggregator_source` declares it
/// with `#[path = "FILE"]`) or a `[[test]]` of its own in the crate's `manifest`
/// (`path = "tests/FILE"`). With `autotests = false`, cargo builds nothing else, so a file
/// added to `tests/` and not declared would never run.
pub fn assert_every_test_file_is_compiled(
    crate_root: &str,
    aggregator: &str,
    aggregator_source: &str,
    manifest: &str,
) {
    let tests = std::path::Path::new(crate_root).join("tests");
    let entries = std::fs::read_dir(&tests)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", tests.display()));
    let mut missing = Vec::new();
    for entry in entries {
        let file = entry
            .expect("a directory entry of tests/")
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !file.ends_with(".rs") || file == aggregator {
            continue;
        }
        let module = aggregator_source.contains(&format!("#[path = \"{file}\"]"));
        let own = manifest.contains(&format!("path = \"tests/{file}\""));
        if !module && !own {
            missing.push(file);
        }
    }
    missing.sort();
    assert!(
        missing.is_empty(),
        "tests/{missing:?} are neither modules of tests/{aggregator} nor [[test]]s of their own in \
         Cargo.toml, so they are never compiled"
    );
}

/// The shipped `models/human_arm.toml` with the shoulder's abduction and rotation locked at 0
/// (`type = "fixed"`): a two-joint spatial chain (shoulder and elbow flexion, about the model's
/// tilted axes) that keeps its six muscles, for muscle tests that must run fast.
///
/// # Panics
/// If the shipped file no longer has those joints as written here.
pub fn human_arm_with_locked_shoulder() -> String {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/human_arm.toml");
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{file}: {e}"));
    let mut locked = text.clone();
    for (joint, axis) in [
        ("shoulder_abduction", "[-1, 0, 0]"),
        ("shoulder_rotation", "[0, 0, 1]"),
    ] {
        let free = format!("name = \"{joint}\"\ntype = \"continuous\"\naxis = {axis}\n");
        assert!(
            locked.contains(&free),
            "{file}: joint {joint} is not `{free}`"
        );
        locked = locked.replacen(&free, &format!("name = \"{joint}\"\ntype = \"fixed\"\n"), 1);
    }
    locked
}
