//! Batch runs: the same rows as single runs, bit for bit, whatever the number of threads;
//! failed runs are reported with their reasons and the others complete.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use armdyn_runtime::ConstantTorque;
use armdyn_runtime::nalgebra::{SVector, Vector2};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use armdyn_sim::{
    BatchOptions, BatchRun, BatchSinks, Collect, FailureReason, Method, Rejection, RunStatus,
    Sample, SampleSink, SimOptions, SummaryOnly, simulate, simulate_batch,
};

type Arm = TwoLinkClosedForm<f64>;
type Input = ConstantTorque<f64, 2>;

/// Run `i` of a small study: the lecture's arm with the forearm's mass and the initial
/// posture varied, some runs damped and driven, on both integrators.
fn study(i: usize) -> BatchRun<Arm, Input, 2> {
    let params = TwoLinkParams::<f64> {
        m2: 1.0 + 0.1 * i as f64,
        b1: if i.is_multiple_of(3) { 0.2 } else { 0.0 },
        ..Default::default()
    };
    let method = if i.is_multiple_of(2) {
        Method::Rk4 { dt: 1e-3 }
    } else {
        Method::dopri5(1e-8, 1e-8)
    };
    BatchRun {
        arm: TwoLinkClosedForm::new(params),
        input: ConstantTorque(Vector2::new(0.0, if i % 4 == 1 { 0.5 } else { 0.0 })),
        q0: Vector2::new(0.3 + 0.25 * i as f64, -0.2 * i as f64),
        qd0: Vector2::new(0.1 * i as f64, 0.0),
        options: SimOptions::new(method, 0.5, 0.05),
    }
}

/// The problems of the lecture's arm with m2 = -1 and I2 = -0.5, from the model's own
/// validation.
fn rejection() -> Rejection {
    let mut model = armdyn_model::Model::from_toml_str(
        include_str!("../../../models/two_link.toml"),
        "two_link.toml",
    )
    .unwrap();
    model.links[1].mass = -1.0;
    model.links[1].inertia = -0.5;
    Rejection::InvalidModel(model.validate().unwrap_err())
}

fn options(threads: usize) -> BatchOptions<'static> {
    BatchOptions {
        threads: Some(threads),
        progress: None,
    }
}

#[test]
fn batch_rows_equal_single_runs_bit_for_bit() {
    let count = 12;
    let reports = simulate_batch(count, |i| Ok(study(i)), &Collect, &options(2)).unwrap();
    assert_eq!(reports.len(), count);
    for (i, report) in reports.iter().enumerate() {
        assert_eq!(report.run, i);
        assert!(report.status.is_completed(), "run {i}: {:?}", report.status);
        let run = study(i);
        let single = simulate(&run.arm, &run.input, &run.q0, &run.qd0, &run.options).unwrap();
        let rows = report.output.as_ref().unwrap();
        assert_eq!(rows.len(), 11);
        // `PartialEq` on f64 fields: bit-for-bit equal values (no NaN here).
        assert_eq!(rows, &single.samples, "run {i}");
        let s = &report.summary;
        assert_eq!(s.rows, 11);
        assert_eq!(s.first, single.samples.first().copied());
        assert_eq!(s.last, single.samples.last().copied());
        assert_eq!(s.last.unwrap().t, 0.5);
        assert_eq!(s.energy.drift(), single.energy_drift());
        assert_eq!(s.stats, single.stats);
        assert_eq!(s.output_evaluations, single.output_evaluations);
    }
    // A free run (no damping, no torque) conserves its energy: run 2 (rk4, dt = 1 ms).
    let free = &reports[2].summary;
    assert!(free.energy.drift() < 1e-9 * free.first.unwrap().total.abs().max(1.0));
    // A damped run loses energy: run 0.
    let damped = &reports[0].summary;
    assert!(damped.last.unwrap().total < damped.first.unwrap().total);
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let count = 9;
    let one = simulate_batch(count, |i| Ok(study(i)), &Collect, &options(1)).unwrap();
    let two = simulate_batch(count, |i| Ok(study(i)), &Collect, &options(2)).unwrap();
    let three = simulate_batch(count, |i| Ok(study(i)), &Collect, &options(3)).unwrap();
    let global =
        simulate_batch(count, |i| Ok(study(i)), &Collect, &BatchOptions::default()).unwrap();
    assert_eq!(one, two);
    assert_eq!(one, three);
    assert_eq!(one, global);
}

#[test]
fn a_failing_run_is_reported_and_the_others_complete() {
    let count = 8;
    let reports = simulate_batch(
        count,
        |i| match i {
            // Bad parameters: the description itself fails.
            1 => Err(rejection()),
            // A negative inertia and mass: M(q) is not positive definite.
            3 => {
                let mut run = study(i);
                run.arm.params.m1 = -5.0;
                run.arm.params.i1 = -1.0;
                run.arm.params.m2 = -5.0;
                run.arm.params.i2 = -1.0;
                Ok(run)
            }
            // A non-finite initial state.
            5 => {
                let mut run = study(i);
                run.q0[1] = f64::NAN;
                Ok(run)
            }
            // An enormous torque: the state overflows to infinity.
            6 => {
                let mut run = study(i);
                run.input = ConstantTorque(Vector2::new(1e300, -1e300));
                run.options.method = Method::Rk4 { dt: 1e-3 };
                Ok(run)
            }
            _ => Ok(study(i)),
        },
        &SummaryOnly,
        &options(2),
    )
    .unwrap();
    for (i, r) in reports.iter().enumerate() {
        match i {
            1 => {
                assert_eq!(r.status, RunStatus::Rejected(rejection()));
                // Every problem, each naming its field, in one line.
                let text = r.status.to_string();
                assert!(text.starts_with("not run: links[2].mass "), "{text}");
                assert!(text.contains("; links[2].inertia "), "{text}");
            }
            3 => assert!(
                matches!(
                    r.status,
                    RunStatus::Failed {
                        t: 0.0,
                        reason: FailureReason::Dynamics(_),
                        ..
                    }
                ),
                "{:?}",
                r.status
            ),
            5 => assert!(matches!(r.status, RunStatus::Options(_)), "{:?}", r.status),
            6 => {
                assert!(
                    matches!(r.status, RunStatus::Failed { t, .. } if t > 0.0 && t < 0.5),
                    "{:?}",
                    r.status
                );
                // The rows before the failure were given to the sink and summarized.
                assert!(r.summary.rows >= 1);
                assert!(r.summary.last.unwrap().t < 0.5);
            }
            _ => {
                assert!(r.status.is_completed(), "run {i}: {:?}", r.status);
                assert_eq!(r.summary.last.unwrap().t, 0.5);
            }
        }
        let text = r.status.to_string();
        assert!(!text.is_empty());
    }
}

/// A sink that fails: at open for run 0, at the third row for run 1, at close for run 2.
struct Faulty {
    closed: Mutex<Vec<(usize, bool)>>,
}

struct Rows(usize, u64);

impl SampleSink<2> for Rows {
    type Error = String;
    fn push(&mut self, _: &Sample<2>) -> Result<(), String> {
        self.1 += 1;
        if self.0 == 1 && self.1 == 3 {
            return Err("disk full".into());
        }
        Ok(())
    }
}

impl BatchSinks<2> for Faulty {
    type Sink = Rows;
    type Output = u64;
    type Error = String;
    fn open(&self, run: usize) -> Result<Rows, String> {
        if run == 0 {
            Err("cannot create run-0.csv".into())
        } else {
            Ok(Rows(run, 0))
        }
    }
    fn close(&self, run: usize, sink: Rows, completed: bool) -> Result<u64, String> {
        self.closed.lock().unwrap().push((run, completed));
        if run == 2 {
            Err("cannot rename run-2.csv".into())
        } else {
            Ok(sink.1)
        }
    }
}

#[test]
fn sink_failures_and_panics_are_reported_per_run() {
    let sinks = Faulty {
        closed: Mutex::new(Vec::new()),
    };
    let reports = simulate_batch(
        5,
        |i| {
            if i == 4 {
                panic!("bad row {i}");
            }
            Ok(study(i))
        },
        &sinks,
        &options(2),
    )
    .unwrap();
    assert_eq!(
        reports[0].status,
        RunStatus::Sink {
            t: None,
            error: "cannot create run-0.csv".into()
        }
    );
    // Run 1's sink refused its third row (t = 0.1 s): two rows were taken.
    assert_eq!(
        reports[1].status,
        RunStatus::Sink {
            t: Some(0.1),
            error: "disk full".into()
        }
    );
    assert_eq!(reports[1].summary.rows, 2);
    assert_eq!(reports[1].output, Some(3));
    assert_eq!(
        reports[2].status,
        RunStatus::Sink {
            t: None,
            error: "cannot rename run-2.csv".into()
        }
    );
    assert!(reports[3].status.is_completed());
    assert_eq!(reports[3].output, Some(11));
    assert_eq!(reports[4].status, RunStatus::Panicked("bad row 4".into()));
    let mut closed = sinks.closed.into_inner().unwrap();
    closed.sort();
    assert_eq!(closed, [(1, false), (2, true), (3, true)]);
}

#[test]
fn progress_counts_every_run_and_zero_threads_is_refused() {
    let calls = AtomicUsize::new(0);
    let largest = AtomicUsize::new(0);
    let progress = |done: usize| {
        calls.fetch_add(1, Ordering::Relaxed);
        largest.fetch_max(done, Ordering::Relaxed);
    };
    let opts = BatchOptions {
        threads: Some(2),
        progress: Some(&progress),
    };
    let reports = simulate_batch(7, |i| Ok(study(i)), &SummaryOnly, &opts).unwrap();
    assert_eq!(reports.len(), 7);
    assert_eq!(calls.load(Ordering::Relaxed), 7);
    assert_eq!(largest.load(Ordering::Relaxed), 7);
    let none = simulate_batch(0, |i| Ok(study(i)), &SummaryOnly, &opts).unwrap();
    assert!(none.is_empty());
    let e = simulate_batch(3, |i| Ok(study(i)), &SummaryOnly, &options(0)).unwrap_err();
    assert_eq!(e.to_string(), "the number of threads must be at least 1");
}

#[test]
fn a_summary_only_run_keeps_the_final_state_of_the_collected_one() {
    let collected = simulate_batch(4, |i| Ok(study(i)), &Collect, &options(2)).unwrap();
    let summarized = simulate_batch(4, |i| Ok(study(i)), &SummaryOnly, &options(2)).unwrap();
    for (c, s) in collected.iter().zip(&summarized) {
        assert_eq!(c.summary, s.summary);
        let last: SVector<f64, 2> = c.output.as_ref().unwrap().last().unwrap().q;
        assert_eq!(s.summary.last.unwrap().q, last);
    }
}

/// A spatial pendulum about x of mass `m`, its centre of mass `r` below the axis and the tip
/// (the hand) `l` below it, on the runtime's reference chain (a hand in 3-D).
fn spatial_pendulum(m: f64, r: f64, l: f64) -> armdyn_runtime::reference::SpatialChain<f64, 1> {
    use armdyn_runtime::nalgebra::{IsometryMatrix3, Matrix3, Translation3, Vector3};
    use armdyn_runtime::reference::{JointKind, SpatialChain, SpatialJoint, SpatialLink};
    SpatialChain::new(
        [SpatialJoint {
            kind: JointKind::Revolute,
            origin: IsometryMatrix3::identity(),
            axis: Vector3::x(),
            damping: 0.0,
        }],
        [SpatialLink {
            mass: m,
            com: Vector3::new(0.0, 0.0, -r),
            inertia: Matrix3::from_diagonal_element(0.01),
        }],
        Vector3::new(0.0, 0.0, -9.81),
        IsometryMatrix3::from_parts(Translation3::new(0.0, 0.0, -l), Default::default()),
    )
    .unwrap()
}

/// Spatial arms run in a batch as planar ones do: each run's rows (with the hand's three
/// coordinates) are the single run's, bit for bit, on any number of threads; the hand stays on
/// the sphere of radius `l` about the axis, in the plane x = 0.
#[test]
fn spatial_arms_run_in_batches_with_their_hand_in_3d() {
    let run = |i: usize| BatchRun {
        arm: spatial_pendulum(1.0 + 0.5 * i as f64, 0.3, 0.6),
        input: ConstantTorque(SVector::<f64, 1>::new(0.2 * i as f64)),
        q0: SVector::<f64, 1>::new(0.4 + 0.3 * i as f64),
        qd0: SVector::<f64, 1>::zeros(),
        options: SimOptions::new(
            if i.is_multiple_of(2) {
                Method::Rk4 { dt: 1e-2 }
            } else {
                Method::dopri5(1e-6, 1e-6)
            },
            0.3,
            0.05,
        ),
    };
    for threads in [1, 2] {
        let reports = simulate_batch(3, |i| Ok(run(i)), &Collect, &options(threads)).unwrap();
        assert_eq!(reports.len(), 3);
        for (i, report) in reports.iter().enumerate() {
            assert!(report.status.is_completed(), "{i}: {}", report.status);
            let rows: &Vec<Sample<1, 3>> = report.output.as_ref().unwrap();
            let spec = run(i);
            let single =
                simulate(&spec.arm, &spec.input, &spec.q0, &spec.qd0, &spec.options).unwrap();
            assert_eq!(rows, &single.samples, "run {i} on {threads} threads");
            assert_eq!(rows.len(), 7);
            for s in rows {
                assert!((s.hand.norm() - 0.6).abs() < 1e-12, "{:?}", s.hand);
                assert_eq!(s.hand.x, 0.0);
                assert!((s.hand.z + 0.6 * s.q[0].cos()).abs() < 1e-12);
            }
            assert_eq!(report.summary.last.unwrap().hand, rows[6].hand);
        }
    }
}
