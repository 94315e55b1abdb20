//! `armdyn derive` and `armdyn eval` on spatial chains (URDF files and `[[joints]]` model
//! files), answered by the structured engine (the canonical form for small chains): the printed forms, the JSON
//! lines of `eval` against the runtime's reference RNEA and the model's forward kinematics,
//! and the errors of bad arguments.

use std::path::PathBuf;

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::spatial::SpatialChain;
use assert_cmd::Command;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

fn data(file: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../model/tests/data")
        .join(file)
        .display()
        .to_string()
}

fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .write_stdin(stdin)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

const CHAIN: &str = r#"
name = "rrp"
gravity = [0.0, 0.0, -9.81]
[[joints]]
name = "waist"
type = "revolute"
axis = [0, 0, 1]
origin = { xyz = [0, 0, 0.3] }
damping = 0.1
[joints.link]
name = "turret"
mass = 2.0
com = [0.0, 0.0, 0.1]
inertia = { ixx = 0.02, iyy = 0.02, izz = 0.01 }
[[joints]]
name = "shoulder"
type = "revolute"
axis = [0, 1, 0]
origin = { xyz = [0, 0, 0.2], rpy = [0, 0, "pi/2"] }
[joints.link]
name = "boom"
mass = 1.5
com = [0.2, 0.0, 0.0]
inertia = { ixx = 0.001, iyy = 0.02, izz = 0.02 }
[[joints]]
name = "slide"
type = "prismatic"
axis = [1, 0, 0]
origin = { xyz = [0.4, 0, 0] }
[joints.link]
name = "rod"
mass = 0.5
com = [0.1, 0.0, 0.0]
inertia = { ixx = 0.0001, iyy = 0.002, izz = 0.002 }
"#;

fn chain_file() -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    std::io::Write::write_all(&mut f, CHAIN.as_bytes()).unwrap();
    f
}

/// The runtime's reference chain of a model (fixed joints merged).
fn reference<const N: usize>(model: &SpatialModel) -> SpatialChain<f64, N> {
    SpatialChain::from_model(model).unwrap_or_else(|e| panic!("{e}"))
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        x => vec![x.as_f64().unwrap()],
    }
}

#[track_caller]
fn close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (a, b) in got.iter().zip(want) {
        assert!(
            (a - b).abs() <= 1e-10 * scale,
            "{what}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn eval_of_a_urdf_answers_the_reference_dynamics_and_the_tip() {
    let path = data("scara.urdf");
    let model = import_file(path.as_ref(), &Selection::default())
        .unwrap()
        .model;
    let chain = reference::<4>(&model);
    let states = [
        (
            [0.3, -1.2, 0.05, 2.0],
            [0.5, -0.4, 0.1, 1.0],
            [1.0, 2.0, -0.5, 0.3],
        ),
        (
            [-2.0, 0.7, 0.12, -0.4],
            [0.0, 1.5, -0.2, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ),
    ];
    let input: String = states
        .iter()
        .map(|(q, qd, qdd)| format!("{{\"q\": {q:?}, \"qd\": {qd:?}, \"qdd\": {qdd:?}}}\n"))
        .collect();
    let (code, out, err) = run(&["eval", &path], &input);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2);
    for (line, (q, qd, qdd)) in lines.iter().zip(&states) {
        // The keys in the planar answer's order, the tip last.
        let keys: Vec<&str> = ["\"M\"", "\"C\"", "\"G\"", "\"D\"", "\"tau\"", "\"tip\""]
            .into_iter()
            .collect();
        let at: Vec<usize> = keys.iter().map(|k| line.find(k).unwrap()).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{line}");
        let v: Value = serde_json::from_str(line).unwrap();
        let (q, qd, qdd) = (
            SVector::<f64, 4>::from(*q),
            SVector::<f64, 4>::from(*qd),
            SVector::<f64, 4>::from(*qdd),
        );
        // Row-major M; the reference's is symmetric, so column-major reads the same.
        close("M", &numbers(&v["M"]), chain.mass_matrix(&q).as_slice());
        close("C", &numbers(&v["C"]), chain.coriolis(&q, &qd).as_slice());
        close("G", &numbers(&v["G"]), chain.gravity(&q).as_slice());
        close("D", &numbers(&v["D"]), chain.damping(&qd).as_slice());
        close(
            "tau",
            &numbers(&v["tau"]),
            chain.inverse_dynamics(&q, &qd, &qdd).as_slice(),
        );
        let tip = model.tip_pose(q.as_slice()).translation.vector;
        close("tip", &numbers(&v["tip"]), tip.as_slice());
    }
}

#[test]
fn eval_reports_bad_lines_and_answers_the_others() {
    let path = data("scara.urdf");
    let input = "{\"q\": [0, 0, 0], \"qd\": [0, 0, 0, 0], \"qdd\": [0, 0, 0, 0]}\n\
                 {\"q\": [0, 0, 0.1, 0], \"qd\": [0, 0, 0, 0], \"qdd\": [0, 0, 0, 0]}\n\
                 {\"q\": [2e6, 0, 0.1, 0], \"qd\": [0, 0, 0, 0], \"qdd\": [0, 0, 0, 0]}\n";
    let (code, out, err) = run(&["eval", &path], input);
    assert_eq!(code, 1);
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(
        err.contains("line 1, column 2: `q` has 3 entries, but the model has 4 joints"),
        "{err}"
    );
    assert!(
        err.contains("line 3, column 2: `q`[0] = ") && err.contains("is beyond ±"),
        "{err}"
    );
    // A prismatic coordinate is a length, not an angle: no angle bound.
    let far = "{\"q\": [0, 0, 2e6, 0], \"qd\": [0, 0, 0, 0], \"qdd\": [0, 0, 0, 0]}\n";
    let (code, out, err) = run(&["eval", &path], far);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1);
}

#[test]
fn derive_prints_small_chains_in_full_and_large_ones_as_a_summary() {
    let file = chain_file();
    let path = file.path().display().to_string();
    let (code, out, err) = run(&["derive", &path], "");
    assert_eq!(code, 0, "{err}");
    // Up to three joints: the canonical Euler–Lagrange form, printed as the lectures print
    // the planar arms.
    let model = SpatialModel::from_file(file.path()).unwrap();
    let canonical = armdyn_symbolic::spatial::derive_spatial(
        &model,
        &armdyn_symbolic::spatial::SpatialOptions::default(),
    )
    .unwrap();
    assert_eq!(
        out,
        armdyn_symbolic::spatial::render_spatial(
            &canonical,
            armdyn_symbolic::equations::Format::Unicode,
            false
        )
    );
    assert!(
        out.starts_with("rrp: 3 joints (revolute, revolute, prismatic)"),
        "{out}"
    );
    assert!(out.contains("\nM₁₁ = ") && out.contains("\nG₃ = ") && out.contains("\nD₁ = "));
    assert!(out.contains("G₃ = −g·m₃·sin(q₂)"), "{out}");
    // Lengths symbolic: the origin translations become symbols of the equations.
    let (code, out, _) = run(&["derive", &path, "--symbolic-lengths"], "");
    assert_eq!(code, 0);
    assert!(out.contains("p₁𝓏") && out.contains("p₃ₓ"), "{out}");
    // General axes in two joints do not fit the exact canonical coefficients: a note, and the
    // structured recursive Newton–Euler listing instead.
    let general = CHAIN
        .replace("axis = [0, 0, 1]", "axis = [0.3, 0.4, 0.866]")
        .replace("axis = [0, 1, 0]", "axis = [0.6, 0.8, 0.1]");
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    std::io::Write::write_all(&mut f, general.as_bytes()).unwrap();
    let (code, out, err) = run(&["derive", &f.path().display().to_string()], "");
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("too large for the canonical form"), "{err}");
    let model = SpatialModel::from_file(f.path()).unwrap();
    let d = armdyn_spatial::derive(&model, &armdyn_spatial::Options::default()).unwrap();
    assert_eq!(out, armdyn_spatial::to_unicode(&d));
    // The UR5 (6 joints): a summary with the sizes and where the full form is.
    let (code, out, err) = run(&["derive", &data("ur5.urdf"), "--tip", "tool0"], "");
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("ur5: spatial chain of 6 joints (6 revolute, 0 prismatic)"),
        "{out}"
    );
    let ur5 = import_file(
        data("ur5.urdf").as_ref(),
        &Selection {
            root: None,
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    let d = armdyn_spatial::derive(&ur5, &armdyn_spatial::Options::default()).unwrap();
    let mcg = d.count(&[
        armdyn_spatial::Output::M,
        armdyn_spatial::Output::C,
        armdyn_spatial::Output::G,
    ]);
    assert!(out.contains("\n  M, C, G "), "{out}");
    assert!(out.contains(&mcg.to_string()), "{out}");
    assert!(out.contains("--format json|latex|sympy"), "{out}");
    assert!(
        !out.contains("M₁₁ ="),
        "the summary does not list the entries"
    );
    // Shipped spatial models by name: the 4-joint human arm as a summary, eval of the SCARA.
    let (code, out, err) = run(&["derive", "human_arm"], "");
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("spatial chain of 4 joints"), "{out}");
    assert!(out.contains("--format json|latex|sympy"), "{out}");
    let (code, out, err) = run(
        &["eval", "scara"],
        "{\"q\": [0.1, 0.2, 0.05, 0.3], \"qd\": [0, 0, 0, 0], \"qdd\": [0, 0, 0, 0]}\n",
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(numbers(&v["tip"]).len(), 3);
    assert_eq!(numbers(&v["M"]).len(), 16);
}

#[test]
fn derive_json_latex_and_sympy_of_a_urdf() {
    let path = data("scara.urdf");
    let (code, out, err) = run(&["derive", &path, "--format", "json"], "");
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["outputs"]["M"].as_array().unwrap().len(), 4);
    assert_eq!(v["joints"][2]["type"], "prismatic");
    assert_eq!(v["parameters"][0]["name"], "g");
    assert_eq!(v["parameters"][0]["value"].as_f64(), Some(9.81));
    assert!(v["operation_counts"]["MCG"]["total"].as_u64().unwrap() > 0);
    let (code, out, _) = run(&["derive", &path, "--format", "latex"], "");
    assert_eq!(code, 0);
    assert!(out.contains("\\begin{aligned}") && out.contains("M_{1,1} &= "));
    let (code, out, _) = run(&["derive", &path, "--format", "sympy"], "");
    assert_eq!(code, 0);
    assert!(out.contains("M = Matrix([[") && out.contains("Q = M*qdd + C + G + D"));
    // --numeric: no parameter symbols are left.
    let (code, out, _) = run(&["derive", &path, "--numeric", "--format", "json"], "");
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["parameters"].as_array().unwrap().is_empty());
}

#[test]
fn bad_spatial_arguments_are_errors() {
    // A branching URDF without --tip names its leaves.
    let (code, _, err) = run(&["derive", &data("ur5.urdf")], "");
    assert_eq!(code, 2);
    assert!(
        err.contains("tool0") && err.contains("tip selection"),
        "{err}"
    );
    // A tip that does not exist.
    let (code, _, err) = run(&["eval", &data("ur5.urdf"), "--tip", "nowhere"], "");
    assert_eq!(code, 2);
    assert!(err.contains("nowhere"), "{err}");
    // --tip on a model file, --symbolic-lengths on a planar arm.
    let file = chain_file();
    let (code, _, err) = run(
        &["derive", &file.path().display().to_string(), "--tip", "rod"],
        "",
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("--root and --tip select a chain of a URDF file"),
        "{err}"
    );
    let (code, _, err) = run(&["derive", "two_link", "--symbolic-lengths"], "");
    assert_eq!(code, 2);
    assert!(
        err.contains("--symbolic-lengths applies to spatial chains"),
        "{err}"
    );
    // An invalid spatial model file is reported at its line.
    let bad = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    std::fs::write(bad.path(), CHAIN.replace("mass = 1.5", "mass = -1.5")).unwrap();
    let (code, _, err) = run(&["derive", &bad.path().display().to_string()], "");
    assert_eq!(code, 2);
    assert!(err.contains("mass"), "{err}");
}
