//! Batch simulation of the UR5 as `armdyn simulate ur5 --batch` runs it: 64 runs of 1 s by
//! fixed-step RK4 (h = 1 ms, a row every 0.1 s into summary-only sinks), each with its own
//! forearm mass (m3 from 0.8 to 1.2 times the model's) and a random start, on the run-time
//! compiled equations (one compilation; each run on its own parameter values through
//! `CompiledSpatial::arm_with`) by `simulate_batch`, on one and on two threads.
//!
//! Both thread counts in the same run, in turns; each figure is the median of 5 rounds, the
//! two-thread ratio the median of the per-round ratios against one thread. The final states
//! of both agree bit for bit (checked before timing), and against the runtime's reference
//! chain with the same values to 1e-9; every report is passed whole to `black_box`. Run with
//! `cargo bench -p armdyn-sim --bench batch` (`ARMDYN_BENCH_RUNS` sets the number of runs,
//! `ARMDYN_BENCH_ROUNDS` the rounds).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use armdyn_jit::{ArmOptions, CompiledArm, CompiledSpatial};
use armdyn_model::SpatialModel;
use armdyn_runtime::ConstantTorque;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::spatial::SpatialChain;
use armdyn_sim::{BatchOptions, BatchRun, Method, SimOptions, SummaryOnly, simulate_batch};

const T_END: f64 = 1.0;
const H: f64 = 1e-3;
/// Output rows every this many seconds.
const OUTPUT: f64 = 0.1;

type V6 = SVector<f64, 6>;

/// Run `i`'s forearm-mass factor and start.
struct Spec {
    factor: f64,
    q0: V6,
    qd0: V6,
}

/// `runs` starts uniform in (−1.5, 1.5) rad and (−1, 1) rad/s (a 64-bit LCG, fixed seed).
fn specs(runs: usize) -> Vec<Spec> {
    let mut state: u64 = 26;
    let mut uniform = move |r: f64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        r * (2.0 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
    };
    (0..runs)
        .map(|i| Spec {
            factor: 0.8 + 0.4 * i as f64 / runs.max(2).saturating_sub(1) as f64,
            q0: V6::from_fn(|_, _| uniform(1.5)),
            qd0: V6::from_fn(|_, _| uniform(1.0)),
        })
        .collect()
}

/// The final states of the runs on `arms`, on `threads` threads.
fn batch<A: armdyn_runtime::SpatialArm<f64, 6> + Copy + Sync>(
    arms: &[A],
    specs: &[Spec],
    threads: usize,
) -> Vec<V6> {
    let reports = simulate_batch(
        specs.len(),
        |i| {
            Ok(BatchRun {
                arm: arms[i],
                input: ConstantTorque(V6::zeros()),
                q0: specs[i].q0,
                qd0: specs[i].qd0,
                options: SimOptions::new(Method::Rk4 { dt: H }, T_END, OUTPUT),
            })
        },
        &SummaryOnly,
        &BatchOptions {
            threads: Some(threads),
            progress: None,
        },
    )
    .unwrap();
    let reports = black_box(reports);
    reports
        .iter()
        .map(|r| {
            assert!(r.status.is_completed(), "{}", r.status);
            r.summary.last.unwrap().q
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let env = |name: &str, default: usize| {
        std::env::var(name)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let (runs, rounds) = (env("ARMDYN_BENCH_RUNS", 64), env("ARMDYN_BENCH_ROUNDS", 5));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = SpatialModel::from_file(&root.join("models/ur5.toml")).unwrap();
    let start = Instant::now();
    let code = CompiledSpatial::new(&model, &ArmOptions::default()).unwrap();
    let m3 = code
        .parameters()
        .iter()
        .position(|p| p.name == "m3")
        .unwrap();
    let specs = specs(runs);
    let values: Vec<Vec<f64>> = specs
        .iter()
        .map(|s| {
            let mut v = code.values().to_vec();
            v[m3] *= s.factor;
            v
        })
        .collect();
    let arms: Vec<CompiledArm<'_, 6>> = values
        .iter()
        .map(|v| code.arm_with::<6>(v).unwrap())
        .collect();
    // The first call compiles forward dynamics and the energies: outside the timing.
    batch(&arms[..1], &specs[..1], 1);
    let compile = start.elapsed().as_secs_f64();
    // The same motions on one and two threads, and on the reference chain of the varied model.
    let one = batch(&arms, &specs, 1);
    assert_eq!(one, batch(&arms, &specs, 2));
    let merged = model.merge_fixed();
    let k3 = merged
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind.is_movable())
        .nth(2)
        .unwrap()
        .0;
    let chains: Vec<SpatialChain<f64, 6>> = specs
        .iter()
        .map(|s| {
            let mut varied = merged.clone();
            varied.joints[k3].link.mass *= s.factor;
            SpatialChain::from_model(&varied).unwrap()
        })
        .collect();
    let reference = batch(&chains, &specs, 2);
    for i in 0..runs {
        let d = (one[i] - reference[i]).amax();
        assert!(d < 1e-9, "run {i}: compiled and reference differ by {d:e}");
    }
    let (mut times, mut ratios) = ([Vec::new(), Vec::new()], Vec::new());
    for _ in 0..rounds {
        let mut round = [0.0; 2];
        for (t, threads) in [1, 2].into_iter().enumerate() {
            let clock = Instant::now();
            black_box(batch(&arms, &specs, threads));
            round[t] = clock.elapsed().as_secs_f64();
            times[t].push(round[t]);
        }
        ratios.push(round[0] / round[1]);
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "UR5 batch on the compiled code: {runs} runs of {T_END} s, RK4 h = {H} s, rows every \
         {OUTPUT} s; compilation and first call {compile:.3} s (outside the timing); median \
         of {rounds} rounds; load average {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("| threads | wall s | simulated s per wall s | RK4 steps per s |");
    println!("|---:|---:|---:|---:|");
    for (t, threads) in [1, 2].into_iter().enumerate() {
        let wall = median(times[t].clone());
        println!(
            "| {threads} | {wall:.3} | {:.1} | {:.0} |",
            runs as f64 * T_END / wall,
            runs as f64 * T_END / H / wall
        );
    }
    println!(
        "two threads against one: {:.2}× (median of the per-round ratios)",
        median(ratios)
    );
}
