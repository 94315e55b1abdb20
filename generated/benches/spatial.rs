//! Speed of the generated spatial arms (UR5, Panda) against the runtime's hand-written numeric
//! spatial chain (`SpatialChain`: RNEA for τ, CRBA for M, the articulated-body algorithm and
//! the Cholesky forward dynamics), built from the same model and measured in the same run.
//!
//! Every implementation is called through an `#[inline(never)]` wrapper, its whole result
//! passed to `black_box`, cycling through 256 pre-drawn random states; generated code and the
//! baseline run in alternating batches of about 20 ms, each time the median of 15 batches and
//! each ratio the median of the 15 per-pair ratios. Run with
//! `cargo bench -p armdyn-generated --bench spatial`.

#[path = "../tests/support/chain.rs"]
mod support;
#[path = "support/timing.rs"]
mod timing;
use std::hint::black_box;
use std::path::PathBuf;
use support::chain;
use timing::{STATES, compare, forward_dynamics, inverse_dynamics, mass_matrix, states};

use armdyn_generated::spatial::{Panda, Ur5};
use armdyn_model::SpatialModel;
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::spatial::SpatialChain;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[inline(never)]
fn forward_dynamics_aba<const N: usize>(
    chain: &SpatialChain<f64, N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    tau: &SVector<f64, N>,
) -> SVector<f64, N> {
    chain.forward_dynamics_aba(q, qd, tau)
}

fn rows<A: ArmDynamics<f64, N>, const N: usize>(name: &str, arm: &A, model: &SpatialModel) {
    let reference = chain::<N>(model);
    let s = states::<N>(N as u64, [3.0, 2.0, 5.0, 10.0]);
    // Same answers before timing.
    for i in 0..STATES {
        let (a, b) = (
            arm.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i]),
            reference.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i]),
        );
        assert!(
            (a - b).amax() <= 1e-9 * a.amax().max(1.0),
            "{name}: generated and reference disagree"
        );
    }
    let (arm, reference) = (black_box(arm), black_box(&reference));
    let cases = [
        (
            "τ (RNEA)",
            compare(
                |i| inverse_dynamics(arm, &s.q[i], &s.qd[i], &s.qdd[i]),
                |i| inverse_dynamics(reference, &s.q[i], &s.qd[i], &s.qdd[i]),
            ),
        ),
        (
            "M (CRBA)",
            compare(
                |i| mass_matrix(arm, &s.q[i]),
                |i| mass_matrix(reference, &s.q[i]),
            ),
        ),
        (
            "FD (Cholesky of M)",
            compare(
                |i| forward_dynamics(arm, &s.q[i], &s.qd[i], &s.tau[i]),
                |i| forward_dynamics(reference, &s.q[i], &s.qd[i], &s.tau[i]),
            ),
        ),
        (
            "FD (against ABA)",
            compare(
                |i| forward_dynamics(arm, &s.q[i], &s.qd[i], &s.tau[i]),
                |i| forward_dynamics_aba(reference, &s.q[i], &s.qd[i], &s.tau[i]),
            ),
        ),
    ];
    for (what, (g, h, r)) in cases {
        println!("| {name} | {what} | {g:.1} | {h:.1} | {r:.2} |");
    }
}

fn main() {
    println!(
        "armdyn generated spatial code against the hand-written SpatialChain (ns per call; ratio = generated / hand-written, median of 15 alternating pairs)\n"
    );
    println!("| arm | quantity | generated (ns) | SpatialChain (ns) | ratio |");
    println!("|---|---|---:|---:|---:|");
    let ur5 = SpatialModel::from_file(&root().join("models/ur5.toml")).unwrap();
    rows::<Ur5, 6>("UR5", &Ur5::default(), &ur5);
    let selection = armdyn_model::urdf::Selection {
        root: None,
        tip: Some("panda_hand_tcp".into()),
        ..Default::default()
    };
    let panda = armdyn_model::urdf::import_file(
        &root().join("crates/model/tests/data/panda.urdf"),
        &selection,
    )
    .unwrap()
    .model;
    rows::<Panda, 7>("Panda", &Panda::default(), &panda);
}
