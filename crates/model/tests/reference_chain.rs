//! The loaded descriptions against the runtime's independent spatial
//! reference (a hand-written RNEA/CRBA in URDF semantics): the same frames,
//! and, for planar arms written as spatial chains, the planar two-link
//! closed form of M(q) and G(q).

use std::f64::consts::PI;
use std::path::PathBuf;

use armdyn_model::urdf::{Selection, import_file};
use armdyn_model::{Model, SpatialModel};
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::spatial::SpatialChain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The reference chain of a model (fixed joints merged first).
fn reference<const N: usize>(model: &SpatialModel) -> SpatialChain<f64, N> {
    SpatialChain::from_model(model).unwrap_or_else(|e| panic!("{e}"))
}

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file)
}

fn same_frames<const N: usize>(model: &SpatialModel, rng: &mut ChaCha8Rng) {
    let chain = reference::<N>(model);
    let merged = model.merge_fixed();
    for _ in 0..50 {
        let q: [f64; N] = std::array::from_fn(|_| rng.random_range(-PI..PI));
        let frames = chain.frames(&SVector::from(q));
        let ours = merged.forward_kinematics(&q);
        for (i, (theirs, ours)) in frames.links.iter().zip(&ours).enumerate() {
            let d = (theirs.to_homogeneous() - ours.to_homogeneous())
                .abs()
                .max();
            assert!(d < 1e-12, "{}: link {i} differs by {d:e}", model.name);
        }
        let d = (frames.tip.to_homogeneous() - model.tip_pose(&q).to_homogeneous())
            .abs()
            .max();
        assert!(d < 1e-12, "{}: tip differs by {d:e}", model.name);
    }
}

#[test]
fn imported_arms_have_the_reference_frames() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let ur5 = import_file(
        &data("ur5.urdf"),
        &Selection {
            root: None,
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    same_frames::<6>(&ur5, &mut rng);
    let scara = import_file(&data("scara.urdf"), &Selection::default())
        .unwrap()
        .model;
    same_frames::<4>(&scara, &mut rng);
    // The reference's mass matrix of the imported arms is symmetric
    // positive definite.
    let chain = reference::<6>(&ur5);
    let m = chain.mass_matrix(&SVector::from([0.1, -0.7, 1.2, 0.4, -0.3, 0.9]));
    assert!((m - m.transpose()).abs().max() < 1e-12);
    assert!(m.cholesky().is_some());
}

#[test]
fn planar_two_link_as_spatial_matches_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..20 {
        let (m1, m2) = (rng.random_range(0.5..3.0), rng.random_range(0.5..3.0));
        let (l1, l2) = (rng.random_range(0.2..1.0), rng.random_range(0.2..1.0));
        let (r1, r2) = (rng.random_range(0.0..l1), rng.random_range(0.0..l2));
        let (i1, i2) = (rng.random_range(0.0..0.1), rng.random_range(0.0..0.1));
        let g = 9.81;
        let src = format!(
            "[[links]]\nmass = {m1:?}\nlength = {l1:?}\ncom = {r1:?}\ninertia = {i1:?}\n\
             [[links]]\nmass = {m2:?}\nlength = {l2:?}\ncom = {r2:?}\ninertia = {i2:?}\n"
        );
        let planar = Model::from_toml_str(&src, "two_link.toml").unwrap();
        let chain = reference::<2>(&SpatialModel::from_planar(&planar));
        for _ in 0..10 {
            let q = [rng.random_range(-PI..PI), rng.random_range(-PI..PI)];
            let c2 = q[1].cos();
            let m = chain.mass_matrix(&SVector::from(q));
            let m11 = i1 + i2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2 + 2.0 * l1 * r2 * c2);
            let m12 = i2 + m2 * (r2 * r2 + l1 * r2 * c2);
            let m22 = i2 + m2 * r2 * r2;
            let expected = armdyn_runtime::nalgebra::Matrix2::new(m11, m12, m12, m22);
            assert!((m - expected).abs().max() < 1e-12, "{m} vs {expected}");
            // U = −m₁ g r₁ cos q₁ − m₂ g (l₁ cos q₁ + r₂ cos(q₁ + q₂)).
            let s1 = q[0].sin();
            let s12 = (q[0] + q[1]).sin();
            let gq = chain.gravity(&SVector::from(q));
            let g1 = m1 * g * r1 * s1 + m2 * g * (l1 * s1 + r2 * s12);
            let g2 = m2 * g * r2 * s12;
            assert!((gq[0] - g1).abs() < 1e-12 && (gq[1] - g2).abs() < 1e-12);
        }
    }
}
