//! DOP853 on ODEs with known solutions (its order, its dense output, error control and
//! failures) and on the lecture's chaotic two-link run against a high-precision reference.

use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::{Vector1, Vector2};
use armdyn_runtime::reference::TwoLinkClosedForm;
use armdyn_sim::dop853::{dop853_step, integrate_dop853};
use armdyn_sim::ode::{Dopri5Params, FnSystem, OdeError, Stats, integrate_dopri5};
use armdyn_sim::{Method, OptionsError, SimOptions, simulate};

type V1 = Vector1<f64>;

/// `x'' = −x` as `(x, v)`: `x = cos t`, `v = −sin t` from `(1, 0)`.
fn oscillator() -> FnSystem<impl Fn(f64, &Vector2<f64>) -> Vector2<f64>> {
    FnSystem(|_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -y[0]))
}

/// `y' = y cos t`, `y(0) = 1`: `y = exp(sin t)`.
fn growth() -> FnSystem<impl Fn(f64, &V1) -> V1> {
    FnSystem(|t: f64, y: &V1| y * t.cos())
}

/// log₂ of successive error ratios under step halving.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Fixed steps of `dop853_step` over `[0, t_end]`.
fn fixed_end(t_end: f64, h: f64) -> f64 {
    let sys = growth();
    let mut stats = Stats::default();
    let steps = (t_end / h).round() as usize;
    let (mut t, mut y) = (0.0, V1::new(1.0));
    let mut k1 = V1::new(1.0);
    for _ in 0..steps {
        let step = dop853_step(&sys, t, &y, &k1, h, &mut stats).unwrap();
        t += h;
        y = step.x_new;
        k1 = y * t.cos();
    }
    assert_eq!(stats.rhs_evaluations, 11 * steps as u64);
    y[0]
}

#[test]
fn fixed_steps_have_order_eight_on_a_scalar_problem() {
    let t_end: f64 = 6.0;
    let exact = t_end.sin().exp();
    let errors: Vec<f64> = [1.0, 0.5, 0.25, 0.125]
        .iter()
        .map(|&h| (fixed_end(t_end, h) - exact).abs())
        .collect();
    for p in orders(&errors) {
        assert!((7.5..9.0).contains(&p), "order {p}, errors {errors:?}");
    }
}

#[test]
fn adaptive_error_follows_the_tolerance_and_beats_dopri5_in_steps() {
    let sys = oscillator();
    let t_end: f64 = 20.0;
    let exact = Vector2::new(t_end.cos(), -t_end.sin());
    let x0 = Vector2::new(1.0, 0.0);
    let mut previous = None;
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let mut out: Vec<(f64, Vector2<f64>)> = Vec::new();
        let mut stats = Stats::default();
        let params = Dopri5Params::dop853(tol, tol);
        let end =
            integrate_dop853(&sys, &params, 0.0, &x0, t_end, &[], &mut out, &mut stats).unwrap();
        // Tolerance proportionality: the global error is a steady multiple of the tolerance.
        let ratio = (end - exact).norm() / tol;
        assert!((0.5..10.0).contains(&ratio), "tol {tol}: error {ratio} tol");
        // Steps grow like tol^(−1/8): 100× tighter, about 100^(1/8) ≈ 1.8× more steps.
        if let Some(before) = previous {
            let ratio = stats.accepted as f64 / before as f64;
            assert!((1.4..2.3).contains(&ratio), "tol {tol}: {ratio}× the steps");
        }
        previous = Some(stats.accepted);
        // FSAL: 12 evaluations per accepted step, 11 per rejected one, plus the first and 1
        // for the initial guess (no dense output without outputs inside steps).
        assert_eq!(
            stats.rhs_evaluations,
            12 * stats.accepted + 11 * stats.rejected + 2,
            "{stats:?}"
        );
        if tol == 1e-12 {
            let mut d5 = Stats::default();
            let mut out: Vec<(f64, Vector2<f64>)> = Vec::new();
            let end5 = integrate_dopri5(
                &sys,
                &Dopri5Params::new(tol, tol),
                0.0,
                &x0,
                t_end,
                &[],
                &mut out,
                &mut d5,
            )
            .unwrap();
            assert!((end5 - exact).norm() > (end - exact).norm());
            assert!(
                d5.rhs_evaluations > 3 * stats.rhs_evaluations,
                "dopri5 {d5:?} vs dop853 {stats:?}"
            );
        }
    }
}

/// The continuous extension of one step is of order 7: its error inside the step is
/// `O(h⁸)`, so it falls by about 2⁸ when `h` halves; it matches both ends.
#[test]
fn dense_output_of_one_step_has_local_error_order_eight() {
    let sys = oscillator();
    let x0 = Vector2::new(1.0, 0.0);
    let exact = |t: f64| Vector2::new(t.cos(), -t.sin());
    let mut errors = Vec::new();
    for h in [1.6, 0.8, 0.4, 0.2] {
        let mut stats = Stats::default();
        let k1 = Vector2::new(0.0, -1.0);
        let step = dop853_step(&sys, 0.0, &x0, &k1, h, &mut stats).unwrap();
        let k13 = Vector2::new(step.x_new[1], -step.x_new[0]);
        let dense = step.dense(&sys, &k13, &mut stats).unwrap();
        assert_eq!(stats.rhs_evaluations, 14);
        assert_eq!(dense.interval(), (0.0, h));
        assert_eq!(dense.eval(0.0), x0);
        assert!((dense.eval(h) - step.x_new).norm() < 1e-15);
        // The largest error over the inside of the step.
        let err = (1..10)
            .map(|i| {
                let t = h * i as f64 / 10.0;
                (dense.eval(t) - exact(t)).norm()
            })
            .fold(0.0, f64::max);
        errors.push(err);
    }
    for p in orders(&errors) {
        assert!(
            (7.5..9.0).contains(&p),
            "local order {p}, errors {errors:?}"
        );
    }
}

#[test]
fn outputs_between_steps_meet_the_tolerance() {
    let sys = oscillator();
    let times: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.0137).collect();
    let t_end = 20.0;
    for tol in [1e-7, 1e-10, 1e-13] {
        let mut out: Vec<(f64, Vector2<f64>)> = Vec::new();
        let mut stats = Stats::default();
        integrate_dop853(
            &sys,
            &Dopri5Params::dop853(tol, tol),
            0.0,
            &Vector2::new(1.0, 0.0),
            t_end,
            &times,
            &mut out,
            &mut stats,
        )
        .unwrap();
        assert_eq!(out.len(), times.len());
        let max_err = out
            .iter()
            .zip(&times)
            .map(|((t, y), &want)| {
                assert_eq!(*t, want);
                (y - Vector2::new(t.cos(), -t.sin())).norm()
            })
            .fold(0.0, f64::max);
        assert!(
            max_err < 100.0 * tol.max(1e-14),
            "tol {tol}: max error {max_err}"
        );
        // Outputs do not shorten steps: at loose tolerance there are far fewer steps than
        // outputs.
        if tol == 1e-7 {
            assert!(stats.accepted < 100, "{stats:?}");
        }
    }
}

#[test]
fn blow_ups_and_failures_stop_with_a_located_error() {
    // y' = y², y(0) = 1: y = 1/(1 − t), singular at t = 1.
    let sys = FnSystem(|_t: f64, y: &V1| V1::new(y[0] * y[0]));
    let mut out: Vec<(f64, V1)> = Vec::new();
    let mut stats = Stats::default();
    let err = integrate_dop853(
        &sys,
        &Dopri5Params::dop853(1e-8, 1e-8),
        0.0,
        &V1::new(1.0),
        2.0,
        &[0.5, 0.9, 1.5],
        &mut out,
        &mut stats,
    )
    .unwrap_err();
    let (t, y) = match &err {
        OdeError::StepSizeUnderflow { t, x, .. } | OdeError::NonFiniteState { t, x } => (*t, x[0]),
        other => panic!("unexpected {other:?}"),
    };
    assert!((t - 1.0).abs() < 1e-3, "stopped at {t}");
    assert!(y > 1e3 || !y.is_finite(), "y = {y}");
    assert_eq!(out.len(), 2);
    assert!((out[0].1[0] - 2.0).abs() < 1e-7);
    assert!((out[1].1[0] - 10.0).abs() < 1e-6);

    // A right-hand side that fails beyond t = 0.3 (as a NaN torque would): the error names
    // where, and the outputs before it were delivered.
    let sys = armdyn_sim_failing();
    let mut out: Vec<(f64, V1)> = Vec::new();
    let err = integrate_dop853(
        &sys,
        &Dopri5Params::dop853(1e-9, 1e-9),
        0.0,
        &V1::new(1.0),
        1.0,
        &[0.1, 0.2, 0.5],
        &mut out,
        &mut Stats::default(),
    )
    .unwrap_err();
    match err {
        OdeError::Rhs { t, source, .. } => {
            assert!(t > 0.3 && t < 0.3 + 1e-6, "failed at {t}");
            assert_eq!(source, "not defined beyond t = 0.3");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert_eq!(out.len(), 2);

    // Invalid settings are refused before any work.
    let err = integrate_dop853(
        &growth(),
        &Dopri5Params::dop853(-1.0, 1e-9),
        0.0,
        &V1::new(1.0),
        1.0,
        &[],
        &mut Vec::new(),
        &mut Stats::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            OdeError::Options(OptionsError::InvalidValue { name: "rtol", value }) if value == -1.0
        ),
        "{err}"
    );
}

struct Failing;

impl armdyn_sim::ode::OdeSystem<1, 1> for Failing {
    type Error = &'static str;
    fn rhs(&self, t: f64, y: &V1) -> Result<V1, &'static str> {
        if t > 0.3 {
            Err("not defined beyond t = 0.3")
        } else {
            Ok(-y)
        }
    }
}

fn armdyn_sim_failing() -> Failing {
    Failing
}

/// The reference state at t = 9.99 s written by `bench/lecture_reference.py`.
fn reference() -> (f64, [f64; 4]) {
    let text = include_str!("data/lecture_reference.txt");
    let mut t = None;
    let mut state = [None; 4];
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let (name, value) = line.split_once(' ').unwrap();
        let value: f64 = value.trim().parse().unwrap();
        match name {
            "t" => t = Some(value),
            "q1" => state[0] = Some(value),
            "q2" => state[1] = Some(value),
            "qd1" => state[2] = Some(value),
            "qd2" => state[3] = Some(value),
            other => panic!("unknown line {other}"),
        }
    }
    (t.unwrap(), state.map(Option::unwrap))
}

/// The lecture's chaotic run (2 links released at rest from 180°, 1°) against the 60-digit
/// reference at t = 9.99 s. Errors grow by about 10⁷ over the run, so the end state measures
/// the global accuracy: at rtol = atol = 1e-12 DOP853 ends closer than dopri5 at the same
/// tolerance with less than half its evaluations (7e-6 rad against 1.2e-5; SciPy's DOP853 at
/// 1e-12 ends 7.1e-6 rad off too), and at 1e-14 within 1e-6 rad, still with fewer
/// evaluations than dopri5 at 1e-12.
#[test]
fn chaotic_lecture_run_ends_near_the_high_precision_reference() {
    let (t_end, want) = reference();
    let arm = TwoLinkClosedForm::<f64>::default();
    let q0 = Vector2::new(180f64.to_radians(), 1f64.to_radians());
    // The reference starts from these very doubles.
    assert_eq!((q0[0], q0[1]), (std::f64::consts::PI, 0.017453292519943295));
    let run = |method| {
        let options = SimOptions::new(method, t_end, 0.01);
        let trajectory = simulate(&arm, &ZeroTorque, &q0, &Vector2::zeros(), &options).unwrap();
        let last = trajectory.last().unwrap();
        assert_eq!(last.t, t_end);
        let angle_error = (last.q[0] - want[0]).abs().max((last.q[1] - want[1]).abs());
        let rate_error = (last.qd[0] - want[2])
            .abs()
            .max((last.qd[1] - want[3]).abs());
        (angle_error, rate_error, trajectory.stats)
    };
    let (dopri5, _, dopri5_stats) = run(Method::dopri5(1e-12, 1e-12));
    let (at_12, rate_12, stats_12) = run(Method::dop853(1e-12, 1e-12));
    let (at_14, rate_14, stats_14) = run(Method::dop853(1e-14, 1e-14));
    assert!(
        dopri5 > 5e-6 && dopri5 < 5e-5,
        "dopri5 at 1e-12: {dopri5:e} rad"
    );
    assert!(
        at_12 < dopri5 && at_12 <= 1e-5,
        "1e-12: {at_12:e} rad, dopri5 {dopri5:e}"
    );
    assert!(rate_12 <= 1e-4, "1e-12: rates {rate_12:e} rad/s");
    assert!(at_14 <= 1e-6, "1e-14: {at_14:e} rad");
    assert!(rate_14 <= 1e-5, "1e-14: rates {rate_14:e} rad/s");
    assert!(
        dopri5_stats.rhs_evaluations > 2 * stats_12.rhs_evaluations
            && dopri5_stats.rhs_evaluations > stats_14.rhs_evaluations,
        "dopri5 {dopri5_stats:?}, dop853 at 1e-12 {stats_12:?}, at 1e-14 {stats_14:?}"
    );
}
