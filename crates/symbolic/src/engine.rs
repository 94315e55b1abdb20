//! Serialized access to Symbolica.
//!
//! Unlicensed, Symbolica allows one thread per user on the machine: a second thread or process
//! that touches it aborts. A thread that has used Symbolica keeps that allowance until the
//! thread ends (an idle thread still holds it). armdyn therefore
//!
//! * runs every Symbolica job ([`run`]) on a thread of its own, one at a time per process, so
//!   any number of caller threads can derive at once and are served in turn; and
//! * takes an exclusive lock on a per-user lock file before that thread starts and releases it
//!   after the thread has ended: a process holds the lock only while it derives, never during
//!   the numeric work that follows, and takes it again for a later derivation. A second
//!   process waits for it, says once on stderr whom it waits for, and gives up after a bound
//!   with an error that names the holder, instead of aborting.
//!
//! The lock file is `$ARMDYN_LOCK_DIR/armdyn-symbolica-<user>.lock`. Without
//! `ARMDYN_LOCK_DIR` its directory is `armdyn-<user>` in the system temporary directory,
//! created with mode 0700 and used only while it is a directory (not a link) that this user
//! owns and nobody else may enter: in a world-writable `/tmp` another user could otherwise
//! plant a symbolic link or a file of their own under the lock's name. The directory does not
//! depend on the session (`$XDG_RUNTIME_DIR` is not set in every session of a user), since the
//! lock must be one per user on the machine. The lock file is opened without following a
//! symbolic link (`O_NOFOLLOW`) and used only while it is a regular file owned by this user.
//! The wait bound is `ARMDYN_LOCK_TIMEOUT` seconds (default 900;
//! any non-negative number of seconds up to a year, fractions allowed); another value is an
//! error naming the variable and the value.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::thread;
use std::time::{Duration, Instant};

/// A failure to get exclusive use of Symbolica.
#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
pub enum EngineError {
    /// Another process held the lock for longer than the wait bound.
    #[error(
        "gave up after {} s waiting for Symbolica, which allows one process per user without a licence: \
         the lock {path} is held by {holder}. Wait for it to finish, or raise ARMDYN_LOCK_TIMEOUT.",
        armdyn_model::human(*bound_ms as f64 / 1000.0)
    )]
    Timeout {
        /// The lock file.
        path: String,
        /// Who holds the lock, as it wrote itself into the file.
        holder: String,
        /// The wait bound (`ARMDYN_LOCK_TIMEOUT`) that ran out, in milliseconds.
        bound_ms: u64,
        /// How long this process waited, in milliseconds (the bound, up to one poll).
        waited_ms: u64,
    },
    /// The lock file could not be opened or locked.
    #[error("cannot use the Symbolica lock file {path}: {message}")]
    LockFile {
        /// The lock file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The lock's directory is missing, or not private to this user.
    #[error(
        "cannot use {path} for the Symbolica lock: {problem}; remove it, or set \
         ARMDYN_LOCK_DIR to a directory of your own"
    )]
    LockDir {
        /// The directory.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Symbolica's cache directory, where it keeps its thread permit, cannot be written:
    /// Symbolica would abort the process.
    #[error(
        "Symbolica keeps its thread permit in its cache directory, and {problem}: set \
         XDG_CACHE_HOME (or HOME) to a directory of your own that you can write"
    )]
    Cache {
        /// What is wrong with the directory.
        problem: String,
    },
    /// `ARMDYN_LOCK_TIMEOUT` is not a number of seconds in the accepted range.
    #[error(
        "ARMDYN_LOCK_TIMEOUT={value:?} is not a valid wait bound: expected a number of seconds \
         from 0 to {MAX_TIMEOUT_SECS} (e.g. 900 or 0.5)"
    )]
    BadTimeout {
        /// The variable's value.
        value: String,
    },
    /// The Symbolica thread could not be started, or its job panicked.
    #[error("the Symbolica thread failed: {0}")]
    Worker(String),
}

/// The longest accepted `ARMDYN_LOCK_TIMEOUT`, in seconds: one year.
pub const MAX_TIMEOUT_SECS: u64 = 365 * 24 * 3600;

/// The wait bound when `ARMDYN_LOCK_TIMEOUT` is not set, in seconds.
pub const DEFAULT_TIMEOUT_SECS: u64 = 900;

/// Serializes the process's use of Symbolica: at most one Symbolica thread exists at a time.
static SERIAL: Mutex<()> = Mutex::new(());

/// The path of the per-user lock file, its directory created if it is the default one.
///
/// # Errors
///
/// [`EngineError::LockDir`] when `ARMDYN_LOCK_DIR` is not a directory, or the default
/// directory cannot be created or is not private to this user.
pub fn lock_path() -> Result<PathBuf, EngineError> {
    let user = user_id();
    let user: String = user
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let name = format!("armdyn-symbolica-{user}.lock");
    match std::env::var_os("ARMDYN_LOCK_DIR").filter(|d| !d.is_empty()) {
        Some(dir) => {
            let dir = PathBuf::from(dir);
            if !dir.is_dir() {
                return Err(EngineError::LockDir {
                    path: format!("ARMDYN_LOCK_DIR={}", dir.display()),
                    problem: "it is not a directory".to_string(),
                });
            }
            Ok(dir.join(name))
        }
        None => {
            let dir = std::env::temp_dir().join(format!("armdyn-{user}"));
            private_dir(&dir)?;
            Ok(dir.join(name))
        }
    }
}

/// Creates `dir` with mode 0700 if it is missing, and checks that it is a directory (not a
/// symbolic link) owned by this user that no one else may read, write or enter.
#[cfg(unix)]
fn private_dir(dir: &std::path::Path) -> Result<(), EngineError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let refuse = |problem: String| EngineError::LockDir {
        path: dir.display().to_string(),
        problem,
    };
    match std::fs::DirBuilder::new().mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(refuse(format!("cannot create it: {e}"))),
    }
    let meta = std::fs::symlink_metadata(dir).map_err(|e| refuse(e.to_string()))?;
    // SAFETY: `geteuid` only reads the process's effective user id.
    let me = unsafe { libc::geteuid() };
    if meta.file_type().is_symlink() {
        return Err(refuse("it is a symbolic link".to_string()));
    }
    if !meta.is_dir() {
        return Err(refuse("it is not a directory".to_string()));
    }
    if meta.uid() != me {
        return Err(refuse(format!(
            "it belongs to uid {}, not to this user (uid {me})",
            meta.uid()
        )));
    }
    if meta.mode() & 0o077 != 0 {
        return Err(refuse(format!(
            "its mode {:04o} lets other users in (it must be 0700)",
            meta.mode() & 0o7777
        )));
    }
    Ok(())
}

#[cfg(not(unix))]
fn private_dir(dir: &std::path::Path) -> Result<(), EngineError> {
    std::fs::create_dir_all(dir).map_err(|e| EngineError::LockDir {
        path: dir.display().to_string(),
        problem: format!("cannot create it: {e}"),
    })
}

/// Opens (creating with mode 0600) the lock file `path` without following a symbolic link,
/// and checks that it is a regular file owned by this user.
#[cfg(unix)]
fn open_lock(path: &std::path::Path) -> Result<File, String> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .mode(0o600)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| {
            if e.raw_os_error() == Some(libc::ELOOP) {
                "it is a symbolic link, which armdyn does not follow; remove it".to_string()
            } else {
                e.to_string()
            }
        })?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    // SAFETY: `geteuid` only reads the process's effective user id.
    let me = unsafe { libc::geteuid() };
    if !meta.is_file() {
        return Err("it is not a regular file; remove it".to_string());
    }
    if meta.uid() != me {
        return Err(format!(
            "it belongs to uid {}, not to this user (uid {me}); remove it, or set \
             ARMDYN_LOCK_DIR to a directory of your own",
            meta.uid()
        ));
    }
    Ok(file)
}

#[cfg(not(unix))]
fn open_lock(path: &std::path::Path) -> Result<File, String> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|e| e.to_string())
}

/// The user the lock is per: the numeric uid on Unix, else the user name.
fn user_id() -> String {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let Ok(meta) = std::fs::metadata("/proc/self") {
            return format!("uid{}", meta.uid());
        }
    }
    std::env::var("USER")
        .or_else(|_| std::env::var("USERNAME"))
        .unwrap_or_else(|_| "user".to_string())
}

/// The wait bound from `ARMDYN_LOCK_TIMEOUT` (unset or empty: [`DEFAULT_TIMEOUT_SECS`]).
///
/// # Errors
///
/// [`EngineError::BadTimeout`] for a value that is not a number of seconds in
/// `0..=`[`MAX_TIMEOUT_SECS`] (negative, NaN, too large, not a number, not Unicode).
pub fn timeout() -> Result<Duration, EngineError> {
    match std::env::var_os("ARMDYN_LOCK_TIMEOUT") {
        None => Ok(Duration::from_secs(DEFAULT_TIMEOUT_SECS)),
        Some(raw) if raw.to_string_lossy().trim().is_empty() => {
            Ok(Duration::from_secs(DEFAULT_TIMEOUT_SECS))
        }
        Some(raw) => {
            let text = raw.to_string_lossy();
            text.trim()
                .parse::<f64>()
                .ok()
                .filter(|s| (0.0..=MAX_TIMEOUT_SECS as f64).contains(s))
                .map(Duration::from_secs_f64)
                .ok_or_else(|| EngineError::BadTimeout {
                    value: text.into_owned(),
                })
        }
    }
}

/// A duration for messages: `0.5 s`, `12 s`, `900 s`.
fn seconds(d: Duration) -> String {
    let s = armdyn_model::seconds(d.as_secs_f64(), armdyn_model::WALL_DIGITS);
    format!("{s} s")
}

fn describe_self() -> String {
    let args: Vec<String> = std::env::args().take(4).collect();
    format!("process {} ({})", std::process::id(), args.join(" "))
}

fn read_holder(file: &mut File) -> String {
    let mut s = String::new();
    let _ = file.seek(SeekFrom::Start(0));
    let _ = file.read_to_string(&mut s);
    let s = s.trim();
    if s.is_empty() {
        "another process".to_string()
    } else {
        s.to_string()
    }
}

/// Checks, before Symbolica is started, that its cache directory (`$XDG_CACHE_HOME`, else
/// `$HOME/.cache`) is a writable directory or can be created in one: Symbolica keeps its
/// thread permit there and aborts the process when it cannot ("Could not acquire Symbolica
/// thread permit"). The directory is only looked at, never created here.
fn check_cache() -> Result<(), EngineError> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    let (dir, from) = match (var("XDG_CACHE_HOME"), var("HOME")) {
        (Some(xdg), _) => (PathBuf::from(xdg), "XDG_CACHE_HOME"),
        (None, Some(home)) => (PathBuf::from(home).join(".cache"), "HOME"),
        (None, None) => {
            return Err(EngineError::Cache {
                problem: "neither XDG_CACHE_HOME nor HOME is set".to_string(),
            });
        }
    };
    let problem = |what: String| EngineError::Cache {
        problem: format!("{} (from {from}) {what}", dir.display()),
    };
    // Symbolica's permits are seen to live in `<cache>/symbolica/locks`. A relative
    // directory is below the working directory, the last ancestor to look at.
    let permits = dir.join("symbolica").join("locks");
    let ancestors = permits.ancestors().map(|p| {
        if p.as_os_str().is_empty() {
            std::path::Path::new(".")
        } else {
            p
        }
    });
    for existing in ancestors {
        let Ok(meta) = std::fs::metadata(existing) else {
            continue;
        };
        let fault = match (meta.is_dir(), writable(existing)) {
            (true, true) => return Ok(()),
            (true, false) => "is not writable",
            (false, _) => "is not a directory",
        };
        return Err(problem(if existing == dir {
            fault.to_string()
        } else {
            format!("cannot be used: {} {fault}", existing.display())
        }));
    }
    Err(problem("cannot be created".to_string()))
}

/// Whether this process may create files in the directory `dir`.
#[cfg(unix)]
fn writable(dir: &std::path::Path) -> bool {
    use std::os::unix::ffi::OsStrExt;
    let Ok(name) = std::ffi::CString::new(dir.as_os_str().as_bytes()) else {
        return false;
    };
    // SAFETY: `access` reads the NUL-terminated name.
    unsafe { libc::access(name.as_ptr(), libc::W_OK | libc::X_OK) == 0 }
}

#[cfg(not(unix))]
fn writable(dir: &std::path::Path) -> bool {
    std::fs::metadata(dir).is_ok_and(|m| !m.permissions().readonly())
}

/// Takes the cross-process lock into `held`, waiting up to `bound`. Called before a Symbolica
/// thread is started; released ([`release`]) after it has ended.
fn acquire_process_lock(held: &mut Option<File>, bound: Duration) -> Result<(), EngineError> {
    let path = lock_path()?;
    let shown = path.display().to_string();
    let lock_err = |e: std::io::Error| EngineError::LockFile {
        path: shown.clone(),
        message: e.to_string(),
    };
    let mut file = open_lock(&path).map_err(|message| EngineError::LockFile {
        path: shown.clone(),
        message,
    })?;
    let start = Instant::now();
    let mut announced = false;
    loop {
        match file.try_lock() {
            Ok(()) => break,
            Err(TryLockError::WouldBlock) => {
                let holder = read_holder(&mut file);
                if start.elapsed() >= bound {
                    return Err(EngineError::Timeout {
                        path: shown,
                        holder,
                        bound_ms: bound.as_millis().try_into().unwrap_or(u64::MAX),
                        waited_ms: start.elapsed().as_millis().try_into().unwrap_or(u64::MAX),
                    });
                }
                if !announced {
                    eprintln!(
                        "armdyn: waiting for Symbolica (one process per user without a licence): \
                         {shown} is held by {holder}; giving up after {}",
                        seconds(bound)
                    );
                    announced = true;
                }
                thread::sleep(Duration::from_millis(50));
            }
            Err(TryLockError::Error(e)) => return Err(lock_err(e)),
        }
    }
    // Record who holds the lock, for the messages of processes that wait for it.
    let _ = file.set_len(0);
    let _ = file.seek(SeekFrom::Start(0));
    let _ = writeln!(file, "{}", describe_self());
    let _ = file.flush();
    *held = Some(file);
    Ok(())
}

/// Releases the cross-process lock, if held, so that other processes can derive while this
/// one does numeric work (or nothing).
fn release(held: &mut Option<File>) {
    if let Some(file) = held.take() {
        let _ = file.unlock();
    }
}

/// Runs `job` on a Symbolica thread of its own while this process holds the cross-process
/// lock, and returns its result.
///
/// Calls from different threads are served one at a time: the lock is taken on the calling
/// thread, the job runs on a new thread, and the lock is released only after that thread has
/// ended. Symbolica counts its one-thread allowance per living thread (a thread that has used
/// it keeps it until the thread ends, even when idle), so ending the thread is what frees the
/// allowance for other processes; the lock is therefore held exactly while a Symbolica thread
/// exists, and never during the numeric work that follows a derivation.
///
/// # Errors
///
/// [`EngineError`] if the lock cannot be had in time ([`EngineError::Timeout`]), the lock file
/// cannot be used, `ARMDYN_LOCK_TIMEOUT` is invalid, or `job` panicked.
pub fn run<T: Send + 'static>(job: impl FnOnce() -> T + Send + 'static) -> Result<T, EngineError> {
    let bound = timeout()?;
    check_cache()?;
    // A job that panicked poisons nothing that matters here: the mutex guards no data.
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut held = None;
    acquire_process_lock(&mut held, bound)?;
    let result = thread::Builder::new()
        .name("armdyn-symbolica".to_string())
        .spawn(job)
        .map_err(|e| EngineError::Worker(e.to_string()))
        .and_then(|handle| {
            handle.join().map_err(|_| {
                EngineError::Worker("a derivation panicked inside Symbolica".to_string())
            })
        });
    // The Symbolica thread has ended (joined, or never started): let other processes in.
    release(&mut held);
    result
}

#[cfg(all(test, unix))]
mod tests {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};

    use super::*;

    /// A fresh directory for one test, removed when dropped.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Scratch {
            let dir = std::env::temp_dir()
                .join(format!("armdyn-engine-test-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir(&dir).unwrap();
            Scratch(dir)
        }

        fn path(&self) -> &std::path::Path {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// The default lock directory is made private (0700), and one that is not this user's
    /// private directory (too open, another owner, a link) is refused.
    #[test]
    fn the_lock_directory_must_be_private() {
        let tmp = Scratch::new("dir");
        let dir = tmp.path().join("armdyn-uid0");
        private_dir(&dir).unwrap();
        assert_eq!(std::fs::metadata(&dir).unwrap().mode() & 0o7777, 0o700);
        private_dir(&dir).unwrap();

        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        let e = private_dir(&dir).unwrap_err().to_string();
        assert!(
            e.contains("mode 0755") && e.contains("ARMDYN_LOCK_DIR"),
            "{e}"
        );
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();

        let link = tmp.path().join("planted");
        std::os::unix::fs::symlink(&dir, &link).unwrap();
        let e = private_dir(&link).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");

        // SAFETY: geteuid reads the effective user id.
        if unsafe { libc::geteuid() } == 0 {
            std::os::unix::fs::chown(&dir, Some(4242), None).unwrap();
            let e = private_dir(&dir).unwrap_err().to_string();
            assert!(e.contains("belongs to uid 4242"), "{e}");
        }
    }

    /// The lock file is never reached through a symbolic link (whose target stays as it was),
    /// and a file of another user under its name is refused.
    #[test]
    fn the_lock_file_is_opened_without_following_links() {
        let tmp = Scratch::new("file");
        let victim = tmp.path().join("victim");
        std::fs::write(&victim, "precious\n").unwrap();
        let lock = tmp.path().join("armdyn-symbolica-uid0.lock");
        std::os::unix::fs::symlink(&victim, &lock).unwrap();
        let e = open_lock(&lock).unwrap_err();
        assert!(e.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");

        std::fs::remove_file(&lock).unwrap();
        let file = open_lock(&lock).unwrap();
        assert!(file.metadata().unwrap().is_file());
        assert_eq!(std::fs::metadata(&lock).unwrap().mode() & 0o777, 0o600);
        drop(file);

        // SAFETY: geteuid reads the effective user id.
        if unsafe { libc::geteuid() } == 0 {
            std::os::unix::fs::chown(&lock, Some(4242), None).unwrap();
            let e = open_lock(&lock).unwrap_err();
            assert!(e.contains("belongs to uid 4242"), "{e}");
        }
    }
}
