//! The allocations of a batch do not grow per run with the number of runs: a batch of
//! summary-only runs allocates a fixed amount (the thread pool, the report vector), and a
//! batch collecting its rows allocates the same per run however many runs there are.
//!
//! A global counter counts every thread's allocations (the runs are on the pool's threads),
//! so this file holds one test only: no other test runs beside it.

use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::Vector2;
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use armdyn_sim::{
    BatchOptions, BatchRun, Collect, Method, SimOptions, SummaryOnly, simulate_batch,
};
use armdyn_test_support::{GlobalCounting, global_allocations};

#[global_allocator]
static GLOBAL: GlobalCounting = GlobalCounting;

fn run(i: usize) -> BatchRun<TwoLinkClosedForm<f64>, ZeroTorque, 2> {
    let params = TwoLinkParams::<f64> {
        m2: 1.0 + 0.01 * i as f64,
        ..Default::default()
    };
    BatchRun {
        arm: TwoLinkClosedForm::new(params),
        input: ZeroTorque,
        q0: Vector2::new(0.5 + 0.001 * i as f64, 0.2),
        qd0: Vector2::zeros(),
        options: SimOptions::new(Method::Rk4 { dt: 1e-3 }, 0.05, 0.01),
    }
}

/// Allocations of a batch of `count` runs into `sinks`.
fn allocations<K: armdyn_sim::BatchSinks<2>>(count: usize, sinks: &K) -> u64
where
    K::Error: Send,
{
    let options = BatchOptions {
        threads: Some(2),
        progress: None,
    };
    let before = global_allocations();
    let reports = simulate_batch(count, |i| Ok(run(i)), sinks, &options).unwrap();
    let after = global_allocations();
    assert!(reports.iter().all(|r| r.status.is_completed()));
    drop(reports);
    after - before
}

#[test]
fn allocations_per_run_do_not_grow_with_the_number_of_runs() {
    // Warm up (rayon's global registry, thread-locals of the pool threads).
    allocations(4, &SummaryOnly);
    let small = allocations(50, &SummaryOnly);
    let large = allocations(800, &SummaryOnly);
    // Summary-only runs allocate nothing each: the batch's cost is fixed (the pool and the
    // report vector), whatever the number of runs.
    assert!(
        large <= small + 8,
        "50 runs: {small} allocations, 800 runs: {large}"
    );
    // Collected rows: each run's vector grows to 6 rows, the same few allocations per run.
    let small = allocations(50, &Collect);
    let large = allocations(800, &Collect);
    let (per_small, per_large) = (small as f64 / 50.0, large as f64 / 800.0);
    assert!(
        per_large <= per_small,
        "50 runs: {per_small} per run, 800 runs: {per_large} per run"
    );
    assert!(per_large <= 5.0, "{per_large} allocations per run");
}
