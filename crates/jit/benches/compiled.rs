//! Speed of the arms compiled at run time (UR5, Panda) against the code generated for the same
//! models at build time (`armdyn-generated`) and against the runtime's hand-written
//! `SpatialChain`, in the same run; then the compile time of every function of the UR5 and the
//! Panda.
//!
//! Every implementation is called through an `#[inline(never)]` wrapper, its whole result
//! passed to `black_box`, cycling through 256 pre-drawn random states; each pair runs in
//! alternating batches of about 20 ms, the median of 15 batches each and each ratio the median
//! of the 15 per-pair ratios (`generated/benches/support/timing.rs`, shared with the generated
//! crate's benches). Run with `cargo bench -p armdyn-jit --bench compiled`.

#[path = "../../../generated/benches/support/timing.rs"]
mod timing;

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use armdyn_generated::spatial::{Panda, Ur5};
use armdyn_jit::{ArmOptions, CompileOptions, CompiledSpatial, Function, Functions};
use armdyn_model::SpatialModel;
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::reference::spatial::SpatialChain;
use timing::{STATES, compare, forward_dynamics, inverse_dynamics, mass_matrix, median, states};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rows<G: ArmDynamics<f64, N>, const N: usize>(name: &str, generated: &G, model: &SpatialModel) {
    let options = ArmOptions {
        eager: Functions::ALL,
        ..ArmOptions::default()
    };
    let code = CompiledSpatial::new(model, &options).unwrap();
    let compiled = code.arm::<N>().unwrap();
    let chain = SpatialChain::<f64, N>::from_model(model).unwrap();
    let s = states::<N>(N as u64, [3.0, 2.0, 5.0, 10.0]);
    // Same answers before timing.
    for i in 0..STATES {
        let a = compiled.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i]);
        let b = generated.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i]);
        let c = chain.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i]);
        let scale = a.amax().max(1.0);
        assert!(
            (a - b).amax() <= 1e-9 * scale,
            "{name}: compiled and generated disagree"
        );
        assert!(
            (a - c).amax() <= 1e-9 * scale,
            "{name}: compiled and reference disagree"
        );
    }
    let (compiled, generated, chain) = (
        black_box(&compiled),
        black_box(generated),
        black_box(&chain),
    );
    type Case<'a> = (&'a str, (f64, f64, f64), (f64, f64, f64));
    let cases: [Case; 3] = [
        (
            "τ (RNEA)",
            compare(
                |i| inverse_dynamics(compiled, &s.q[i], &s.qd[i], &s.qdd[i]),
                |i| inverse_dynamics(generated, &s.q[i], &s.qd[i], &s.qdd[i]),
            ),
            compare(
                |i| inverse_dynamics(compiled, &s.q[i], &s.qd[i], &s.qdd[i]),
                |i| inverse_dynamics(chain, &s.q[i], &s.qd[i], &s.qdd[i]),
            ),
        ),
        (
            "M (CRBA)",
            compare(
                |i| mass_matrix(compiled, &s.q[i]),
                |i| mass_matrix(generated, &s.q[i]),
            ),
            compare(
                |i| mass_matrix(compiled, &s.q[i]),
                |i| mass_matrix(chain, &s.q[i]),
            ),
        ),
        (
            "FD (Cholesky of M)",
            compare(
                |i| forward_dynamics(compiled, &s.q[i], &s.qd[i], &s.tau[i]),
                |i| forward_dynamics(generated, &s.q[i], &s.qd[i], &s.tau[i]),
            ),
            compare(
                |i| forward_dynamics(compiled, &s.q[i], &s.qd[i], &s.tau[i]),
                |i| forward_dynamics(chain, &s.q[i], &s.qd[i], &s.tau[i]),
            ),
        ),
    ];
    for (what, (c, g, r), (c2, h, r2)) in cases {
        println!(
            "| {name} | {what} | {:.1} | {g:.1} | {r:.2} | {h:.1} | {r2:.2} |",
            0.5 * (c + c2)
        );
    }
}

/// Median compile times (derivation excluded) of 7 compilations: every function, every
/// function with `∂τ/∂q`, `∂τ/∂q̇`, and what a simulation calls (forward dynamics and the
/// energies: what compilation on first use compiles for `armdyn simulate`); then each function
/// alone, on one thread, to show where the time goes.
fn compile_times(name: &str, model: &SpatialModel) {
    let dynamics = armdyn_spatial::derive(model, &armdyn_spatial::Options::default()).unwrap();
    let time = |eager: Functions, derivatives: bool, threads: usize| {
        let options = ArmOptions {
            derivatives,
            eager,
            compile: CompileOptions {
                threads,
                ..CompileOptions::default()
            },
        };
        let mut wall = Vec::new();
        let mut nodes = 0;
        for _ in 0..7 {
            let t = Instant::now();
            let code = CompiledSpatial::from_dynamics(dynamics.clone(), &options).unwrap();
            wall.push(t.elapsed().as_secs_f64() * 1e3);
            assert_eq!(code.compiled(), eager);
            nodes = eager.iter().map(|f| code.nodes(f)).sum::<usize>();
            black_box(code);
        }
        (nodes, median(wall))
    };
    let t = Instant::now();
    black_box(armdyn_spatial::derive(model, &armdyn_spatial::Options::default()).unwrap());
    let derive = t.elapsed().as_secs_f64() * 1e3;
    for (what, eager, derivatives) in [
        ("all", Functions::ALL.without(Function::Derivatives), false),
        ("all + ∂τ/∂q, ∂τ/∂q̇", Functions::ALL, true),
        ("simulation (FD, T, U)", Functions::SIMULATION, false),
    ] {
        let (nodes, ms) = time(eager, derivatives, 0);
        println!("| {name} | {what} | {nodes} | {ms:.1} ms | {derive:.1} ms |");
    }
    for f in Function::ALL {
        let (nodes, ms) = time(Functions::NONE.with(f), true, 1);
        println!("| {name} | {f:?} alone, one thread | {nodes} | {ms:.2} ms | |");
    }
}

fn main() {
    let ur5 = SpatialModel::from_file(&root().join("models/ur5.toml")).unwrap();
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
    println!(
        "armdyn compiled at run time against generated code and the hand-written SpatialChain \
         (ns per call; ratios = compiled / other, medians of 15 alternating pairs)\n"
    );
    println!(
        "| arm | quantity | compiled (ns) | generated (ns) | compiled / generated | SpatialChain (ns) | compiled / SpatialChain |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|");
    rows::<Ur5, 6>("UR5", &Ur5::default(), &ur5);
    rows::<Panda, 7>("Panda", &Panda::default(), &panda);
    println!("\nCompile time of every function (median of 7; the derivation alone beside it)\n");
    println!("| arm | functions | program nodes | compile | derive |");
    println!("|---|---|---:|---:|---:|");
    compile_times("UR5", &ur5);
    compile_times("Panda", &panda);
}
