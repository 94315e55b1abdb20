//! Speed of the generated musculoskeletal arm26 (`armdyn_generated::Arm26`, rigid tendons,
//! `x = (q, q̇, a)`), with its baselines measured in the same run:
//!
//! * the state derivative `f(x, e)`, unchecked and checked, against the numeric model of
//!   `armdyn-muscle` (`arm26().rigid_tendon_rate`: the same equations through the generic
//!   curve functions, polynomial paths and the hand-written closed-form skeleton);
//! * the analytic Jacobian `∂f/∂x, ∂f/∂e` against the numeric model's exact `∂f/∂x` (one
//!   forward-mode pass of 10-direction dual numbers);
//! * MotorNet's `RigidTendonArm26` step at batch size 1 on one CPU thread
//!   (`bench/motornet_arm26.py`, when `motornet` and PyTorch import; otherwise the row says so).
//!
//! Every call goes through a closure whose whole output is `black_box`ed, cycling through 256
//! pre-drawn valid states (random postures, velocities, activations and excitations); times are
//! medians of 15 alternating batches, ratios medians of the per-pair ratios. Run with
//! `cargo bench -p armdyn-generated --bench muscles`.

#[path = "support/timing.rs"]
mod timing;
use std::hint::black_box;

use armdyn_generated::Arm26;
use armdyn_muscle::Tendon;
use armdyn_runtime::Musculoskeletal;
use armdyn_runtime::nalgebra::{SVector, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use timing::{STATES, compare};

fn main() {
    let arm = Arm26::default();
    let numeric = armdyn_muscle::arm26::arm26();
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let mut xs = Vec::new();
    let mut es = Vec::new();
    while xs.len() < STATES {
        let x = SVector::<f64, 10>::from_fn(|i, _| match i {
            0 => rng.random_range(1.6..3.0),
            1 => rng.random_range(0.6..2.2),
            2 | 3 => rng.random_range(-2.0..2.0),
            _ => rng.random_range(0.0..1.0),
        });
        let e = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(0.0..1.0));
        if arm.check_state(&x, &e).is_ok() {
            xs.push(x);
            es.push(e);
        }
    }
    let split = |x: &SVector<f64, 10>| {
        (
            Vector2::new(x[0], x[1]),
            Vector2::new(x[2], x[3]),
            SVector::<f64, 6>::from_fn(|i, _| x[4 + i]),
        )
    };
    let numeric_f = |i: usize| {
        let (q, qd, a) = split(&xs[i]);
        black_box(numeric.rigid_tendon_rate(
            black_box(&q),
            &qd,
            &a,
            black_box(&es[i]),
            &Vector2::zeros(),
        ))
        .ok()
        .map(|r| (r.qdd, r.activation_rate))
    };
    println!("| arm26, rigid tendons | generated (ns) | baseline (ns) | baseline / generated |");
    println!("|---|---:|---:|---:|");
    let (g, b, r) = compare(
        |i| black_box(arm.state_derivative(black_box(&xs[i]), black_box(&es[i]))),
        numeric_f,
    );
    println!(
        "| f(x, e), unchecked, vs armdyn-muscle | {g:.1} | {b:.1} | {:.2} |",
        1.0 / r
    );
    let generated = g;
    let (g, b, r) = compare(
        |i| black_box(arm.try_state_derivative(black_box(&xs[i]), black_box(&es[i]))).ok(),
        numeric_f,
    );
    println!(
        "| f(x, e), checked, vs armdyn-muscle | {g:.1} | {b:.1} | {:.2} |",
        1.0 / r
    );
    let (g, b, r) = compare(
        |i| black_box(arm.state_jacobian(black_box(&xs[i]), black_box(&es[i]))).ok(),
        |i| {
            black_box(numeric.state_jacobian(Tendon::Rigid, black_box(&xs[i]), black_box(&es[i])))
                .ok()
        },
    );
    println!(
        "| f, ∂f/∂x, ∂f/∂e vs armdyn-muscle's dual-number ∂f/∂x | {g:.1} | {b:.1} | {:.2} |",
        1.0 / r
    );

    // MotorNet, in its own process (Python, PyTorch on one thread), against the unchecked
    // generated f(x, e) timed above.
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/motornet_arm26.py");
    match std::process::Command::new("python3").arg(script).output() {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            // What was timed: MotorNet itself, or the NumPy re-creation when it cannot import.
            let what = String::from_utf8_lossy(&out.stderr)
                .lines()
                .next()
                .unwrap_or("")
                .to_string();
            match text.trim().parse::<f64>() {
                Ok(ns) => println!(
                    "| f(x, e) vs {what} (Python, batch 1, 1 thread) | {generated:.1} | {ns:.0} | {:.0} |",
                    ns / generated
                ),
                Err(_) => println!("| MotorNet: unexpected output `{}` | | | |", text.trim()),
            }
        }
        Ok(out) => println!(
            "| MotorNet not measured: {} | | | |",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ),
        Err(e) => println!("| MotorNet not measured: python3: {e} | | | |"),
    }
}
