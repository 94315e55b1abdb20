//! How a command fails: the message for stderr and the exit status.

use std::io::{self, Write};
use std::process::ExitCode;

/// Exit status for bad input or usage (as clap uses for usage errors).
pub const EXIT_INPUT: u8 = 2;
/// Exit status for a run that could not be completed (failed `eval` lines, a derivation or
/// I/O failure).
pub const EXIT_FAILED: u8 = 1;

/// A failed command.
#[derive(Debug)]
pub enum Failure {
    /// Print each line of the message as `armdyn: error: LINE` and exit with `code`.
    Error {
        /// The message; one error line per text line.
        message: String,
        /// The exit status.
        code: u8,
    },
    /// The errors were already reported; exit with `code`.
    Reported(u8),
    /// Standard output was closed by the reader (e.g. `armdyn derive | head -1`): stop
    /// quietly.
    BrokenPipe,
}

impl Failure {
    /// Bad input: exit status 2.
    pub fn input(message: impl Into<String>) -> Failure {
        Failure::Error {
            message: message.into(),
            code: EXIT_INPUT,
        }
    }

    /// A failure that is not the input's fault: exit status 1.
    pub fn failed(message: impl Into<String>) -> Failure {
        Failure::Error {
            message: message.into(),
            code: EXIT_FAILED,
        }
    }

    /// A model that cannot be read: every problem as `file:line:column: message`.
    pub fn model(e: armdyn_model::ModelError) -> Failure {
        Failure::input(e.to_string())
    }

    /// A failed write to standard output.
    pub fn output(e: io::Error) -> Failure {
        if e.kind() == io::ErrorKind::BrokenPipe {
            Failure::BrokenPipe
        } else {
            Failure::failed(format!("cannot write to standard output: {e}"))
        }
    }

    /// Reports the failure on stderr and returns the exit status.
    pub fn report(self) -> ExitCode {
        match self {
            Failure::Error { message, code } => {
                for line in message.lines() {
                    error(line);
                }
                ExitCode::from(code)
            }
            Failure::Reported(code) => ExitCode::from(code),
            Failure::BrokenPipe => ExitCode::SUCCESS,
        }
    }
}

/// Writes `armdyn: error: MESSAGE` to stderr (ignoring a closed stderr rather than
/// panicking).
pub fn error(message: &str) {
    let _ = writeln!(io::stderr().lock(), "armdyn: error: {message}");
}
