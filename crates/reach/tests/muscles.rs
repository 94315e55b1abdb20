//! The muscle criteria of `optimize_muscles` against independent oracles: static optimization
//! (the muscle crate's dual Newton solver, a separate method) at every collocation point, a
//! one-joint closed form, and the minimum-jerk path of the same reach.

use armdyn_muscle::arm26::arm26;
use armdyn_muscle::{
    Activation, ConstantMomentArms, Muscle, MuscleDrivenArm, MusculotendonDeGroote2016,
    MusculotendonParams, StaticOptimization,
};
use armdyn_plan::{Elbow, PointToPoint, Profile, Trajectory};
use armdyn_reach::{
    Cost, Criterion, MuscleOptions, OptimizeOptions, ReachProblem, optimize_muscles,
    path_deviation, sample_motion,
};
use armdyn_runtime::nalgebra::{Vector1, Vector2};
use armdyn_runtime::reference::Rnea;
use armdyn_runtime::{ArmDynamics, DualDerivatives, HandKinematics, dual::Dual64};

fn reach() -> PointToPoint<2> {
    PointToPoint::new(
        Profile::Quintic,
        Vector2::new(2.0, 1.4),
        Vector2::new(2.6, 1.9),
        0.6,
    )
    .unwrap()
}

/// With the path held, the problem at one collocation point is static optimization's: the
/// optimum's activations equal its answer at every point (reserves ρ = 1 N·m, p = 2; without
/// reserves, p = 3, against static optimization with reserves too weak to matter).
#[test]
fn every_knot_of_the_activation_optimum_is_static_optimization_with_reserves() {
    knots_are_static_optimization(Some(1.0), 2.0, 1.0, 1e-9);
}

#[test]
fn every_knot_of_the_activation_optimum_is_static_optimization_without_reserves() {
    knots_are_static_optimization(None, 3.0, 1e-3, 1e-6);
}

fn knots_are_static_optimization(
    reserve: Option<f64>,
    exponent: f64,
    so_reserve: f64,
    tolerance: f64,
) {
    let arm = arm26();
    let options = OptimizeOptions::with_intervals(16);
    {
        let muscle = MuscleOptions {
            reserve,
            exponent,
            excitation_bounds: false,
            ..MuscleOptions::default()
        };
        let m = optimize_muscles::<_, _, _, 2, 6, 2>(
            &arm,
            &reach(),
            Criterion::Activation,
            &options,
            &muscle,
        )
        .unwrap();
        let r = m.motion().report();
        assert!(r.relative_gradient < 1e-8, "{r:?}");
        assert!(r.cost < r.initial_cost);
        match reserve {
            Some(_) => assert!(r.reserve_cost > 0.0 && r.torque_balance == 0.0),
            None => assert!(r.torque_balance <= 1e-6 && r.reserve_cost == 0.0),
        }
        let so = StaticOptimization {
            reserve_optimal_torque: so_reserve,
            exponent,
            ..StaticOptimization::default()
        };
        let mut worst: f64 = 0.0;
        let mut active = 0;
        for (t, a) in m.times().iter().zip(m.activations()) {
            let s = m.motion().sample(*t);
            let tau = arm
                .skeleton
                .inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
            let sol = arm
                .static_optimization(&s.position, &s.velocity, &tau, &so)
                .unwrap();
            worst = worst.max((sol.activations - a).amax());
            active += a.iter().filter(|v| **v > 1e-3).count();
            assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
        }
        assert!(worst < tolerance, "p = {exponent}: {worst}");
        // Not a trivial optimum: muscles on and off along the reach.
        assert!(active > 17 && active < 17 * 6, "{active}");
        // Without reserves the muscles produce the torques.
        if reserve.is_none() {
            assert!(m.largest_reserve().value <= 1e-6);
        }
    }
}

/// Weighted sums trade the terms: adding torque change to activation raises the activation
/// cost above its minimum and lowers the torque-change cost below minimum activation's.
#[test]
fn a_weighted_sum_trades_activation_for_torque_change() {
    let arm = arm26();
    let options = OptimizeOptions::with_intervals(16);
    let muscle = MuscleOptions {
        reserve: Some(1.0),
        ..MuscleOptions::default()
    };
    let both = Cost::parse("activation=1,torque-change=0.001").unwrap();
    let probe = Cost::new(&[
        (Criterion::Activation, 1.0),
        (Criterion::TorqueChange, 1e-12),
    ])
    .unwrap();
    let pure =
        optimize_muscles::<_, _, _, 2, 6, 2>(&arm, &reach(), probe, &options, &muscle).unwrap();
    let mixed =
        optimize_muscles::<_, _, _, 2, 6, 2>(&arm, &reach(), both, &options, &muscle).unwrap();
    let term = |m: &armdyn_reach::MuscleMotion<2, 6>, c: Criterion| {
        m.motion()
            .report()
            .term_costs
            .iter()
            .find(|(x, _)| *x == c)
            .unwrap()
            .1
    };
    assert!(term(&mixed, Criterion::Activation) > term(&pure, Criterion::Activation));
    assert!(term(&mixed, Criterion::TorqueChange) < term(&pure, Criterion::TorqueChange));
}

/// One joint, an antagonist pair with constant moment arms ±r and nearly constant gain
/// (fibres 100 m long at their optimal length, so force–length and force–velocity stay within
/// 10⁻³ of 1): minimum activation is minimum torque, whose rest-to-rest optimum for an inertia
/// `I` is the cubic `q = q₀ + Δ (3s² − 2s³)`, with one muscle at a time at `a = I q̈ / (r F)`.
#[test]
fn one_joint_minimum_activation_is_the_minimum_torque_cubic() {
    let (mass, length, com, inertia) = (1.0, 0.3, 0.15, 0.05);
    let rnea = Rnea::new([mass], [length], [com], [inertia], [0.0], 0.0);
    let dual = Rnea::new(
        [Dual64::from(mass)],
        [Dual64::from(length)],
        [Dual64::from(com)],
        [Dual64::from(inertia)],
        [Dual64::from(0.0)],
        Dual64::from(0.0),
    );
    let skeleton = DualDerivatives::new(rnea, dual);
    let (force, r, fibre, slack) = (1000.0, 0.03, 100.0, 0.1);
    let (q0, delta, duration) = (0.2, 0.8, 0.5);
    let mid = q0 + 0.5 * delta;
    let muscle = |name: &str, arm: f64| {
        let mut params = MusculotendonParams::new(force, fibre, slack);
        params.fiber_damping = 0.0;
        Muscle {
            name: name.into(),
            model: MusculotendonDeGroote2016::new(params).into(),
            // l(q) = l₀ − r q with the fibre at its optimal length at the middle of the reach.
            path: ConstantMomentArms {
                length_at_zero: fibre + slack + arm * mid,
                moment_arms: [arm],
            },
        }
    };
    let arm = MuscleDrivenArm {
        skeleton,
        muscles: [muscle("flexor", r), muscle("extensor", -r)],
        activation: Activation::default(),
    };
    let start = PointToPoint::new(
        Profile::Quintic,
        Vector1::new(q0),
        Vector1::new(q0 + delta),
        duration,
    )
    .unwrap();
    let options = OptimizeOptions::with_intervals(40);
    let m = optimize_muscles::<_, _, _, 1, 2, 2>(
        &arm,
        &start,
        Criterion::Activation,
        &options,
        &MuscleOptions {
            excitation_bounds: false,
            ..MuscleOptions::default()
        },
    )
    .unwrap();
    let total_inertia = inertia + mass * com * com;
    for s in [0.1, 0.25, 0.4, 0.6, 0.9] {
        let t = s * duration;
        let cubic = q0 + delta * (3.0 * s * s - 2.0 * s * s * s);
        let q = m.motion().sample(t).position[0];
        assert!((q - cubic).abs() < 2e-3 * delta, "s = {s}: {q} vs {cubic}");
    }
    // On the same grid the discrete optimum is minimum torque's (its accelerations differ from
    // the cubic's by a few per cent near the ends, where the discrete q̈ is free): the flexor
    // alone accelerates, a = τ / (r F), the extensor alone brakes (to the gain's departure
    // from F: the passive and force–length terms, 0.3 %).
    let torque =
        armdyn_reach::optimize::<_, _, 1, 2>(&arm.skeleton, &start, Criterion::Torque, &options)
            .unwrap();
    let peak = total_inertia * 6.0 * delta / (duration * duration) / (r * force);
    for (t, a) in m.times().iter().zip(m.activations()) {
        let s = torque.sample(*t);
        let tau = arm
            .skeleton
            .inverse_dynamics(&s.position, &s.velocity, &s.acceleration)[0];
        let (on, off) = if tau > 0.0 {
            (a[0], a[1])
        } else {
            (a[1], a[0])
        };
        assert!(
            (on - tau.abs() / (r * force)).abs() < 5e-3 * peak,
            "t = {t}: {a} vs {tau}"
        );
        assert!(off < 1e-3 * peak, "t = {t}: {a}");
    }
    // And the activation cost is the torque cost over (r F)².
    let act = m.motion().report().cost;
    let tc = torque.report().cost;
    assert!(
        (act - tc / (r * force).powi(2)).abs() < 1e-2 * act,
        "{act} vs {tc}"
    );
}

/// For arm26's reach across the front, minimum jerk is straight and minimum activation is
/// not: the dynamic criterion's hand path bows out.
#[test]
fn arm26_minimum_activation_path_differs_from_minimum_jerk() {
    let arm = arm26();
    let start = arm.skeleton.hand_position(&Vector2::new(2.0, 1.4));
    let end = arm.skeleton.hand_position(&Vector2::new(2.6, 1.9));
    let problem = ReachProblem::two_link(arm.skeleton, start, end, 0.6, Elbow::Positive).unwrap();
    let jerk = problem.minimum_jerk().unwrap();
    let options = OptimizeOptions::with_intervals(16);
    let muscle = MuscleOptions {
        reserve: Some(1.0),
        ..MuscleOptions::default()
    };
    let m =
        optimize_muscles::<_, _, _, 2, 6, 2>(&arm, &jerk, Criterion::Activation, &options, &muscle)
            .unwrap();
    let straight = path_deviation(&sample_motion(&arm.skeleton, &jerk, 1e-3).unwrap());
    let curved = path_deviation(&sample_motion(&arm.skeleton, m.motion(), 1e-3).unwrap());
    assert!(straight.max_distance < 1e-9, "{straight:?}");
    assert!(curved.max_distance > 2e-3, "{curved:?}");
    // The excitations that activation dynamics need stay in [0, 1].
    let (low, high) = m.excitation_range();
    assert!(m.realizable(), "{low:?} {high:?}");
    assert!(low.value >= -1e-6 && high.value <= 1.0 + 1e-6);
    println!(
        "arm26 min-activation hand path deviation: {:.4} m ({:.2} % of {:.3} m)",
        curved.max_distance,
        100.0 * curved.relative,
        curved.distance
    );
}

#[test]
fn bad_muscle_settings_are_refused() {
    let arm = arm26();
    let options = OptimizeOptions::with_intervals(16);
    for (muscle, says) in [
        (
            MuscleOptions {
                exponent: 1.5,
                ..MuscleOptions::default()
            },
            "exponent",
        ),
        (
            MuscleOptions {
                reserve: Some(0.0),
                ..MuscleOptions::default()
            },
            "reserve",
        ),
    ] {
        let e = optimize_muscles::<_, _, _, 2, 6, 2>(
            &arm,
            &reach(),
            Criterion::Activation,
            &options,
            &muscle,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(says), "{e}");
    }
    let e = optimize_muscles::<_, _, _, 2, 6, 2>(
        &arm,
        &reach(),
        Criterion::Torque,
        &options,
        &MuscleOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no muscle criterion"), "{e}");
    let e = armdyn_reach::optimize::<_, _, 2, 2>(
        &arm.skeleton,
        &reach(),
        Criterion::Activation,
        &options,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("muscle-driven"), "{e}");
}
