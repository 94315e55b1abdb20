//! Batch throughput of the lecture's two-link arm (generated `TwoLinkArm`, RK4, dt = 1 ms):
//!
//! 1. `simulate_batch` on 1 and 2 threads, as simulated seconds per wall second;
//! 2. MuJoCo's `rollout` on the same arm at the same step, single-threaded
//!    (`bench/mujoco_rollout.py`, which clears `mjcb_time`), measured in the same run after
//!    checking that one trajectory agrees;
//! 3. the runs advanced four at a time on `WideF64x4` lanes (`armdyn_sim::lanes`, the generated
//!    `SimdDynamics`) against the scalar generated code, as states per second per core, on one
//!    and two threads.
//!
//! Run with `cargo bench -p armdyn-generated --bench batch` (MuJoCo: `python3 -m pip install
//! mujoco`; `ARMDYN_BENCH_NO_PYTHON=1` leaves it out, `PYTHON` picks the interpreter,
//! `ARMDYN_BENCH_RUNS` sets the number of runs, default 64). Each figure is the best of 3.

use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use armdyn_generated::TwoLinkArm;
use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::{SMatrix, Vector2};
use armdyn_sim::lanes::{LaneOptions, LaneRun, simulate_lanes};
use armdyn_sim::ode::{Stats, rk4_step};
use armdyn_sim::{
    ArmSystem, BatchOptions, BatchRun, Method, SimOptions, SummaryOnly, simulate, simulate_batch,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const T_END: f64 = 10.0;
const DT: f64 = 1e-3;

fn initial_states(runs: usize) -> Vec<(Vector2<f64>, Vector2<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..runs)
        .map(|_| {
            let mut u = || rng.random_range(-1.0..1.0);
            (Vector2::new(u(), u()), Vector2::new(u(), u()))
        })
        .collect()
}

/// The CPU time of this process so far (all its threads, ended ones included), in seconds,
/// from `/proc/self/stat` (10 ms resolution); 0 where that is not available.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let fields: Vec<f64> = after
        .split_whitespace()
        .filter_map(|f| f.parse().ok())
        .collect();
    // Fields 14 and 15 of the file (utime, stime) are the 12th and 13th after the name.
    match (fields.get(10), fields.get(11)) {
        (Some(user), Some(system)) => (user + system) / 100.0,
        _ => 0.0,
    }
}

/// Best wall time of 3, with the CPU time of that run.
fn best_of_3_cpu(mut f: impl FnMut()) -> (f64, f64) {
    (0..3)
        .map(|_| {
            let (t, c) = (Instant::now(), cpu_seconds());
            f();
            (t.elapsed().as_secs_f64(), cpu_seconds() - c)
        })
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
}

fn best_of_3(mut f: impl FnMut()) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A batch over `states` on `threads` threads; returns the final states (for comparison).
fn batch(states: &[(Vector2<f64>, Vector2<f64>)], threads: usize) -> Vec<Vector2<f64>> {
    let arm = TwoLinkArm::default();
    let options = BatchOptions {
        threads: Some(threads),
        progress: None,
    };
    let reports = simulate_batch(
        states.len(),
        |i| {
            Ok(BatchRun {
                arm,
                input: ZeroTorque,
                q0: states[i].0,
                qd0: states[i].1,
                // Output every 10 ms (each row: forward dynamics, energies, hand).
                options: SimOptions::new(Method::Rk4 { dt: DT }, T_END, 0.01),
            })
        },
        &SummaryOnly,
        &options,
    )
    .expect("batch");
    reports
        .iter()
        .map(|r| {
            assert!(r.status.is_completed());
            r.summary.last.expect("rows").q
        })
        .collect()
}

struct MuJoCo {
    single_thread_s: f64,
    single_thread_cpu_s: f64,
    check_q: [f64; 2],
    version: String,
    callback_before: String,
}

/// The number after `"key": ` in a flat JSON text.
fn number(json: &str, key: &str) -> Option<f64> {
    let at = json.find(&format!("\"{key}\": "))? + key.len() + 4;
    let rest = &json[at..];
    let end = rest.find([',', '}', ']'])?;
    rest[..end].trim().parse().ok()
}

fn text(json: &str, key: &str) -> Option<String> {
    let at = json.find(&format!("\"{key}\": "))? + key.len() + 4;
    let rest = &json[at..];
    let end = rest.find([',', '}'])?;
    Some(rest[..end].trim().trim_matches('"').to_string())
}

fn mujoco(python: &str, runs: usize) -> Result<MuJoCo, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench/mujoco_rollout.py");
    let out = Command::new(python)
        .arg(&script)
        .args(["--runs", &runs.to_string(), "--t-end", &T_END.to_string()])
        .args(["--check", "0.5,0.3,0,0,2"])
        .output()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    let json = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() || json.contains("\"error\"") {
        return Err(format!("{json} {}", String::from_utf8_lossy(&out.stderr)));
    }
    let q_at = json.find("\"q\": [").ok_or("no check state")? + 6;
    let q: Vec<f64> = json[q_at..json[q_at..].find(']').map(|e| q_at + e).ok_or("bad q")?]
        .split(',')
        .map(|v| v.trim().parse().map_err(|_| "bad q".to_string()))
        .collect::<Result<_, _>>()?;
    Ok(MuJoCo {
        single_thread_s: number(&json, "single_thread_s").ok_or("no timing")?,
        single_thread_cpu_s: number(&json, "single_thread_cpu_s").ok_or("no CPU timing")?,
        check_q: [q[0], q[1]],
        version: text(&json, "mujoco").unwrap_or_default(),
        callback_before: text(&json, "mjcb_time_before").unwrap_or_default(),
    })
}

fn main() {
    let runs: usize = std::env::var("ARMDYN_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    let states = initial_states(runs);
    let simulated = runs as f64 * T_END;

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average before the run (other processes share the cores): {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    // 1. Batch throughput, 1 and 2 threads.
    let finals = batch(&states, 1);
    assert_eq!(finals, batch(&states, 2), "thread-count independence");
    let (one, one_cpu) = best_of_3_cpu(|| {
        black_box(batch(black_box(&states), 1));
    });
    let (two, two_cpu) = best_of_3_cpu(|| {
        black_box(batch(black_box(&states), 2));
    });
    println!("armdyn simulate_batch, {runs} runs × {T_END} s, RK4 dt = 1 ms, rows every 10 ms:");
    println!(
        "  1 thread : {one:.3} s wall, {:.0} simulated s per wall s; {one_cpu:.2} s CPU, {:.0} \
         simulated s per CPU s",
        simulated / one,
        simulated / one_cpu
    );
    println!(
        "  2 threads: {two:.3} s wall, {:.0} simulated s per wall s ({:.2}× from 1 thread); \
         {two_cpu:.2} s CPU, {:.0} simulated s per CPU s (parallel efficiency {:.0} %)",
        simulated / two,
        one / two,
        simulated / two_cpu,
        100.0 * one_cpu / two_cpu
    );

    // 2. MuJoCo.
    if std::env::var_os("ARMDYN_BENCH_NO_PYTHON").is_none() {
        let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        match mujoco(&python, runs) {
            Ok(m) => {
                let arm = TwoLinkArm::default();
                let options = SimOptions::new(Method::Rk4 { dt: DT }, 2.0, 2.0);
                let q0 = Vector2::new(0.5, 0.3);
                let ours = simulate(&arm, &ZeroTorque, &q0, &Vector2::zeros(), &options)
                    .expect("check run");
                let q = ours.last().expect("rows").q;
                let gap = (q[0] - m.check_q[0]).abs().max((q[1] - m.check_q[1]).abs());
                println!(
                    "check trajectory (q0 = 0.5, 0.3 rad, 2 s): armdyn q = {:?}, MuJoCo q = {:?}, \
                     largest difference {gap:.1e} rad",
                    q.as_slice(),
                    m.check_q
                );
                assert!(gap < 1e-9, "MuJoCo's arm is not armdyn's");
                println!(
                    "MuJoCo {} rollout, single thread (mjcb_time before clearing: {}): {:.3} s \
                     wall, {:.0} simulated s per wall s; {:.2} s CPU, {:.0} simulated s per CPU s",
                    m.version,
                    m.callback_before,
                    m.single_thread_s,
                    simulated / m.single_thread_s,
                    m.single_thread_cpu_s,
                    simulated / m.single_thread_cpu_s
                );
                println!(
                    "  per CPU second, armdyn 2 threads / MuJoCo 1 thread: {:.1}×",
                    m.single_thread_cpu_s / two_cpu
                );
                println!(
                    "  armdyn 2 threads / MuJoCo 1 thread: {:.1}×; armdyn 1 thread / MuJoCo 1 \
                     thread: {:.1}×",
                    m.single_thread_s / two,
                    m.single_thread_s / one
                );
            }
            Err(e) => println!("MuJoCo left out: {e}"),
        }
    }

    // 3. The same runs four at a time on WideF64x4 lanes (`simulate_lanes`, the generated
    //    `SimdDynamics`) against the scalar generated code stepped by `rk4_step`, on one thread
    //    and on two: states (RK4 steps of one arm) per second per core.
    let arm = TwoLinkArm::default();
    let steps = 200_000usize / 4;
    let starts: Vec<SMatrix<f64, 2, 2>> = states
        .iter()
        .map(|(q, qd)| SMatrix::<f64, 2, 2>::from_columns(&[*q, *qd]))
        .collect();
    let scalar_run = |starts: &[SMatrix<f64, 2, 2>], steps: usize, threads: usize| {
        let system = ArmSystem {
            arm: &arm,
            input: &ZeroTorque,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            use rayon::prelude::*;
            starts
                .par_iter()
                .map(|x0| {
                    let mut stats = Stats::default();
                    let mut x = *x0;
                    for k in 0..steps {
                        x = rk4_step(&system, k as f64 * DT, &x, DT, &mut stats).expect("step");
                    }
                    x
                })
                .collect::<Vec<_>>()
        })
    };
    let lane_runs: Vec<LaneRun<TwoLinkArm, 2>> = states
        .iter()
        .map(|(q, qd)| LaneRun {
            arm,
            q0: *q,
            qd0: *qd,
            tau: Vector2::zeros(),
        })
        .collect();
    let lane_run = |runs: &[LaneRun<TwoLinkArm, 2>], steps: usize, threads: usize| {
        let options = LaneOptions {
            dt: DT,
            steps,
            energy_every: steps,
            threads: Some(threads),
        };
        simulate_lanes(runs, &options).expect("lanes")
    };
    // Agreement over 2 s (the motion is chaotic: rounding differences grow beyond that).
    let check = 2000;
    let scalar = scalar_run(&starts, check, 1);
    let lane = lane_run(&lane_runs, check, 1);
    let mut gap = 0.0f64;
    for (s, l) in scalar.iter().zip(&lane) {
        assert_eq!(l.failed_at, None);
        gap = gap
            .max((s.column(0) - l.q).amax())
            .max((s.column(1) - l.qd).amax());
    }
    assert!(gap < 1e-9, "lanes and scalar runs differ by {gap:e}");
    let states_per_s = |t: f64| runs as f64 * steps as f64 / t;
    for threads in [1, 2] {
        let t_scalar = best_of_3(|| {
            black_box(scalar_run(black_box(&starts), steps, threads));
        });
        let t_lanes = best_of_3(|| {
            black_box(lane_run(black_box(&lane_runs), steps, threads));
        });
        println!(
            "{runs} arms × {steps} RK4 steps, {threads} thread(s): scalar generated code \
             {:.3e} states/s ({:.3e} per thread), WideF64x4 lanes {:.3e} states/s ({:.3e} per \
             thread): {:.2}× (lanes agree with scalar to {gap:.1e} after {} s; SIMD width \
             compiled: {})",
            states_per_s(t_scalar),
            states_per_s(t_scalar) / threads as f64,
            states_per_s(t_lanes),
            states_per_s(t_lanes) / threads as f64,
            t_scalar / t_lanes,
            check as f64 * DT,
            if cfg!(target_feature = "avx") {
                "AVX (4 lanes)"
            } else {
                "SSE2 (2 × 2 lanes; build with RUSTFLAGS=-Ctarget-cpu=native for AVX)"
            }
        );
    }
}
