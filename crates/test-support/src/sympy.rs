//! The SymPy baselines of the derivation benches: a Python script run as a subprocess with a
//! time limit.

use std::ffi::OsStr;
use std::io::Read as _;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A baseline script, the interpreter that runs it and the wall-time limit of one run.
pub struct Sympy {
    /// The Python interpreter, e.g. `python3`.
    pub python: String,
    /// The script.
    pub script: PathBuf,
    /// A run taking longer is killed ([`RunError::OverLimit`]).
    pub limit: Duration,
}

/// Why a run gave no output.
#[derive(Debug)]
pub enum RunError {
    /// It took longer than [`Sympy::limit`] and was killed.
    OverLimit,
    /// It could not be started, or it failed (the last line of its stderr).
    Failed(String),
}

impl Sympy {
    /// `Ok(version line)` when the script, the interpreter and SymPy are there, `Err(note)`
    /// otherwise.
    pub fn probe(&self) -> Result<String, String> {
        if !self.script.is_file() {
            return Err(format!("{} not found", self.script.display()));
        }
        let out = Command::new(&self.python)
            .args([
                "-c",
                "import sys, sympy; print('Python', sys.version.split()[0], '/ SymPy', sympy.__version__)",
            ])
            .output()
            .map_err(|e| format!("cannot run {}: {e}", self.python))?;
        if !out.status.success() {
            return Err(format!(
                "{} cannot import sympy ({}); install it with `python3 -m pip install sympy`",
                self.python,
                String::from_utf8_lossy(&out.stderr)
                    .trim()
                    .lines()
                    .last()
                    .unwrap_or("")
            ));
        }
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
    }

    /// Runs the script with `args`, killing it after the limit; returns its stdout. Both pipes
    /// are drained while it runs, so that a large output cannot block it.
    pub fn run<S: AsRef<OsStr>>(&self, args: &[S]) -> Result<String, RunError> {
        let mut child = Command::new(&self.python)
            .arg(&self.script)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| RunError::Failed(format!("cannot run {}: {e}", self.python)))?;
        let mut stdout_pipe = child.stdout.take().expect("piped");
        let mut stderr_pipe = child.stderr.take().expect("piped");
        let out_reader = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stdout_pipe.read_to_string(&mut s);
            s
        });
        let err_reader = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stderr_pipe.read_to_string(&mut s);
            s
        });
        let start = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if start.elapsed() > self.limit => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(RunError::OverLimit);
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => return Err(RunError::Failed(e.to_string())),
            }
        };
        let stdout = out_reader.join().unwrap_or_default();
        let stderr = err_reader.join().unwrap_or_default();
        if status.success() {
            Ok(stdout)
        } else {
            let msg = stderr.trim().lines().last().unwrap_or("").to_string();
            Err(RunError::Failed(format!("exit {status}: {msg}")))
        }
    }
}
