//! The SymPy baseline of the spatial derivation benchmark,
//! `bench/sympy_kane.py` (sympy.physics.mechanics' `KanesMethod` on a URDF
//! chain), against the runtime's hand-written RNEA/CRBA on the UR5 imported by
//! armdyn: the same parameters (names and structural zeros as armdyn's
//! spatial engines), and at random parameter values and states the same M(q),
//! C(q, q̇) and G(q) to 1e-9 relative.
//!
//! Needs `python3` with SymPy; without it the test is skipped, except under
//! `CI=true`, where a missing SymPy fails it.

use armdyn_test_support::python_peer_or_skip;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use armdyn_model::urdf::{Selection, import_file};
use armdyn_model::{JointType, SpatialModel};
use armdyn_runtime::nalgebra::{IsometryMatrix3, Matrix3, Rotation3, SMatrix, SVector, Vector3};
use armdyn_runtime::reference::spatial::{
    JointKind, SpatialChain, SpatialJoint, SpatialLink, isometry,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A model's parameters as armdyn's spatial engines name them (g, then per
/// joint m, c, I), each with its value; zeros are structural and left out.
fn parameters(model: &SpatialModel) -> Vec<(String, f64)> {
    let mut out = vec![("g".to_string(), Vector3::from(model.gravity).norm())];
    for (j, joint) in model.joints.iter().enumerate() {
        let j = j + 1;
        let l = &joint.link;
        let i = &l.inertia;
        out.push((format!("m{j}"), l.mass));
        for (axis, c) in ["x", "y", "z"].iter().zip(l.com) {
            out.push((format!("c{j}{axis}"), c));
        }
        for (name, v) in [
            ("xx", i.ixx),
            ("yy", i.iyy),
            ("zz", i.izz),
            ("xy", i.ixy),
            ("xz", i.ixz),
            ("yz", i.iyz),
        ] {
            out.push((format!("I{j}{name}"), v));
        }
    }
    out.retain(|(_, v)| *v != 0.0);
    out
}

/// The reference chain of a merged model with the parameter values `p`.
fn reference<const N: usize>(model: &SpatialModel, p: &[(String, f64)]) -> SpatialChain<f64, N> {
    let value = |name: String| p.iter().find(|(n, _)| *n == name).map_or(0.0, |(_, v)| *v);
    let joints = std::array::from_fn(|i| {
        let j = &model.joints[i];
        SpatialJoint {
            kind: match j.kind {
                JointType::Prismatic => JointKind::Prismatic,
                _ => JointKind::Revolute,
            },
            origin: isometry(&j.origin),
            axis: Vector3::from(j.axis),
            damping: 0.0,
        }
    });
    let links = std::array::from_fn(|i| {
        let k = i + 1;
        let v = |s: &str| value(format!("I{k}{s}"));
        let (xy, xz, yz) = (v("xy"), v("xz"), v("yz"));
        SpatialLink {
            mass: value(format!("m{k}")),
            com: Vector3::new(
                value(format!("c{k}x")),
                value(format!("c{k}y")),
                value(format!("c{k}z")),
            ),
            inertia: Matrix3::new(v("xx"), xy, xz, xy, v("yy"), yz, xz, yz, v("zz")),
        }
    });
    let gravity = Vector3::from(model.gravity).normalize() * value("g".into());
    let tip = IsometryMatrix3::identity();
    SpatialChain::new(joints, links, gravity, tip).unwrap()
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn numbers(v: &serde_json::Value, what: &str) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{what} is not an array: {v}"))
        .iter()
        .map(|x| {
            x.as_f64()
                .unwrap_or_else(|| panic!("{what}: {x} is no number"))
        })
        .collect()
}

/// Largest difference relative to the largest reference entry.
fn relative(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
    got.iter()
        .zip(want)
        .fold(0.0f64, |a, (g, w)| a.max((g - w).abs()))
        / scale
}

/// Runs the script on `urdf` (chain to `tip`) at random parameter values and
/// a random state, and compares its M, C, G and forcing with the reference
/// chain of armdyn's import of the same file; with `lagrange`, the script's
/// `LagrangesMethod` (which does not split C off: M, G and the forcing).
fn check<const N: usize>(urdf: &Path, tip: Option<&str>, seed: u64, lagrange: bool) {
    let selection = Selection {
        root: None,
        tip: tip.map(str::to_string),
        ..Default::default()
    };
    let model = import_file(urdf, &selection).unwrap().model.merge_fixed();
    assert_eq!(model.joints.len(), N);
    let defaults = parameters(&model);

    // Every parameter moved off its URDF value, so that a swapped name or a
    // lost symbol shows: masses, g and centres of mass scaled at random, each
    // inertia tensor scaled and the diagonal tensor of a unit-mass box,
    // (b²+c², a²+c², a²+b²)/12, added, which keeps it a rigid body's (PSD,
    // triangle inequality) and its structural zeros zero.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p: Vec<(String, f64)> = defaults
        .iter()
        .map(|(n, v)| (n.clone(), v * rng.random_range(0.6..1.4)))
        .collect();
    for j in 1..=N {
        let s = rng.random_range(0.6..1.4);
        let [a, b, c]: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.05..0.3));
        let box_ = [
            ("xx", b * b + c * c),
            ("yy", a * a + c * c),
            ("zz", a * a + b * b),
        ];
        for (n, v) in p.iter_mut() {
            let Some(part) = n.strip_prefix(&format!("I{j}")) else {
                continue;
            };
            let (_, default) = defaults.iter().find(|(d, _)| d == n).unwrap();
            let extra = box_.iter().find(|(k, _)| *k == part);
            *v = s * default + extra.map_or(0.0, |(_, d)| d / 12.0);
        }
    }
    let q: [f64; N] = std::array::from_fn(|_| rng.random_range(-PI..PI));
    let qd: [f64; N] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
    let params = serde_json::Value::Object(
        p.iter()
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect(),
    );

    let mut command = Command::new("python3");
    command
        .arg(root().join("bench/sympy_kane.py"))
        .arg(urdf)
        .arg("--no-ops");
    if lagrange {
        command.arg("--lagrange");
    }
    if let Some(tip) = tip {
        command.args(["--tip", tip]);
    }
    let out = command
        // `--q=…`: a leading minus would read as an option.
        .arg(format!("--q={}", list(&q)))
        .arg(format!("--qd={}", list(&qd)))
        .arg(format!("--params={params}"))
        .stdin(Stdio::null())
        .output()
        .expect("run python3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "sympy_kane.py failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");

    // The same parameters, in armdyn's order, with the URDF's values.
    let names: Vec<(String, f64)> = r["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["name"].as_str().unwrap().to_string(),
                x["value"].as_f64().unwrap(),
            )
        })
        .collect();
    let ours: Vec<&str> = defaults.iter().map(|(n, _)| n.as_str()).collect();
    let theirs: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(theirs, ours, "parameter names");
    for ((n, got), (_, want)) in names.iter().zip(&defaults) {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{n}: the script reads {got}, armdyn {want}"
        );
    }
    assert_eq!(r["dof"].as_u64(), Some(N as u64));
    assert_eq!(r["simplified"], false);

    let chain = reference::<N>(&model, &p);
    let (qv, qdv) = (SVector::from(q), SVector::from(qd));
    let m_ref: SMatrix<f64, N, N> = chain.mass_matrix(&qv);
    let c_ref = chain.coriolis(&qv, &qdv);
    let g_ref = chain.gravity(&qv);
    // Gravity and motion load every comparison below.
    assert!(
        g_ref.norm() > 1e-3 && c_ref.norm() > 1e-3,
        "{g_ref} {c_ref}"
    );
    let m: Vec<f64> = r["M"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| numbers(row, "M row"))
        .collect();
    let m_want: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |k| (i, k)))
        .map(|(i, k)| m_ref[(i, k)])
        .collect();
    let forcing_want: Vec<f64> = (0..N).map(|i| -(c_ref[i] + g_ref[i])).collect();
    let method = r["method"].as_str().unwrap_or("?");
    assert_eq!(
        method,
        if lagrange {
            "LagrangesMethod"
        } else {
            "KanesMethod"
        }
    );
    let mut parts = vec![
        ("M", m, m_want),
        ("G", numbers(&r["G"], "G"), g_ref.iter().copied().collect()),
        ("forcing", numbers(&r["forcing"], "forcing"), forcing_want),
    ];
    if lagrange {
        assert!(r["C"].is_null(), "LagrangesMethod's C is not split off");
    } else {
        parts.push(("C", numbers(&r["C"], "C"), c_ref.iter().copied().collect()));
    }
    for (what, got, want) in parts {
        let err = relative(&got, &want);
        assert!(
            err < 1e-9,
            "{}: {what}: {method} differs from the reference by {err:e}\n  got  {got:?}\n  want {want:?}",
            urdf.display()
        );
    }
}

#[test]
fn kane_script_matches_the_reference_on_the_ur5() {
    if python_peer_or_skip("sympy", "sympy", "the KanesMethod baseline is checked") {
        let urdf = root().join("crates/model/tests/data/ur5.urdf");
        check::<6>(&urdf, Some("tool0"), 11, false);
    }
}

/// A rigid body's inertia tensor about its centre of mass, as URDF's six
/// values: a box's principal moments turned by a random rotation.
fn random_inertia(rng: &mut ChaCha8Rng) -> String {
    let m = rng.random_range(0.5..3.0);
    let [a, b, c]: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.05..0.4));
    let d = Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b))
        * (m / 12.0);
    let r = Rotation3::from_euler_angles(
        rng.random_range(-PI..PI),
        rng.random_range(-PI..PI),
        rng.random_range(-PI..PI),
    );
    let i = r.matrix() * d * r.matrix().transpose();
    format!(
        r#"<mass value="{m:?}"/><inertia ixx="{:?}" iyy="{:?}" izz="{:?}" ixy="{:?}" ixz="{:?}" iyz="{:?}"/>"#,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)]
    )
}

#[test]
fn kane_script_matches_the_reference_on_a_random_chain() {
    if !python_peer_or_skip("sympy", "sympy", "the KanesMethod baseline is checked") {
        return;
    }
    // Revolute, prismatic and continuous joints about unnormalised oblique
    // axes, origins with general and quarter-turn rpy, inertial origins with
    // their own rpy, full inertia tensors, a massive link on a fixed joint
    // with a general rotation (merged into its parent) and a massless tool
    // frame. (Three coordinates: SymPy needs seconds for this one already.)
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut u = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let mut v3 = |lo: f64, hi: f64| format!("{:?} {:?} {:?}", u(lo, hi), u(lo, hi), u(lo, hi));
    let joints = [
        ("revolute", "0.3 -0.5 0.8", "0 0 0"),
        ("prismatic", "1 2 -0.5", "1.5707963267948966 0 0"),
        ("fixed", "1 0 0", ""),
        (
            "continuous",
            "0 0 -2",
            "0 -1.5707963267948966 3.141592653589793",
        ),
    ];
    let mut urdf = String::from("<robot name=\"random\">\n  <link name=\"l0\"/>\n");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for (k, (kind, axis, rpy)) in joints.iter().enumerate() {
        let rpy = if rpy.is_empty() {
            v3(-PI, PI)
        } else {
            rpy.to_string()
        };
        urdf += &format!(
            "  <joint name=\"j{}\" type=\"{kind}\">\n    <parent link=\"l{k}\"/><child link=\"l{}\"/>\n    \
             <origin xyz=\"{}\" rpy=\"{rpy}\"/><axis xyz=\"{axis}\"/>\n    \
             <limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n",
            k + 1,
            k + 1,
            v3(-0.4, 0.4),
        );
        urdf += &format!(
            "  <link name=\"l{}\">\n    <inertial><origin xyz=\"{}\" rpy=\"{}\"/>{}</inertial>\n  </link>\n",
            k + 1,
            v3(-0.2, 0.2),
            v3(-PI, PI),
            random_inertia(&mut rng),
        );
    }
    urdf += "  <joint name=\"tool\" type=\"fixed\"><parent link=\"l4\"/><child link=\"tool0\"/>\
             <origin xyz=\"0 0 0.1\"/></joint>\n  <link name=\"tool0\"/>\n</robot>\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("random.urdf");
    std::fs::write(&path, &urdf).unwrap();
    check::<3>(&path, None, 14, false);
}

/// The Panda arm to its hand's TCP (full inertia tensors, seven joints, the
/// hand merged into link 7 through a −π/4 turn): SymPy needs about 20 s, too
/// long for the test suite. `cargo test -p armdyn-model --test sympy_kane --
/// --ignored` runs it.
#[test]
#[ignore = "SymPy's KanesMethod takes about 20 s on the Panda"]
fn kane_script_matches_the_reference_on_the_panda() {
    if python_peer_or_skip("sympy", "sympy", "the KanesMethod baseline is checked") {
        let urdf = root().join("crates/model/tests/data/panda.urdf");
        check::<7>(&urdf, Some("panda_hand_tcp"), 15, false);
    }
}

/// `--lagrange` on a small chain: a revolute joint about the horizontal y, a
/// prismatic one along its link's x (a quarter turn about x between them), a
/// revolute one about its link's y; full inertia tensors, gravity on every
/// joint. (Oblique axes make LagrangesMethod slow;
/// KanesMethod is checked on them above.)
#[test]
fn lagrange_script_matches_the_reference_on_a_small_chain() {
    if !python_peer_or_skip("sympy", "sympy", "the KanesMethod baseline is checked") {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let joints = [
        ("revolute", "0 1 0", "0 0 0", "0 0 0.3"),
        ("prismatic", "1 0 0", "1.5707963267948966 0 0", "0.1 0 0.2"),
        ("revolute", "0 1 0", "0 0 0", "0.25 0 0"),
    ];
    let mut urdf = String::from("<robot name=\"small\">\n  <link name=\"l0\"/>\n");
    for (k, (kind, axis, rpy, xyz)) in joints.iter().enumerate() {
        urdf += &format!(
            "  <joint name=\"j{}\" type=\"{kind}\"><parent link=\"l{k}\"/><child link=\"l{}\"/>\
             <origin xyz=\"{xyz}\" rpy=\"{rpy}\"/><axis xyz=\"{axis}\"/></joint>\n",
            k + 1,
            k + 1,
        );
        urdf += &format!(
            "  <link name=\"l{}\"><inertial><origin xyz=\"0.05 -0.02 0.1\"/>{}</inertial></link>\n",
            k + 1,
            random_inertia(&mut rng),
        );
    }
    urdf += "</robot>\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.urdf");
    std::fs::write(&path, &urdf).unwrap();
    check::<3>(&path, None, 17, true);
}
