//! End-to-end tests of the `armdyn` binary.
//!
//! Several tests run the binary at the same time; the processes queue on armdyn's Symbolica
//! lock, each holding it for one short derivation.
//!
//! Without a Symbolica licence, Symbolica shows its licence banner when it is first used; the
//! binary routes it to standard error, so standard output must hold nothing but the answers.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Command as StdCommand, Stdio};

use armdyn_test_support::python_peer_or_skip;
use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

fn armdyn() -> Command {
    Command::new(BIN)
}

fn stdout_of(args: &[&str]) -> String {
    let out = armdyn().args(args).assert().success().get_output().clone();
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

/// The whole output, after checking that its first line is the document's own first line
/// (nothing, not even a licence banner, comes before it on standard output).
fn from_line(text: &str, first: impl Fn(&str) -> bool) -> String {
    let head = text.lines().next().unwrap_or_default();
    assert!(
        first(head),
        "standard output does not start with the document:\n{text}"
    );
    text.to_string()
}

/// The JSON lines of an `eval` answer.
fn json_lines(text: &str) -> Vec<Value> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

// The two-link arm of models/two_link.toml.
const M1: f64 = 2.1;
const M2: f64 = 1.65;
const I1: f64 = 0.025;
const I2: f64 = 0.075;
const L1: f64 = 0.3384;
const R1: f64 = 0.1692;
const R2: f64 = 0.2277;
const GRAV: f64 = 9.81;

/// The lectures' closed form of the two-link arm: (M, C, G).
fn two_link_closed_form(q: [f64; 2], qd: [f64; 2]) -> ([[f64; 2]; 2], [f64; 2], [f64; 2]) {
    let (c2, s2) = (q[1].cos(), q[1].sin());
    let m11 = I1 + I2 + M1 * R1 * R1 + M2 * (L1 * L1 + R2 * R2 + 2.0 * L1 * R2 * c2);
    let m12 = I2 + M2 * (R2 * R2 + L1 * R2 * c2);
    let m22 = I2 + M2 * R2 * R2;
    let c = [
        -M2 * L1 * R2 * s2 * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
        M2 * L1 * R2 * s2 * qd[0] * qd[0],
    ];
    let s12 = (q[0] + q[1]).sin();
    let g = [
        GRAV * q[0].sin() * (M1 * R1 + M2 * L1) + GRAV * M2 * R2 * s12,
        GRAV * M2 * R2 * s12,
    ];
    ([[m11, m12], [m12, m22]], c, g)
}

fn assert_close(what: &str, got: f64, want: f64) {
    let rel = (got - want).abs() / want.abs().max(1e-300);
    assert!(
        rel <= 1e-12 || (got - want).abs() <= 1e-15,
        "{what}: got {got}, want {want} (relative error {rel:e})"
    );
}

#[test]
fn derive_without_model_prints_the_lecture_two_link_arm() {
    let out = stdout_of(&["derive"]);
    for line in [
        "two_link_arm: 2 links, relative joint angles, θ₁ from the −y axis, gravity along −y",
        "M₁₁ = I₁ + I₂ + m₁·r₁² + m₂·(l₁² + r₂² + 2·l₁·r₂·cos(θ₂))",
        "M₁₂ = M₂₁ = I₂ + m₂·(r₂² + l₁·r₂·cos(θ₂))",
        "M₂₂ = I₂ + m₂·r₂²",
        "C₁ = −2·l₁·m₂·r₂·sin(θ₂)·θ̇₁·θ̇₂ − l₁·m₂·r₂·sin(θ₂)·θ̇₂²",
        "C₂ = l₁·m₂·r₂·sin(θ₂)·θ̇₁²",
        "G₁ = g·sin(θ₁)·(m₁·r₁ + l₁·m₂) + g·m₂·r₂·sin(θ₁ + θ₂)",
        "G₂ = g·m₂·r₂·sin(θ₁ + θ₂)",
    ] {
        assert!(
            out.lines().any(|l| l == line),
            "missing line {line:?} in:\n{out}"
        );
    }
    // No damping in the lecture's arm, so no D lines.
    assert!(!out.lines().any(|l| l.starts_with("D₁")), "{out}");
}

#[test]
fn derive_shipped_models_by_name() {
    let out = stdout_of(&["derive", "double_pendulum"]);
    assert!(out.contains("absolute link angles"), "{out}");
    assert!(
        out.lines()
            .any(|l| l == "M₁₂ = M₂₁ = l₁·m₂·r₂·cos(θ₁ − θ₂)"),
        "{out}"
    );
    let out = stdout_of(&["derive", "three_link"]);
    assert!(out.contains("three_link_arm: 3 links"), "{out}");
    assert!(out.lines().any(|l| l.starts_with("M₃₃ = ")), "{out}");
}

#[test]
fn derive_numeric_and_latex() {
    let out = stdout_of(&["derive", "two_link", "--numeric"]);
    assert!(out.contains("with g = 9.81 m/s², m₁ = 2.1 kg"), "{out}");
    assert!(out.lines().any(|l| l == "M₂₂ = 0.1605480285"), "{out}");

    let out = stdout_of(&["derive", "--format", "latex"]);
    let doc = from_line(&out, |l| l.starts_with('%'));
    assert!(doc.contains("\\begin{aligned}"), "{doc}");
    assert!(doc.trim_end().ends_with("\\end{aligned}"), "{doc}");
}

#[test]
fn derive_json_has_the_documented_keys_and_values() {
    let out = stdout_of(&["derive", "two_link", "--format", "json"]);
    let doc = from_line(&out, |l| l == "{");
    let v: Value = serde_json::from_str(&doc).expect("valid JSON");
    assert_eq!(v["model"], "two_link_arm");
    assert_eq!(v["q"], serde_json::json!(["q1", "q2"]));
    assert_eq!(v["qd"], serde_json::json!(["qd1", "qd2"]));
    assert_eq!(v["qdd"], serde_json::json!(["qdd1", "qdd2"]));
    for key in ["C", "G"] {
        assert_eq!(v[key].as_array().map(Vec::len), Some(2), "{key}");
    }
    let m = v["M"].as_array().expect("M is an array");
    assert_eq!(m.len(), 2);
    assert!(m.iter().all(|row| row.as_array().map(Vec::len) == Some(2)));
    assert!(v["T"].is_string() && v["U"].is_string());
    assert_eq!(v["G"][1], "g*m2*r2*sin(q1 + q2)");

    let params = v["parameters"].as_array().expect("parameters");
    for p in params {
        assert!(p["symbol"].is_string() && p["quantity"].is_string() && p["value"].is_f64());
    }
    let find = |s: &str| {
        params
            .iter()
            .find(|p| p["symbol"] == s)
            .unwrap_or_else(|| panic!("no parameter {s}"))
    };
    assert_eq!(find("m2")["value"].as_f64(), Some(1.65));
    assert_eq!(find("m2")["link"].as_u64(), Some(2));
    assert_eq!(find("m2")["quantity"], "mass");
    assert_eq!(find("r1")["value"].as_f64(), Some(0.1692));
    assert_eq!(find("r1")["link"].as_u64(), Some(1));
    assert_eq!(find("g")["value"].as_f64(), Some(9.81));
    assert!(find("g").get("link").is_none(), "gravity has no link");
}

#[test]
fn derive_sympy_script_runs_and_matches_the_closed_form() {
    if !python_peer_or_skip("sympy", "sympy", "the SymPy-script check runs") {
        return;
    }
    let out = stdout_of(&["derive", "--format", "sympy"]);
    let script = from_line(&out, |l| l.starts_with("# "));
    let (q, qd, qdd) = ([0.3, -0.7], [1.1, 0.4], [-0.5, 2.0]);
    let (m, c, g) = two_link_closed_form(q, qd);
    let tau: Vec<f64> = (0..2)
        .map(|j| m[j][0] * qdd[0] + m[j][1] * qdd[1] + c[j] + g[j])
        .collect();
    let check = format!(
        r#"
state = {{q1: {q0:?}, q2: {q1:?}, qd1: {qd0:?}, qd2: {qd1:?}, qdd1: {qdd0:?}, qdd2: {qdd1:?}}}
subs = dict(values)
subs.update(state)
def close(name, expr, want):
    got = float(expr.subs(subs))
    assert abs(got - want) <= 1e-12 * max(abs(want), 1e-300), (name, got, want)
close("M11", M[0, 0], {m00:?})
close("M12", M[0, 1], {m01:?})
close("M21", M[1, 0], {m01:?})
close("M22", M[1, 1], {m11:?})
close("C1", C[0], {c0:?})
close("C2", C[1], {c1:?})
close("G1", G[0], {g0:?})
close("G2", G[1], {g1:?})
close("Q1", Q[0], {t0:?})
close("Q2", Q[1], {t1:?})
assert D.subs(subs) == Matrix([0, 0])
print("sympy check ok")
"#,
        q0 = q[0],
        q1 = q[1],
        qd0 = qd[0],
        qd1 = qd[1],
        qdd0 = qdd[0],
        qdd1 = qdd[1],
        m00 = m[0][0],
        m01 = m[0][1],
        m11 = m[1][1],
        c0 = c[0],
        c1 = c[1],
        g0 = g[0],
        g1 = g[1],
        t0 = tau[0],
        t1 = tau[1],
    );
    let mut child = StdCommand::new("python3")
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run python3");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all((script.clone() + check.as_str()).as_bytes())
        .expect("write the script");
    let out = child.wait_with_output().expect("python3 finishes");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.contains("sympy check ok"),
        "python3 failed:\n{stderr}\nscript:\n{script}"
    );
}

#[test]
fn eval_two_link_matches_the_closed_form() {
    let (q, qd, qdd) = ([0.3, -0.7], [1.1, 0.4], [-0.5, 2.0]);
    let input = format!("{}\n", serde_json::json!({"q": q, "qd": qd, "qdd": qdd}));
    let out = armdyn()
        .args(["eval", "two_link"])
        .write_stdin(input)
        .assert()
        .success()
        .get_output()
        .clone();
    let answers = json_lines(&String::from_utf8(out.stdout).expect("UTF-8"));
    assert_eq!(answers.len(), 1);
    let a = &answers[0];
    let mut keys: Vec<&String> = a.as_object().expect("object").keys().collect();
    keys.sort();
    assert_eq!(keys, ["C", "D", "G", "M", "tau"]);

    let (m, c, g) = two_link_closed_form(q, qd);
    for j in 0..2 {
        let row = floats(&a["M"][j]);
        assert_eq!(row.len(), 2);
        for k in 0..2 {
            assert_close(&format!("M{}{}", j + 1, k + 1), row[k], m[j][k]);
        }
    }
    let (got_c, got_g, got_d, got_tau) = (
        floats(&a["C"]),
        floats(&a["G"]),
        floats(&a["D"]),
        floats(&a["tau"]),
    );
    for j in 0..2 {
        assert_close(&format!("C{}", j + 1), got_c[j], c[j]);
        assert_close(&format!("G{}", j + 1), got_g[j], g[j]);
        assert_eq!(got_d[j], 0.0);
        let tau = m[j][0] * qdd[0] + m[j][1] * qdd[1] + c[j] + g[j];
        assert_close(&format!("tau{}", j + 1), got_tau[j], tau);
    }
}

/// A zero that comes out of `b·q̇` with b = 0 and q̇ < 0 is `-0.0` in IEEE arithmetic; the
/// answer writes it as `0.0`.
#[test]
fn eval_writes_no_negative_zeros() {
    let out = armdyn()
        .args(["eval", "two_link"])
        .write_stdin("{\"q\": [0, 0], \"qd\": [-1.5, -0.5], \"qdd\": [0, 0]}\n")
        .assert()
        .success()
        .get_output()
        .clone();
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    assert!(text.contains("\"D\":[0.0,0.0]"), "{text}");
    assert!(!text.contains("-0.0,") && !text.contains("-0.0]"), "{text}");
}

/// `--numeric` prints coefficients to 12 significant digits, not with the rounding noise of
/// the products of the model's values.
#[test]
fn derive_numeric_prints_readable_coefficients() {
    let out = stdout_of(&["derive", "two_link", "--numeric"]);
    // m₂ l₁ r₂ = 1.65 · 0.3384 · 0.2277 = 0.127138572, and
    // I₁ + I₂ + m₁r₁² + m₂(l₁² + r₂²) = 0.4346171965 (exactly, in decimals; in binary
    // floating point the sum is 0.43461719649999997).
    assert!(
        out.contains("M₁₁ = 0.4346171965 + 0.254277144·cos(θ₂)"),
        "{out}"
    );
    assert!(out.contains("0.127138572·sin(θ₂)"), "{out}");
    for token in out.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        let digits = token.trim_start_matches(['0', '.']).replace('.', "");
        assert!(
            digits.len() <= 12,
            "`{token}` has more than 12 significant digits:\n{out}"
        );
    }
}

#[test]
fn eval_reports_bad_lines_and_answers_the_others() {
    let input = "{\"q\": [0.3, -0.7], \"qd\": [1.1, 0.4], \"qdd\": [-0.5, 2.0]}\n\
                 {\"q\": [0.3], \"qd\": [1.1, 0.4], \"qdd\": [-0.5, 2.0]}\n\
                 \n\
                 {\"q\": [0, 0], \"qd\": [0, 0], \"qdd\": [0, 0]}\n";
    let out = armdyn()
        .args(["eval", "two_link"])
        .write_stdin(input)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "armdyn: error: line 2, column 2: `q` has 1 entries, but the model has 2 joints",
        ))
        .get_output()
        .clone();
    let stdout = String::from_utf8(out.stdout).expect("UTF-8");
    let answers = json_lines(&stdout);
    assert_eq!(answers.len(), 2, "{stdout}");
    // At rest and hanging straight down, nothing acts.
    assert_eq!(floats(&answers[1]["tau"]), [0.0, 0.0]);
    let stderr = String::from_utf8(out.stderr).expect("UTF-8");
    assert!(
        !stderr.contains("line 1:") && !stderr.contains("line 4:"),
        "{stderr}"
    );
}

#[test]
fn eval_rejects_each_kind_of_bad_line() {
    let lines = [
        r#"{"q": [0.1], "qd": [0.0], "qdd": [0.0]}"#,
        "not json",
        r#"{"q": [0.1], "qd": [0.0]}"#,
        r#"{"q": [0.1], "qd": [0.0], "qdd": [0.0], "extra": 1}"#,
        r#"{"q": ["a"], "qd": [0.0], "qdd": [0.0]}"#,
        r#"[[0.1], [0.0], [0.0]]"#,
        r#"{"q": [0.1], "qd": [0.0], "qdd": [0.0]"#,
        r#"{"q": [0.1], "qd": [0.0], "qdd": [0.0]}"#,
    ];
    let out = armdyn()
        .args(["eval", "one_link"])
        .write_stdin(lines.join("\n") + "\n")
        .assert()
        .code(1)
        .get_output()
        .clone();
    assert_eq!(
        json_lines(&String::from_utf8(out.stdout).expect("UTF-8")).len(),
        2
    );
    let stderr = String::from_utf8(out.stderr).expect("UTF-8");
    for (n, what) in [
        (2, "expected a JSON object"),
        (3, "missing field `qdd`"),
        (4, "unknown field `extra`"),
        (5, "invalid type: string \"a\""),
        (6, "expected a JSON object"),
        (7, "invalid JSON"),
    ] {
        assert!(
            stderr.lines().any(
                |l| l.starts_with(&format!("armdyn: error: line {n}, column ")) && l.contains(what)
            ),
            "line {n} ({what}) not reported in:\n{stderr}"
        );
    }
    assert!(
        !stderr.contains("line 1:") && !stderr.contains("line 8:"),
        "{stderr}"
    );
}

/// A one-link model with unit damping, where `damping = b·q̇` passes q̇ through unchanged.
const DAMPED: &str = "name = \"damped\"\n\
                      [[links]]\n\
                      mass = 1.0\n\
                      length = 1.0\n\
                      shape = \"rod\"\n\
                      damping = 1.0\n";

#[test]
fn eval_keeps_full_double_precision() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("damped.toml");
    std::fs::write(&path, DAMPED).expect("write model");
    let rates = [
        0.1 + 0.2,
        0.1,
        1.0 / 3.0,
        -2.0f64.sqrt(),
        5e-324,
        2.2250738585072014e-308,
        1.7976931348623157e300,
        123456789.12345679,
    ];
    let input: String = rates
        .iter()
        .map(|r| {
            format!(
                "{}\n",
                serde_json::json!({"q": [0.5], "qd": [r], "qdd": [0.0]})
            )
        })
        .collect();
    assert!(input.contains("0.30000000000000004"));
    let out = armdyn()
        .args(["eval", path.to_str().expect("UTF-8 path")])
        .write_stdin(input)
        .assert()
        .success()
        .get_output()
        .clone();
    let stdout = String::from_utf8(out.stdout).expect("UTF-8");
    let answers = json_lines(&stdout);
    assert_eq!(answers.len(), rates.len());
    for (a, r) in answers.iter().zip(rates) {
        let d = floats(&a["D"])[0];
        assert_eq!(d.to_bits(), r.to_bits(), "damping {d} for q̇ = {r}");
    }
    assert!(stdout.contains("0.30000000000000004"), "{stdout}");
}

#[test]
fn models_lists_the_shipped_models() {
    let out = stdout_of(&["models"]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 11, "{out}");
    // The planar arms, then the spatial chains with their joint types and sources.
    for (line, (name, joints, types, start)) in lines[7..].iter().zip([
        ("human_arm", "4 joints", "RRRR", "Human right arm in 3-D, segments from de Leva (1996)"),
        ("scara", "4 joints", "RRPR", "SCARA (RRPR) with the Adept Cobra 600's standard DH table"),
        ("puma560", "6 joints", "RRRRRR", "Unimation PUMA 560: modified (Craig) DH table and inertial parameters of Armstrong, Khatib & Burdick (1986)"),
        ("ur5", "6 joints", "RRRRRR", "Universal Robots UR5 (CB3): Universal Robots' standard DH table"),
    ]) {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[0], name, "{line}");
        assert_eq!(words[1..3].join(" "), joints, "{line}");
        assert_eq!(words[3], types, "{line}");
        assert!(words[4..].join(" ").starts_with(start), "{line}");
    }
    for (line, (name, links, angles, start)) in lines.iter().zip([
        ("one_link", "1 link", "relative", "One-link arm:"),
        ("two_link", "2 links", "relative", "Two-link arm:"),
        ("three_link", "3 links", "relative", "Three-link arm:"),
        ("double_pendulum", "2 links", "absolute", "Double pendulum:"),
        (
            "uno_1989",
            "2 links",
            "relative",
            "Two-link arm for the minimum torque-change",
        ),
        (
            "arm26",
            "2 links",
            "relative",
            "MotorNet's RigidTendonArm26:",
        ),
        (
            "arm26_paths",
            "2 links",
            "relative",
            "OpenSim's Arm26 as a planar arm",
        ),
    ]) {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[0], name, "{line}");
        assert_eq!(words[1..3].join(" "), links, "{line}");
        assert_eq!(words[3], angles, "{line}");
        assert!(words[4..].join(" ").starts_with(start), "{line}");
    }
}

#[test]
fn bad_model_file_names_file_line_column_and_field() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "[[links]]\nmass = -1\nlength = 0.5\nshape = \"rod\"\n\n[[links]]\nmass = 1\nlength = -2\nshape = \"rod\"\n",
    )
    .expect("write model");
    let shown = path.display().to_string();
    for command in ["derive", "eval"] {
        armdyn()
            .args([command, &shown])
            .assert()
            .code(2)
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains(format!(
                "armdyn: error: {shown}:2:8: links[1].mass must be > 0 kg, got -1"
            )))
            .stderr(predicate::str::contains(format!(
                "armdyn: error: {shown}:8:10: links[2].length"
            )));
    }
}

/// A chain of `n` rod links as a model file.
fn chain_toml(n: usize) -> String {
    "[[links]]\nmass = 1\nlength = 0.5\nshape = \"rod\"\n".repeat(n)
}

/// A derivation above the bound is refused at once, before any work (and before waiting for
/// Symbolica), with the estimate and the flags that raise the bound.
#[test]
fn large_derivations_are_refused_with_an_estimate_unless_the_bound_is_raised() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("long_chain.toml");
    std::fs::write(&path, chain_toml(21)).expect("write model");
    let shown = path.display().to_string();
    for command in ["derive", "eval", "codegen"] {
        armdyn()
            .args([command, &shown])
            .env("ARMDYN_LOCK_TIMEOUT", "0")
            .assert()
            .code(2)
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains(
                "armdyn: error: cannot derive `long_chain`: model `long_chain` has 21 links, \
                 more than the bound of 20: its derivation would take about",
            ))
            .stderr(predicate::str::contains(
                "give --max-links 21 or --force to derive it anyway",
            ))
            .stderr(predicate::str::contains("waiting for Symbolica").not());
    }
    // A lower bound refuses a small model too; the bound must be at least 1.
    std::fs::write(&path, chain_toml(3)).expect("write model");
    armdyn()
        .args(["derive", &shown, "--max-links", "2"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "has 3 links, more than the bound of 2",
        ));
    armdyn()
        .args(["derive", &shown, "--max-links", "0"])
        .assert()
        .code(2);
    armdyn()
        .args(["derive", &shown, "--max-links", "3", "--force"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("cannot be used with"));
    // Within the bound: derived, and without a progress bar when stderr is not a terminal.
    for flags in [&["--max-links", "3"][..], &["--force"][..]] {
        armdyn()
            .args(["derive", &shown])
            .args(flags)
            .assert()
            .success()
            .stdout(predicate::str::contains("M₃₃ = "))
            .stderr(predicate::str::contains("deriving").not());
    }
}

#[test]
fn unknown_model_name_lists_the_shipped_names() {
    armdyn()
        .args(["derive", "four_link"])
        .assert()
        .code(2)
        .stderr(predicate::str::starts_with("armdyn: error: "))
        .stderr(predicate::str::contains(
            "one_link, two_link, three_link, double_pendulum, uno_1989, arm26",
        ));
}

#[test]
fn usage_errors_exit_2() {
    armdyn()
        .args(["derive", "--format", "xml"])
        .assert()
        .code(2);
    armdyn().arg("eval").assert().code(2);
    armdyn().arg("frobnicate").assert().code(2);
}

#[test]
fn a_file_wins_over_a_shipped_name() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("two_link"),
        "name = \"local\"\n[[links]]\nmass = 1.0\nlength = 1.0\nshape = \"point\"\n",
    )
    .expect("write model");
    let out = armdyn()
        .current_dir(dir.path())
        .args(["derive", "two_link"])
        .assert()
        .success()
        .get_output()
        .clone();
    let stdout = String::from_utf8(out.stdout).expect("UTF-8");
    assert!(stdout.contains("local: 1 link,"), "{stdout}");
}

#[test]
fn help_states_the_conventions() {
    let out = stdout_of(&["--help"]);
    for text in ["vertical plane", "−y", "negative y-axis", "radians"] {
        assert!(out.contains(text), "{text:?} not in:\n{out}");
    }
    let out = stdout_of(&["derive", "--help"]);
    assert!(out.contains("unicode") && out.contains("sympy") && out.contains("--numeric"));
}

#[cfg(unix)]
fn assert_quiet_end(status: std::process::ExitStatus, stderr: &str) {
    use std::os::unix::process::ExitStatusExt;
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        status.success() || status.signal() == Some(libc_sigpipe()),
        "{status:?}: {stderr}"
    );
}

#[cfg(not(unix))]
fn assert_quiet_end(status: std::process::ExitStatus, stderr: &str) {
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(status.success(), "{status:?}: {stderr}");
}

#[cfg(unix)]
fn libc_sigpipe() -> i32 {
    13
}

fn read_stderr(child: &mut std::process::Child) -> String {
    let mut s = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut s)
        .expect("read stderr");
    s
}

#[test]
fn derive_into_a_closed_pipe_does_not_panic() {
    // As `armdyn derive | head -1`: read one line, then close the pipe.
    let mut child = StdCommand::new(BIN)
        .args(["derive", "three_link"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn armdyn");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("read a line");
    assert!(!first.is_empty());
    let stderr = read_stderr(&mut child);
    assert_quiet_end(child.wait().expect("armdyn ends"), &stderr);

    // The pipe closed before anything is written.
    let mut child = StdCommand::new(BIN)
        .args(["derive", "--format", "json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn armdyn");
    drop(child.stdout.take());
    let stderr = read_stderr(&mut child);
    assert_quiet_end(child.wait().expect("armdyn ends"), &stderr);
}

#[test]
fn eval_into_a_closed_pipe_does_not_panic() {
    let mut child = StdCommand::new(BIN)
        .args(["eval", "two_link"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn armdyn");
    let mut stdin = child.stdin.take().expect("stdin");
    // Far more output than a pipe holds.
    let feeder = std::thread::spawn(move || {
        let line = "{\"q\": [0.3, -0.7], \"qd\": [1.1, 0.4], \"qdd\": [-0.5, 2.0]}\n";
        for _ in 0..5000 {
            if stdin.write_all(line.as_bytes()).is_err() {
                break;
            }
        }
    });
    let mut reader = BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    while !line.starts_with('{') {
        line.clear();
        assert!(reader.read_line(&mut line).expect("read a line") > 0);
    }
    drop(reader);
    let stderr = read_stderr(&mut child);
    assert_quiet_end(child.wait().expect("armdyn ends"), &stderr);
    feeder.join().expect("feeder");
}

#[test]
fn codegen_writes_the_same_module_as_the_generated_crate() {
    // From the workspace root, `models/two_link.toml` names the file as build.rs does.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = armdyn()
        .current_dir(&root)
        .args([
            "codegen",
            "models/two_link.toml",
            "--runtime-path",
            "::armdyn_runtime",
        ])
        .assert()
        .success()
        .get_output()
        .clone();
    let text = String::from_utf8(out.stdout).unwrap();
    let committed = std::fs::read_to_string(root.join("generated/committed/two_link.rs")).unwrap();
    assert_eq!(text, committed, "armdyn codegen and build.rs disagree");
}

#[test]
fn codegen_of_spatial_chains_writes_the_generated_crates_modules() {
    // A [[joints]] file, a DH file, a shipped name and a URDF file's chain, byte for byte the
    // modules build.rs writes (and commits). (The shipped human arm has muscles: its module is
    // two committed files, checked in derive_muscles.rs.)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (args, stem) in [
        (vec!["models/ur5.toml"], "ur5"),
        (vec!["models/scara.toml"], "scara"),
        (vec!["puma560"], "puma560"),
        (
            vec![
                "crates/model/tests/data/panda.urdf",
                "--tip",
                "panda_hand_tcp",
            ],
            "panda",
        ),
    ] {
        let out = armdyn()
            .current_dir(&root)
            .arg("codegen")
            .args(&args)
            .args(["--runtime-path", "::armdyn_runtime"])
            .assert()
            .success()
            .get_output()
            .clone();
        let text = String::from_utf8(out.stdout).unwrap();
        let committed =
            std::fs::read_to_string(root.join(format!("generated/committed/{stem}.rs"))).unwrap();
        assert!(
            text == committed,
            "armdyn codegen {args:?} and build.rs disagree"
        );
    }
    // Constants: no parameter struct, the values folded in; a chain selection on a TOML file
    // is refused.
    let out = armdyn()
        .args(["codegen", "ur5", "--constants"])
        .assert()
        .success()
        .get_output()
        .clone();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("pub struct Ur5<T = f64>"), "{text}");
    assert!(text.contains("::armdyn::runtime::TipPose<T, 6>"), "{text}");
    assert!(
        !text.contains("Ur5Params"),
        "constants mode has no parameter struct"
    );
    armdyn()
        .args(["codegen", "ur5", "--tip", "wrist_3_link"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--root and --tip select a chain of a URDF file",
        ));
}

#[test]
fn codegen_regressor_is_the_generated_crates() {
    // `--regressor` writes the committed regressor modules byte for byte; a planar arm with
    // absolute angles has no regressor in the joint coordinates, and constants mean nothing.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (model, stem) in [("models/two_link.toml", "two_link"), ("ur5", "ur5")] {
        let out = armdyn()
            .current_dir(&root)
            .args([
                "codegen",
                model,
                "--regressor",
                "--runtime-path",
                "::armdyn_runtime",
            ])
            .assert()
            .success()
            .get_output()
            .clone();
        let text = String::from_utf8(out.stdout).unwrap();
        let committed =
            std::fs::read_to_string(root.join(format!("generated/committed/regressor_{stem}.rs")))
                .unwrap();
        assert!(
            text == committed,
            "armdyn codegen {model} --regressor and build.rs disagree"
        );
    }
    armdyn()
        .args(["codegen", "double_pendulum", "--regressor"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--regressor: model `double_pendulum`: identification needs relative angles",
        ));
    armdyn()
        .args(["codegen", "ur5", "--regressor", "--constants"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("cannot be used with"));
}

#[test]
fn codegen_to_a_file_with_constants_and_a_bad_type_name() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("arm.rs");
    armdyn()
        .args(["codegen", "one_link", "--constants", "-o"])
        .arg(&file)
        .assert()
        .success();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.starts_with("// @generated by armdyn"));
    assert!(text.contains("pub struct OneLinkArm<T = f64>"));
    assert!(
        !text.contains("OneLinkArmParams"),
        "constants mode has no parameter struct"
    );
    // m g r = 1.65 · 9.81 · 0.5, folded in.
    assert!(
        text.contains(&format!("{}f64", 1.65 * 9.81 * 0.5)),
        "{text}"
    );
    armdyn()
        .args(["codegen", "one_link", "--type-name", "not an ident"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--type-name `not an ident` is not a valid identifier",
        ));
    // A keyword is refused before the derivation, not after it as code that does not parse.
    for keyword in ["Self", "type", "gen"] {
        armdyn()
            .args(["codegen", "one_link", "--type-name", keyword])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(format!(
                "--type-name `{keyword}` is a Rust keyword and cannot be used as a name"
            )))
            .stderr(predicate::str::contains("does not parse").not());
    }
}
