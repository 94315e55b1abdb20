//! Point-to-point profiles and via points against their closed forms.

use armdyn_plan::{Limits, PlanError, PointToPoint, Profile, Trajectory, ViaPoints};
use armdyn_runtime::nalgebra::{SVector, Vector2, Vector3};
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// Peak of |f| over a fine grid of [0, T].
fn peak(
    plan: &impl Trajectory<3>,
    f: impl Fn(&armdyn_plan::Sample<3>) -> Vector3<f64>,
) -> Vector3<f64> {
    let n = 200_000;
    let mut m = Vector3::zeros();
    for k in 0..=n {
        let s = plan.sample(plan.duration() * k as f64 / n as f64);
        m = m.zip_map(&f(&s).abs(), f64::max);
    }
    m
}

#[test]
fn cubic_boundary_conditions_midpoint_and_peaks() {
    let (a, b) = (Vector3::new(0.2, -1.0, 0.5), Vector3::new(1.4, 0.5, 0.5));
    let t = 2.5;
    let plan = PointToPoint::new(Profile::Cubic, a, b, t).unwrap();
    let d = b - a;
    // Ends: exact positions, zero velocities; accelerations ±6 D/T² just inside.
    let s0 = plan.sample(0.0);
    assert_eq!(s0.position, a);
    assert_eq!(s0.velocity, Vector3::zeros());
    let s1 = plan.sample(t);
    assert_eq!(s1.position, b);
    assert_eq!(s1.velocity, Vector3::zeros());
    let eps = 1e-9;
    let start = plan.sample(eps);
    assert!((start.acceleration - d * (6.0 / (t * t))).norm() < 1e-7);
    let end = plan.sample(t - eps);
    assert!((end.acceleration + d * (6.0 / (t * t))).norm() < 1e-7);
    assert!((end.position - b).norm() < 1e-15 + 1e-12);
    // Midpoint: half way, peak velocity 1.5 D/T, zero acceleration.
    let mid = plan.sample(t / 2.0);
    assert!((mid.position - (a + b) / 2.0).norm() < 1e-15);
    assert!((mid.velocity - d * (1.5 / t)).norm() < 1e-14);
    assert!(mid.acceleration.norm() < 1e-14);
    // x(t) = a + D(3τ² − 2τ³) at τ = 0.3.
    let s = plan.sample(0.3 * t).position;
    assert!((s - (a + d * (3.0 * 0.09 - 2.0 * 0.027))).norm() < 1e-15);
    // Clamped outside [0, T], at rest.
    assert_eq!(plan.sample(-1.0).position, a);
    assert_eq!(plan.sample(10.0).position, b);
    assert_eq!(plan.sample(10.0).acceleration, Vector3::zeros());
    assert_eq!(plan.sample(f64::NAN).position, a);
}

/// The lecture's cubic `q(t) = a₀ + a₁t + a₂t² + a₃t³` with `q(0) = q₀`, `q(T) = q_f`,
/// `q̇(0) = q̇(T) = 0`: `a₀ = q₀`, `a₁ = 0`, `a₂ = 3D/T²`, `a₃ = −2D/T³`. Its acceleration
/// `2a₂ + 6a₃t` is not zero at the ends; the samples at `t = 0` and `t = T` carry these
/// one-sided values, and outside `[0, T]` the plan is at rest.
#[test]
fn cubic_end_rows_carry_the_one_sided_acceleration() {
    let (q0, qf) = (
        Vector2::new(10f64.to_radians(), 20f64.to_radians()),
        Vector2::new(60f64.to_radians(), 90f64.to_radians()),
    );
    let t = 2.0;
    let plan = PointToPoint::new(Profile::Cubic, q0, qf, t).unwrap();
    let d = qf - q0;
    let a2 = d * (3.0 / (t * t));
    let a3 = d * (-2.0 / (t * t * t));
    let s0 = plan.sample(0.0);
    assert!(
        (s0.acceleration - a2 * 2.0).norm() < 1e-15,
        "{}",
        s0.acceleration
    );
    assert_eq!(s0.position, q0);
    assert_eq!(s0.velocity, Vector2::zeros());
    let s1 = plan.sample(t);
    assert!(
        (s1.acceleration - (a2 * 2.0 + a3 * (6.0 * t))).norm() < 1e-15,
        "{}",
        s1.acceleration
    );
    assert_eq!(s1.position, qf);
    assert_eq!(s1.velocity, Vector2::zeros());
    // Continuous from inside: the end values are the limits of the interior ones.
    assert!((plan.sample(1e-9).acceleration - s0.acceleration).norm() < 1e-8);
    assert!((plan.sample(t - 1e-9).acceleration - s1.acceleration).norm() < 1e-8);
    // At rest just outside.
    assert_eq!(plan.sample(-1e-12).acceleration, Vector2::zeros());
    assert_eq!(plan.sample(t + 1e-12).acceleration, Vector2::zeros());
    assert_eq!(plan.sample(t + 1e-12).position, qf);
}

/// A via-point spline's end rows carry its end segments' accelerations: for two knots it is
/// the cubic, `q̈(0) = 6D/T²`, `q̈(T) = −6D/T²`; with more knots the limits from inside.
#[test]
fn via_point_end_rows_carry_the_one_sided_acceleration() {
    let (a, b) = (Vector2::new(0.3, -0.2), Vector2::new(1.1, 0.9));
    let two = ViaPoints::new(&[(0.0, a), (1.5, b)]).unwrap();
    let d = b - a;
    assert!((two.sample(0.0).acceleration - d * (6.0 / 2.25)).norm() < 1e-14);
    assert!((two.sample(1.5).acceleration + d * (6.0 / 2.25)).norm() < 1e-14);
    let knots = [
        (0.0, Vector2::new(0.0, 0.0)),
        (0.7, Vector2::new(1.0, -0.5)),
        (2.0, Vector2::new(-0.5, 0.4)),
    ];
    let plan = ViaPoints::new(&knots).unwrap();
    for (t, inside) in [(0.0, 1e-9), (2.0, 2.0 - 1e-9)] {
        let s = plan.sample(t);
        assert!(
            s.acceleration.norm() > 1.0,
            "at t = {t}: {}",
            s.acceleration
        );
        assert!((plan.sample(inside).acceleration - s.acceleration).norm() < 1e-6);
        assert_eq!(s.velocity, Vector2::zeros());
        assert!((s.position - plan.points()[if t == 0.0 { 0 } else { 2 }]).norm() == 0.0);
    }
    assert_eq!(plan.sample(-0.1).acceleration, Vector2::zeros());
    assert_eq!(plan.sample(2.1).acceleration, Vector2::zeros());
}

#[test]
fn quintic_boundary_conditions_midpoint_and_peaks() {
    let (a, b) = (Vector3::new(-0.3, 0.0, 2.0), Vector3::new(0.9, -2.0, 1.0));
    let t = 1.7;
    let plan = PointToPoint::new(Profile::Quintic, a, b, t).unwrap();
    let d = b - a;
    for time in [0.0, t] {
        let s = plan.sample(time);
        assert_eq!(s.velocity, Vector3::zeros());
        assert_eq!(s.acceleration, Vector3::zeros());
    }
    // Zero acceleration at the ends of the open interval too (continuity).
    for time in [1e-9, t - 1e-9] {
        let s = plan.sample(time);
        assert!(s.acceleration.norm() < 1e-6, "{}", s.acceleration);
        assert!(s.velocity.norm() < 1e-12);
    }
    let mid = plan.sample(t / 2.0);
    assert!((mid.position - (a + b) / 2.0).norm() < 1e-15);
    assert!((mid.velocity - d * (1.875 / t)).norm() < 1e-13);
    assert!(mid.acceleration.norm() < 1e-13);
    // Peak acceleration (10/√3) D/T² at τ = (3 − √3)/6.
    let tau = (3.0 - 3f64.sqrt()) / 6.0;
    let acc = plan.sample(tau * t).acceleration;
    assert!((acc - d * (10.0 / 3f64.sqrt() / (t * t))).norm() < 1e-12);
    // The grid peaks agree with the closed forms.
    let vmax = peak(&plan, |s| s.velocity);
    let amax = peak(&plan, |s| s.acceleration);
    for j in 0..3 {
        assert!(close(vmax[j], 1.875 * d[j].abs() / t, 1e-9));
        assert!(close(
            amax[j],
            10.0 / 3f64.sqrt() * d[j].abs() / (t * t),
            1e-8
        ));
    }
}

#[test]
fn duration_from_velocity_limit_attains_it() {
    let (a, b) = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, -3.0, 0.5));
    let vmax = Vector3::new(2.0, 1.0, 2.0);
    for (profile, cv) in [(Profile::Cubic, 1.5), (Profile::Quintic, 1.875)] {
        let plan = PointToPoint::with_limits(profile, a, b, &Limits::velocity(vmax)).unwrap();
        // Joint 1 limits: T = c·3/1.
        assert!(close(plan.duration(), cv * 3.0, 1e-15));
        let v = peak(&plan, |s| s.velocity);
        assert!(close(v[1], 1.0, 1e-9), "{profile:?}: {v}");
        for j in 0..3 {
            assert!(v[j] <= vmax[j] * (1.0 + 1e-12));
        }
    }
}

#[test]
fn duration_from_acceleration_limit_attains_it() {
    let (a, b) = (Vector3::new(0.0, 1.0, 0.0), Vector3::new(2.0, 0.0, 0.1));
    // Velocity generous, acceleration tight: the acceleration limit decides.
    let limits = Limits::uniform_velocity(100.0).with_acceleration(Vector3::new(1.0, 1.0, 1.0));
    for (profile, ca) in [
        (Profile::Cubic, 6.0),
        (Profile::Quintic, 10.0 / 3f64.sqrt()),
    ] {
        let plan = PointToPoint::with_limits(profile, a, b, &limits).unwrap();
        assert!(close(plan.duration(), (ca * 2.0f64).sqrt(), 1e-15));
        let acc = peak(&plan, |s| s.acceleration);
        assert!(close(acc[0], 1.0, 1e-4), "{profile:?}: {acc}");
        assert!(acc[0] <= 1.0 + 1e-12);
    }
    // Velocity decides when it is the tighter one.
    let limits = Limits::uniform_velocity(0.5).with_acceleration(Vector3::repeat(10.0));
    let plan = PointToPoint::with_limits(Profile::Quintic, a, b, &limits).unwrap();
    assert!(close(plan.duration(), 1.875 * 2.0 / 0.5, 1e-15));
}

#[test]
fn speed_limit_along_a_line() {
    let (a, b) = (Vector2::new(0.1, -0.5), Vector2::new(0.4, -0.1)); // |D| = 0.5
    let plan = PointToPoint::with_speed_limit(Profile::Quintic, a, b, 0.25, None).unwrap();
    assert!(close(plan.duration(), 1.875 * 0.5 / 0.25, 1e-15));
    assert!(close(
        plan.sample(plan.duration() / 2.0).velocity.norm(),
        0.25,
        1e-14
    ));
}

#[test]
fn no_motion_has_zero_duration_and_is_at_rest() {
    let a = Vector3::new(0.3, 0.2, 0.1);
    let plan =
        PointToPoint::with_limits(Profile::Cubic, a, a, &Limits::uniform_velocity(1.0)).unwrap();
    assert_eq!(plan.duration(), 0.0);
    let s = plan.sample(0.5);
    assert_eq!(s.position, a);
    assert_eq!(s.velocity, Vector3::zeros());
}

#[test]
fn invalid_inputs_are_errors() {
    let a = Vector2::new(0.0, 0.0);
    assert_eq!(
        PointToPoint::new(Profile::Cubic, a, a, 0.0).unwrap_err(),
        PlanError::InvalidDuration(0.0)
    );
    let e = PointToPoint::new(Profile::Cubic, a, Vector2::new(1.0, f64::NAN), 1.0).unwrap_err();
    assert_eq!(e.to_string(), "end[1] = NaN is not finite");
    let e = PointToPoint::with_limits(
        Profile::Cubic,
        a,
        Vector2::new(1.0, 1.0),
        &Limits::velocity(Vector2::new(1.0, -2.0)),
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "velocity limit [1] = -2 is not positive");
    let e = PointToPoint::with_limits(
        Profile::Quintic,
        a,
        Vector2::new(1.0, 0.0),
        &Limits::uniform_velocity(f64::INFINITY),
    )
    .unwrap_err();
    assert_eq!(e, PlanError::UnboundedMotion);
    let e = ViaPoints::new(&[(0.0, a)]).unwrap_err();
    assert_eq!(e, PlanError::TooFewKnots(1));
    let e = ViaPoints::new(&[(0.0, a), (1.0, a), (1.0, a)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "knot 2 is at t = 1 s, not after knot 1 at t = 1 s"
    );
    let e = ViaPoints::new(&[(0.5, a), (1.0, a)]).unwrap_err();
    assert_eq!(e, PlanError::StartNotAtZero(0.5));
    let e = ViaPoints::new(&[(0.0, a), (1.0, Vector2::new(f64::INFINITY, 0.0))]).unwrap_err();
    assert_eq!(e.to_string(), "knot 1[0] = inf is not finite");
}

#[test]
fn two_knots_are_the_cubic() {
    let (a, b) = (Vector3::new(0.0, 1.0, -1.0), Vector3::new(2.0, 0.0, 1.0));
    let via = ViaPoints::new(&[(0.0, a), (1.3, b)]).unwrap();
    let cubic = PointToPoint::new(Profile::Cubic, a, b, 1.3).unwrap();
    for k in 0..=50 {
        let t = 1.3 * k as f64 / 50.0;
        let (s, c) = (via.sample(t), cubic.sample(t));
        assert!((s.position - c.position).norm() < 1e-13);
        assert!((s.velocity - c.velocity).norm() < 1e-12);
        if k > 0 && k < 50 {
            assert!((s.acceleration - c.acceleration).norm() < 1e-11);
        }
    }
}

/// The jump of `f` at `t`, from one-sided limits extrapolated from `t ± e, t ± 2e, t ± 3e`:
/// cubic extrapolation is exact for the spline's piecewise polynomials, so the jump is zero
/// to rounding exactly when `f` is continuous.
fn jump<const D: usize>(
    plan: &ViaPoints<D>,
    t: f64,
    f: impl Fn(&armdyn_plan::Sample<D>) -> SVector<f64, D>,
) -> f64 {
    let e = 1e-3;
    let at = |s: f64| f(&plan.sample(t + s));
    let right = at(e) * 4.0 - at(2.0 * e) * 6.0 + at(3.0 * e) * 4.0 - at(4.0 * e);
    let left = at(-e) * 4.0 - at(-2.0 * e) * 6.0 + at(-3.0 * e) * 4.0 - at(-4.0 * e);
    (right - left).norm() / (1.0 + right.norm())
}

#[test]
fn via_points_are_passed_with_continuous_velocity_and_acceleration() {
    let knots = [
        (0.0, Vector2::new(0.0, 0.0)),
        (0.7, Vector2::new(1.0, -0.5)),
        (1.0, Vector2::new(1.2, 0.4)),
        (2.5, Vector2::new(-0.5, 0.4)),
        (3.0, Vector2::new(0.0, 1.0)),
    ];
    let plan = ViaPoints::new(&knots).unwrap();
    assert_eq!(plan.duration(), 3.0);
    for (t, x) in knots {
        assert!((plan.sample(t).position - x).norm() < 1e-15, "at t = {t}");
    }
    assert_eq!(plan.sample(0.0).velocity, Vector2::zeros());
    assert_eq!(plan.sample(3.0).velocity, Vector2::zeros());
    assert!(plan.sample(1e-12).velocity.norm() < 1e-9);
    assert!(plan.sample(3.0 - 1e-12).velocity.norm() < 1e-9);
    for &(t, _) in &knots[1..4] {
        // Velocity is nonzero at the interior knots, yet continuous there; so is acceleration.
        assert!(plan.sample(t).velocity.norm() > 0.1);
        assert!(
            jump(&plan, t, |s| s.velocity) < 1e-10,
            "velocity jumps at {t}"
        );
        assert!(
            jump(&plan, t, |s| s.acceleration) < 1e-10,
            "acceleration jumps at {t}"
        );
        // The position jump test would pass for any interpolant; check the derivative: the
        // velocity reported at the knot equals the central difference of the position.
        let h = 1e-6;
        let fd = (plan.sample(t + h).position - plan.sample(t - h).position) / (2.0 * h);
        assert!((fd - plan.sample(t).velocity).norm() < 1e-6);
    }
}

proptest! {
    #[test]
    fn via_points_derivatives_are_consistent(
        xs in proptest::collection::vec(-2.0f64..2.0, 3..8),
        gaps in proptest::collection::vec(0.05f64..2.0, 8),
        frac in 0.01f64..0.99,
    ) {
        let mut t = 0.0;
        let knots: Vec<(f64, SVector<f64, 1>)> = xs.iter().enumerate().map(|(i, x)| {
            if i > 0 { t += gaps[i - 1]; }
            (t, SVector::<f64, 1>::new(*x))
        }).collect();
        let plan = ViaPoints::new(&knots).unwrap();
        for (t, x) in &knots {
            prop_assert!((plan.sample(*t).position - x).norm() < 1e-13);
        }
        for &(ti, _) in &knots[1..knots.len() - 1] {
            prop_assert!(jump(&plan, ti, |s| s.velocity) < 1e-9);
            prop_assert!(jump(&plan, ti, |s| s.acceleration) < 1e-9);
        }
        // Velocity and acceleration are the derivatives of position and velocity.
        let time = plan.duration() * frac;
        let h = 1e-5;
        // Within one segment (the jerk jumps at the knots).
        prop_assume!(knots.iter().all(|(tk, _)| (tk - time).abs() > 2.0 * h));
        let (a, b, c) = (plan.sample(time - h), plan.sample(time), plan.sample(time + h));
        prop_assert!(((c.position - a.position) / (2.0 * h) - b.velocity).norm() < 1e-5 * (1.0 + b.velocity.norm()));
        prop_assert!(((c.velocity - a.velocity) / (2.0 * h) - b.acceleration).norm() < 1e-4 * (1.0 + b.acceleration.norm()));
    }

    #[test]
    fn profiles_meet_their_ends_for_any_motion(
        a in proptest::array::uniform3(-3.0f64..3.0),
        b in proptest::array::uniform3(-3.0f64..3.0),
        t in 0.1f64..10.0,
        quintic: bool,
    ) {
        let profile = if quintic { Profile::Quintic } else { Profile::Cubic };
        let (a, b) = (Vector3::from(a), Vector3::from(b));
        let plan = PointToPoint::new(profile, a, b, t).unwrap();
        prop_assert_eq!(plan.sample(0.0).position, a);
        prop_assert_eq!(plan.sample(t).position, b);
        let near_end = plan.sample(t * (1.0 - 1e-12));
        prop_assert!((near_end.position - b).norm() < 1e-10);
        prop_assert!(near_end.velocity.norm() < 1e-9);
        let mid = plan.sample(t / 2.0);
        prop_assert!((mid.velocity - (b - a) * (profile.peak_velocity_factor() / t)).norm() < 1e-12 * (1.0 + (b - a).norm() / t));
    }
}
