//! What the benchmarks share: random states cycled through, `#[inline(never)]` call wrappers
//! and timing in alternating batches. Each bench uses the part it needs.
#![allow(dead_code)]

use std::hint::black_box;
use std::time::Instant;

use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How many pre-drawn states a timing loop cycles through.
pub const STATES: usize = 256;

/// [`STATES`] random states and inputs.
pub struct States<const N: usize> {
    pub q: Vec<SVector<f64, N>>,
    pub qd: Vec<SVector<f64, N>>,
    pub qdd: Vec<SVector<f64, N>>,
    /// Torques for forward dynamics (forward dynamics of random torques).
    pub tau: Vec<SVector<f64, N>>,
}

/// States with every component uniform in (−r, r), `ranges` = [r_q, r_q̇, r_q̈, r_τ], drawn in
/// that order from ChaCha8 seeded with `seed`.
pub fn states<const N: usize>(seed: u64, ranges: [f64; 4]) -> States<N> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |r: f64| {
        (0..STATES)
            .map(|_| SVector::<f64, N>::from_fn(|_, _| rng.random_range(-r..r)))
            .collect::<Vec<_>>()
    };
    let [q, qd, qdd, tau] = ranges;
    States {
        q: draw(q),
        qd: draw(qd),
        qdd: draw(qdd),
        tau: draw(tau),
    }
}

// Every implementation is called through these `#[inline(never)]` wrappers (one copy per
// arm type), so the compiler sees neither which outputs are read nor that the parameters are
// the same on every call: it cannot drop unread outputs or hoist parameter products out of
// the timing loop. The whole result is passed to `black_box`.

#[inline(never)]
pub fn inverse_dynamics<A: ArmDynamics<f64, N>, const N: usize>(
    arm: &A,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> SVector<f64, N> {
    arm.inverse_dynamics(q, qd, qdd)
}

#[inline(never)]
pub fn mass_matrix<A: ArmDynamics<f64, N>, const N: usize>(
    arm: &A,
    q: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    arm.mass_matrix(q)
}

#[inline(never)]
pub fn forward_dynamics<A: ArmDynamics<f64, N>, const N: usize>(
    arm: &A,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    tau: &SVector<f64, N>,
) -> SVector<f64, N> {
    arm.forward_dynamics(q, qd, tau)
}

/// Iterations for a batch of about 20 ms of `f`.
fn calibrate<R>(f: &mut impl FnMut(usize) -> R) -> usize {
    let mut iters = 1_000usize;
    loop {
        let t = Instant::now();
        for i in 0..iters {
            black_box(f(i % STATES));
        }
        if t.elapsed().as_secs_f64() > 0.02 || iters > 1 << 26 {
            return iters;
        }
        iters *= 2;
    }
}

/// Nanoseconds per call of `f` over `iters` calls cycling through the states, every result
/// consumed whole.
fn batch<R>(f: &mut impl FnMut(usize) -> R, iters: usize) -> f64 {
    let t = Instant::now();
    for i in 0..iters {
        black_box(f(i % STATES));
    }
    t.elapsed().as_secs_f64() * 1e9 / iters as f64
}

/// The median (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Nanoseconds per call of `f` and of `g`, measured in alternating batches so that both see
/// the same machine conditions: the medians of 15 batches each and the median of the 15
/// per-pair ratios.
pub fn compare<R, S>(
    mut f: impl FnMut(usize) -> R,
    mut g: impl FnMut(usize) -> S,
) -> (f64, f64, f64) {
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
