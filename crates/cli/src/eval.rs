//! `armdyn eval`: evaluates derived dynamics at states read as JSON lines.

use std::io::{BufRead, BufReader, Read, Write};

use armdyn_spatial::SpatialDynamics;
use armdyn_symbolic::Dynamics;
use armdyn_symbolic::derive::Evaluation;
use serde::{Deserialize, Serialize};

use crate::failure::{self, EXIT_FAILED, Failure};
use crate::units::{self, Measure};

/// The shape of an input line, for messages.
const SHAPE: &str = r#"{"q": [...], "qd": [...], "qdd": [...]}"#;

// The longest input line read, in bytes, its newline not counted (1 MiB; a state of a hundred
// joints takes about 8 kB): the limit of every line-oriented input. A longer line ends the run
// with an error rather than being held in memory whole (`eval ur5 < /dev/zero`).
use armdyn_sim::lines::{LineLimited, LineTooLong, MAX_LINE};

/// One input line: a state in radians, rad/s and rad/s².
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// The equations `eval` evaluates.
pub enum Equations<'a> {
    /// A planar arm's canonical equations.
    Planar(&'a Dynamics),
    /// A spatial chain's structured equations, at the model's parameter values.
    Spatial(&'a SpatialDynamics),
}

/// Reads states from `input`, one JSON object per line, and writes one JSON [`Evaluation`]
/// per state to `output` (for a spatial chain with the tip position added, `"tip": [x, y, z]`). Blank lines are skipped. A bad line is reported on stderr with its
/// 1-based line number and the other lines are still answered; then the result is a
/// [`Failure`] with exit status 1.
pub fn run(equations: &Equations<'_>, input: impl Read, output: impl Write) -> Result<(), Failure> {
    let mut input = BufReader::new(LineLimited::new(input));
    let mut out = std::io::BufWriter::new(output);
    let mut failed = 0usize;
    let mut buf = Vec::new();
    let mut number = 0usize;
    loop {
        // Pass on every answer so far before waiting for more input, so that a caller
        // feeding one line at a time gets each answer at once.
        if !input.buffer().contains(&b'\n') {
            out.flush().map_err(Failure::output)?;
        }
        buf.clear();
        let read = match input.read_until(b'\n', &mut buf) {
            Ok(read) => read,
            Err(e) => {
                let Some(long) = LineTooLong::of(&e) else {
                    return Err(Failure::failed(format!("cannot read standard input: {e}")));
                };
                out.flush().map_err(Failure::output)?;
                return Err(Failure::input(format!(
                    "line {}: longer than {MAX_LINE} bytes without a newline; a state is \
                     one short JSON object per line, {SHAPE}; no further lines were read",
                    long.line
                )));
            }
        };
        if read == 0 {
            break;
        }
        number += 1;
        match answer(equations, &buf) {
            Ok(None) => {}
            Ok(Some(json)) => {
                out.write_all(json.as_bytes())
                    .and_then(|()| out.write_all(b"\n"))
                    .map_err(Failure::output)?;
            }
            Err(message) => {
                failed += 1;
                failure::error(&format!("line {number}, {message}"));
            }
        }
    }
    out.flush().map_err(Failure::output)?;
    if failed > 0 {
        let lines = if failed == 1 { "line" } else { "lines" };
        failure::error(&format!("{failed} input {lines} could not be evaluated"));
        return Err(Failure::Reported(EXIT_FAILED));
    }
    Ok(())
}

/// The JSON answer to one input line, `None` for a blank line, or what is wrong with it and
/// at which 1-based column (in characters) of the line.
fn answer(equations: &Equations<'_>, line: &[u8]) -> Result<Option<String>, String> {
    let line = match std::str::from_utf8(line) {
        Ok(line) => line,
        Err(e) => {
            let valid = std::str::from_utf8(&line[..e.valid_up_to()]).unwrap_or_default();
            return Err(format!(
                "column {}: not UTF-8 text: {e}",
                valid.chars().count() + 1
            ));
        }
    };
    let line = line.trim_end_matches(['\n', '\r']);
    if line.trim().is_empty() {
        return Ok(None);
    }
    // serde would also read a struct from an array; only an object is a state.
    let first = line.len() - line.trim_start().len();
    if !line[first..].starts_with('{') {
        return Err(format!(
            "column {}: expected a JSON object {SHAPE}",
            column_of(line, first)
        ));
    }
    let state: State = serde_json::from_str(line).map_err(|e| describe(&e))?;
    // The key of a vector, for its column; keys spelled with escapes fall back to column 1.
    let at = |name: &str| column_of(line, line.find(&format!("\"{name}\"")).unwrap_or(0));
    let dynamics = match equations {
        Equations::Planar(d) => d,
        Equations::Spatial(d) => return spatial_answer(d, &state, at).map(Some),
    };
    // An angle beyond the bound has lost its fraction of a turn to rounding. (Rates and
    // accelerations may be as large as the result stays finite.)
    if let Some((bound, unit)) = Measure::Angle.bound()
        && let Some(i) = state.q.iter().position(|v| v.abs() > bound)
    {
        return Err(format!(
            "column {}: `q`[{i}] = {} is beyond ±{} {unit}, the largest angle accepted",
            at("q"),
            armdyn_model::human(state.q[i]),
            units::bound(bound)
        ));
    }
    let mut evaluation = dynamics
        .evaluate(&state.q, &state.qd, &state.qdd)
        .map_err(|e| format!("column {}: {e}", at(e.name)))?;
    // `-0.0` (the sign of a zero product, e.g. `b·q̇` with b = 0 and q̇ < 0) is written as 0.
    for x in evaluation
        .mass_matrix
        .iter_mut()
        .flatten()
        .chain(&mut evaluation.coriolis)
        .chain(&mut evaluation.gravity)
        .chain(&mut evaluation.damping)
        .chain(&mut evaluation.tau)
    {
        *x += 0.0;
    }
    if !is_finite(&evaluation) {
        return Err("column 1: the result is not finite (an input value is too large)".to_string());
    }
    serde_json::to_string(&evaluation)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// The 1-based column, in characters, of byte offset `at` of `line`.
fn column_of(line: &str, at: usize) -> usize {
    line[..at.min(line.len())].chars().count() + 1
}

/// A JSON error with its column (the line number is the input's, given by the caller).
fn describe(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = text.strip_suffix(&suffix).unwrap_or(&text);
    let what = match e.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => "invalid JSON: ",
        _ => "",
    };
    format!("column {}: {what}{message}", e.column().max(1))
}

fn is_finite(e: &Evaluation) -> bool {
    e.mass_matrix
        .iter()
        .flatten()
        .chain(&e.coriolis)
        .chain(&e.gravity)
        .chain(&e.damping)
        .chain(&e.tau)
        .all(|x| x.is_finite())
}

/// The answer for a spatial chain: `{"M", "C", "G", "D", "tau", "tip"}`, one coordinate
/// per joint (rad for revolute joints, m for prismatic ones).
fn spatial_answer(
    d: &SpatialDynamics,
    state: &State,
    at: impl Fn(&str) -> usize,
) -> Result<String, String> {
    let n = d.dof();
    for (name, v) in [("q", &state.q), ("qd", &state.qd), ("qdd", &state.qdd)] {
        if v.len() != n {
            return Err(format!(
                "column {}: `{name}` has {} entries, but the model has {n} joints",
                at(name),
                v.len()
            ));
        }
    }
    if let Some((bound, unit)) = Measure::Angle.bound()
        && let Some(i) =
            (0..n).find(|i| d.joints()[*i].1.is_rotational() && state.q[*i].abs() > bound)
    {
        return Err(format!(
            "column {}: `q`[{i}] = {} is beyond ±{} {unit}, the largest angle accepted",
            at("q"),
            armdyn_model::human(state.q[i]),
            units::bound(bound)
        ));
    }
    let e = d
        .evaluate(&d.default_parameters(), &state.q, &state.qd, &state.qdd)
        .map_err(|e| match e {
            armdyn_spatial::Error::NonFinite { argument, .. } => {
                format!("column {}: {e}", at(argument))
            }
            _ => "column 1: the result is not finite (an input value is too large)".to_string(),
        })?;
    // `-0.0` is written as 0.
    let v = |x: &[f64]| x.iter().map(|x| x + 0.0).collect::<Vec<f64>>();
    let m: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| e.m[(i, j)] + 0.0).collect())
        .collect();
    let answer = SpatialAnswer {
        m,
        c: v(e.c.as_slice()),
        g: v(e.g.as_slice()),
        damping: v(e.d.as_slice()),
        tau: v(e.tau.as_slice()),
        tip: v(e.tip_position.as_slice()),
    };
    serde_json::to_string(&answer).map_err(|e| e.to_string())
}

/// One answer for a spatial chain, in the planar answer's order with the tip position last.
#[derive(Serialize)]
struct SpatialAnswer {
    #[serde(rename = "M")]
    m: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<f64>,
    #[serde(rename = "G")]
    g: Vec<f64>,
    #[serde(rename = "D")]
    damping: Vec<f64>,
    tau: Vec<f64>,
    tip: Vec<f64>,
}
