//! The regressor against independent oracles: `Y(q, q̇, q̈) π` equals the runtime's hand-written
//! spatial RNEA (`SpatialChain`, which works on the model's mass, centre of mass and inertia
//! about it, never on standard parameters) for every shipped spatial model and the URDF arms,
//! at random states and at random valid parameters; the lecture's two-link arm against its
//! closed form; and the conversions between model and standard parameters both ways.

use std::path::PathBuf;

use armdyn_identify::{
    BaseParameters, LinkStandard, PlanarStandard, Regressor, RegressorOptions, spatial_standard,
    with_spatial_standard,
};
use armdyn_model::urdf::{Selection, import_file};
use armdyn_model::{AnyModel, Inertia, Model, SpatialModel};
use armdyn_runtime::nalgebra::{DVector, SVector};
use armdyn_runtime::reference::spatial::SpatialChain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn spatial_models() -> Vec<(String, SpatialModel)> {
    let mut out = Vec::new();
    for name in ["human_arm", "scara", "puma560", "ur5"] {
        let path = root().join("models").join(format!("{name}.toml"));
        let m = SpatialModel::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        out.push((name.to_string(), m));
    }
    for (file, tip) in [
        ("ur5.urdf", Some("tool0")),
        ("scara.urdf", None),
        ("panda.urdf", Some("panda_hand_tcp")),
    ] {
        let path = root().join("crates/model/tests/data").join(file);
        let selection = Selection {
            tip: tip.map(str::to_string),
            ..Default::default()
        };
        let m = import_file(&path, &selection)
            .unwrap_or_else(|e| panic!("{file}: {e}"))
            .model;
        out.push((file.to_string(), m));
    }
    out
}

/// `model` with every movable link's inertials changed at random but kept a rigid body's:
/// mass scaled by [0.5, 2], centre of mass moved by up to 5 cm, inertia scaled by [0.5, 2]
/// plus a random positive semi-definite part, damping in [0, 0.5].
fn perturbed(model: &SpatialModel, rng: &mut ChaCha8Rng) -> SpatialModel {
    let mut m = model.merge_fixed();
    for j in &mut m.joints {
        let l = &mut j.link;
        if l.mass == 0.0 {
            l.mass = rng.random_range(0.1..1.0);
        } else {
            l.mass *= rng.random_range(0.5..2.0);
        }
        for c in &mut l.com {
            *c += rng.random_range(-0.05..0.05);
        }
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.1..0.1));
        let extra = Inertia::steiner(rng.random_range(0.0..0.5), a);
        let s = rng.random_range(0.5..2.0);
        l.inertia = Inertia::from_matrix(&(l.inertia.matrix() * s)).plus(&extra);
        j.damping = rng.random_range(0.0..0.5);
    }
    m
}

/// `|a − b|∞ ≤ rel · max(|b|∞, 1)`.
#[track_caller]
fn close(what: &str, a: &[f64], b: &[f64], rel: f64) {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        diff <= rel * scale,
        "{what}: difference {diff:e} (allowed {:e})\n {a:?}\n {b:?}",
        rel * scale
    );
}

fn check<const N: usize>(name: &str, model: &SpatialModel, rng: &mut ChaCha8Rng) {
    let y = Regressor::spatial(model, RegressorOptions::default()).unwrap();
    assert_eq!(y.dof(), N, "{name}");
    assert_eq!(y.parameters().len(), 11 * N);
    for (label, m) in [
        ("model", model.merge_fixed()),
        ("random", perturbed(model, rng)),
    ] {
        let chain = SpatialChain::<f64, N>::from_model(&m).unwrap();
        let pi = y.values_of(&spatial_standard(&m)).unwrap();
        for _ in 0..5 {
            let q = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let qd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let qdd = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let yv = y.eval(q.as_slice(), qd.as_slice(), qdd.as_slice()).unwrap();
            let tau = &yv * &pi;
            let reference = chain.inverse_dynamics(&q, &qd, &qdd);
            close(
                &format!("{name} ({label} parameters) at q = {q:?}"),
                tau.as_slice(),
                reference.as_slice(),
                1e-12,
            );
        }
    }
}

#[test]
fn y_pi_equals_the_reference_rnea_for_every_shipped_and_urdf_chain() {
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    for (name, model) in spatial_models() {
        match model.merge_fixed().joints.len() {
            4 => check::<4>(&name, &model, &mut rng),
            6 => check::<6>(&name, &model, &mut rng),
            7 => check::<7>(&name, &model, &mut rng),
            n => panic!("{name}: {n} joints"),
        }
    }
}

/// A random chain with prismatic joints and general axes and origins.
#[test]
fn random_chains_with_prismatic_joints_match_the_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(2517);
    for case in 0..6 {
        let mut src = String::from("gravity = [0.3, -1.2, -9.6]\n");
        for j in 0..4 {
            let kind = if (case + j) % 3 == 0 {
                "prismatic"
            } else {
                "revolute"
            };
            let v = |rng: &mut ChaCha8Rng| rng.random_range(-0.4..0.4);
            src.push_str(&format!(
                "[[joints]]\ntype = \"{kind}\"\norigin = {{ xyz = [{}, {}, {}], rpy = [{}, {}, {}] }}\n\
                 axis = [{}, {}, 1]\n[joints.link]\nmass = {}\ncom = [{}, {}, {}]\n\
                 inertia = {{ ixx = 0.05, iyy = 0.04, izz = 0.03, ixy = 0.001, ixz = -0.002, iyz = 0.0015 }}\n",
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
                rng.random_range(0.5..3.0),
                v(&mut rng),
                v(&mut rng),
                v(&mut rng),
            ));
        }
        let model = SpatialModel::from_toml_str(&src, "random.toml").unwrap();
        check::<4>(&format!("random chain {case}"), &model, &mut rng);
    }
}

/// The columns are functions of the state alone: the standard-parameter symbols, which the
/// graph keeps, have no effect on them.
#[test]
fn columns_do_not_depend_on_the_parameter_symbols() {
    let (_, model) = spatial_models().remove(3); // ur5
    let y = Regressor::spatial(&model, RegressorOptions::default()).unwrap();
    let (graph, nodes) = y.nodes();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let state: Vec<f64> = (0..18).map(|_| rng.random_range(-2.0..2.0)).collect();
    let at = |params: Vec<f64>| {
        graph
            .eval(nodes, &[params, state.clone()].concat())
            .unwrap()
    };
    let zero = at(vec![0.0; 66]);
    let random = at((0..66).map(|_| rng.random_range(-5.0..5.0)).collect());
    assert_eq!(zero, random);
    let yv = y.eval(&state[..6], &state[6..12], &state[12..]).unwrap();
    assert_eq!(yv.transpose().as_slice(), zero.as_slice());
}

fn two_link() -> Model {
    Model::from_file(&root().join("models/two_link.toml")).unwrap()
}

/// The lecture's 2-link arm: τ = M q̈ + C + G + D with M, C, G as the README prints them,
/// written as columns of m₁, m₁r₁, I₁ + m₁r₁², b₁, m₂, m₂r₂, I₂ + m₂r₂², b₂.
#[test]
fn two_link_regressor_is_the_closed_form() {
    let mut model = two_link();
    model.links[0].damping = 0.3;
    model.links[1].damping = 0.2;
    let y = Regressor::planar(&model, RegressorOptions::default()).unwrap();
    let names: Vec<&str> = y.parameters().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["m1", "mr1", "zz1", "b1", "m2", "mr2", "zz2", "b2"]);
    let (l1, g) = (model.links[0].length, model.gravity);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..10 {
        let q: [f64; 2] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let qd: [f64; 2] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let qdd: [f64; 2] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let (s1, c2, s2, s12) = (q[0].sin(), q[1].cos(), q[1].sin(), (q[0] + q[1]).sin());
        let expected = [
            [0.0, 0.0],
            [g * s1, 0.0],
            [qdd[0], 0.0],
            [qd[0], 0.0],
            [l1 * l1 * qdd[0] + g * l1 * s1, 0.0],
            [
                l1 * (2.0 * c2 * qdd[0] + c2 * qdd[1]
                    - s2 * qd[1] * qd[1]
                    - 2.0 * s2 * qd[0] * qd[1])
                    + g * s12,
                l1 * c2 * qdd[0] + l1 * s2 * qd[0] * qd[0] + g * s12,
            ],
            [qdd[0] + qdd[1], qdd[0] + qdd[1]],
            [0.0, qd[1]],
        ];
        let yv = y.eval(&q, &qd, &qdd).unwrap();
        for (k, col) in expected.iter().enumerate() {
            close(
                &format!("column {} at q = {q:?}", names[k]),
                &[yv[(0, k)], yv[(1, k)]],
                col,
                1e-13,
            );
        }
        // π of the model gives the lecture's τ.
        let pi = y.model_values();
        let l = &model.links;
        let (m1, r1, i1) = (l[0].mass, l[0].com, l[0].inertia);
        let (m2, r2, i2) = (l[1].mass, l[1].com, l[1].inertia);
        let m11 = i1 + i2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2 + 2.0 * l1 * r2 * c2);
        let m12 = i2 + m2 * (r2 * r2 + l1 * r2 * c2);
        let m22 = i2 + m2 * r2 * r2;
        let c1 = -2.0 * l1 * m2 * r2 * s2 * qd[0] * qd[1] - l1 * m2 * r2 * s2 * qd[1] * qd[1];
        let cc2 = l1 * m2 * r2 * s2 * qd[0] * qd[0];
        let g1 = g * s1 * (m1 * r1 + l1 * m2) + g * m2 * r2 * s12;
        let g2 = g * m2 * r2 * s12;
        let tau = [
            m11 * qdd[0] + m12 * qdd[1] + c1 + g1 + 0.3 * qd[0],
            m12 * qdd[0] + m22 * qdd[1] + cc2 + g2 + 0.2 * qd[1],
        ];
        close("τ of the model", (&yv * &pi).as_slice(), &tau, 1e-13);
    }
}

#[test]
fn coulomb_columns_are_the_signs_of_the_rates() {
    let y = Regressor::planar(
        &two_link(),
        RegressorOptions {
            damping: true,
            coulomb: true,
        },
    )
    .unwrap();
    let names: Vec<&str> = y.parameters().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names[3..5], ["b1", "fc1"]);
    let yv = y.eval(&[0.1, 0.2], &[-0.5, 0.0], &[0.0, 0.0]).unwrap();
    assert_eq!((yv[(0, 4)], yv[(1, 4)]), (-1.0, 0.0));
    assert_eq!((yv[(0, 9)], yv[(1, 9)]), (0.0, 0.0));
}

#[test]
fn conversions_round_trip() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (name, model) in spatial_models() {
        let m = perturbed(&model, &mut rng);
        let back = with_spatial_standard(&m, &spatial_standard(&m)).unwrap();
        for (a, b) in m.joints.iter().zip(&back.joints) {
            close(
                &format!("{name}: mass"),
                &[b.link.mass],
                &[a.link.mass],
                1e-14,
            );
            close(&format!("{name}: com"), &b.link.com, &a.link.com, 1e-13);
            close(
                &format!("{name}: inertia"),
                &b.link.inertia.values(),
                &a.link.inertia.values(),
                1e-12,
            );
            assert_eq!(a.damping, b.damping);
        }
    }
    // Steiner by hand: a 2 kg point at (0.1, 0.2, 0.3) with no own inertia.
    let s = LinkStandard::from_body(2.0, [0.1, 0.2, 0.3], &Inertia::ZERO, 0.0);
    close(
        "J",
        &s.inertia.values(),
        &[0.26, 0.20, 0.10, -0.04, -0.06, -0.12],
        1e-15,
    );
    close("h", &s.first_moment, &[0.2, 0.4, 0.6], 1e-15);
    // Planar: m r and I + m r².
    let arm = two_link();
    let p = PlanarStandard::from_link(&arm.links[1]);
    let l = &arm.links[1];
    close(
        "planar",
        &[p.first_moment, p.inertia],
        &[l.mass * l.com, l.inertia + l.mass * l.com * l.com],
        1e-15,
    );
    let back = p.to_link(l).unwrap();
    close(
        "planar back",
        &[back.com, back.inertia],
        &[l.com, l.inertia],
        1e-14,
    );
}

#[test]
fn unphysical_parameters_are_refused_with_the_link() {
    let (_, model) = spatial_models().remove(3);
    let y = Regressor::spatial(&model, RegressorOptions::default()).unwrap();
    let mut pi: DVector<f64> = y.model_values();
    pi[11 * 2] = -1.0; // m3
    pi[11 * 4 + 4] = -0.5; // xx5
    let e = y.model_with(&pi).unwrap_err().to_string();
    assert!(
        e.contains("link 3") && e.contains("mass is negative"),
        "{e}"
    );
    assert!(e.contains("link 5"), "{e}");
    // The model's own parameters give the model back.
    let AnyModel::Spatial(back) = y.model_with(&y.model_values()).unwrap() else {
        panic!("a spatial model");
    };
    assert_eq!(back.joints.len(), 6);
    // Absolute angles are refused, naming the model.
    let dp = Model::from_file(&root().join("models/double_pendulum.toml")).unwrap();
    let e = Regressor::planar(&dp, RegressorOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("relative angles"), "{e}");
    // Wrong lengths and non-finite states are errors.
    assert!(y.eval(&[0.0; 5], &[0.0; 6], &[0.0; 6]).is_err());
    assert!(y.eval(&[f64::NAN; 6], &[0.0; 6], &[0.0; 6]).is_err());
}

/// The Stäubli RX-90 of Khalil & Dombre's modified DH table (D3 = RL4 = 0.45 m), every
/// standard parameter symbolic: its inverse dynamics takes fewer multiplications than
/// SYMORO's customized Newton–Euler output (325 multiplications, 282 additions without friction
/// and rotor inertia), with as many additions but one, and `Y·π` equals the reference RNEA.
#[test]
fn rx90_needs_fewer_multiplications_than_symoro() {
    let rx90 =
        SpatialModel::from_file(&root().join("crates/identify/tests/data/rx90.toml")).unwrap();
    let s = armdyn_spatial::derive_standard(&rx90).unwrap();
    let count = s.graph.count(&s.tau);
    // The damping bⱼ q̇ⱼ takes one multiplication and one addition per joint.
    let (muls, adds) = (count.muls - 6, count.adds - 6);
    println!(
        "RX-90, τ in the standard parameters: {count}; without the damping {muls} multiplications, {adds} additions"
    );
    assert!(muls < 325, "{count}");
    assert!(adds <= 285, "{count}");
    let y = Regressor::spatial(&rx90, RegressorOptions::default()).unwrap();
    assert_eq!(BaseParameters::of(&y).unwrap().len(), 42);
    check::<6>("rx90", &rx90, &mut ChaCha8Rng::seed_from_u64(90));
}
