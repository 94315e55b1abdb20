//! Streamed simulation: the rows given to a sink are those `simulate` collects, in order; a
//! sink that refuses a row stops the run there; a blow-up counts the rows streamed before it;
//! and the CSV writer writes what `write_samples` writes, row by row.

use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::Vector2;
use armdyn_runtime::reference::TwoLinkClosedForm;
use armdyn_sim::{
    CsvRows, Method, OptionsError, Output, Sample, SampleSink, SimError, SimOptions, StreamError,
    Table, WriteError, simulate, simulate_into, write_samples,
};

fn start() -> Vector2<f64> {
    Vector2::new(170f64.to_radians(), 5f64.to_radians())
}

#[test]
fn streamed_rows_are_the_collected_rows() {
    let arm = TwoLinkClosedForm::<f64>::default();
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::dopri5(1e-9, 1e-9),
        Method::Dopri5Fixed { dt: 2e-3 },
    ] {
        for options in [
            SimOptions::new(method, 2.0, 0.01),
            // Not a multiple of the output interval: t_end is an extra last row.
            SimOptions::new(method, 1.005, 0.01),
            SimOptions::new(method, 1.0, 0.3).with_output_times(vec![0.0, 0.25, 0.25, 0.9]),
        ] {
            let collected = simulate(&arm, &ZeroTorque, &start(), &Vector2::zeros(), &options)
                .expect("simulates");
            let mut streamed: Vec<Sample<2>> = Vec::new();
            let run = simulate_into(
                &arm,
                &ZeroTorque,
                &start(),
                &Vector2::zeros(),
                &options,
                &mut streamed,
            )
            .expect("simulates");
            assert_eq!(
                streamed, collected.samples,
                "{method:?} {:?}",
                options.output
            );
            assert_eq!(run.rows, streamed.len() as u64);
            assert_eq!(run.stats, collected.stats);
            assert_eq!(run.output_evaluations, collected.output_evaluations);
            assert_eq!(options.output_count(), Ok(run.rows));
            let listed = options.output_times().expect("valid");
            let times: Vec<f64> = streamed.iter().map(|s| s.t).collect();
            assert_eq!(times, listed);
        }
    }
}

/// Refuses the row after `limit` rows.
struct Limited {
    limit: u64,
    taken: Vec<f64>,
}

impl SampleSink<2> for Limited {
    type Error = String;
    fn push(&mut self, s: &Sample<2>) -> Result<(), String> {
        if self.taken.len() as u64 == self.limit {
            return Err(format!("full at t = {}", s.t));
        }
        self.taken.push(s.t);
        Ok(())
    }
}

#[test]
fn a_refusing_sink_stops_the_run_at_that_row() {
    let arm = TwoLinkClosedForm::<f64>::default();
    for method in [Method::Rk4 { dt: 1e-3 }, Method::dopri5(1e-9, 1e-9)] {
        let options = SimOptions::new(method, 100.0, 0.1);
        let mut sink = Limited {
            limit: 7,
            taken: Vec::new(),
        };
        let err = simulate_into(
            &arm,
            &ZeroTorque,
            &start(),
            &Vector2::zeros(),
            &options,
            &mut sink,
        )
        .unwrap_err();
        let StreamError::Sink { t, rows, error } = err else {
            panic!("{method:?}: {err}")
        };
        assert_eq!(rows, 7);
        assert!((t - 0.7).abs() < 1e-12, "{t}");
        assert_eq!(error, format!("full at t = {t}"));
        assert_eq!(sink.taken.len(), 7);
    }
}

#[test]
fn a_blow_up_counts_the_rows_streamed_before_it() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let input = |t: f64, _q: &Vector2<f64>, _qd: &Vector2<f64>| {
        Vector2::new(if t > 0.5 { f64::INFINITY } else { 0.0 }, 0.0)
    };
    let options = SimOptions::new(Method::Rk4 { dt: 1e-3 }, 10.0, 0.01);
    let mut rows: Vec<Sample<2>> = Vec::new();
    let err = simulate_into(
        &arm,
        &input,
        &start(),
        &Vector2::zeros(),
        &options,
        &mut rows,
    )
    .unwrap_err();
    let StreamError::Sim(SimError::Failed(failure)) = err else {
        panic!("{err}")
    };
    assert_eq!(failure.rows, 51);
    assert_eq!(rows.len(), 51);
    assert!(failure.partial.samples.is_empty());
    assert!(failure.t > 0.5 && failure.t <= 0.501, "{}", failure.t);
    assert!(failure.to_string().contains("(51 rows recorded before)"));

    // The collecting form keeps them in the failure.
    let SimError::Failed(failure) =
        simulate(&arm, &input, &start(), &Vector2::zeros(), &options).unwrap_err()
    else {
        panic!("fails")
    };
    assert_eq!(failure.partial.samples, rows);
    assert_eq!(failure.rows, 51);
}

#[test]
fn long_grids_stream_but_are_not_collected() {
    // 10⁹ rows: too many to collect, fine to stream (counted without listing them).
    let options = SimOptions::new(Method::Rk4 { dt: 1e-3 }, 1e6, 1e-3);
    assert_eq!(options.output_count(), Ok(1_000_000_001));
    assert!(matches!(
        options.output_times(),
        Err(OptionsError::TooManyOutputs { .. })
    ));
    let arm = TwoLinkClosedForm::<f64>::default();
    let err = simulate(&arm, &ZeroTorque, &start(), &Vector2::zeros(), &options).unwrap_err();
    assert!(matches!(
        err,
        SimError::Options(OptionsError::TooManyOutputs { .. })
    ));
    // A streamed run of that grid starts: the sink sees its first rows at 0, 1 ms, 2 ms.
    let mut sink = Limited {
        limit: 3,
        taken: Vec::new(),
    };
    let err = simulate_into(
        &arm,
        &ZeroTorque,
        &start(),
        &Vector2::zeros(),
        &options,
        &mut sink,
    )
    .unwrap_err();
    assert!(matches!(err, StreamError::Sink { rows: 3, .. }), "{err}");
    assert_eq!(sink.taken, vec![0.0, 1e-3, 2e-3]);
    // Beyond 2⁵³ rows the grid index is not exact: refused.
    let options = SimOptions {
        output: Output::Every(1e-9),
        ..SimOptions::new(Method::Rk4 { dt: 1e-3 }, 1e8, 1.0)
    };
    assert!(matches!(
        options.output_count(),
        Err(OptionsError::TooManyOutputs { .. })
    ));
}

#[test]
fn csv_rows_write_what_write_samples_writes() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let options = SimOptions::new(Method::dopri5(1e-9, 1e-9), 1.0, 0.05);
    let trajectory =
        simulate(&arm, &ZeroTorque, &start(), &Vector2::zeros(), &options).expect("simulates");
    let mut whole = Vec::new();
    write_samples(&trajectory.samples, &mut whole, "whole").expect("writes");

    let mut rows = CsvRows::<Vec<u8>, 2>::new(Vec::new(), "streamed").expect("header");
    let run = simulate_into(
        &arm,
        &ZeroTorque,
        &start(),
        &Vector2::zeros(),
        &options,
        &mut rows,
    )
    .expect("simulates");
    assert_eq!(rows.rows(), run.rows);
    let streamed = rows.finish().expect("flushes");
    assert_eq!(
        String::from_utf8(streamed.clone()),
        String::from_utf8(whole)
    );

    let table = Table::read(streamed.as_slice(), "streamed.csv").expect("reads back");
    assert_eq!(table.len() as u64, run.rows);
    let q1 = table.column("q1").expect("q1");
    for (s, q) in trajectory.samples.iter().zip(q1) {
        assert_eq!(s.q[0], *q);
    }
}

#[test]
fn csv_rows_with_extra_columns_append_them_to_every_row_and_read_back() {
    let arm = TwoLinkClosedForm::<f64>::default();
    let options = SimOptions::new(Method::dopri5(1e-9, 1e-9), 0.2, 0.05);
    let trajectory =
        simulate(&arm, &ZeroTorque, &start(), &Vector2::zeros(), &options).expect("simulates");
    let extra = ["a".to_string(), "b".to_string()];
    let mut rows = CsvRows::<Vec<u8>, 2>::with_columns(Vec::new(), "extra", &extra).unwrap();
    for (k, s) in trajectory.samples.iter().enumerate() {
        rows.push_with(s, &[k as f64, -0.5 * s.t]).expect("writes");
    }
    // A row without its extra values is refused, naming both counts.
    let e = rows.push_with(&trajectory.samples[0], &[1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            WriteError::Columns {
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = rows.push(&trajectory.samples[0]).unwrap_err();
    assert!(
        matches!(
            e,
            WriteError::Columns {
                expected: 2,
                found: 0,
                ..
            }
        ),
        "{e}"
    );
    let text = rows.finish().expect("flushes");
    let table = Table::read(text.as_slice(), "extra.csv").expect("reads back");
    assert_eq!(table.joints(), 2);
    assert_eq!(table.len(), trajectory.samples.len());
    let (a, b) = (table.column("a").unwrap(), table.column("b").unwrap());
    for (k, s) in trajectory.samples.iter().enumerate() {
        assert_eq!(a[k], k as f64);
        assert_eq!(b[k], -0.5 * s.t);
        assert_eq!(table.column("q2").unwrap()[k], s.q[1]);
    }
}
