//! The imported URDF arms against Pinocchio, an independent reader and dynamics library: M(q),
//! G(q) and the tip pose at a few configurations, from Pinocchio's URDF model reduced to the
//! chain (`buildReducedModel`: side branches on movable joints locked at 0 or at given
//! positions, fixed-joint subtrees merged into their body, as the importer does). The values are committed
//! test data (`crates/model/tests/data/pinocchio_reference.json`, written once by
//! `bench/pinocchio_reference.py`), so Pinocchio is not needed here.
//!
//! Both of armdyn's numeric paths are checked: the structured equations of `armdyn-spatial`
//! and the runtime's reference chain (`SpatialChain::from_model`). They share the model's
//! `Origin::rotation()` and `merge_fixed()`, so their agreement with each other cannot catch a
//! bug there; Pinocchio can.

use std::path::PathBuf;

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};
use armdyn_runtime::nalgebra::{DMatrix, SVector};
use armdyn_runtime::reference::spatial::SpatialChain;
use armdyn_spatial::{Options, derive};
use serde_json::Value;

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../model/tests/data")
        .join(file)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// `|a − b| ≤ rel · max(|a|∞, |b|∞, 1)`.
#[track_caller]
fn close(what: &str, a: &[f64], b: &[f64], rel: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let big = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = big(a).max(big(b)).max(1.0);
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        diff <= rel * scale,
        "{what}: largest difference {diff:e} (allowed {:e})\n armdyn    {a:?}\n Pinocchio {b:?}",
        rel * scale
    );
}

/// One arm against its Pinocchio values.
fn check<const N: usize>(arm: &Value, model: &SpatialModel, rel: f64) {
    let file = arm["file"].as_str().unwrap();
    let chain = SpatialChain::<f64, N>::from_model(model).unwrap_or_else(|e| panic!("{e}"));
    let d = derive(model, &Options::default()).unwrap();
    let params = d.default_parameters();
    let states = arm["states"].as_array().unwrap();
    assert!(states.len() >= 3, "{file}: a few configurations");
    for (k, s) in states.iter().enumerate() {
        let q = floats(&s["q"]);
        let what = |x: &str| format!("{file}, configuration {k} (q = {q:?}): {x}");
        let (m, g) = (floats(&s["M"]), floats(&s["G"]));
        let (p, r) = (floats(&s["tip_position"]), floats(&s["tip_rotation"]));

        // The structured equations (M row-major, the rotation row-major).
        let zero = vec![0.0; N];
        let e = d.evaluate(&params, &q, &zero, &zero).unwrap();
        close(&what("M"), e.m.transpose().as_slice(), &m, rel);
        close(&what("G"), e.g.as_slice(), &g, rel);
        close(&what("tip position"), e.tip_position.as_slice(), &p, rel);
        close(
            &what("tip rotation"),
            e.tip_rotation.transpose().as_slice(),
            &r,
            rel,
        );

        // The reference chain.
        let sq = SVector::<f64, N>::from_column_slice(&q);
        let mc = DMatrix::from_column_slice(N, N, chain.mass_matrix(&sq).as_slice());
        close(&what("chain M"), mc.transpose().as_slice(), &m, rel);
        close(&what("chain G"), chain.gravity(&sq).as_slice(), &g, rel);
        let pose = chain.tip_pose(&sq);
        close(
            &what("chain tip position"),
            pose.translation.vector.as_slice(),
            &p,
            rel,
        );
        close(
            &what("chain tip rotation"),
            pose.rotation.matrix().transpose().as_slice(),
            &r,
            rel,
        );
    }
}

#[test]
fn imported_arms_match_pinocchio() {
    let text = std::fs::read_to_string(data("pinocchio_reference.json")).unwrap();
    let reference: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(floats(&reference["gravity"]), [0.0, 0.0, -9.81]);
    let arms = reference["arms"].as_array().unwrap();
    let files: Vec<&str> = arms.iter().map(|a| a["file"].as_str().unwrap()).collect();
    assert_eq!(
        files,
        [
            "side_branches.urdf",
            "side_branches.urdf",
            "ur5.urdf",
            "scara.urdf",
            "panda.urdf"
        ]
    );
    for arm in arms {
        let file = arm["file"].as_str().unwrap();
        let tip = arm["tip"].as_str().unwrap();
        // Side-branch joints locked at positions other than 0, where given.
        let locked_at: Vec<(String, f64)> = arm["locked_at"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(name, q)| (name.clone(), q.as_f64().unwrap()))
            .collect();
        let selection = Selection {
            tip: Some(tip.into()),
            locked_at,
            ..Default::default()
        };
        let model = import_file(&data(file), &selection)
            .unwrap_or_else(|e| panic!("{e}"))
            .model;
        assert_eq!(model.gravity, [0.0, 0.0, -9.81]);
        // The same joints, and every body Pinocchio moves: side branches included.
        let joints: Vec<&str> = model
            .joints
            .iter()
            .filter(|j| j.kind.is_movable())
            .map(|j| j.name.as_str())
            .collect();
        let theirs: Vec<&str> = arm["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        assert_eq!(joints, theirs, "{file}");
        let mass: f64 = model.joints.iter().map(|j| j.link.mass).sum();
        close(
            &format!("{file}: moving mass"),
            &[mass],
            &[arm["moving_mass"].as_f64().unwrap()],
            1e-14,
        );
        // ur5.urdf writes π as 3.14159265, which the importer takes as the exact quarter
        // turn it means (within 1e-6 rad) and Pinocchio as written: they differ by 3.6e-9 rad.
        let rel = if file == "ur5.urdf" { 1e-8 } else { 1e-12 };
        match model.dof() {
            4 => check::<4>(arm, &model, rel),
            6 => check::<6>(arm, &model, rel),
            7 => check::<7>(arm, &model, rel),
            n => panic!("{file}: {n} joints"),
        }
    }
}

/// The side branches matter: leaving out what hangs behind the movable joints off the chain
/// (the old behaviour, `SideBranches::Drop`) moves M and G away from Pinocchio's by far more
/// than the tolerance above.
#[test]
fn dropping_side_branches_departs_from_pinocchio() {
    let text = std::fs::read_to_string(data("pinocchio_reference.json")).unwrap();
    let reference: Value = serde_json::from_str(&text).unwrap();
    let arm = &reference["arms"][0];
    assert_eq!(arm["file"], "side_branches.urdf");
    let selection = Selection {
        tip: Some("tcp".into()),
        side_branches: armdyn_model::urdf::SideBranches::Drop,
        ..Default::default()
    };
    let model = import_file(&data("side_branches.urdf"), &selection)
        .unwrap()
        .model;
    let d = derive(&model, &Options::default()).unwrap();
    let s = &arm["states"][1];
    let q = floats(&s["q"]);
    let e = d
        .evaluate(&d.default_parameters(), &q, &[0.0; 4], &[0.0; 4])
        .unwrap();
    let g = floats(&s["G"]);
    let off =
        e.g.iter()
            .zip(&g)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
    assert!(off > 1e-2, "G differs by only {off:e}");
}
