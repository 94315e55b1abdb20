//! What the sines and cosines of the joint angles cost in a generated mass matrix, and
//! `armdyn_runtime::trig::sin_cos_array` against the system library's `sin_cos` on the same
//! angles.
//!
//! For the UR5 (M needs the sines and cosines of q₁…q₅), the Panda (q₁…q₆) and the planar
//! chain of 8 links (the 8 absolute angles q₁ + … + qᵢ): ns per call of the generated
//! `mass_matrix`, of the system library's `f64::sin_cos` on each of those angles, and of
//! `sin_cos_array` on all of them, at 256 random states (q in [−3, 3]) cycled through, every
//! result passed whole to `black_box`. The three are timed in turn in 201 short batches of 1 000
//! calls each (about 0.1 ms, shorter than a time slice of a loaded machine); each figure is the
//! fastest batch and, in brackets, the median one.
//!
//! ```sh
//! cargo bench -p armdyn-generated --bench trig
//! ```

#[path = "support/timing.rs"]
mod timing;

use std::hint::black_box;

use armdyn_generated::chains::Chain8;
use armdyn_generated::spatial::{Panda, Ur5};
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::trig::sin_cos_array;
use std::time::Instant;
use timing::{STATES, median, states};

/// ns per call of `f` over one batch of 1 000 calls cycling through the states.
fn batch<R>(f: &mut impl FnMut(usize) -> R) -> f64 {
    let t = Instant::now();
    for i in 0..1000 {
        black_box(f(i % STATES));
    }
    // 1 000 calls: seconds × 10⁹ / 10³.
    t.elapsed().as_secs_f64() * 1e6
}

/// The fastest and the median batch of each of `fs`, timed in turn.
fn race<const K: usize>(fs: &mut [&mut dyn FnMut(usize) -> f64; K]) -> [(f64, f64); K] {
    let mut t: [Vec<f64>; K] = std::array::from_fn(|_| Vec::new());
    for round in 0..202 {
        for (k, f) in fs.iter_mut().enumerate() {
            let ns = batch(f);
            if round > 0 {
                t[k].push(ns);
            }
        }
    }
    t.map(|v| (v.iter().copied().fold(f64::INFINITY, f64::min), median(v)))
}

/// The system library, one angle at a time.
#[inline(never)]
fn system<const K: usize>(x: &[f64; K]) -> ([f64; K], [f64; K]) {
    let mut s = [0.0; K];
    let mut c = [0.0; K];
    for k in 0..K {
        (s[k], c[k]) = x[k].sin_cos();
    }
    (s, c)
}

/// All angles at once.
#[inline(never)]
fn vector<const K: usize>(x: &[f64; K]) -> ([f64; K], [f64; K]) {
    sin_cos_array(*x)
}

/// M, the system library and `sin_cos_array` for one arm, `angles` giving its K angles.
fn arm<A: ArmDynamics<f64, N>, const N: usize, const K: usize>(
    name: &str,
    arm: &A,
    angles: impl Fn(&[f64]) -> [f64; K],
) {
    let s = states::<N>(7, [3.0, 3.0, 10.0, 10.0]);
    let x: Vec<[f64; K]> = s.q.iter().map(|q| angles(q.as_slice())).collect();
    let arm = black_box(arm);
    // Each closure consumes its whole result and returns one number of it.
    let mut m = |i: usize| black_box(timing::mass_matrix(arm, &s.q[i]))[(0, 0)];
    let mut sys = |i: usize| black_box(system(black_box(&x[i]))).0[0];
    let mut vec = |i: usize| black_box(vector(black_box(&x[i]))).0[0];
    let [m, sys, vec] = race(&mut [&mut m, &mut sys, &mut vec]);
    println!(
        "{name:>7}: M {:6.1} ns [{:6.1}]; {K} × sin_cos, system library {:5.1} ns [{:5.1}] \
         ({:.0} % of M); sin_cos_array {:5.1} ns [{:5.1}] ({:.2}× the system library)",
        m.0,
        m.1,
        sys.0,
        sys.1,
        100.0 * sys.0 / m.0,
        vec.0,
        vec.1,
        sys.0 / vec.0,
    );
}

fn main() {
    // Under `cargo test` (no `--bench`), nothing to check: the values are tested elsewhere.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    arm("ur5", &Ur5::<f64>::default(), |q| {
        [q[1], q[2], q[3], q[4], q[5]]
    });
    arm("panda", &Panda::<f64>::default(), |q| {
        [q[1], q[2], q[3], q[4], q[5], q[6]]
    });
    arm("chain8", &Chain8::<f64>::default(), |q| {
        let mut phi = [0.0; 8];
        let mut sum = 0.0;
        for k in 0..8 {
            sum += q[k];
            phi[k] = sum;
        }
        phi
    });
}
