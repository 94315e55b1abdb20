//! Arm simulation: conservation and dissipation of energy, the pendulum period, measured
//! convergence orders, output times, failures with partial rows, options and progress.

use std::cell::{Cell, RefCell};

use armdyn_runtime::nalgebra::{SVector, Vector1, Vector2};
use armdyn_runtime::reference::{Rnea, TwoLinkClosedForm, TwoLinkParams};
use armdyn_runtime::{
    ArmDynamics, ConstantTorque, DynamicsError, HandKinematics, InputArgument, PlanarArm,
    ZeroTorque,
};
use armdyn_sim::{
    FailureReason, Method, OptionsError, SimError, SimOptions, TorqueTable, Trajectory, simulate,
};

fn lecture_arm(b: f64) -> TwoLinkClosedForm<f64> {
    TwoLinkClosedForm::new(TwoLinkParams {
        b1: b,
        b2: b,
        ..TwoLinkParams::default()
    })
}

fn upright() -> Vector2<f64> {
    Vector2::new(180f64.to_radians(), 1f64.to_radians())
}

fn run<const N: usize>(
    arm: &impl PlanarArm<f64, N>,
    q0: SVector<f64, N>,
    qd0: SVector<f64, N>,
    options: &SimOptions<'_>,
) -> Trajectory<N> {
    match simulate(arm, &ZeroTorque, &q0, &qd0, options) {
        Ok(t) => t,
        Err(e) => panic!("simulation failed: {e}"),
    }
}

fn max_relative_drift<const N: usize>(traj: &Trajectory<N>) -> f64 {
    let e0 = traj.samples[0].total;
    traj.samples
        .iter()
        .map(|s| ((s.total - e0) / e0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn undamped_lecture_arm_conserves_energy_to_1e_9() {
    let arm = lecture_arm(0.0);
    let options = SimOptions::new(Method::dopri5(1e-12, 1e-12), 10.0, 0.01);
    let traj = run(&arm, upright(), Vector2::zeros(), &options);
    assert_eq!(traj.samples.len(), 1001);
    let drift = max_relative_drift(&traj);
    eprintln!(
        "rtol 1e-12: max relative energy drift {drift:e}, {:?}",
        traj.stats
    );
    assert!(drift <= 1e-9, "drift {drift:e}");
    // The arm falls from upright: it really moves (energy is exchanged).
    let max_kinetic = traj.samples.iter().map(|s| s.kinetic).fold(0.0, f64::max);
    assert!(max_kinetic > 0.5 * traj.samples[0].total);
}

#[test]
fn work_of_the_lecture_run_is_counted() {
    let arm = lecture_arm(0.0);
    let options = SimOptions::new(Method::dopri5(1e-9, 1e-9), 10.0, 0.01);
    let traj = run(&arm, upright(), Vector2::zeros(), &options);
    let s = traj.stats;
    eprintln!(
        "dopri5 rtol 1e-9: {s:?}, {} output evaluations, drift {:e}",
        traj.output_evaluations,
        max_relative_drift(&traj)
    );
    // FSAL: 6 new evaluations per attempted step, one at t0, one for the first-step guess.
    assert_eq!(s.rhs_evaluations, 6 * (s.accepted + s.rejected) + 2);
    assert_eq!(traj.output_evaluations, 1001);
    // Outputs come from the dense output: the same steps as with a single output row.
    let sparse = run(
        &arm,
        upright(),
        Vector2::zeros(),
        &SimOptions::new(Method::dopri5(1e-9, 1e-9), 10.0, 10.0),
    );
    assert_eq!(sparse.stats, s);
    assert_eq!(sparse.last().unwrap(), traj.last().unwrap());
    assert!(max_relative_drift(&traj) < 1e-6);

    let rk4 = run(
        &arm,
        upright(),
        Vector2::zeros(),
        &SimOptions::new(Method::Rk4 { dt: 1e-3 }, 10.0, 0.01),
    );
    eprintln!(
        "rk4 dt 1e-3: {:?}, drift {:e}",
        rk4.stats,
        max_relative_drift(&rk4)
    );
    assert_eq!(rk4.stats.accepted, 10_000);
    assert_eq!(rk4.stats.rejected, 0);
    assert_eq!(rk4.stats.rhs_evaluations, 40_000);
    assert!(max_relative_drift(&rk4) < 1e-6);
    // Both agree with each other while the motion is not yet chaotic (it is from about 5 s).
    for (a, b) in traj
        .samples
        .iter()
        .zip(&rk4.samples)
        .take_while(|(a, _)| a.t <= 3.0)
    {
        assert_eq!(a.t, b.t);
        assert!((a.q - b.q).norm() < 1e-5, "t = {}: {} vs {}", a.t, a.q, b.q);
    }
}

#[test]
fn damped_arm_energy_never_increases_between_rows() {
    let arm = lecture_arm(0.2);
    let options = SimOptions::new(Method::dopri5(1e-10, 1e-10), 10.0, 0.01);
    let traj = run(&arm, upright(), Vector2::zeros(), &options);
    let e0 = traj.samples[0].total;
    for w in traj.samples.windows(2) {
        assert!(
            w[1].total <= w[0].total + 1e-12 * e0,
            "energy rose from {} to {} between t = {} and {}",
            w[0].total,
            w[1].total,
            w[0].t,
            w[1].t
        );
    }
    let last = traj.last().unwrap().total;
    assert!(last < 0.5 * e0, "damping dissipates: {last} vs {e0}");
    // Power balance dE/dt = −q̇ᵀ D(q̇) = −b |q̇|², integrated by the trapezoidal rule.
    let dissipated: f64 = traj
        .samples
        .windows(2)
        .map(|w| 0.5 * (w[1].t - w[0].t) * 0.2 * (w[0].qd.norm_squared() + w[1].qd.norm_squared()))
        .sum();
    assert!(((e0 - last) - dissipated).abs() < 1e-3 * (e0 - last));
    // The energy only falls, so the drift is what it lost by the end.
    let drift = traj.energy_drift();
    assert!(
        (drift - (e0 - last)).abs() <= 1e-12 * e0,
        "{drift} vs {}",
        e0 - last
    );
    let empty = Trajectory::<2> {
        samples: Vec::new(),
        ..traj
    };
    assert_eq!(empty.energy_drift(), 0.0);
}

#[test]
fn one_link_small_angle_period_matches_closed_form() {
    let (m, l, r, inertia, g) = (1.3, 0.8, 0.35, 0.04, 9.81);
    let arm = Rnea::<f64, 1>::new([m], [l], [r], [inertia], [0.0], g);
    let period = 2.0 * std::f64::consts::PI * ((m * r * r + inertia) / (m * g * r)).sqrt();
    let theta0 = 1e-3;
    let mut options = SimOptions::new(Method::dopri5(1e-12, 1e-16), 10.0 * period, 1e-3);
    options.t_end = 10.2 * period;
    let traj = run(&arm, Vector1::new(theta0), Vector1::zeros(), &options);
    // Downward zero crossings of q, by linear interpolation between rows of the dense output.
    let crossings: Vec<f64> = traj
        .samples
        .windows(2)
        .filter(|w| w[0].q[0] > 0.0 && w[1].q[0] <= 0.0)
        .map(|w| w[0].t + (w[1].t - w[0].t) * w[0].q[0] / (w[0].q[0] - w[1].q[0]))
        .collect();
    assert_eq!(crossings.len(), 10);
    let measured = (crossings[9] - crossings[0]) / 9.0;
    let rel = (measured - period) / period;
    // The amplitude raises the period by θ₀²/16 = 6.25e-8.
    let rel_corrected = (measured - period * (1.0 + theta0 * theta0 / 16.0)) / period;
    eprintln!(
        "period {period}, measured {measured}, rel {rel:e}, amplitude-corrected {rel_corrected:e}"
    );
    assert!(rel.abs() < 1e-6, "relative period error {rel:e}");
    assert!(
        rel_corrected.abs() < 1e-8,
        "corrected error {rel_corrected:e}"
    );
    // First crossing at a quarter period.
    assert!((crossings[0] - 0.25 * period).abs() < 1e-6 * period);
}

/// Final state after 0.5 s from a moderate swing, for a method.
fn final_state(method: Method) -> SVector<f64, 4> {
    let arm = lecture_arm(0.1);
    let options = SimOptions::new(method, 0.5, 0.5);
    let traj = run(
        &arm,
        Vector2::new(1.0, -0.4),
        Vector2::new(0.0, 1.0),
        &options,
    );
    let s = traj.last().unwrap();
    assert_eq!(s.t, 0.5);
    SVector::<f64, 4>::new(s.q[0], s.q[1], s.qd[0], s.qd[1])
}

fn measured_orders(method: impl Fn(f64) -> Method, steps: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let reference = final_state(Method::Dopri5Fixed { dt: 0.5 / 12800.0 });
    let errors: Vec<f64> = steps
        .iter()
        .map(|&h| (final_state(method(h)) - reference).norm())
        .collect();
    let orders = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    (errors, orders)
}

#[test]
fn rk4_converges_with_order_four_on_the_arm() {
    let (errors, orders) = measured_orders(
        |dt| Method::Rk4 { dt },
        &[0.5 / 80.0, 0.5 / 160.0, 0.5 / 320.0, 0.5 / 640.0],
    );
    eprintln!("rk4 errors {errors:?}, orders {orders:?}");
    for p in orders {
        assert!((p - 4.0).abs() < 0.3, "order {p}; errors {errors:?}");
    }
}

#[test]
fn fixed_step_dopri5_converges_with_order_five_on_the_arm() {
    let (errors, orders) = measured_orders(
        |dt| Method::Dopri5Fixed { dt },
        &[0.5 / 20.0, 0.5 / 40.0, 0.5 / 80.0, 0.5 / 160.0],
    );
    eprintln!("dopri5 fixed errors {errors:?}, orders {orders:?}");
    for p in orders {
        assert!((p - 5.0).abs() < 0.3, "order {p}; errors {errors:?}");
    }
}

#[test]
fn rows_are_at_the_requested_times_exactly_and_consistent() {
    let arm = lecture_arm(0.1);
    let times = vec![0.0, 0.0101, 0.123456789, 0.5, 0.7770001, 1.3, 2.0];
    let tau = ConstantTorque(Vector2::new(0.3, -0.1));
    let q0 = Vector2::new(0.4, 0.2);
    let mut results = Vec::new();
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::dopri5(1e-11, 1e-11),
        Method::Dopri5Fixed { dt: 1e-2 },
    ] {
        let options = SimOptions::new(method, 2.0, 1.0).with_output_times(times.clone());
        let traj = simulate(&arm, &tau, &q0, &Vector2::zeros(), &options).unwrap();
        let got: Vec<f64> = traj.times().collect();
        assert_eq!(got, times, "{method:?}");
        for s in &traj.samples {
            assert_eq!(s.tau, tau.0);
            assert!((arm.inverse_dynamics(&s.q, &s.qd, &s.qdd) - s.tau).norm() < 1e-12);
            assert_eq!(s.total, s.kinetic + s.potential);
            assert_eq!(s.hand, arm.hand_position(&s.q));
        }
        results.push(traj);
    }
    for other in &results[1..] {
        for (a, b) in results[0].samples.iter().zip(&other.samples) {
            assert!(
                (a.q - b.q).norm() < 1e-8 && (a.qd - b.qd).norm() < 1e-7,
                "t = {}",
                a.t
            );
        }
    }
    // Output every 0.3 s over [0.1, 1]: 0.1, 0.4, 0.7, 1.0 (the last snapped to t_end).
    let options = SimOptions::new(Method::Rk4 { dt: 0.01 }, 1.0, 0.3).with_t0(0.1);
    let traj = simulate(&arm, &tau, &q0, &Vector2::zeros(), &options).unwrap();
    let got: Vec<f64> = traj.times().collect();
    assert_eq!(got, vec![0.1, 0.1 + 0.3, 0.1 + 2.0 * 0.3, 1.0]);
    // Output every 0.4 s over [0, 1]: 0, 0.4, 0.8 and t_end.
    let options = SimOptions::new(Method::Rk4 { dt: 0.01 }, 1.0, 0.4);
    let got: Vec<f64> = simulate(&arm, &tau, &q0, &Vector2::zeros(), &options)
        .unwrap()
        .times()
        .collect();
    assert_eq!(got, vec![0.0, 0.4, 0.8, 1.0]);
}

#[test]
fn nan_input_after_half_a_second_stops_with_partial_rows_and_names_time_and_state() {
    let arm = lecture_arm(0.0);
    let input = |t: f64, _q: &Vector2<f64>, _qd: &Vector2<f64>| {
        if t > 0.5 {
            Vector2::new(f64::NAN, 0.0)
        } else {
            Vector2::zeros()
        }
    };
    for method in [Method::Rk4 { dt: 1e-3 }, Method::dopri5(1e-9, 1e-9)] {
        let options = SimOptions::new(method, 10.0, 0.01);
        let err = simulate(&arm, &input, &upright(), &Vector2::zeros(), &options).unwrap_err();
        let message = err.to_string();
        let SimError::Failed(failure) = err else {
            panic!("{message}")
        };
        assert_eq!(
            failure.reason,
            FailureReason::Dynamics(DynamicsError::NonFiniteInput {
                argument: InputArgument::Torque,
                index: 0
            })
        );
        assert!(
            failure.t > 0.5 && failure.t < 0.6,
            "{method:?}: t = {}",
            failure.t
        );
        // The state named is the trajectory's state there: finite, near the last row.
        let rows = &failure.partial.samples;
        let last = rows.last().unwrap();
        // RK4 records the row at 0.5 (a grid point). Dopri5 rejects the steps whose trial
        // stages meet the NaN and shrinks them towards it, so it fails just after 0.5 and has
        // recorded every row before.
        if let Method::Rk4 { .. } = method {
            assert_eq!(rows.len(), 51);
        } else {
            assert!(failure.t - 0.5 < 1e-6, "dopri5 failed at t = {}", failure.t);
            assert!(rows.len() >= 50 && last.t <= 0.5, "{} rows", rows.len());
        }
        assert!(last.t <= failure.t);
        assert!((failure.q - last.q).norm() < 0.1 && failure.q.iter().all(|v| v.is_finite()));
        // The time, as every time is printed (9 significant digits).
        let t = armdyn_model::seconds(failure.t, armdyn_model::TIME_DIGITS);
        assert!(message.contains(&format!("t = {t} s")), "{message}");
        assert!(message.contains("τ[0] is not finite"), "{message}");
        assert!(
            message.contains(&format!("{} rows", rows.len())),
            "{message}"
        );
    }
}

#[test]
fn absurd_parameters_fail_with_the_reason() {
    // A negative inertia makes the mass matrix indefinite.
    let arm = Rnea::<f64, 1>::new([1.0], [1.0], [0.5], [-1.0], [0.0], 9.81);
    let err = simulate(
        &arm,
        &ZeroTorque,
        &Vector1::new(0.1),
        &Vector1::zeros(),
        &SimOptions::new(Method::dopri5(1e-9, 1e-9), 1.0, 0.1),
    )
    .unwrap_err();
    let SimError::Failed(f) = err else {
        panic!("{err}")
    };
    assert_eq!(
        f.reason,
        FailureReason::Dynamics(DynamicsError::NotPositiveDefinite { pivot: 0 })
    );
    assert_eq!(f.t, 0.0);
    assert_eq!(f.q, Vector1::new(0.1));
    assert!(f.partial.samples.is_empty());

    // Too many steps keeps the rows so far.
    let mut options = SimOptions::new(Method::Rk4 { dt: 1e-3 }, 1.0, 0.1);
    options.max_steps = 250;
    let err = simulate(
        &lecture_arm(0.0),
        &ZeroTorque,
        &upright(),
        &Vector2::zeros(),
        &options,
    )
    .unwrap_err();
    let SimError::Failed(f) = err else {
        panic!("{err}")
    };
    assert_eq!(f.reason, FailureReason::TooManySteps { max: 250 });
    assert!((f.t - 0.25).abs() < 1e-12);
    assert_eq!(f.partial.samples.len(), 3);
}

#[test]
fn invalid_options_are_errors() {
    let arm = lecture_arm(0.0);
    let sim = |method: Method, t_end: f64, output_dt: f64, q0: Vector2<f64>| match simulate(
        &arm,
        &ZeroTorque,
        &q0,
        &Vector2::zeros(),
        &SimOptions::new(method, t_end, output_dt),
    ) {
        Err(SimError::Options(e)) => e,
        other => panic!("expected an options error, got {other:?}"),
    };
    let q = Vector2::new(0.1, 0.2);
    assert_eq!(
        sim(Method::Rk4 { dt: 0.0 }, 1.0, 0.1, q),
        OptionsError::InvalidValue {
            name: "dt",
            value: 0.0
        }
    );
    assert_eq!(
        sim(Method::Dopri5Fixed { dt: -1.0 }, 1.0, 0.1, q),
        OptionsError::InvalidValue {
            name: "dt",
            value: -1.0
        }
    );
    assert_eq!(
        sim(Method::dopri5(-1e-6, 1e-6), 1.0, 0.1, q),
        OptionsError::InvalidValue {
            name: "rtol",
            value: -1e-6
        }
    );
    assert_eq!(
        sim(
            Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-6,
                max_step: 0.0,
                initial_step: None
            },
            1.0,
            0.1,
            q
        ),
        OptionsError::InvalidValue {
            name: "max_step",
            value: 0.0
        }
    );
    assert_eq!(
        sim(Method::Rk4 { dt: 0.01 }, -1.0, 0.1, q),
        OptionsError::EndBeforeStart {
            t0: 0.0,
            t_end: -1.0
        }
    );
    assert_eq!(
        sim(Method::Rk4 { dt: 0.01 }, 1.0, 0.0, q),
        OptionsError::InvalidValue {
            name: "output_dt",
            value: 0.0
        }
    );
    let e = sim(
        Method::Rk4 { dt: 0.01 },
        1.0,
        0.1,
        Vector2::new(0.0, f64::INFINITY),
    );
    assert_eq!(
        e,
        OptionsError::NonFiniteInitialState {
            index: 1,
            value: f64::INFINITY
        }
    );
    assert_eq!(e.to_string(), "initial state entry 1 = inf is not finite");
    let options =
        SimOptions::new(Method::Rk4 { dt: 0.01 }, 1.0, 0.1).with_output_times(vec![0.0, 1.5]);
    let err = simulate(&arm, &ZeroTorque, &q, &Vector2::zeros(), &options).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Options(OptionsError::OutputTime { index: 1, .. })
        ),
        "{err}"
    );
    assert!(err.partial().is_none());
}

#[test]
fn progress_is_reported_non_decreasing_and_ends_at_one() {
    let arm = lecture_arm(0.0);
    let seen = RefCell::new(Vec::new());
    let calls = Cell::new(0);
    let progress = |f: f64| {
        calls.set(calls.get() + 1);
        seen.borrow_mut().push(f);
    };
    let options = SimOptions::new(Method::Rk4 { dt: 1e-4 }, 2.0, 0.1).with_progress(&progress);
    run(&arm, upright(), Vector2::zeros(), &options);
    let seen = seen.into_inner();
    assert!(seen.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(*seen.last().unwrap(), 1.0);
    // 20000 steps, but reported in increments of at least 0.001.
    assert!((900..=1002).contains(&calls.get()), "{} calls", calls.get());
}

#[test]
fn torque_table_input_drives_the_arm_like_the_function_it_samples() {
    let arm = lecture_arm(0.1);
    // A piecewise-linear torque: a table of it and the same function as a closure.
    let knots = [(0.0, 0.0), (0.5, 2.0), (1.0, -1.0), (1.5, 0.0)];
    let table = TorqueTable::<2>::from_rows(
        knots
            .iter()
            .map(|&(t, v)| (t, Vector2::new(v, -0.5 * v)))
            .collect(),
    )
    .unwrap();
    let f = |t: f64, _q: &Vector2<f64>, _qd: &Vector2<f64>| {
        let v = if t <= 0.5 {
            4.0 * t
        } else if t <= 1.0 {
            2.0 - 6.0 * (t - 0.5)
        } else if t <= 1.5 {
            -1.0 + 2.0 * (t - 1.0)
        } else {
            0.0
        };
        Vector2::new(v, -0.5 * v)
    };
    let options = SimOptions::new(Method::Rk4 { dt: 1e-3 }, 2.0, 0.25);
    let a = simulate(&arm, &table, &Vector2::zeros(), &Vector2::zeros(), &options).unwrap();
    let b = simulate(&arm, &f, &Vector2::zeros(), &Vector2::zeros(), &options).unwrap();
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert!((x.tau - y.tau).norm() < 1e-12, "t = {}", x.t);
        assert!((x.q - y.q).norm() < 1e-12, "t = {}", x.t);
    }
    // The torque moved the arm.
    assert!(a.last().unwrap().q.norm() > 0.01);
}

/// A row's energies and hand position against the pendulum's closed forms:
/// `T = ½ (I + m r²) q̇²`, `U = m g r (1 − cos q)`, `H = l (sin q, −cos q)`.
#[test]
fn a_row_holds_the_closed_form_energies_and_hand() {
    let (m, l, r, i, g) = (2.0, 1.5, 0.6, 0.1, 9.81);
    let arm = Rnea::<f64, 1>::new([m], [l], [r], [i], [0.0], g);
    let (q, qd) = (0.7f64, -1.3f64);
    let s = armdyn_sim::Sample::of(
        &arm,
        0.25,
        Vector1::new(q),
        Vector1::new(qd),
        Vector1::new(4.0),
        Vector1::new(5.0),
    );
    assert_eq!((s.t, s.qdd[0], s.tau[0]), (0.25, 4.0, 5.0));
    let kinetic = 0.5 * (i + m * r * r) * qd * qd;
    let potential = m * g * r * (1.0 - q.cos());
    assert!((s.kinetic - kinetic).abs() < 1e-14);
    assert!((s.potential - potential).abs() < 1e-14);
    assert_eq!(s.total, s.kinetic + s.potential);
    assert!((s.hand - Vector2::new(l * q.sin(), -l * q.cos())).norm() < 1e-15);
}
