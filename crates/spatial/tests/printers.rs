//! The printers: the Unicode listing and LaTeX of a pendulum against its closed form, and the
//! SymPy script and the JSON expressions of a random chain run by Python and compared with
//! `evaluate`.

use std::io::Write;
use std::process::{Command, Stdio};

use armdyn_model::{
    AnyModel, Inertia, Joint, JointType, Limits, Origin, SpatialLink, SpatialModel,
};
use armdyn_spatial::{Listing, Options, Output, derive, to_json, to_latex, to_sympy, to_unicode};
use serde_json::Value;

const PENDULUM: &str = r#"
name = "pendulum"
gravity = [0.0, 0.0, -9.81]
[[joints]]
name = "hinge"
type = "revolute"
axis = [1, 0, 0]
damping = 0.05
[joints.link]
name = "rod"
mass = 2.0
com = [0.0, 0.0, -0.5]
inertia = { ixx = 0.04, iyy = 0.04, izz = 0.001 }
"#;

fn pendulum() -> SpatialModel {
    match AnyModel::from_toml_str(PENDULUM, "pendulum.toml").unwrap() {
        AnyModel::Spatial(m) => m,
        other => panic!("not spatial: {other:?}"),
    }
}

/// A pendulum about x hanging along −z: M = Iₓₓ + m c𝓏², C = 0, G = −m c𝓏 g sin q, D = b q̇.
#[test]
fn listing_and_latex_of_a_pendulum_are_its_closed_form() {
    let d = derive(&pendulum(), &Options::default()).unwrap();
    assert_eq!(
        to_unicode(&d),
        "pendulum: spatial chain of 1 joint (1 revolute, 0 prismatic), structured recursive Newton–Euler form
τ = M(q)·q̈ + C(q, q̇) + G(q) + D(q̇)
parameters (model values): g = 9.81 m/s², m₁ = 2 kg, c₁𝓏 = −0.5 m, I₁ₓₓ = 0.04 kg·m², I₁ᵧᵧ = 0.04 kg·m², I₁𝓏𝓏 = 0.001 kg·m², b₁ = 0.05 N·m·s/rad
M, C, G: 7 operations (1 addition, 4 multiplications, 1 negation, 1 cos/sin)

x₁ = m₁·c₁𝓏

M₁₁ = I₁ₓₓ + c₁𝓏·x₁

C₁ = 0

G₁ = −x₁·g·sin(q₁)

D₁ = b₁·q̇₁
"
    );
    assert_eq!(
        to_latex(&d),
        "% pendulum: equations of motion (armdyn, structured recursive Newton–Euler form)
\\begin{aligned}
x_{1} &= m_{1} c_{1z} \\\\
M_{1,1} &= I_{1xx} + c_{1z} x_{1} \\\\
C_{1} &= 0 \\\\
G_{1} &= -x_{1} g \\sin\\left(q_{1}\\right) \\\\
D_{1} &= b_{1} \\dot{q}_{1}
\\end{aligned}
"
    );
    // The numbers agree with the closed form.
    let q = 0.7;
    let e = d
        .evaluate(&d.default_parameters(), &[q], &[1.5], &[-2.0])
        .unwrap();
    let m = 0.04 + 2.0 * 0.25;
    let g = 2.0 * 0.5 * 9.81 * q.sin();
    assert!((e.m[(0, 0)] - m).abs() < 1e-15);
    assert!((e.g[0] - g).abs() < 1e-14);
    assert!((e.tau[0] - (m * -2.0 + g + 0.05 * 1.5)).abs() < 1e-13);
}

/// A three-joint chain: a quarter-turn origin, a general axis, a prismatic joint, a full
/// inertia tensor and damping.
fn chain() -> SpatialModel {
    let link = |k: usize, mass: f64, com: [f64; 3], inertia: Inertia| SpatialLink {
        name: format!("l{k}"),
        mass,
        com,
        inertia,
    };
    let joint = |k: usize, kind, origin, axis, damping, link| Joint {
        name: format!("j{k}"),
        kind,
        origin,
        axis,
        damping,
        limits: Limits::default(),
        link,
    };
    let s = 1.0 / 3f64.sqrt();
    let full = Inertia {
        ixx: 0.03,
        iyy: 0.025,
        izz: 0.02,
        ixy: 0.002,
        ixz: -0.001,
        iyz: 0.0015,
    };
    let model = SpatialModel {
        name: "three".into(),
        gravity: [0.0, 0.0, -9.81],
        base: "base".into(),
        joints: vec![
            joint(
                1,
                JointType::Revolute,
                Origin::translation([0.0, 0.0, 0.2]),
                [0.0, 0.0, 1.0],
                0.1,
                link(
                    1,
                    2.0,
                    [0.1, 0.0, 0.05],
                    Inertia::diagonal(0.02, 0.03, 0.025),
                ),
            ),
            joint(
                2,
                JointType::Revolute,
                Origin {
                    xyz: [0.3, 0.0, 0.0],
                    rpy: [std::f64::consts::FRAC_PI_2, 0.0, 0.0],
                },
                [s, s, s],
                0.0,
                link(2, 1.5, [0.15, -0.02, 0.0], full),
            ),
            joint(
                3,
                JointType::Prismatic,
                Origin {
                    xyz: [0.25, 0.1, 0.0],
                    rpy: [0.3, -0.2, 0.5],
                },
                [1.0, 0.0, 0.0],
                0.2,
                link(
                    3,
                    0.8,
                    [0.0, 0.0, -0.1],
                    Inertia::diagonal(0.004, 0.004, 0.002),
                ),
            ),
        ],
        tip: Origin::translation([0.1, 0.0, 0.0]),
    };
    model.validate().unwrap();
    model
}

fn python_with(module: Option<&str>) -> bool {
    let code = module.map_or("pass".to_string(), |m| format!("import {m}"));
    let ok = Command::new("python3")
        .args(["-c", &code])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        // In CI the check must run: a missing Python or SymPy is a broken setup, not a skip.
        let ci = std::env::var("CI").unwrap_or_default();
        assert!(
            ci.is_empty() || ci == "false" || ci == "0",
            "CI={ci} but python3 cannot run `{code}`: install it (python3 -m pip install sympy)"
        );
        println!("note: skipped, `python3 -c '{code}'` fails");
    }
    ok
}

fn run_python(script: &str) -> String {
    let mut child = Command::new("python3")
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(script.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "python failed:\n{}\n--- script ---\n{script}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn state() -> ([f64; 3], [f64; 3], [f64; 3]) {
    ([0.4, -1.1, 0.15], [0.9, -0.3, 0.5], [-1.2, 0.8, 2.1])
}

#[test]
fn sympy_script_gives_the_evaluated_equations() {
    if !python_with(Some("sympy")) {
        return;
    }
    let d = derive(&chain(), &Options::default()).unwrap();
    let (q, qd, qdd) = state();
    // Not the model values: the script's symbols must carry the parameters.
    let params: Vec<f64> = d.default_parameters().iter().map(|p| p * 1.1).collect();
    let e = d.evaluate(&params, &q, &qd, &qdd).unwrap();
    // The symbols rebound to SymPy numbers before the intermediates are defined, so that SymPy
    // evaluates the script's own expressions (a substitution into the nested expressions
    // afterwards takes SymPy minutes).
    let mut bind = String::from("from sympy import Float\n");
    for (p, v) in d.parameters().iter().zip(&params) {
        bind += &format!("{} = Float({v:?})\n", p.name);
    }
    for k in 0..3 {
        bind += &format!(
            "q{0} = Float({1:?})\nqd{0} = Float({2:?})\nqdd{0} = Float({3:?})\n",
            k + 1,
            q[k],
            qd[k],
            qdd[k]
        );
    }
    let script = to_sympy(&d);
    let at = script.find("\nq = Matrix(").expect("the coordinate vector") + 1;
    let check = "import json\nprint(json.dumps({name: [float(x) for x in m] for name, m in \
                 [('M', M), ('C', C), ('G', G), ('D', D), ('Q', Q)]}))\n";
    let out = run_python(&format!("{}{bind}{}{check}", &script[..at], &script[at..]));
    let got: Value = serde_json::from_str(out.trim()).unwrap();
    let compare = |name: &str, want: &[f64]| {
        let v: Vec<f64> = got[name]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(v.len(), want.len(), "{name}");
        for (a, b) in v.iter().zip(want) {
            assert!(
                (a - b).abs() <= 1e-10 * b.abs().max(1.0),
                "{name}: {v:?} vs {want:?}"
            );
        }
    };
    // SymPy's Matrix iterates row-major.
    compare("M", e.m.transpose().as_slice());
    compare("C", e.c.as_slice());
    compare("G", e.g.as_slice());
    compare("D", e.d.as_slice());
    compare("Q", e.tau.as_slice());
}

#[test]
fn json_holds_every_output_and_python_evaluates_them() {
    let d = derive(&chain(), &Options::default()).unwrap();
    let json = to_json(&d);
    // Parameters in order with their values, and the operation counts of the graph.
    let params = json["parameters"].as_array().unwrap();
    assert_eq!(params.len(), d.parameters().len());
    for (j, p) in params.iter().zip(d.parameters()) {
        assert_eq!(j["name"], p.name.as_str());
        assert_eq!(j["value"].as_f64(), Some(p.value));
    }
    let mcg = d.count(&[Output::M, Output::C, Output::G]);
    assert_eq!(
        json["operation_counts"]["MCG"]["total"].as_u64(),
        Some(mcg.total() as u64)
    );
    assert_eq!(
        json["operation_counts"]["M"]["muls"].as_u64(),
        Some(d.count(&[Output::M]).muls as u64)
    );
    let mut all = Vec::new();
    for q in Output::ALL {
        all.extend_from_slice(d.nodes(q));
    }
    assert_eq!(
        json["intermediates"].as_array().unwrap().len(),
        Listing::new(d.graph(), &all).intermediates.len()
    );
    assert_eq!(json["outputs"]["J"].as_array().unwrap().len(), 6);
    assert_eq!(json["outputs"]["J"][0].as_array().unwrap().len(), 3);
    if !python_with(None) {
        return;
    }
    // Plain Python floats: the expressions are Python syntax with cos and sin.
    let (q, qd, qdd) = state();
    let e = d.evaluate(&d.default_parameters(), &q, &qd, &qdd).unwrap();
    let script = format!(
        r#"
import json, math, sys
doc = json.loads(sys.stdin.readline())
env = {{"cos": math.cos, "sin": math.sin}}
for p in doc["parameters"]:
    env[p["name"]] = p["value"]
for k, (a, b, c) in enumerate(zip({q:?}, {qd:?}, {qdd:?})):
    env["q%d" % (k + 1)] = a
    env["qd%d" % (k + 1)] = b
    env["qdd%d" % (k + 1)] = c
for x in doc["intermediates"]:
    env[x["name"]] = eval(x["expr"], env)
def value(v):
    if isinstance(v, list):
        return [value(x) for x in v]
    return float(eval(v, env))
print(json.dumps({{k: value(v) for k, v in doc["outputs"].items()}}))
"#
    );
    let mut child = Command::new("python3")
        .args(["-c", &script])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = json.to_string();
    input.push('\n');
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    let flat = |v: &Value| -> Vec<f64> {
        match v {
            Value::Array(rows) => rows
                .iter()
                .flat_map(|r| match r {
                    Value::Array(x) => x.iter().map(|y| y.as_f64().unwrap()).collect(),
                    x => vec![x.as_f64().unwrap()],
                })
                .collect(),
            x => vec![x.as_f64().unwrap()],
        }
    };
    let row_major = |m: &armdyn_runtime::nalgebra::DMatrix<f64>| m.transpose().as_slice().to_vec();
    let want: [(&str, Vec<f64>); 12] = [
        ("M", row_major(&e.m)),
        ("C", e.c.as_slice().to_vec()),
        ("G", e.g.as_slice().to_vec()),
        ("D", e.d.as_slice().to_vec()),
        ("tau", e.tau.as_slice().to_vec()),
        ("christoffel", row_major(&e.christoffel)),
        ("T", vec![e.kinetic]),
        ("U", vec![e.potential]),
        ("tip_position", e.tip_position.as_slice().to_vec()),
        (
            "tip_rotation",
            e.tip_rotation.transpose().as_slice().to_vec(),
        ),
        ("J", row_major(&e.jacobian)),
        ("Jdot", row_major(&e.jacobian_dot)),
    ];
    for (key, w) in want {
        let g = flat(&got[key]);
        assert_eq!(g.len(), w.len(), "{key}");
        for (a, b) in g.iter().zip(&w) {
            assert!(
                (a - b).abs() <= 1e-10 * b.abs().max(1.0),
                "{key}: {g:?} vs {w:?}"
            );
        }
    }
}

#[test]
fn latex_of_a_chain_is_one_aligned_block() {
    let d = derive(&chain(), &Options::default()).unwrap();
    let tex = to_latex(&d);
    let body: Vec<&str> = tex
        .lines()
        .skip_while(|l| *l != "\\begin{aligned}")
        .skip(1)
        .take_while(|l| *l != "\\end{aligned}")
        .collect();
    // M's upper triangle (6), C, G, D (3 each) and the intermediates, one per line.
    let text = to_unicode(&d);
    let intermediates = text.lines().filter(|l| l.starts_with('x')).count();
    assert_eq!(body.len(), intermediates + 6 + 9, "{tex}");
    assert!(body.iter().all(|l| l.contains(" &= ")));
    let depth = tex.chars().fold(0i64, |d, c| match c {
        '{' => d + 1,
        '}' => d - 1,
        _ => d,
    });
    assert_eq!(depth, 0, "unbalanced braces in {tex}");
    assert!(tex.contains("\\dot{q}_{1}") && tex.contains("I_{2xy}") && tex.contains("b_{3}"));
}

#[test]
fn summary_counts_the_entries_and_operations() {
    let d = derive(&chain(), &Options::default()).unwrap();
    let s = armdyn_spatial::to_summary(&d);
    assert!(s.starts_with("three: spatial chain of 3 joints (2 revolute, 1 prismatic)"));
    let line = |name: &str| {
        s.lines()
            .find(|l| l.trim_start().starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no line for {name} in {s}"))
            .to_string()
    };
    let m = line("M");
    assert!(m.contains("9 of    9 entries nonzero"), "{m}");
    assert!(m.ends_with(&d.count(&[Output::M]).to_string()), "{m}");
    let mcg = line("M, C, G");
    assert!(
        mcg.ends_with(&d.count(&[Output::M, Output::C, Output::G]).to_string()),
        "{mcg}"
    );
    // J: the vertical first axis gives ω = (0, 0, q̇₁) and no vertical velocity from q̇₁, the
    // prismatic last joint no angular velocity: 6 exact zeros of 18.
    let j = line("J");
    assert!(j.contains("12 of   18 entries nonzero"), "{j}");
}
