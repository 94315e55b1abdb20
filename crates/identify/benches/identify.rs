//! Times of the identification steps and operation counts, printed (no statistics harness):
//! for the UR5, the PUMA 560 and the Panda, the derivation of the regressor, the base
//! parameters, the operations of τ in the standard parameters and of Y; for the Panda, the
//! identification from 10 s sampled at 1 kHz (a Fourier motion, τ = Y π of the model), with
//! measured q̇, q̈ and from q alone (filtered and differentiated).

use std::path::PathBuf;
use std::time::Instant;

use armdyn_identify::excite::Fourier;
use armdyn_identify::{BaseParameters, Motion, Processing, Regressor, RegressorOptions, identify};
use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn main() {
    let shipped =
        |name: &str| SpatialModel::from_file(&root().join(format!("models/{name}.toml"))).unwrap();
    let panda = import_file(
        &root().join("crates/model/tests/data/panda.urdf"),
        &Selection {
            tip: Some("panda_hand_tcp".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    // The Stäubli RX-90, Khalil & Dombre's modified DH table, with joint damping; its
    // inertial values do not matter here: every standard parameter is a symbol.
    let rx90 =
        SpatialModel::from_file(&root().join("crates/identify/tests/data/rx90.toml")).unwrap();
    for (name, model) in [
        ("RX-90", rx90),
        ("UR5", shipped("ur5")),
        ("PUMA 560", shipped("puma560")),
        ("Panda", panda.clone()),
    ] {
        let t0 = Instant::now();
        let y = Regressor::spatial(&model, RegressorOptions::default()).unwrap();
        let t_derive = t0.elapsed();
        let t0 = Instant::now();
        let base = BaseParameters::of(&y).unwrap();
        let t_base = t0.elapsed();
        let s = armdyn_spatial::derive_standard(&model).unwrap();
        let tau_ops = s.graph.count(&s.tau);
        let (graph, nodes) = y.nodes();
        let y_ops = graph.count(nodes);
        println!(
            "{name}: regressor derived in {:.2} ms, base parameters ({} of {}) in {:.2} ms; \
             τ in the standard parameters: {tau_ops}; Y: {y_ops}",
            t_derive.as_secs_f64() * 1e3,
            base.len(),
            y.parameters().len(),
            t_base.as_secs_f64() * 1e3
        );
    }
    // The Panda: 10 s at 1 kHz.
    let y = Regressor::spatial(&panda, RegressorOptions::default()).unwrap();
    let base = BaseParameters::of(&y).unwrap();
    let pi = y.model_values();
    let n = y.dof();
    let fourier = Fourier {
        period: 10.0,
        offset: vec![0.0; n],
        a: (0..n)
            .map(|j| {
                (0..5)
                    .map(|l| 0.3 * (((j * 5 + l) as f64 * 1.7).sin()))
                    .collect()
            })
            .collect(),
        b: (0..n)
            .map(|j| {
                (0..5)
                    .map(|l| 0.3 * (((j * 5 + l) as f64 * 2.3).cos()))
                    .collect()
            })
            .collect(),
    };
    let mut motion = Motion {
        t: Vec::new(),
        q: vec![Vec::new(); n],
        qd: Some(vec![Vec::new(); n]),
        qdd: Some(vec![Vec::new(); n]),
        tau: vec![Vec::new(); n],
    };
    for k in 0..10_001 {
        let t = k as f64 * 1e-3;
        let (q, qd, qdd) = fourier.state(t);
        let tau = y.eval(&q, &qd, &qdd).unwrap() * &pi;
        motion.t.push(t);
        for j in 0..n {
            motion.q[j].push(q[j]);
            motion.qd.as_mut().unwrap()[j].push(qd[j]);
            motion.qdd.as_mut().unwrap()[j].push(qdd[j]);
            motion.tau[j].push(tau[j]);
        }
    }
    let truth = base.values(&pi);
    for (label, processing) in [
        ("measured q̇, q̈", Processing::default()),
        (
            "q alone, 20 Hz",
            Processing {
                differentiate: true,
                cutoff: Some(20.0),
                ..Processing::default()
            },
        ),
    ] {
        let t0 = Instant::now();
        let id = identify(&y, &base, &motion, &processing).unwrap();
        let dt = t0.elapsed();
        let worst = (0..base.len())
            .map(|i| (id.estimate.values[i] - truth[i]).abs() / (truth[i].abs() + 1e-3))
            .fold(0.0f64, f64::max);
        println!(
            "Panda, 10 s at 1 kHz ({label}): identified in {:.3} s ({} samples used), largest \
             relative error {worst:.2e}",
            dt.as_secs_f64(),
            id.samples
        );
    }
}
