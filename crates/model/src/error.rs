//! Error types reported by the front ends.

use std::collections::HashMap;
use std::fmt;

use crate::raw::IssueKind;

/// How many problems of one kind a report shows before it summarises the rest
/// as "… and N more like it".
pub const SHOWN_ALIKE: usize = 10;

/// Everything that is wrong with one model source (a file or an inline
/// string), collected in one go.
///
/// `Display` prints one line per problem in the form
/// `origin:line:column: message`, e.g.
/// `models/x.toml:7:8: links[1].mass must be > 0 kg, got -1`. Of many alike
/// problems (the same kind about the same field of different links) it shows
/// the first [`SHOWN_ALIKE`] and then one line
/// `origin: … and 99990 more like it`; `problems` always holds them all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", render(.origin, .problems))]
pub struct ModelError {
    /// Where the model came from: the path or origin name given to the loader.
    pub origin: String,
    /// All problems found, in the order they were detected. Never empty.
    pub problems: Vec<Problem>,
}

/// One problem in a model source.
#[derive(Debug, Clone, PartialEq)]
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
    /// What is wrong, with the values it is about: every problem a model reader finds has
    /// one (planar files' checks, and every problem of a spatial `[[joints]]`/DH file or a URDF
    /// file, [`IssueKind::Spatial`]); `None` for TOML and XML syntax errors, a planar file's
    /// type errors and unknown keys, IO errors, and notes.
    pub kind: Option<IssueKind>,
}

/// A problem found by [`crate::Model::validate`] in a model built in Rust
/// code, where there is no source text to point at.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Path of the offending field, e.g. `links[2].mass` (1-based) or `gravity`.
    pub field: String,
    /// Human-readable description that names the problem and the value
    /// (`kind`'s `Display`).
    pub message: String,
    /// What is wrong, with the values it is about ([`IssueKind::Spatial`] for the problems
    /// of spatial models).
    pub kind: IssueKind,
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
    // Problems without a kind (syntax errors) are each their own.
    let key = |p: &Problem| p.kind.as_ref().map(IssueKind::like_key);
    let mut total: HashMap<_, usize> = HashMap::new();
    for p in problems {
        if let Some(k) = key(p) {
            *total.entry(k).or_default() += 1;
        }
    }
    let mut shown: HashMap<_, usize> = HashMap::new();
    let mut lines = Vec::new();
    for p in problems {
        let Some(k) = key(p) else {
            lines.push(located(origin, p));
            continue;
        };
        let count = shown.entry(k.clone()).or_default();
        *count += 1;
        if *count <= SHOWN_ALIKE {
            lines.push(located(origin, p));
        }
        let all = total[&k];
        if *count == SHOWN_ALIKE && all > SHOWN_ALIKE {
            lines.push(format!(
                "{origin}: … and {} more like it",
                all - SHOWN_ALIKE
            ));
        }
    }
    lines.join("\n")
}

/// `origin:line:column: message`.
fn located(origin: &str, p: &Problem) -> String {
    if p.line == 0 {
        format!("{origin}: {}", p.message)
    } else {
        format!("{origin}:{}:{}: {}", p.line, p.column, p.message)
    }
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
                kind: None,
            }],
        }
    }
}
