//! Muscle-driven spatial chains on the command line: the shipped human_arm's six muscles
//! (arm26's, on 3-D geometric paths) in `armdyn muscles` against OpenSim 4.6's lengths and
//! moment arms of the same paths, and `armdyn simulate --excitation` against physical laws on
//! the rows it writes.

use crate::common;

use std::path::Path;

use common::{Csv, contains, fails, ok};

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

const MUSCLES: [&str; 6] = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"];

/// OpenSim 4.6's length and moment arms of `muscle` at the posture of `row` of the committed
/// CSV (crates/muscle/tests/data/human_arm_opensim.py): `(q, l, r)`.
fn opensim(row: usize, muscle: usize) -> ([f64; 4], f64, [f64; 4]) {
    let csv = include_str!("../../muscle/tests/data/human_arm_opensim.csv");
    let v: Vec<f64> = csv
        .lines()
        .nth(row + 1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let at = 4 + 5 * muscle;
    (
        [v[0], v[1], v[2], v[3]],
        v[at],
        [v[at + 1], v[at + 2], v[at + 3], v[at + 4]],
    )
}

#[test]
fn muscles_table_of_human_arm_equals_opensim() {
    for row in [3, 6] {
        let (q, _, _) = opensim(row, 0);
        let at: Vec<String> = q.iter().map(|v| v.to_string()).collect();
        let text = ok(&["muscles", "human_arm", "--at", &at.join(",")]).stdout;
        for (i, name) in MUSCLES.iter().enumerate() {
            let (_, l, r) = opensim(row, i);
            let line = text
                .lines()
                .find(|l| l.split_whitespace().next() == Some(name))
                .unwrap_or_else(|| panic!("no row for {name} in:\n{text}"));
            let cells: Vec<&str> = line.split_whitespace().skip(1).collect();
            let num = |k: usize| -> f64 { cells[k].parse().unwrap() };
            // Printed to 5 decimals.
            assert!((num(0) - l).abs() <= 5e-6, "{line}: l vs OpenSim {l}");
            for (j, r) in r.iter().enumerate() {
                assert!(
                    (num(2 + j) - r).abs() <= 5e-6,
                    "{line}: r{} vs OpenSim {r}",
                    j + 1
                );
            }
        }
    }
    // The CSV sweep: every moment arm is minus the central difference of the length (steps
    // of 0.75°, error O(h²) up to about 1e-5 m where a short segment swings).
    let points = 201;
    let csv = ok(&[
        "muscles",
        "human_arm",
        "--format",
        "csv",
        "--at",
        "0.3,0.2,0.1,1",
        "--range",
        "-60deg:90deg",
        "--points",
        &points.to_string(),
    ])
    .stdout;
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4 * points);
    let num = |r: &Vec<&str>, c: usize| -> f64 { r[c].parse().unwrap() };
    for joint in 1..=4 {
        let sweep: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == joint.to_string()).collect();
        let qc = col(&format!("q{joint}"));
        for m in MUSCLES {
            let (lc, rc) = (col(&format!("l_{m}")), col(&format!("r_{m}")));
            for k in 1..sweep.len() - 1 {
                let h = num(sweep[k + 1], qc) - num(sweep[k - 1], qc);
                let fd = -(num(sweep[k + 1], lc) - num(sweep[k - 1], lc)) / h;
                let r = num(sweep[k], rc);
                assert!((r - fd).abs() < 3e-5, "{m} joint {joint}: r {r} vs {fd}");
            }
        }
    }
    let e = fails(&["muscles", "human_arm", "--at", "1,2,3"], 2);
    contains(&e, "--at");
    let e = fails(&["muscles", "ur5"], 2);
    contains(&e, "has no [[muscles]]");
}

/// A run of human_arm under gravity: on every row the muscles' power into the skeleton τ·q̇
/// is −Σ F l̇, and the energy changes at the rate τ·q̇ (no damping), integrated over the run.
#[test]
fn simulate_human_arm_from_excitations_keeps_the_power_balance() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let run = ok(&[
        "simulate",
        "human_arm",
        "--excitation",
        "0.05,0.05,0.05,0.6,0.6,0.3",
        "--q0",
        "0.2,0.3,0.1,0.5",
        "--t-end",
        "0.2",
        "--dt",
        "0.002",
        "--method",
        "dop853",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
        "-o",
        path_str(&out),
    ]);
    contains(
        &run.stderr,
        "simulated human_arm with 6 muscles (rigid tendons, dop853",
    );
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 101);
    assert!(csv.col("hand_z").iter().all(|z| z.is_finite()));
    // The flexors win: the elbow flexes.
    assert!(csv.get(100, "q4") > 0.5 + 0.1, "{}", csv.get(100, "q4"));
    let power = |r: usize| -> f64 {
        (1..=4)
            .map(|j| csv.get(r, &format!("tau{j}")) * csv.get(r, &format!("qd{j}")))
            .sum()
    };
    for r in 0..csv.rows.len() {
        let muscle: f64 = MUSCLES
            .iter()
            .map(|m| csv.get(r, &format!("F_{m}")) * csv.get(r, &format!("v_{m}")))
            .sum();
        let joint = power(r);
        assert!(
            (joint + muscle).abs() <= 1e-9 * (1.0 + muscle.abs()),
            "row {r}: τ·q̇ {joint} vs −ΣF·l̇ {}",
            -muscle
        );
    }
    // dE/dt = τ·q̇: Simpson's rule over the rows.
    let n = csv.rows.len() - 1;
    let h = 0.002;
    let mut work = power(0) + power(n);
    for r in 1..n {
        work += if r % 2 == 1 { 4.0 } else { 2.0 } * power(r);
    }
    work *= h / 3.0;
    let de = csv.get(n, "total") - csv.get(0, "total");
    assert!(
        (de - work).abs() < 1e-6 * (1.0 + de.abs()),
        "ΔE {de} vs ∫τ·q̇ {work}"
    );
}

/// With zero excitation, every fibre at its optimal length (so the passive force vanishes) and
/// no gravity, a spatial chain at rest stays there: every row is the first.
#[test]
fn zero_excitation_and_no_passive_force_nothing_moves() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("chain.toml");
    // Binary-exact lengths at q = 0: 0.1875 and 0.25, each the tendon slack length plus the
    // optimal fibre length.
    std::fs::write(
        &model,
        "\
name = \"chain\"
gravity = [0, 0, 0]
[[joints]]
name = \"shoulder\"
type = \"revolute\"
axis = [0, -1, 0]
[joints.link]
name = \"upper\"
mass = 2
com = [0, 0, -0.125]
inertia = { ixx = 0.01, iyy = 0.01, izz = 0.002 }
[[joints]]
name = \"elbow\"
type = \"revolute\"
origin = { xyz = [0, 0, -0.25] }
axis = [1, 0, 0]
[joints.link]
name = \"fore\"
mass = 1
com = [0, 0, -0.125]
inertia = { ixx = 0.006, iyy = 0.006, izz = 0.001 }
[[muscles]]
name = \"front\"
max_isometric_force = 800
optimal_fiber_length = 0.125
tendon_slack_length = 0.0625
path = { points = [ { link = \"ground\", at = [0.0625, 0, 0.0625] },
                    { link = \"upper\", at = [0.0625, 0, -0.125] } ] }
[[muscles]]
name = \"side\"
max_isometric_force = 600
optimal_fiber_length = 0.125
tendon_slack_length = 0.125
path = { points = [ { link = \"upper\", at = [0, 0.0625, -0.125] },
                    { link = \"fore\", at = [0, 0.0625, -0.125] } ] }
",
    )
    .unwrap();
    let out = dir.path().join("rest.csv");
    ok(&[
        "simulate",
        path_str(&model),
        "--excitation",
        "0",
        "--t-end",
        "1",
        "--dt",
        "0.25",
        "-o",
        path_str(&out),
    ]);
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 5);
    for row in &csv.rows[1..] {
        assert_eq!(row[1..], csv.rows[0][1..]);
    }
    for name in ["q1", "q2", "qd1", "tau1", "tau2", "F_front", "F_side"] {
        assert_eq!(csv.get(4, name), 0.0, "{name}");
    }
    assert_eq!(csv.get(4, "l_front"), 0.1875);
    assert_eq!(csv.get(4, "l_side"), 0.25);

    // The front muscle alone at full excitation: its force is about F_max and its shoulder
    // torque r·F with r = 0.0625 m (its vertical line of action 0.0625 m in front of the
    // shoulder axis), and it raises the arm forward.
    let out = dir.path().join("front.csv");
    ok(&[
        "simulate",
        path_str(&model),
        "--excitation",
        "1,0",
        "--t-end",
        "0.1",
        "--dt",
        "0.1",
        "-o",
        path_str(&out),
    ]);
    let csv = Csv::read(&out);
    let f = csv.get(0, "F_front");
    assert!((0.99 * 800.0..800.0).contains(&f), "{f}");
    let r = 0.0625;
    assert!(
        (csv.get(0, "tau1") - r * f).abs() < 1e-12,
        "{}",
        csv.get(0, "tau1")
    );
    assert_eq!(csv.get(0, "tau2"), 0.0);
    assert!(csv.get(1, "q1") > 0.1);

    // Mistakes in the muscles are located in the file.
    let bad = std::fs::read_to_string(&model).unwrap().replace(
        "\"fore\", at = [0, 0.0625, -0.125]",
        "\"forearm\", at = [0, 0.0625]",
    );
    std::fs::write(&model, bad).unwrap();
    let e = fails(&["simulate", path_str(&model), "--excitation", "0"], 2);
    contains(
        &e,
        "chain.toml:35:30: muscles[2].path.points[2].link: no link named `forearm`",
    );
    contains(
        &e,
        "chain.toml:35:46: muscles[2].path.points[2].at needs three coordinates",
    );
}

/// `armdyn inverse human_arm --motion FILE --muscles`: at every row the torques are the
/// reference chain's inverse dynamics, the muscles and reserves produce them, and the
/// activations meet the optimality conditions of least Σa² + Σu² (as for arm26:
/// aᵢ = clamp(Σⱼ λⱼ rⱼᵢ Aᵢ, 0, 1), λ = reserve/ρ², Aᵢ the active force at full activation).
#[test]
fn static_optimization_of_a_planned_human_arm_motion() {
    use armdyn_model::SpatialMuscleModel;
    use armdyn_muscle::spatial_model_muscles;
    use armdyn_runtime::dual::DualDerivatives;
    use armdyn_runtime::nalgebra::SVector;
    use armdyn_runtime::reference::spatial::SpatialChain;

    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.csv");
    ok(&[
        "plan",
        "human_arm",
        "--from",
        "0,0,0,0.5",
        "--to",
        "0.4,0.2,0.1,1.3",
        "--duration",
        "0.4",
        "--dt",
        "0.02",
        "-o",
        path_str(&plan),
    ]);
    let out = dir.path().join("so.csv");
    let rho = 0.5;
    let run = ok(&[
        "inverse",
        "human_arm",
        "--motion",
        path_str(&plan),
        "--derivatives",
        "recorded",
        "--muscles",
        "--reserve",
        &rho.to_string(),
        "-o",
        path_str(&out),
    ]);
    contains(&run.stderr, "static optimization of human_arm: 21 rows");
    // arm26's muscles cross the shoulder's flexion axis only near it: the reserves hold the
    // abduction and rotation.
    contains(&run.stderr, "joint 2: reserves needed in");
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 21);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml");
    let m = SpatialMuscleModel::from_file(&path).unwrap();
    let chain = SpatialChain::<f64, 4>::from_model(&m.model).unwrap();
    let arm = spatial_model_muscles::<4, 6>(&m.model, &m.muscles)
        .unwrap()
        .on(DualDerivatives::spatial(chain));
    let mut active = 0;
    for r in 0..csv.rows.len() {
        let v = |p: &str| SVector::<f64, 4>::from_fn(|j, _| csv.get(r, &format!("{p}{}", j + 1)));
        let (q, qd, qdd, tau) = (v("q"), v("qd"), v("qdd"), v("tau"));
        let id = chain.inverse_dynamics(&q, &qd, &qdd);
        assert!((id - tau).norm() < 1e-10 * (1.0 + tau.norm()), "row {r}");
        let a = SVector::<f64, 6>::from_fn(|i, _| csv.get(r, &format!("a_{}", MUSCLES[i])));
        let f = SVector::<f64, 6>::from_fn(|i, _| csv.get(r, &format!("F_{}", MUSCLES[i])));
        let reserve = v("reserve");
        let passive = arm.rigid_tendon_forces(&q, &qd, &SVector::zeros()).unwrap();
        let full = arm
            .rigid_tendon_forces(&q, &qd, &SVector::repeat(1.0))
            .unwrap();
        let gain = full.forces - passive.forces;
        let arms = passive.moment_arms;
        let forces = passive.forces + gain.component_mul(&a);
        assert!((forces - f).amax() < 1e-9 * (1.0 + f.amax()), "row {r}");
        assert!((arms * f + reserve - tau).amax() < 1e-8, "row {r}");
        assert!((v("muscle_tau") - arms * f).amax() < 1e-9, "row {r}");
        let lambda = reserve / (rho * rho);
        for i in 0..6 {
            let s = arms.column(i).dot(&lambda) * gain[i];
            assert!(
                (a[i] - s.clamp(0.0, 1.0)).abs() < 1e-8,
                "row {r} muscle {i}: a {} vs clamp({s})",
                a[i]
            );
        }
        active += usize::from(a.amax() > 1e-3);
    }
    assert!(active > 15, "{active}");
}

/// The SymPy half of [`derive_prints_human_arms_muscle_paths`]: imports SymPy while the test
/// derives, then runs the printed script named on standard input and, at each posture given
/// there, evaluates every muscle's printed `l` and `r_j`, and `−∂l/∂q_j` by SymPy's own
/// differentiation of the printed `l` for the muscles named in `differentiate`.
const SYMPY_MUSCLES: &str = r#"
import json, sys
import sympy
data = json.load(sys.stdin)
ns = {}
exec(open(data["script"]).read(), ns)
q = [ns["q%d" % k] for k in range(1, 5)]
exprs = []
for name in data["names"]:
    l = ns["l_" + name]
    exprs.append(l)
    exprs.extend(ns["r_%s_%d" % (name, j)] for j in range(1, 5))
    if name in data["differentiate"]:
        exprs.extend(-sympy.diff(l, x) for x in q)
    else:
        exprs.extend(ns["r_%s_%d" % (name, j)] for j in range(1, 5))
f = sympy.lambdify(q, exprs, "math")
print(json.dumps([[float(v) for v in f(*p)] for p in data["postures"]]))
"#;

/// `derive` prints every muscle's `l(q)`, `r = −∂l/∂q` and `τ_muscles` after the dynamics. The
/// SymPy script's values equal OpenSim 4.6 at the committed postures and the numeric path at
/// random ones (1e-12), and its `r` equals SymPy's `−∂l/∂q` of its own `l`.
#[test]
fn derive_prints_human_arms_muscle_paths() {
    use armdyn_model::{MusclePathSpec, SpatialMuscleModel};
    use armdyn_muscle::SpatialGeometricPath;
    use armdyn_runtime::nalgebra::SVector;
    use rand::{Rng, SeedableRng};

    let sympy = armdyn_test_support::python_peer_or_skip(
        "sympy",
        "sympy",
        "the printed muscle equations are checked against OpenSim",
    );
    let dir = tempfile::tempdir().unwrap();
    let checker = dir.path().join("check.py");
    std::fs::write(&checker, SYMPY_MUSCLES).unwrap();
    // Started first: SymPy's import takes most of the check's time.
    let child = sympy.then(|| {
        std::process::Command::new("python3")
            .arg(&checker)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    });
    // JSON and LaTeX carry the muscles beside the dynamics; the brachialis spans the elbow only.
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["derive", "human_arm", "--format", "json"]).stdout).unwrap();
    assert!(json["outputs"]["M"].is_array());
    let names: Vec<&str> = json["muscles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, MUSCLES);
    assert_eq!(
        json["muscles"][5]["r"],
        serde_json::json!(["0", "0", "0", json["muscles"][5]["r"][3]])
    );
    // Each segment's length, √(d·d), is an intermediate shared by l and the moment arms.
    let roots = json["muscle_intermediates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["expr"].as_str().unwrap().starts_with("sqrt("))
        .count();
    assert!(roots >= 6, "{roots}");
    assert_eq!(json["tau_muscles"].as_array().unwrap().len(), 4);
    assert!(json["muscle_intermediates"].is_array());
    let latex = ok(&["derive", "human_arm", "--format", "latex"]).stdout;
    contains(&latex, "\\sqrt{");
    contains(
        &latex,
        "r_{\\mathrm{BRA},1} = -\\frac{\\partial l_{\\mathrm{BRA}}}{\\partial q_{1}} &= 0",
    );

    let Some(mut child) = child else {
        return;
    };
    let script = ok(&["derive", "human_arm", "--format", "sympy"]).stdout;
    let file = dir.path().join("human_arm.py");
    std::fs::write(&file, &script).unwrap();

    let model = SpatialMuscleModel::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml"),
    )
    .unwrap();
    let paths: Vec<SpatialGeometricPath<4>> = model
        .muscles
        .iter()
        .map(|m| {
            let MusclePathSpec::SpatialPoints(p) = &m.path else {
                panic!("{}", m.name)
            };
            SpatialGeometricPath::on_model(&model.model, p.clone()).unwrap()
        })
        .collect();
    let rows = include_str!("../../muscle/tests/data/human_arm_opensim.csv")
        .lines()
        .count()
        - 1;
    let mut postures: Vec<[f64; 4]> = (0..rows).map(|row| opensim(row, 0).0).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    postures.extend((0..8).map(|_| std::array::from_fn(|_| rng.random_range(-1.5..1.5))));
    // SymPy differentiates three muscles of three kinds: from the base across all four joints
    // (TRIlong), across the shoulder and the elbow (BIClong), across the elbow only (BRA).
    let input = serde_json::json!({
        "script": file,
        "names": MUSCLES,
        "differentiate": ["TRIlong", "BIClong", "BRA"],
        "postures": postures,
    })
    .to_string();
    use std::io::Write;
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
    let values: Vec<Vec<f64>> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(values.len(), postures.len());
    for (k, (q, row)) in postures.iter().zip(&values).enumerate() {
        for (i, name) in MUSCLES.iter().enumerate() {
            let v = &row[9 * i..9 * (i + 1)];
            let (l, r) = if k < rows {
                let (_, l, r) = opensim(k, i);
                (l, r)
            } else {
                let (l, r) = paths[i]
                    .try_length_and_moment_arms(&SVector::from(*q))
                    .unwrap();
                (l, [r[0], r[1], r[2], r[3]])
            };
            assert!(
                (v[0] - l).abs() < 1e-12,
                "{name} at {q:?}: l {} vs {l}",
                v[0]
            );
            for j in 0..4 {
                assert!(
                    (v[1 + j] - r[j]).abs() < 1e-12,
                    "{name} at {q:?}: r{} {} vs {}",
                    j + 1,
                    v[1 + j],
                    r[j]
                );
                assert!(
                    (v[1 + j] - v[5 + j]).abs() < 1e-12,
                    "{name} at {q:?}: r{} {} vs SymPy's −∂l/∂q {}",
                    j + 1,
                    v[1 + j],
                    v[5 + j]
                );
            }
        }
    }
}

/// Elastic tendons on a spatial chain: radau5 with the Jacobian (dual numbers through the
/// muscles and the chain) and an explicit method agree, and every row keeps the power
/// balance.
#[test]
fn elastic_human_arm_runs_through_radau5() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("elastic.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml"),
    )
    .unwrap()
    .replace(
        "activation = \"thelen2003\"\n",
        "activation = \"thelen2003\"\ntendon = \"elastic\"\n",
    );
    std::fs::write(&model, text).unwrap();
    let run = |method: &str, out: &Path| {
        ok(&[
            "simulate",
            path_str(&model),
            "--excitation",
            "0.05,0.05,0.05,0.6,0.6,0.3",
            "--q0",
            "0.2,0.3,0.1,0.5",
            "--t-end",
            "0.04",
            "--dt",
            "0.01",
            "--method",
            method,
            "--rtol",
            "1e-9",
            "--atol",
            "1e-9",
            "-o",
            path_str(out),
        ])
    };
    let (implicit, explicit) = (dir.path().join("radau.csv"), dir.path().join("dopri.csv"));
    contains(
        &run("auto", &implicit).stderr,
        "(elastic tendons, radau5 with the exact Jacobian",
    );
    run("dopri5", &explicit);
    let (a, b) = (Csv::read(&implicit), Csv::read(&explicit));
    assert_eq!(a.rows.len(), 5);
    for r in 0..5 {
        for name in ["q1", "q2", "q3", "q4", "qd4", "lm_BIClong", "F_BRA"] {
            let (x, y) = (a.get(r, name), b.get(r, name));
            assert!(
                (x - y).abs() < 1e-6 * (1.0 + y.abs()),
                "row {r} {name}: {x} vs {y}"
            );
        }
        let joint: f64 = (1..=4)
            .map(|j| a.get(r, &format!("tau{j}")) * a.get(r, &format!("qd{j}")))
            .sum();
        let muscle: f64 = MUSCLES
            .iter()
            .map(|m| a.get(r, &format!("F_{m}")) * a.get(r, &format!("v_{m}")))
            .sum();
        assert!(
            (joint + muscle).abs() <= 1e-9 * (1.0 + muscle.abs()),
            "row {r}"
        );
    }
}

/// A muscle run's sidecar keeps the muscles: simulating the sidecar model file again, with the
/// same excitations, writes the same rows byte for byte (activations, lengths, forces and
/// muscle torques included), for a spatial chain (human_arm, geometric paths) and a planar arm
/// (arm26, polynomial paths).
#[test]
fn the_sidecar_of_a_muscle_run_reproduces_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    for (model, excitation, q0) in [
        ("human_arm", "0.05,0.1,0.2,0.6,0.4,0.3", "0.2,0.3,0.1,0.5"),
        ("arm26", "0.1,0.2,0.3,0.4,0.5,0.6", "0.8,1.2"),
    ] {
        let first = dir.path().join(format!("{model}.csv"));
        let args = |m: &str, o: &Path| -> Vec<String> {
            [
                "simulate",
                m,
                "--excitation",
                excitation,
                "--q0",
                q0,
                "--t-end",
                "0.1",
                "--dt",
                "0.01",
                "-o",
            ]
            .iter()
            .map(|s| s.to_string())
            .chain([path_str(o).to_string()])
            .collect()
        };
        let a = args(model, &first);
        ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
        let sidecar = dir.path().join(format!("{model}.csv.model.toml"));
        let text = std::fs::read_to_string(&sidecar).unwrap();
        assert_eq!(text.matches("[[muscles]]").count(), 6, "{text}");
        let again = dir.path().join(format!("{model}_again.csv"));
        let b = args(path_str(&sidecar), &again);
        ok(&b.iter().map(String::as_str).collect::<Vec<_>>());
        let (x, y) = (
            std::fs::read_to_string(&first).unwrap(),
            std::fs::read_to_string(&again).unwrap(),
        );
        assert!(
            x.lines().next().unwrap().contains("F_"),
            "{model}: muscle columns"
        );
        assert_eq!(x, y, "{model}: the sidecar's run differs");
    }
}

/// The `values` of the `<animate attributeName="{attribute}">` after `from` in `svg`, one list
/// of points per frame.
fn animated_points(svg: &str, from: usize, attribute: &str) -> Vec<Vec<(f64, f64)>> {
    animated(svg, from, attribute)
        .split(';')
        .map(|frame| {
            frame
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

fn animated<'a>(svg: &'a str, from: usize, attribute: &str) -> &'a str {
    let key = format!("attributeName=\"{attribute}\" values=\"");
    let start = from + svg[from..].find(&key).unwrap() + key.len();
    &svg[start..start + svg[start..].find('"').unwrap()]
}

/// A projected point `(u, v)`, m, and the pixel it is drawn at.
type Pair = ((f64, f64), (f64, f64));

/// `armdyn animate --view all` of a human_arm muscle run (its sidecar has the muscles, so no
/// --model) draws each muscle in each of the four views as a polyline through its path points,
/// coloured by the row's activation. The oracle rebuilds every point from the row's joint
/// angles with the numeric path (`SpatialGeometricPath::positions`) and the view's projection;
/// each pane's metres-to-pixels map (one scale, one offset) is fitted to the first frame and
/// must then hold, to the SVG's 0.1 px rounding, for every point of every frame.
#[test]
fn animate_draws_spatial_muscles_coloured_by_activation_in_every_view() {
    use armdyn_draw::View;
    use armdyn_model::{MusclePathSpec, SpatialMuscleModel};
    use armdyn_muscle::SpatialGeometricPath;
    use armdyn_runtime::nalgebra::SVector;
    let dir = tempfile::tempdir().unwrap();
    let excitation = dir.path().join("e.csv");
    std::fs::write(
        &excitation,
        "t,e1,e2,e3,e4,e5,e6\n0,0.05,0.2,0.9,0.1,0.6,0.3\n0.3,0.9,0.1,0.05,0.8,0.2,0.4\n",
    )
    .unwrap();
    let run = dir.path().join("run.csv");
    ok(&[
        "simulate",
        "human_arm",
        "--excitation",
        path_str(&excitation),
        "--q0",
        "0.3,0.4,0.2,1.0",
        "--t-end",
        "0.3",
        "--dt",
        "0.1",
        "-o",
        path_str(&run),
    ]);
    let csv = Csv::read(&run);
    assert_eq!(csv.rows.len(), 4);
    let svg_path = dir.path().join("anim.svg");
    ok(&[
        "animate",
        path_str(&run),
        "-o",
        path_str(&svg_path),
        "--fps",
        "10",
        "--view",
        "all",
    ]);
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let model = SpatialMuscleModel::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml"),
    )
    .unwrap();
    let paths: Vec<SpatialGeometricPath<4>> = model
        .muscles
        .iter()
        .map(|m| {
            let MusclePathSpec::SpatialPoints(p) = &m.path else {
                panic!("{}", m.name)
            };
            SpatialGeometricPath::on_model(&model.model, p.clone()).unwrap()
        })
        .collect();
    let starts: Vec<usize> = svg
        .match_indices("class=\"muscle\"")
        .map(|(i, _)| i)
        .collect();
    assert_eq!(starts.len(), 4 * 6, "six muscles in each of four panes");
    let mut checked = 0;
    for (pane, view) in View::ALL.iter().enumerate() {
        // (3-D point projected, drawn pixel) of every muscle point of every frame.
        let mut pairs: Vec<Vec<Pair>> = vec![Vec::new(); csv.rows.len()];
        for (m, path) in paths.iter().enumerate() {
            let at = starts[pane * 6 + m];
            let lines = animated_points(&svg, at, "points");
            let colours: Vec<&str> = animated(&svg, at, "stroke").split(';').collect();
            assert_eq!(lines.len(), csv.rows.len());
            for (k, drawn) in lines.iter().enumerate() {
                let q = SVector::<f64, 4>::from_fn(|j, _| csv.get(k, &format!("q{}", j + 1)));
                let want = path.positions(&q);
                assert_eq!(drawn.len(), want.len());
                for (p, d) in want.iter().zip(drawn) {
                    pairs[k].push((view.project([p.x, p.y, p.z]), *d));
                }
                let a = csv.get(k, &format!("a_{}", model.muscles[m].name));
                let c = armdyn_draw::activation_colour(a);
                assert_eq!(
                    colours[k],
                    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2),
                    "pane {pane} muscle {m} frame {k}"
                );
            }
            assert!(colours.first() != colours.last(), "muscle {m}");
        }
        // pixel = (ox + s·u, oy − s·v), fitted by least squares to frame 0.
        let f0 = &pairs[0];
        let n = f0.len() as f64;
        let mean = |f: &dyn Fn(&Pair) -> f64| f0.iter().map(f).sum::<f64>() / n;
        let (mu, mv) = (mean(&|p| p.0.0), mean(&|p| p.0.1));
        let (mx, my) = (mean(&|p| p.1.0), mean(&|p| p.1.1));
        let num: f64 = f0
            .iter()
            .map(|((u, v), (x, y))| (u - mu) * (x - mx) - (v - mv) * (y - my))
            .sum();
        let den: f64 = f0
            .iter()
            .map(|((u, v), _)| (u - mu).powi(2) + (v - mv).powi(2))
            .sum();
        let s = num / den;
        assert!(s > 100.0, "pane {pane}: scale {s} px/m");
        let (ox, oy) = (mx - s * mu, my + s * mv);
        for (k, frame) in pairs.iter().enumerate() {
            for ((u, v), (x, y)) in frame {
                let (wx, wy) = (ox + s * u, oy - s * v);
                assert!(
                    (x - wx).abs() < 0.3 && (y - wy).abs() < 0.3,
                    "pane {pane} frame {k}: drawn ({x}, {y}) vs ({wx}, {wy})"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 400, "{checked}");
}

/// The compiled engine (the default) and the reference chain with dual-number derivatives
/// (`--engine reference`) give human_arm's muscle runs the same rows to 1e-9: rigid tendons
/// through dopri5, elastic tendons through radau5 with the exact Jacobian (the compiled
/// `∂τ/∂q`, `∂τ/∂q̇` against the dual numbers). Every column of every row is compared:
/// positions, rates, accelerations, torques, the hand, energies, and each muscle's activation,
/// length, velocity, force (and fibre length).
#[test]
fn compiled_and_reference_engines_give_the_same_muscle_rows() {
    let dir = tempfile::tempdir().unwrap();
    let elastic = dir.path().join("elastic.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml"),
    )
    .unwrap()
    .replace(
        "activation = \"thelen2003\"\n",
        "activation = \"thelen2003\"\ntendon = \"elastic\"\n",
    );
    std::fs::write(&elastic, text).unwrap();
    for (model, method, t_end, tendons) in [
        ("human_arm", "dopri5", "0.05", "rigid tendons, dopri5"),
        (
            path_str(&elastic),
            "radau5",
            "0.03",
            "elastic tendons, radau5 with the exact Jacobian",
        ),
    ] {
        let run = |engine: &str| {
            let out = dir.path().join(format!("{engine}.csv"));
            let done = ok(&[
                "simulate",
                model,
                "--excitation",
                "0.05,0.05,0.05,0.6,0.6,0.3",
                "--q0",
                "0.2,0.3,0.1,0.5",
                "--t-end",
                t_end,
                "--dt",
                "0.01",
                "--method",
                method,
                "--rtol",
                "1e-8",
                "--atol",
                "1e-8",
                "--engine",
                engine,
                "-o",
                path_str(&out),
            ]);
            contains(&done.stderr, tendons);
            Csv::read(&out)
        };
        let (compiled, reference) = (run("compiled"), run("reference"));
        assert_eq!(compiled.names, reference.names);
        assert!(compiled.names.iter().any(|n| n == "F_BRA"));
        assert_eq!(compiled.rows.len(), reference.rows.len(), "{model}");
        assert!(compiled.rows.len() >= 4);
        for (r, (a, b)) in compiled.rows.iter().zip(&reference.rows).enumerate() {
            for (c, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                    "{model} row {r} {}: compiled {x} vs reference {y}",
                    compiled.names[c]
                );
            }
        }
    }
}
