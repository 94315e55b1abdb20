//! `model_with_values` is the inverse of the derivation's parameter table: a chain given
//! random values of its parameters derives parameters whose model values are those values.

use std::path::PathBuf;

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};
use armdyn_spatial::{Options, ParameterKind, derive, model_with_values};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Random values of `model`'s parameters set with `model_with_values` come back as the model
/// values of the derived parameters, bit for bit; the gravity keeps its direction.
fn round_trip(name: &str, model: &SpatialModel, rng: &mut ChaCha8Rng) {
    let options = Options {
        symbolic_lengths: true,
        numeric: false,
    };
    let d = derive(model, &options).unwrap();
    let parameters = d.parameters();
    assert!(!parameters.is_empty(), "{name}");
    let values: Vec<f64> = parameters
        .iter()
        .map(|p| match p.kind {
            // Off-diagonal inertias small enough to keep the tensor valid; the rest positive.
            ParameterKind::Inertia
                if p.component.len() == 2 && p.component[..1] != p.component[1..] =>
            {
                rng.random_range(-1e-4..1e-4)
            }
            ParameterKind::Inertia => rng.random_range(0.5..1.0),
            ParameterKind::Com | ParameterKind::Length => rng.random_range(-0.5..0.5),
            _ => rng.random_range(0.1..10.0),
        })
        .collect();
    let merged = model.merge_fixed();
    let varied = model_with_values(&merged, parameters, &values);
    varied
        .validate()
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let again = derive(&varied, &options).unwrap();
    let names: Vec<&str> = again.parameters().iter().map(|p| p.name.as_str()).collect();
    let expected: Vec<&str> = parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, expected, "{name}");
    for (p, (q, v)) in parameters
        .iter()
        .zip(again.parameters().iter().zip(&values))
    {
        assert_eq!(q.value.to_bits(), v.to_bits(), "{name}: {}", p.name);
    }
    let unit = |g: [f64; 3]| {
        let n = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        g.map(|x| x / n)
    };
    for (a, b) in unit(varied.gravity).iter().zip(unit(merged.gravity)) {
        assert!((a - b).abs() < 1e-15, "{name}: gravity direction");
    }
}

#[test]
fn values_set_on_a_chain_are_its_derived_parameters_values() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for name in ["ur5", "human_arm", "puma560"] {
        let model = SpatialModel::from_file(&root().join(format!("models/{name}.toml"))).unwrap();
        round_trip(name, &model, &mut rng);
    }
    // A URDF chain with fixed joints between its movable ones.
    let panda = import_file(
        &root().join("crates/model/tests/data/panda.urdf"),
        &Selection {
            tip: Some("panda_hand_tcp".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    round_trip("panda", &panda, &mut rng);
}
