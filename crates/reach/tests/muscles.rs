//! The muscle criteria of `optimize_muscles` against independent oracles: static optimization
//! (the muscle crate's dual Newton solver, a separate method) at every collocation point, a
//! one-joint closed form, and the minimum-jerk path of the same reach.

use armdyn_model::SpatialMuscleModel;
use armdyn_muscle::arm26::arm26;
use armdyn_muscle::spatial_model_muscles;
use armdyn_muscle::{
    Activation, ConstantMomentArms, Muscle, MuscleDrivenArm, MusculotendonDeGroote2016,
    MusculotendonParams, StaticOptimization,
};
use armdyn_plan::{Elbow, PointToPoint, Profile, Trajectory};
use armdyn_reach::{
    Cost, Criterion, MuscleOptions, OptimizeOptions, ReachProblem, ViaPoint, optimize_muscles,
    path_deviation, sample_motion,
};
use armdyn_runtime::nalgebra::{Vector1, Vector2};
use armdyn_runtime::reference::Rnea;
use armdyn_runtime::reference::spatial::SpatialChain;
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

/// The shipped `human_arm` (a spatial chain: three shoulder joints and the elbow) with its six
/// muscles on geometric paths (straight segments between points of the links, in 3-D), with
/// the shoulder's abduction and rotation locked at 0 (`type = "fixed"`): shoulder and elbow
/// flexion move, about the model's tilted axes, on the reference chain with dual-number
/// derivatives. `gravity` as given, m/s² down.
fn human_arm(gravity: f64) -> MuscleDrivenArm<SpatialSkeleton<2>, armdyn_muscle::Path<2>, 2, 3> {
    let locked = armdyn_test_support::human_arm_with_locked_shoulder();
    let mut m = SpatialMuscleModel::from_toml_str(&locked, "human_arm.toml").unwrap();
    m.model.gravity = [0.0, 0.0, -gravity];
    let chain = SpatialChain::<f64, 2>::from_model(&m.model).unwrap();
    let all = spatial_model_muscles::<2, 6>(&m.model, &m.muscles)
        .unwrap()
        .on(DualDerivatives::spatial(chain));
    // Triceps long head and biceps long head (both cross the shoulder and the elbow) and the
    // brachialis (the elbow only): three of the six, which keeps the test fast.
    let [tri, _, _, bic, _, bra] = all.muscles;
    MuscleDrivenArm {
        skeleton: all.skeleton,
        muscles: [tri, bic, bra],
        activation: all.activation,
    }
}

type SpatialSkeleton<const N: usize> =
    DualDerivatives<SpatialChain<f64, N>, SpatialChain<Dual64, N>>;

/// A reach of the human arm: shoulder flexion 0.2 → 0.7 rad, elbow flexion 0.6 → 1.3 rad.
fn spatial_reach() -> PointToPoint<2> {
    PointToPoint::new(
        Profile::Quintic,
        Vector2::new(0.2, 0.6),
        Vector2::new(0.7, 1.3),
        0.5,
    )
    .unwrap()
}
/// On a spatial muscle model (human_arm as above, with reserves ρ = 1 N·m) every
/// collocation point of the minimum-activation optimum is static optimization's answer there
/// (the muscle crate's dual Newton solver); the torque balance τ = Σ r F + ρ u holds at every
/// point with τ from the skeleton's inverse dynamics and Σ r F from the muscles' forces, both
/// recomputed here.
#[test]
fn spatial_minimum_activation_knots_are_static_optimization() {
    let arm = human_arm(9.81);
    let options = OptimizeOptions::with_intervals(8);
    let muscle = MuscleOptions {
        reserve: Some(1.0),
        ..MuscleOptions::default()
    };
    let m = optimize_muscles::<_, _, _, 2, 3, 3>(
        &arm,
        &spatial_reach(),
        Criterion::Activation,
        &options,
        &muscle,
    )
    .unwrap();
    let r = m.motion().report();
    assert!(r.relative_gradient < 1e-8, "{r:?}");
    assert!(r.cost < r.initial_cost, "{r:?}");
    let so = StaticOptimization {
        reserve_optimal_torque: 1.0,
        exponent: 2.0,
        ..StaticOptimization::default()
    };
    let (mut worst, mut balance, mut active): (f64, f64, usize) = (0.0, 0.0, 0);
    for (k, (t, a)) in m.times().iter().zip(m.activations()).enumerate() {
        let s = m.motion().sample(*t);
        let tau = arm
            .skeleton
            .inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
        let sol = arm
            .static_optimization(&s.position, &s.velocity, &tau, &so)
            .unwrap();
        worst = worst.max((sol.activations - a).amax());
        let f = arm
            .rigid_tendon_forces(&s.position, &s.velocity, a)
            .unwrap();
        balance = balance.max((tau - f.torque - m.reserve_torques()[k]).amax());
        active += a.iter().filter(|v| **v > 1e-3).count();
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)), "{a}");
    }
    assert!(worst < 1e-8, "{worst}");
    assert!(balance < 1e-9, "{balance}");
    // The muscles do work: some are on along the reach.
    assert!(active > 5, "{active}");
}

/// Minimum activation of arm26 (reserves ρ = 1 N·m) through a via point off the free
/// optimum's hand path: the returned spline's hand is at the via point at its time (to
/// 10⁻⁶ m), and the constrained optimum costs more than the free one.
#[test]
fn a_muscle_reach_passes_its_via_point() {
    let arm = arm26();
    let muscle = MuscleOptions {
        reserve: Some(1.0),
        ..MuscleOptions::default()
    };
    let free = optimize_muscles::<_, _, _, 2, 6, 2>(
        &arm,
        &reach(),
        Criterion::Activation,
        &OptimizeOptions::with_intervals(8),
        &muscle,
    )
    .unwrap();
    let t = 0.25;
    let q = free.motion().sample(t).position;
    let via = arm.skeleton.hand_position(&q) + Vector2::new(0.02, -0.015);
    let options = OptimizeOptions {
        via_points: vec![ViaPoint {
            time: t,
            hand: vec![via[0], via[1]],
        }],
        ..OptimizeOptions::with_intervals(8)
    };
    let m = optimize_muscles::<_, _, _, 2, 6, 2>(
        &arm,
        &reach(),
        Criterion::Activation,
        &options,
        &muscle,
    )
    .unwrap();
    let hand = arm.skeleton.hand_position(&m.motion().sample(t).position);
    assert!((hand - via).norm() < 1e-6, "{hand} vs {via}");
    let (a, b) = (free.motion().report(), m.motion().report());
    assert!(
        b.cost + b.reserve_cost > a.cost + a.reserve_cost,
        "{b:?} vs {a:?}"
    );
    assert!(b.relative_gradient < 1e-6, "{b:?}");
}

/// A joint limit that the free minimum-activation optimum of arm26 crosses (a shoulder
/// reach with the elbow at 1.4 rad at both ends, which the dynamics make it leave): the
/// constrained optimum keeps the elbow within half its free excursion (to 10⁻⁶ rad) at every
/// collocation point and touches the limit, the activations stay in [0, 1], and the cost
/// rises.
#[test]
fn joint_limits_hold_on_a_muscle_reach() {
    let arm = arm26();
    let reach = PointToPoint::new(
        Profile::Quintic,
        Vector2::new(2.0, 1.4),
        Vector2::new(2.6, 1.4),
        0.6,
    )
    .unwrap();
    let muscle = MuscleOptions {
        reserve: Some(1.0),
        ..MuscleOptions::default()
    };
    let intervals = 8;
    let solve = |options: &OptimizeOptions| {
        optimize_muscles::<_, _, _, 2, 6, 2>(&arm, &reach, Criterion::Activation, options, &muscle)
            .unwrap()
    };
    let free = solve(&OptimizeOptions::with_intervals(intervals));
    let elbow: Vec<f64> = free
        .times()
        .iter()
        .map(|t| free.motion().sample(*t).position[1])
        .collect();
    let (lo, hi) = elbow
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let (limit_lo, limit_hi) = if hi - 1.4 > 1.4 - lo {
        (f64::NEG_INFINITY, 1.4 + 0.5 * (hi - 1.4))
    } else {
        (1.4 - 0.5 * (1.4 - lo), f64::INFINITY)
    };
    assert!(
        hi - lo > 0.02,
        "the free optimum's elbow stays at its ends: [{lo}, {hi}]"
    );
    let m = solve(&OptimizeOptions {
        joint_limits: vec![(f64::NEG_INFINITY, f64::INFINITY), (limit_lo, limit_hi)],
        ..OptimizeOptions::with_intervals(intervals)
    });
    let mut closest = f64::INFINITY;
    for (t, a) in m.times().iter().zip(m.activations()) {
        let q = m.motion().sample(*t).position[1];
        assert!(
            q >= limit_lo - 1e-6 && q <= limit_hi + 1e-6,
            "t = {t}: {q} outside [{limit_lo}, {limit_hi}]"
        );
        closest = closest.min((q - limit_lo).abs().min((q - limit_hi).abs()));
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)), "{a}");
    }
    assert!(closest < 1e-4, "the limit is not reached: {closest:e}");
    let (a, b) = (free.motion().report(), m.motion().report());
    assert!(b.limit_violation <= 1e-6, "{b:?}");
    assert!(
        b.cost + b.reserve_cost > a.cost + a.reserve_cost,
        "{b:?} vs {a:?}"
    );
}
