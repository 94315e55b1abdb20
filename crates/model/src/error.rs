//! Error types reported by the front ends.

use std::fmt;

/// Everything that is wrong with one model source (a file or an inline
/// string), collected in one go.
///
/// `Display` prints one line per problem in the form
/// `origin:line:column: message`, e.g.
/// `models/x.toml:7:8: links[1].mass must be > 0 kg, got -1`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(.origin, .problems))]
pub struct ModelError {
    /// Where the model came from: the path or origin name given to the loader.
    pub origin: String,
    /// All problems found, in the order they were detected. Never empty.
    pub problems: Vec<Problem>,
}

/// One problem in a model source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// 1-based line of the offending text; 0 when unknown (e.g. an IO error).
    pub line: usize,
    /// 1-based column (counted in characters) of the offending text; 0 when unknown.
    pub column: usize,
    /// Path of the offending field, e.g. `links[2].mass` (link indices are
    /// 1-based) or `gravity`; empty when the problem is not tied to a field
    /// (TOML syntax errors, IO errors).
    pub field: String,
    /// Human-readable description that names the problem and the value.
    pub message: String,
}

/// A problem found by [`crate::Model::validate`] in a model built in Rust
/// code, where there is no source text to point at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Path of the offending field, e.g. `links[2].mass` (1-based) or `gravity`.
    pub field: String,
    /// Human-readable description that names the problem and the value.
    pub message: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            f.write_str(&self.message)
        } else {
            write!(f, "{}:{}: {}", self.line, self.column, self.message)
        }
    }
}

fn render(origin: &str, problems: &[Problem]) -> String {
    let mut out = String::new();
    for (i, p) in problems.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(origin);
        if p.line != 0 {
            out.push_str(&format!(":{}:{}", p.line, p.column));
        }
        out.push_str(": ");
        out.push_str(&p.message);
    }
    out
}

impl ModelError {
    /// A model error with a single problem that has no position in the source.
    pub(crate) fn without_position(origin: &str, message: String) -> ModelError {
        ModelError {
            origin: origin.to_string(),
            problems: vec![Problem {
                line: 0,
                column: 0,
                field: String::new(),
                message,
            }],
        }
    }
}
