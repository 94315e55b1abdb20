//! Speed of the generated code, with every baseline measured in the same run:
//!
//! * the 2-link arm against the lecture's closed form written by hand
//!   (`armdyn_runtime::reference::TwoLinkClosedForm`), and
//! * chains of n = 2…10 links against a recursive Newton–Euler implementation (O(n),
//!   `armdyn_runtime::reference::Rnea`).
//!
//! Each figure is the median over 15 batches of the time per call, cycling through 256
//! pre-drawn random states so that nothing is constant-folded. Run with
//! `cargo bench -p armdyn-generated --bench dynamics`; add `RUSTFLAGS="-C target-cpu=native"`
//! to measure with FMA.

use std::hint::black_box;
use std::time::Instant;

use armdyn_generated::TwoLinkArm;
use armdyn_generated::chains::*;
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::{Rnea, TwoLinkClosedForm};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STATES: usize = 256;

struct States<const N: usize> {
    q: Vec<SVector<f64, N>>,
    qd: Vec<SVector<f64, N>>,
    qdd: Vec<SVector<f64, N>>,
}

fn states<const N: usize>(seed: u64) -> States<N> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |r: f64| {
        (0..STATES)
            .map(|_| SVector::<f64, N>::from_fn(|_, _| rng.random_range(-r..r)))
            .collect::<Vec<_>>()
    };
    States {
        q: draw(3.0),
        qd: draw(3.0),
        qdd: draw(10.0),
    }
}

/// Median nanoseconds per call of `f(i)` over 15 batches.
fn ns_per_call(mut f: impl FnMut(usize) -> f64) -> f64 {
    // Calibrate a batch to about 20 ms.
    let mut iters = 1_000usize;
    loop {
        let t = Instant::now();
        let mut acc = 0.0;
        for i in 0..iters {
            acc += f(i % STATES);
        }
        black_box(acc);
        if t.elapsed().as_secs_f64() > 0.02 || iters > 1 << 26 {
            break;
        }
        iters *= 2;
    }
    let mut samples: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            let mut acc = 0.0;
            for i in 0..iters {
                acc += f(i % STATES);
            }
            black_box(acc);
            t.elapsed().as_secs_f64() * 1e9 / iters as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

struct Timing {
    inverse: f64,
    mass: f64,
    forward: f64,
}

fn time_arm<A: ArmDynamics<f64, N>, const N: usize>(arm: &A, s: &States<N>) -> Timing {
    let arm = black_box(arm);
    Timing {
        inverse: ns_per_call(|i| arm.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0]),
        mass: ns_per_call(|i| arm.mass_matrix(&s.q[i])[(0, 0)]),
        forward: ns_per_call(|i| arm.forward_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0]),
    }
}

fn rnea_like<A: ArmDynamics<f64, N>, const N: usize>(arm: &A, file: &str) -> Rnea<f64, N> {
    let _ = arm;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let model = armdyn_model::Model::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let pick = |f: fn(&armdyn_model::Link) -> f64| std::array::from_fn(|i| f(&model.links[i]));
    Rnea::new(
        pick(|l| l.mass),
        pick(|l| l.length),
        pick(|l| l.com),
        pick(|l| l.inertia),
        pick(|l| l.damping),
        model.gravity,
    )
}

fn chain_row<A: ArmDynamics<f64, N> + Default, const N: usize>(rows: &mut Vec<String>) {
    let arm = A::default();
    let rnea = rnea_like(&arm, &format!("chains/chain{N}.toml"));
    let s = states::<N>(N as u64);
    // Same answers before timing.
    let (a, b) = (
        arm.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
        rnea.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
    );
    assert!(
        (a - b).amax() <= 1e-9 * a.amax().max(1.0),
        "chain{N}: generated and RNEA disagree"
    );
    let g = time_arm(&arm, &s);
    let r = time_arm(&rnea, &s);
    rows.push(format!(
        "| {N} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} |",
        g.inverse,
        r.inverse,
        g.inverse / r.inverse,
        g.mass,
        r.mass,
        g.mass / r.mass,
        g.forward,
        r.forward,
        g.forward / r.forward
    ));
}

fn main() {
    println!("armdyn generated code benchmark (ns per call, median of 15 batches)\n");

    let s = states::<2>(1);
    let generated = time_arm(&TwoLinkArm::default(), &s);
    let hand = time_arm(&TwoLinkClosedForm::default(), &s);
    println!("## 2-link arm: generated vs the lecture's closed form written by hand\n");
    println!("| function | generated (ns) | hand-written (ns) | ratio |");
    println!("|---|---:|---:|---:|");
    for (name, g, h) in [
        ("inverse_dynamics", generated.inverse, hand.inverse),
        ("mass_matrix", generated.mass, hand.mass),
        ("forward_dynamics", generated.forward, hand.forward),
    ] {
        println!("| {name} | {g:.1} | {h:.1} | {:.2} |", g / h);
    }

    println!("\n## n-link chains: generated vs recursive Newton–Euler (RNEA)\n");
    println!(
        "| n | ID gen | ID RNEA | ratio | M gen | M RNEA | ratio | FD gen | FD RNEA | ratio |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    chain_row::<Chain2, 2>(&mut rows);
    chain_row::<Chain3, 3>(&mut rows);
    chain_row::<Chain4, 4>(&mut rows);
    chain_row::<Chain5, 5>(&mut rows);
    chain_row::<Chain6, 6>(&mut rows);
    chain_row::<Chain7, 7>(&mut rows);
    chain_row::<Chain8, 8>(&mut rows);
    chain_row::<Chain9, 9>(&mut rows);
    chain_row::<Chain10, 10>(&mut rows);
    for r in rows {
        println!("{r}");
    }
    println!("\n(ratio < 1: generated is faster.)\n");
    println!("## Operation counts of the generated functions (adds/multiplies/sin-cos)\n");
    println!("{}", armdyn_generated::OP_COUNTS);
}
