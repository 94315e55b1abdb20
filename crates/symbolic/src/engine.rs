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
//! The lock file is `$ARMDYN_LOCK_DIR/armdyn-symbolica-<user>.lock` (default directory: the
//! system temporary directory). The wait bound is `ARMDYN_LOCK_TIMEOUT` seconds (default 900;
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

/// The path of the per-user lock file.
pub fn lock_path() -> PathBuf {
    let dir = std::env::var_os("ARMDYN_LOCK_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    let user = user_id();
    let user: String = user
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    dir.join(format!("armdyn-symbolica-{user}.lock"))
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
    format!("{} s", armdyn_model::human(d.as_secs_f64()))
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

/// Takes the cross-process lock into `held`, waiting up to `bound`. Called before a Symbolica
/// thread is started; released ([`release`]) after it has ended.
fn acquire_process_lock(held: &mut Option<File>, bound: Duration) -> Result<(), EngineError> {
    let path = lock_path();
    let shown = path.display().to_string();
    let lock_err = |e: std::io::Error| EngineError::LockFile {
        path: shown.clone(),
        message: e.to_string(),
    };
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(lock_err)?;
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
