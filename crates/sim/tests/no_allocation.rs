//! Integration steps allocate nothing: the number of heap allocations of a simulation does
//! not depend on the number of steps, only on the number of output rows; and a streamed
//! simulation allocates nothing at all, however many rows it gives its sink.

use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::Vector2;
use armdyn_runtime::reference::TwoLinkClosedForm;
use std::convert::Infallible;

use armdyn_sim::{Method, Sample, SampleSink, SimOptions, simulate, simulate_into};
use armdyn_test_support::{ThreadCounting, thread_allocations as allocations};

#[global_allocator]
static GLOBAL: ThreadCounting = ThreadCounting;

fn allocations_of(method: Method, t_end: f64) -> (u64, u64) {
    let arm = TwoLinkClosedForm::<f64>::default();
    let q0 = Vector2::new(3.0, 0.1);
    // Two rows (t0 and t_end) whatever t_end is.
    let options = SimOptions::new(method, t_end, t_end);
    let before = allocations();
    let traj = simulate(&arm, &ZeroTorque, &q0, &Vector2::zeros(), &options).unwrap();
    let after = allocations();
    assert_eq!(traj.samples.len(), 2);
    (after - before, traj.stats.accepted)
}

/// Keeps the row count, the last row and the largest energy drift: what a summary needs,
/// in constant memory.
struct Summary {
    rows: u64,
    first_total: Option<f64>,
    drift: f64,
    last: Option<Sample<2>>,
}

impl SampleSink<2> for Summary {
    type Error = Infallible;
    fn push(&mut self, s: &Sample<2>) -> Result<(), Infallible> {
        self.rows += 1;
        let e0 = *self.first_total.get_or_insert(s.total);
        self.drift = self.drift.max((s.total - e0).abs());
        self.last = Some(*s);
        Ok(())
    }
}

/// Allocations of a streamed run with a row every millisecond, the rows and the last time.
fn streamed_allocations(method: Method, t_end: f64) -> (u64, u64, f64) {
    let arm = TwoLinkClosedForm::<f64>::default();
    let q0 = Vector2::new(3.0, 0.1);
    let options = SimOptions::new(method, t_end, 1e-3);
    let mut sink = Summary {
        rows: 0,
        first_total: None,
        drift: 0.0,
        last: None,
    };
    let before = allocations();
    let run = simulate_into(
        &arm,
        &ZeroTorque,
        &q0,
        &Vector2::zeros(),
        &options,
        &mut sink,
    )
    .unwrap();
    let after = allocations();
    assert_eq!(run.rows, sink.rows);
    // Free motion: the energy is conserved to the integrator's accuracy.
    assert!(
        sink.drift < 1e-4 * sink.first_total.unwrap(),
        "{method:?}: drift {}",
        sink.drift
    );
    (after - before, sink.rows, sink.last.unwrap().t)
}

// One test function: the counts are per thread, and the warm-up below runs once.
#[test]
fn allocations_do_not_grow_with_the_number_of_steps() {
    // Warm up: the first call may meet one-time allocations of the test harness.
    allocations_of(Method::Rk4 { dt: 0.1 }, 0.5);
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::dopri5(1e-10, 1e-10),
        Method::Dopri5Fixed { dt: 1e-3 },
        Method::radau5(1e-10, 1e-10),
        Method::auto(1e-10, 1e-10),
        Method::dop853(1e-12, 1e-12),
    ] {
        let (short, short_steps) = allocations_of(method, 0.5);
        let (long, long_steps) = allocations_of(method, 5.0);
        assert!(
            long_steps > 5 * short_steps,
            "{method:?}: {short_steps} vs {long_steps} steps"
        );
        assert_eq!(
            short, long,
            "{method:?}: allocations for {short_steps} and {long_steps} steps"
        );
        // The rows (the output times are computed on demand).
        assert_eq!(long, 1, "{method:?}");

        // Streamed: 501 and 5001 rows (one every ms, both ends), no allocation at all.
        let (short, short_rows, short_end) = streamed_allocations(method, 0.5);
        let (long, long_rows, long_end) = streamed_allocations(method, 5.0);
        assert_eq!((short_rows, short_end), (501, 0.5), "{method:?}");
        assert_eq!((long_rows, long_end), (5001, 5.0), "{method:?}");
        assert_eq!((short, long), (0, 0), "{method:?}: streamed allocations");
    }
}
