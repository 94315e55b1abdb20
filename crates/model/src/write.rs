//! Writing a model back out as TOML.

use std::fmt::Write as _;

use crate::Model;

pub(crate) fn to_toml_string(model: &Model) -> String {
    let mut out = String::new();
    // `write!` into a String cannot fail; the results are ignored on purpose.
    let _ = writeln!(
        out,
        "# armdyn model (SI units: kg, m, kg·m², N·m·s/rad, m/s²)"
    );
    let _ = writeln!(out, "name = {}", string(&model.name));
    let _ = writeln!(out, "gravity = {}", float(model.gravity));
    let _ = writeln!(out, "angles = {}", string(model.angles.as_str()));
    let _ = writeln!(out, "damping = {}", string(model.damping.as_str()));
    for link in &model.links {
        let _ = writeln!(out);
        let _ = writeln!(out, "[[links]]");
        let _ = writeln!(out, "name = {}", string(&link.name));
        let _ = writeln!(out, "mass = {}", float(link.mass));
        let _ = writeln!(out, "length = {}", float(link.length));
        let _ = writeln!(out, "com = {}", float(link.com));
        let _ = writeln!(out, "inertia = {}", float(link.inertia));
        let _ = writeln!(out, "damping = {}", float(link.damping));
    }
    out
}

/// A TOML float literal that parses back to exactly `v`.
pub(crate) fn float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        // `Debug` prints the shortest representation that round-trips, always
        // with a fractional part or an exponent (e.g. `1.0`, `1e-7`), all of
        // which are valid TOML floats.
        format!("{v:?}")
    }
}

/// A TOML basic string literal.
pub(crate) fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
