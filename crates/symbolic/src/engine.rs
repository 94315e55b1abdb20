//! Serialized access to Symbolica.
//!
//! Unlicensed, Symbolica allows one thread per user on the machine: a second thread or process
//! that touches it aborts. armdyn therefore
//!
//! * runs every Symbolica call of a process on one dedicated worker thread ([`run`]), so any
//!   number of caller threads can derive at once and are served in turn; and
//! * takes an exclusive lock on a per-user lock file before the worker first touches
//!   Symbolica, and holds it until the process ends. A second process waits for it, says once
//!   on stderr whom it waits for, and gives up after a bound with an error that names the
//!   holder, instead of aborting.
//!
//! The lock file is `$ARMDYN_LOCK_DIR/armdyn-symbolica-<user>.lock` (default directory: the
//! system temporary directory). The wait bound is `ARMDYN_LOCK_TIMEOUT` seconds (default 900).

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::PathBuf;
use std::sync::mpsc;
use std::sync::{Mutex, OnceLock};
use std::thread;
use std::time::{Duration, Instant};

/// A failure to get exclusive use of Symbolica.
#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
pub enum EngineError {
    /// Another process held the lock for longer than the wait bound.
    #[error(
        "gave up after {:.1} s waiting for Symbolica, which allows one process per user without a licence: \
         the lock {path} is held by {holder}. Wait for it to finish, or raise ARMDYN_LOCK_TIMEOUT.",
        *waited_ms as f64 / 1000.0
    )]
    Timeout {
        /// The lock file.
        path: String,
        /// Who holds the lock, as it wrote itself into the file.
        holder: String,
        /// How long this process waited, in milliseconds.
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
    /// The worker thread is gone (a previous job panicked inside Symbolica).
    #[error("the Symbolica worker thread stopped: {0}")]
    Worker(String),
}

type Job = Box<dyn FnOnce() + Send + 'static>;

struct Worker {
    jobs: Mutex<mpsc::Sender<Job>>,
}

static WORKER: OnceLock<Result<Worker, EngineError>> = OnceLock::new();
static LOCK: OnceLock<File> = OnceLock::new();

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

fn timeout() -> Duration {
    let secs = std::env::var("ARMDYN_LOCK_TIMEOUT")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(900.0);
    Duration::from_secs_f64(secs)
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

/// Takes the cross-process lock, waiting up to the bound. Called on the worker thread before
/// Symbolica is first touched; the file stays locked until the process ends.
fn acquire_process_lock() -> Result<(), EngineError> {
    if LOCK.get().is_some() {
        return Ok(());
    }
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
    let bound = timeout();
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
                        waited_ms: start.elapsed().as_millis() as u64,
                    });
                }
                if !announced {
                    eprintln!(
                        "armdyn: waiting for Symbolica (one process per user without a licence): \
                         {shown} is held by {holder}; giving up after {} s",
                        bound.as_secs()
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
    let _ = LOCK.set(file);
    Ok(())
}

fn worker() -> Result<&'static Worker, EngineError> {
    WORKER
        .get_or_init(|| {
            let (tx, rx) = mpsc::channel::<Job>();
            thread::Builder::new()
                .name("armdyn-symbolica".to_string())
                .spawn(move || {
                    for job in rx {
                        // A panicking job drops its reply channel; the thread lives on.
                        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
                    }
                })
                .map(|_| Worker {
                    jobs: Mutex::new(tx),
                })
                .map_err(|e| EngineError::Worker(e.to_string()))
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// Runs `job` on the process's single Symbolica thread, after taking the cross-process lock,
/// and returns its result. Jobs from different threads are served one at a time.
pub fn run<T: Send + 'static>(job: impl FnOnce() -> T + Send + 'static) -> Result<T, EngineError> {
    let worker = worker()?;
    let (tx, rx) = mpsc::channel();
    let wrapped: Job = Box::new(move || {
        let result = acquire_process_lock().map(|()| job());
        let _ = tx.send(result);
    });
    worker
        .jobs
        .lock()
        .map_err(|e| EngineError::Worker(e.to_string()))?
        .send(wrapped)
        .map_err(|e| EngineError::Worker(e.to_string()))?;
    rx.recv()
        .map_err(|_| EngineError::Worker("a derivation panicked inside Symbolica".to_string()))?
}
