//! What an interrupted run leaves behind: nothing.
//!
//! Outputs are written to temporary files (and a batch's parts to a temporary directory)
//! beside their targets and renamed over them when complete ([`crate::output`]). Each
//! temporary path is registered here while it exists; on SIGINT or SIGTERM a watcher thread
//! removes every registered path, says on standard error that the run was interrupted and
//! which outputs were not written, and ends the process with status 128 + the signal's number
//! (130 for SIGINT, 143 for SIGTERM), as a shell reports a process killed by the signal.
//!
//! A rename over the target and the deregistration of its temporary path happen under the
//! registry's lock ([`Guard::commit`]), which the watcher takes too: a signal during the
//! rename waits for it, so an output is either complete or not there.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// A registered temporary path.
struct Entry {
    /// The temporary file or directory.
    temporary: PathBuf,
    /// A directory (removed with its contents) rather than a file.
    directory: bool,
    /// The output it becomes, for the message.
    target: String,
}

static REGISTRY: Mutex<BTreeMap<u64, Entry>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicU64 = AtomicU64::new(0);

fn registry() -> MutexGuard<'static, BTreeMap<u64, Entry>> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Keeps a temporary path registered until it is dropped or committed.
#[must_use = "the temporary path is deregistered when the guard is dropped"]
pub struct Guard(u64);

impl Guard {
    /// Runs `rename` (which moves the temporary path onto its target) and deregisters the
    /// path, with no signal handled in between.
    pub fn commit<T>(self, rename: impl FnOnce() -> T) -> T {
        let mut entries = registry();
        let value = rename();
        entries.remove(&self.0);
        drop(entries);
        std::mem::forget(self);
        value
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        registry().remove(&self.0);
    }
}

fn register(temporary: &Path, directory: bool, target: &Path) -> Guard {
    let id = NEXT.fetch_add(1, Ordering::Relaxed);
    registry().insert(
        id,
        Entry {
            temporary: temporary.to_path_buf(),
            directory,
            target: target.display().to_string(),
        },
    );
    Guard(id)
}

/// Registers the temporary file `temporary` that becomes `target`.
pub fn register_file(temporary: &Path, target: &Path) -> Guard {
    register(temporary, false, target)
}

/// Registers the temporary directory `temporary` whose contents become `target`.
pub fn register_dir(temporary: &Path, target: &Path) -> Guard {
    register(temporary, true, target)
}

/// Removes every path in `entries` and returns the message for the signal `name`.
fn clean_up(entries: &BTreeMap<u64, Entry>, name: &str) -> String {
    let mut targets: Vec<&str> = Vec::new();
    for entry in entries.values() {
        let _ = if entry.directory {
            std::fs::remove_dir_all(&entry.temporary)
        } else {
            std::fs::remove_file(&entry.temporary)
        };
        if !targets.contains(&entry.target.as_str()) {
            targets.push(&entry.target);
        }
    }
    if targets.is_empty() {
        format!("armdyn: interrupted by {name}")
    } else {
        format!(
            "armdyn: interrupted by {name}: nothing was written to {} (the unfinished output \
             was removed)",
            targets.join(", ")
        )
    }
}

/// The write end of the pipe the signal handler reports on (-1 before [`install`]).
#[cfg(unix)]
static PIPE: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(-1);

/// The signal handler: writes the signal's number to the pipe, the only thing an
/// async-signal-safe handler may do here; the watcher thread does the rest.
#[cfg(unix)]
extern "C" fn on_signal(signal: libc::c_int) {
    let fd = PIPE.load(Ordering::Relaxed);
    if fd >= 0 {
        let byte = u8::try_from(signal).unwrap_or(0);
        // SAFETY: `write` is async-signal-safe; the buffer is one live byte.
        unsafe { libc::write(fd, std::ptr::from_ref(&byte).cast(), 1) };
    }
}

/// Starts the watcher thread for SIGINT and SIGTERM. Called first thing in `main`; if the
/// signals cannot be watched, they keep their default action (the process ends at once).
#[cfg(unix)]
pub fn install() {
    let mut fds = [0 as libc::c_int; 2];
    // SAFETY: `pipe` fills the two-element array.
    if unsafe { libc::pipe(fds.as_mut_ptr()) } != 0 {
        return;
    }
    let [read, write] = fds;
    // SAFETY: both are descriptors this process just opened.
    unsafe {
        libc::fcntl(read, libc::F_SETFD, libc::FD_CLOEXEC);
        libc::fcntl(write, libc::F_SETFD, libc::FD_CLOEXEC);
    }
    PIPE.store(write, Ordering::Relaxed);
    let watcher = std::thread::Builder::new()
        .name("armdyn-signals".to_string())
        .spawn(move || {
            let mut byte = 0u8;
            loop {
                // SAFETY: reads one byte into `byte` from the pipe's read end.
                let n = unsafe { libc::read(read, std::ptr::from_mut(&mut byte).cast(), 1) };
                if n == 1 {
                    break;
                }
                if n < 0 && io_interrupted() {
                    continue;
                }
                return;
            }
            let signal = libc::c_int::from(byte);
            let name = if signal == libc::SIGINT {
                "SIGINT"
            } else {
                "SIGTERM"
            };
            // The registry stays locked: the process ends next, and no rename may start.
            let entries = registry();
            let message = clean_up(&entries, name);
            let _ = writeln!(std::io::stderr().lock(), "{message}");
            // Exit without running destructors or flushing buffered output: a partial
            // row must not be completed into standard output after the message.
            // SAFETY: `_exit` ends the process; it touches no Rust state.
            unsafe { libc::_exit(128 + signal) };
        });
    if watcher.is_err() {
        return;
    }
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // A signal ignored when the process started (`nohup`, a background job of a
        // non-interactive shell) stays ignored.
        // SAFETY: reads the current action into a zeroed `sigaction`.
        let ignored = unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            libc::sigaction(signal, std::ptr::null(), &raw mut old) == 0
                && old.sa_sigaction == libc::SIG_IGN
        };
        if ignored {
            continue;
        }
        // SAFETY: installs `on_signal`, which only writes to the pipe, with SA_RESTART so
        // that interrupted system calls of the run resume.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&raw mut action.sa_mask);
            libc::sigaction(signal, &raw const action, std::ptr::null_mut());
        }
    }
}

#[cfg(unix)]
fn io_interrupted() -> bool {
    std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted
}

#[cfg(not(unix))]
pub fn install() {}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(temporary: &Path, directory: bool, target: &str) -> Entry {
        Entry {
            temporary: temporary.to_path_buf(),
            directory,
            target: target.to_string(),
        }
    }

    /// Registered files and directories are removed, and their targets named once each.
    #[test]
    fn clean_up_removes_what_is_registered_and_names_the_targets() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(".run.csv.part");
        std::fs::write(&file, "t,q1\n0,0").unwrap();
        let parts = dir.path().join(".armdyn-batch-x");
        std::fs::create_dir(&parts).unwrap();
        std::fs::write(parts.join("a.csv"), "t\n").unwrap();
        let summary = dir.path().join(".long-summary.csv.part");
        std::fs::write(&summary, "run\n").unwrap();
        let entries = BTreeMap::from([
            (0, entry(&file, false, "run.csv")),
            (1, entry(&parts, true, "long.csv")),
            (2, entry(&summary, false, "long.csv")),
        ]);
        let message = clean_up(&entries, "SIGINT");
        assert!(!file.exists() && !parts.exists() && !summary.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert_eq!(
            message,
            "armdyn: interrupted by SIGINT: nothing was written to run.csv, long.csv (the \
             unfinished output was removed)"
        );
        assert_eq!(
            clean_up(&BTreeMap::new(), "SIGTERM"),
            "armdyn: interrupted by SIGTERM"
        );
    }

    /// A guard deregisters its path when dropped or committed, and a commit runs the rename.
    #[test]
    fn guards_deregister_on_drop_and_commit() {
        let registered = |g: &Guard| registry().contains_key(&g.0);
        let a = register_file(Path::new("/nonexistent/.a.part"), Path::new("a"));
        let b = register_dir(Path::new("/nonexistent/.b"), Path::new("b"));
        assert!(registered(&a) && registered(&b));
        let id = a.0;
        assert_eq!(a.commit(|| 7), 7);
        assert!(!registry().contains_key(&id));
        let id = b.0;
        drop(b);
        assert!(!registry().contains_key(&id));
    }
}
