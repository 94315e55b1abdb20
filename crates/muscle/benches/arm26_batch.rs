//! Batched arm26 steps across both cores: many independent arm26 arms (De Groote rigid-tendon
//! muscles, MotorNet's model) stepped with classical RK4 at a fixed 2 ms step (one step = four
//! state derivatives), on one thread and then on every available core (`std::thread::scope`,
//! the batch split evenly), in the same run. With `pip install myosuite` the same run also
//! times MyoSuite's `myoElbowPose1D6MRandom-v0` (2 DOF, 6 muscles, MuJoCo) stepping with random
//! controls on one thread (`benches/myoelbow_steps.py`); `ARMDYN_BENCH_NO_PYTHON=1` leaves it
//! out.
//!
//! Run with `cargo bench -p armdyn-muscle --bench arm26_batch`. Every arm starts from its own
//! posture and excitation; every final state goes through `black_box`.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use armdyn_muscle::arm26::arm26;
use armdyn_runtime::nalgebra::{SVector, Vector2};

type State = (Vector2<f64>, Vector2<f64>, SVector<f64, 6>);

const DT: f64 = 0.002;

/// One RK4 step of `ẋ = f(x, e)` for `x = (q, q̇, a)`.
fn step(arm: &ArmT, x: &State, e: &SVector<f64, 6>) -> State {
    let f = |x: &State| {
        let r = arm
            .rigid_tendon_rate(&x.0, &x.1, &x.2, e, &Vector2::zeros())
            .expect("arm26 stays in its valid postures");
        (x.1, r.qdd, r.activation_rate)
    };
    let add = |x: &State, k: &State, h: f64| (x.0 + k.0 * h, x.1 + k.1 * h, x.2 + k.2 * h);
    let k1 = f(x);
    let k2 = f(&add(x, &k1, 0.5 * DT));
    let k3 = f(&add(x, &k2, 0.5 * DT));
    let k4 = f(&add(x, &k3, DT));
    (
        x.0 + (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (DT / 6.0),
        x.1 + (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (DT / 6.0),
        x.2 + (k1.2 + k2.2 * 2.0 + k3.2 * 2.0 + k4.2) * (DT / 6.0),
    )
}

type ArmT = armdyn_muscle::MuscleDrivenArm<
    armdyn_runtime::reference::TwoLinkClosedForm<f64>,
    armdyn_muscle::PolynomialPath<2>,
    2,
    6,
>;

/// The batch's starting states and excitations, all different.
fn batch(n: usize) -> Vec<(State, SVector<f64, 6>)> {
    (0..n)
        .map(|i| {
            let s = i as f64 / n as f64;
            let q = Vector2::new(2.2 + 0.4 * s, 1.4 + 0.5 * (1.0 - s));
            let e = SVector::<f64, 6>::from_fn(|m, _| {
                0.02 + 0.1 * ((m as f64 + 1.0) * (s + 0.1)).fract()
            });
            ((q, Vector2::zeros(), e), e)
        })
        .collect()
}

/// Steps every arm of `arms` `steps` times; returns the number of steps taken.
fn run(arm: &ArmT, arms: &mut [(State, SVector<f64, 6>)], steps: usize) -> usize {
    for (x, e) in arms.iter_mut() {
        for _ in 0..steps {
            *x = step(arm, x, e);
        }
    }
    black_box(&*arms);
    arms.len() * steps
}

fn steps_per_second(threads: usize, arms: usize, steps: usize) -> f64 {
    let arm = arm26();
    let mut all = batch(arms);
    let chunk = arms.div_ceil(threads);
    let start = Instant::now();
    let total: usize = std::thread::scope(|scope| {
        let handles: Vec<_> = all
            .chunks_mut(chunk)
            .map(|part| {
                let arm = &arm;
                scope.spawn(move || run(arm, part, steps))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).sum()
    });
    let seconds = start.elapsed().as_secs_f64();
    black_box(&all);
    total as f64 / seconds
}

fn myoelbow() -> Option<f64> {
    if std::env::var_os("ARMDYN_BENCH_NO_PYTHON").is_some() {
        return None;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/myoelbow_steps.py");
    let out = Command::new("python3").arg(script).output().ok()?;
    if !out.status.success() {
        eprintln!(
            "MyoSuite not measured: {}",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
        return None;
    }
    if let Some(line) = String::from_utf8_lossy(&out.stderr).lines().last() {
        println!("  MyoSuite myoElbow: {line}");
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

fn main() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (arms, steps) = (64, 500);
    // Warm up, then the median of five runs each.
    steps_per_second(1, 8, 50);
    let median = |threads: usize| {
        let mut v: Vec<f64> = (0..5)
            .map(|_| steps_per_second(threads, arms, steps))
            .collect();
        v.sort_by(f64::total_cmp);
        v[2]
    };
    let one = median(1);
    let all = median(cores);
    println!("arm26 rigid tendon, RK4 at 2 ms, {arms} arms × {steps} steps:");
    println!("  1 thread:   {:.0} steps/s", one);
    println!(
        "  {cores} threads:  {:.0} steps/s ({:.0} per core; {:.2}× one thread)",
        all,
        all / cores as f64,
        all / one
    );
    match myoelbow() {
        Some(myo) => println!(
            "  MyoSuite myoElbow, MuJoCo on 1 thread: {myo:.0} steps/s; armdyn on 1 thread / \
             myoElbow = {:.1}×, per core on {cores} = {:.1}×",
            one / myo,
            all / cores as f64 / myo
        ),
        None => println!("  MyoSuite myoElbow: not measured in this run"),
    }
}
