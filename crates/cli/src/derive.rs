//! `armdyn derive`: loads a model, derives its dynamics and prints them.

use std::io::Write;

use armdyn_symbolic::Dynamics;
use armdyn_symbolic::equations::{self, Format};

use crate::failure::Failure;
use crate::shipped;

/// Loads the model named by `arg` and derives its equations of motion (once).
pub fn dynamics(arg: &str) -> Result<Dynamics, Failure> {
    let model = shipped::load(arg)?;
    banner_to_stderr(|| armdyn_symbolic::derive(&model))
        .map_err(|e| Failure::failed(format!("cannot derive `{}`: {e}", model.name)))
}

/// Runs `f` with standard output pointed at standard error.
///
/// Unlicensed, Symbolica prints its licence banner on standard output when it is first used.
/// The banner is kept and shown in full, on the terminal's standard error, so that standard
/// output carries only armdyn's answers (JSON for `--format json` and `eval`) and stays
/// machine-readable.
#[cfg(unix)]
fn banner_to_stderr<T>(f: impl FnOnce() -> T) -> T {
    let _ = std::io::stdout().flush();
    // SAFETY: dup/dup2/close on the process's own standard descriptors; no memory is shared.
    let saved = unsafe { libc::dup(1) };
    if saved < 0 || unsafe { libc::dup2(2, 1) } < 0 {
        return f();
    }
    let result = f();
    let _ = std::io::stdout().flush();
    // SAFETY: as above; `saved` is a descriptor this function owns.
    unsafe {
        libc::dup2(saved, 1);
        libc::close(saved);
    }
    result
}

#[cfg(not(unix))]
fn banner_to_stderr<T>(f: impl FnOnce() -> T) -> T {
    f()
}

/// Prints the equations of `model` (default: the shipped two-link arm) in `format`.
pub fn run(model: Option<&str>, format: Format, numeric: bool) -> Result<(), Failure> {
    let dynamics = dynamics(model.unwrap_or(shipped::DEFAULT))?;
    let text = equations::render(&dynamics, format, numeric);
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(Failure::output)
}
