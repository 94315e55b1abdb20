//! Tolerances below what double precision can meet: every adaptive integrator raises `rtol`
//! to `MIN_RTOL` and `atol` (zero included) to `MIN_ATOL`, so tightening either tolerance never
//! makes a result worse.
//!
//! Oracles: the harmonic oscillator's closed form `x = cos t`, and for the lecture's two-link
//! arm under a constant torque a reference run that two different methods (DOP853 and
//! RADAU5) agree on.

use armdyn_runtime::ConstantTorque;
use armdyn_runtime::nalgebra::{SMatrix, Vector2};
use armdyn_runtime::reference::TwoLinkClosedForm;
use armdyn_sim::dop853::integrate_dop853;
use armdyn_sim::ode::{Dopri5Params, FnSystem, MIN_ATOL, MIN_RTOL, integrate_dopri5};
use armdyn_sim::radau::{FnJacobianSystem, Radau5Params, integrate_radau5};
use armdyn_sim::{Method, SimOptions, Stats, simulate_with_derivatives};

/// The tolerances tried, loosest first.
const RTOLS: [f64; 10] = [
    1e-3, 1e-6, 1e-9, 1e-12, 1e-14, 1e-16, 1e-20, 1e-30, 1e-50, 1e-100,
];

/// Rounding noise allowed between two runs near the floor: a run at `MIN_RTOL` over a few
/// periods carries errors of order 10⁻¹², which may differ by that much between runs.
const NOISE: f64 = 2e-12;

/// `ẍ = −x`, `x(0) = 1`, `ẋ(0) = 0` over `[0, 10]`: the error of `(x, ẋ)` at the end against
/// `(cos 10, −sin 10)`, for each method.
fn oscillator_error(method: &str, rtol: f64, atol: f64) -> (f64, Stats) {
    let f = |_t: f64, x: &Vector2<f64>| Vector2::new(x[1], -x[0]);
    let x0 = Vector2::new(1.0, 0.0);
    let mut stats = Stats::default();
    let mut outputs: Vec<(f64, Vector2<f64>)> = Vec::new();
    let x = match method {
        "dopri5" => integrate_dopri5(
            &FnSystem(f),
            &Dopri5Params::new(rtol, atol),
            0.0,
            &x0,
            10.0,
            &[],
            &mut outputs,
            &mut stats,
        ),
        "dop853" => integrate_dop853(
            &FnSystem(f),
            &Dopri5Params::dop853(rtol, atol),
            0.0,
            &x0,
            10.0,
            &[],
            &mut outputs,
            &mut stats,
        ),
        _ => integrate_radau5(
            &FnJacobianSystem(f, |_t: f64, _x: &Vector2<f64>| {
                SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0)
            }),
            &Radau5Params::new(rtol, atol),
            0.0,
            &x0,
            10.0,
            &[],
            &mut outputs,
            &mut stats,
        ),
    }
    .unwrap_or_else(|e| panic!("{method} at rtol {rtol:e}, atol {atol:e}: {e}"));
    let exact = Vector2::new(10f64.cos(), -10f64.sin());
    ((x - exact).amax(), stats)
}

#[test]
fn the_floor_is_a_hundred_roundoffs() {
    assert_eq!(MIN_RTOL, 100.0 * f64::EPSILON);
    // The tolerance a run uses, as a caller sees it.
    let m = Method::radau5(1e-100, 1e-9).effective();
    assert_eq!(m.rtol(), Some(MIN_RTOL));
    assert_eq!(Method::dopri5(1e-6, 1e-9).effective().rtol(), Some(1e-6));
    assert_eq!(Method::Rk4 { dt: 0.01 }.effective().rtol(), None);
    // Invalid values are not hidden by the floor: validation still names them.
    assert_eq!(Method::dop853(0.0, 1e-9).effective().rtol(), Some(0.0));
    assert!(
        Method::auto(f64::NAN, 1e-9)
            .effective()
            .rtol()
            .unwrap()
            .is_nan()
    );
}

#[test]
fn the_absolute_floor_is_one_roundoff_in_the_states_units() {
    assert_eq!(MIN_ATOL, f64::EPSILON);
    for atol in [0.0, 1e-300, 1e-20, MIN_ATOL / 2.0] {
        assert_eq!(
            Method::dopri5(1e-6, atol).effective().atol(),
            Some(MIN_ATOL)
        );
        assert_eq!(Dopri5Params::new(1e-6, atol).effective().atol, MIN_ATOL);
        assert_eq!(Radau5Params::new(1e-6, atol).effective().atol, MIN_ATOL);
    }
    assert_eq!(Method::radau5(1e-6, 1e-9).effective().atol(), Some(1e-9));
    assert_eq!(Method::Rk4 { dt: 0.01 }.effective().atol(), None);
    // Invalid values are not hidden by the floor: validation still names them.
    for bad in [-1e-9, f64::NAN, f64::INFINITY] {
        let m = Method::dop853(1e-6, bad).effective();
        assert!(m.atol().unwrap().is_nan() || m.atol() == Some(bad));
        let p = Dopri5Params::new(1e-6, bad).effective();
        assert!(p.validate().is_err(), "atol {bad} passes validation");
    }
}

#[test]
fn tightening_the_absolute_tolerance_never_worsens_the_oscillator() {
    // rtol at its floor, atol from loose to zero: x and ẋ pass through zero, where only atol
    // bounds the step.
    for method in ["dopri5", "dop853", "radau5"] {
        let mut previous = f64::INFINITY;
        let mut last = f64::NAN;
        for atol in [1e-3, 1e-6, 1e-9, 1e-12, 1e-16, 1e-30, 1e-300, 0.0] {
            let (error, _) = oscillator_error(method, MIN_RTOL, atol);
            assert!(
                error <= previous + NOISE,
                "{method}: atol {atol:e} gives error {error:e}, worse than {previous:e} at the \
                 looser tolerance before it"
            );
            previous = previous.min(error);
            last = error;
        }
        // atol = 0 runs as MIN_ATOL, and meets the tolerance.
        let (at_floor, _) = oscillator_error(method, MIN_RTOL, MIN_ATOL);
        assert_eq!(last, at_floor, "{method}: atol 0 runs as MIN_ATOL");
        assert!(last < 1e-10, "{method}: {last:e}");
    }
}

#[test]
fn tightening_the_tolerance_never_worsens_the_oscillator() {
    for method in ["dopri5", "dop853", "radau5"] {
        let mut previous = f64::INFINITY;
        let mut tightest = (f64::NAN, Stats::default());
        for tol in RTOLS {
            let (error, stats) = oscillator_error(method, tol, tol);
            println!(
                "{method} tol {tol:e}: error {error:.3e}, {} steps",
                stats.accepted
            );
            assert!(
                error <= previous + NOISE,
                "{method}: tolerance {tol:e} gives error {error:e}, worse than {previous:e} at \
                 the looser tolerance before it"
            );
            previous = previous.min(error);
            tightest = (error, stats);
        }
        // The tightest request runs at the floor and meets it.
        assert!(tightest.0 < 1e-10, "{method}: {:e}", tightest.0);
        let (at_floor, stats) = oscillator_error(method, MIN_RTOL, 1e-100);
        assert_eq!(
            at_floor, tightest.0,
            "{method}: rtol 1e-100 runs as MIN_RTOL"
        );
        assert_eq!(stats.accepted, tightest.1.accepted);
    }
}

/// The two-link arm released from (1, 0.5) rad under τ = (0.5, 0.5) N·m for 2 s, `atol` at the
/// command line's default 10⁻⁹: the end state for `method`.
fn arm_end(method: Method) -> Vector2<f64> {
    let arm = TwoLinkClosedForm::<f64>::default();
    let input = ConstantTorque(Vector2::new(0.5, 0.5));
    let options = SimOptions::new(method, 2.0, 0.5);
    let run = simulate_with_derivatives(
        &arm,
        &input,
        &Vector2::new(1.0, 0.5),
        &Vector2::zeros(),
        &options,
    )
    .unwrap_or_else(|e| panic!("{method:?}: {e}"));
    let last = run.last().unwrap();
    assert_eq!(last.t, 2.0);
    last.q
}

/// A method at a given `rtol`.
type MethodAt = fn(f64) -> Method;

#[test]
fn tightening_the_tolerance_never_worsens_the_arm() {
    let reference = arm_end(Method::dop853(1e-13, 1e-13));
    let peer = arm_end(Method::radau5(1e-12, 1e-12));
    assert!(
        (reference - peer).amax() < 1e-8,
        "reference {reference:?}, radau5 {peer:?}"
    );
    let methods: [(&str, MethodAt); 4] = [
        ("dopri5", |r| Method::dopri5(r, 1e-9)),
        ("dop853", |r| Method::dop853(r, 1e-9)),
        ("radau5", |r| Method::radau5(r, 1e-9)),
        ("auto", |r| Method::auto(r, 1e-9)),
    ];
    for (name, method) in methods {
        let mut previous = f64::INFINITY;
        for rtol in RTOLS {
            let error = (arm_end(method(rtol)) - reference).amax();
            println!("{name} rtol {rtol:e}: error {error:.3e}");
            // The reference itself is good to about 1e-10.
            assert!(
                error <= previous + 1e-10,
                "{name}: rtol {rtol:e} gives error {error:e}, worse than {previous:e} before"
            );
            previous = previous.min(error);
        }
        // atol = 1e-9 bounds the accuracy from rtol 1e-9 on.
        assert!(previous < 1e-9, "{name}: {previous:e}");
    }
}
