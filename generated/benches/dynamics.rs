//! Speed of the generated code, with every baseline measured in the same run:
//!
//! * the 2-link arm against the lecture's closed form written by hand
//!   (`armdyn_runtime::reference::TwoLinkClosedForm`), and
//! * chains of n = 2…10 links against a recursive Newton–Euler implementation (O(n),
//!   `armdyn_runtime::reference::Rnea`).
//!
//! Generated code and its baseline run in alternating batches of about 20 ms, cycling through
//! 256 pre-drawn random states so that nothing is constant-folded; each time is the median of
//! 15 batches and each ratio the median of the 15 per-pair ratios. Run with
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

/// Iterations for a batch of about 20 ms of `f`.
fn calibrate(f: &mut impl FnMut(usize) -> f64) -> usize {
    let mut iters = 1_000usize;
    loop {
        let t = Instant::now();
        let mut acc = 0.0;
        for i in 0..iters {
            acc += f(i % STATES);
        }
        black_box(acc);
        if t.elapsed().as_secs_f64() > 0.02 || iters > 1 << 26 {
            return iters;
        }
        iters *= 2;
    }
}

fn batch(f: &mut impl FnMut(usize) -> f64, iters: usize) -> f64 {
    let t = Instant::now();
    let mut acc = 0.0;
    for i in 0..iters {
        acc += f(i % STATES);
    }
    black_box(acc);
    t.elapsed().as_secs_f64() * 1e9 / iters as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Nanoseconds per call of `f` and of `g`, measured in alternating batches so that both see
/// the same machine conditions: the medians of 15 batches each and the median of the 15
/// per-pair ratios.
fn compare(mut f: impl FnMut(usize) -> f64, mut g: impl FnMut(usize) -> f64) -> (f64, f64, f64) {
    let (nf, ng) = (calibrate(&mut f), calibrate(&mut g));
    let (mut tf, mut tg, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..15 {
        let a = batch(&mut f, nf);
        let b = batch(&mut g, ng);
        tf.push(a);
        tg.push(b);
        ratios.push(a / b);
    }
    (median(tf), median(tg), median(ratios))
}

/// (generated ns, baseline ns, ratio) for inverse dynamics, mass matrix, forward dynamics.
fn compare_arms<A: ArmDynamics<f64, N>, B: ArmDynamics<f64, N>, const N: usize>(
    a: &A,
    b: &B,
    s: &States<N>,
) -> [(f64, f64, f64); 3] {
    let (a, b) = (black_box(a), black_box(b));
    [
        compare(
            |i| a.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0],
            |i| b.inverse_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0],
        ),
        compare(
            |i| a.mass_matrix(&s.q[i])[(0, 0)],
            |i| b.mass_matrix(&s.q[i])[(0, 0)],
        ),
        compare(
            |i| a.forward_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0],
            |i| b.forward_dynamics(&s.q[i], &s.qd[i], &s.qdd[i])[0],
        ),
    ]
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
    let [id, m, fd] = compare_arms(&arm, &rnea, &s);
    rows.push(format!(
        "| {N} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} |",
        id.0, id.1, id.2, m.0, m.1, m.2, fd.0, fd.1, fd.2
    ));
}

fn main() {
    println!(
        "armdyn generated code benchmark (ns per call; ratio = generated / baseline, median of 15 alternating pairs)\n"
    );

    let s = states::<2>(1);
    let rows = compare_arms(&TwoLinkArm::default(), &TwoLinkClosedForm::default(), &s);
    println!("## 2-link arm: generated vs the lecture's closed form written by hand\n");
    println!("| function | generated (ns) | hand-written (ns) | ratio |");
    println!("|---|---:|---:|---:|");
    for (name, (g, h, r)) in ["inverse_dynamics", "mass_matrix", "forward_dynamics"]
        .into_iter()
        .zip(rows)
    {
        println!("| {name} | {g:.1} | {h:.1} | {r:.2} |");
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
