//! Minimum jerk, minimum torque change and minimum torque on the lecture's two-link arm.
//!
//! Every test runs on the generated arm (`lecture::TwoLinkArm`, the committed generated code);
//! `generated_and_closed_form_arms_reach_alike` checks it against the lecture's closed form
//! written by hand.

use armdyn_plan::{Elbow, IkError, PlanError, Trajectory, TwoLinkIk};
use armdyn_reach::lecture::{self, DURATION, FRONT, SIDE};
use armdyn_reach::lecture::{TwoLinkArm, TwoLinkArmParams};
use armdyn_reach::{
    Criterion, OptimalMotion, OptimizeOptions, QuinticSpline, ReachError, ReachProblem,
    discrete_cost, path_deviation, peak_speed, sample_at, sample_motion,
};
use armdyn_runtime::nalgebra::{Vector2, Vector4};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use armdyn_runtime::{ArmDynamics, HandKinematics, PlanarArm};

fn side() -> Vector2<f64> {
    Vector2::from(SIDE)
}

fn front() -> Vector2<f64> {
    Vector2::from(FRONT)
}

fn solve(criterion: Criterion, options: &OptimizeOptions) -> OptimalMotion<2> {
    lecture::side_to_front()
        .unwrap()
        .optimize(criterion, options)
        .unwrap()
}

/// The joint angles of the documented movement's ends, from closed-form IK on the negative
/// elbow branch.
fn ik_ends() -> (Vector2<f64>, Vector2<f64>) {
    let ik = TwoLinkIk::from_arm(&lecture::horizontal_arm()).unwrap();
    (
        ik.solve_branch(&side(), Elbow::Negative).unwrap(),
        ik.solve_branch(&front(), Elbow::Negative).unwrap(),
    )
}

/// Applies the motion's torques `τ(t)` to the arm by classical Runge–Kutta from its initial
/// state and returns the largest joint-angle difference from the motion.
fn replay_error(arm: &impl PlanarArm<f64, 2>, motion: &impl Trajectory<2>, steps: usize) -> f64 {
    let duration = motion.duration();
    let h = duration / steps as f64;
    let tau = |t: f64| sample_at(arm, motion, t).tau;
    let f = |t: f64, x: &Vector4<f64>| {
        let (q, qd) = (Vector2::new(x[0], x[1]), Vector2::new(x[2], x[3]));
        let qdd = arm.forward_dynamics(&q, &qd, &tau(t));
        Vector4::new(qd[0], qd[1], qdd[0], qdd[1])
    };
    let s0 = motion.sample(0.0);
    let mut x = Vector4::new(
        s0.position[0],
        s0.position[1],
        s0.velocity[0],
        s0.velocity[1],
    );
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = f(t, &x);
        let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
        let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
        let k4 = f(t + h, &(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        let q = motion.sample(t + h).position;
        worst = worst.max((Vector2::new(x[0], x[1]) - q).amax());
    }
    worst
}

#[test]
fn minimum_jerk_is_straight_with_the_quintic_peak_speed() {
    let problem = lecture::side_to_front().unwrap();
    let arm = *problem.arm();
    let mj = problem.minimum_jerk().unwrap();
    let samples = sample_motion(&arm, &mj, 1e-3).unwrap();
    assert_eq!(samples.len(), 601);
    assert_eq!(samples.last().unwrap().t, DURATION);
    let d = (front() - side()).norm();
    let deviation = path_deviation(&samples);
    assert!((deviation.distance - d).abs() < 1e-12);
    assert!(deviation.max_distance <= 1e-9, "{deviation:?}");
    let peak = peak_speed(&samples);
    let expected = 1.875 * d / DURATION;
    assert!((peak.speed - expected).abs() <= 1e-9 * expected, "{peak:?}");
    assert!((peak.time - 0.5 * DURATION).abs() <= 1e-6, "{peak:?}");
    // At rest at both ends, at the targets.
    for (s, x) in [(&samples[0], side()), (samples.last().unwrap(), front())] {
        assert!((s.hand - x).norm() < 1e-12);
        assert!(s.qd.amax() < 1e-12 && s.qdd.amax() < 1e-9);
    }
}

#[test]
fn minimum_torque_change_meets_boundary_conditions_and_dynamics() {
    let arm = lecture::horizontal_arm();
    let options = OptimizeOptions::default();
    let tmc = solve(Criterion::TorqueChange, &options);
    let report = tmc.report();
    let (q0, qt) = ik_ends();
    let a = tmc.spline().derivatives(0.0);
    let b = tmc.spline().derivatives(DURATION);
    assert!((a[0] - q0).amax() <= 1e-9 && (b[0] - qt).amax() <= 1e-9);
    for d in [a[1], a[2], b[1], b[2]] {
        assert!(d.amax() <= 1e-9, "{d}");
    }
    assert!(report.boundary_residual <= 1e-9);
    assert!((arm.hand_position(&a[0]) - side()).norm() <= 1e-9);
    assert!((arm.hand_position(&b[0]) - front()).norm() <= 1e-9);
    // The torques are inverse dynamics of the motion: applied to the arm from its start, they
    // reproduce it.
    assert!(report.dynamics_residual <= 1e-9);
    let replay = replay_error(&arm, &tmc, 6000);
    assert!(replay <= 1e-7, "replay error {replay} rad");
    // The samples' torques are zero at rest at both ends (no gravity).
    let samples = sample_motion(&arm, &tmc, 1e-3).unwrap();
    assert!(samples[0].tau.amax() <= 1e-9 && samples.last().unwrap().tau.amax() <= 1e-9);
    for s in &samples {
        assert!((s.hand_speed - s.hand_velocity.norm()).abs() < 1e-15);
    }
}

/// First-order optimality: the optimizer's measure `‖Jᵀr‖` is below `10⁻⁸` of its value at
/// the minimum-jerk start, and, independently of it, the discretized cost computed from the
/// public spline grows in both directions of perturbations of the control points, with a
/// central-difference slope below `10⁻⁶` of the slope at the start.
#[test]
fn minimum_torque_change_is_first_order_optimal() {
    let arm = lecture::horizontal_arm();
    let options = OptimizeOptions::default();
    let tmc = solve(Criterion::TorqueChange, &options);
    let report = tmc.report();
    assert!(report.relative_gradient <= 1e-8, "{report:?}");
    assert!(report.gradient_norm <= 1e-8 * report.initial_gradient_norm);
    assert!(report.iterations >= 2 && report.iterations <= 50);
    let m = options.collocation_intervals;
    let cost = |spline: &QuinticSpline<2>| {
        discrete_cost(&arm, spline, Criterion::TorqueChange, m).unwrap()
    };
    let base = cost(tmc.spline());
    assert!((base - report.cost).abs() <= 1e-9 * base);
    let control = tmc.spline().control_points().to_vec();
    let breaks = tmc.spline().breaks().to_vec();
    let n = control.len();
    let eps = 1e-5;
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..3 {
        let direction: Vec<Vector2<f64>> = (0..n)
            .map(|i| {
                if (3..n - 3).contains(&i) {
                    Vector2::new(next(), next())
                } else {
                    Vector2::zeros()
                }
            })
            .collect();
        let shifted = |s: f64| {
            let c = control
                .iter()
                .zip(&direction)
                .map(|(c, d)| c + d * s)
                .collect();
            QuinticSpline::new(breaks.clone(), c).unwrap()
        };
        let (plus, minus) = (cost(&shifted(eps)), cost(&shifted(-eps)));
        assert!(plus > base && minus > base, "{plus} {base} {minus}");
        let slope = (plus - minus) / (2.0 * eps);
        let norm = direction
            .iter()
            .map(|d| d.norm_squared())
            .sum::<f64>()
            .sqrt();
        assert!(
            slope.abs() <= 1e-6 * report.initial_gradient_norm * norm,
            "slope {slope}"
        );
    }
}

#[test]
fn minimum_torque_change_beats_minimum_jerk_and_curves_the_path() {
    let problem = lecture::side_to_front().unwrap();
    let arm = *problem.arm();
    let options = OptimizeOptions::default();
    let mj = problem.minimum_jerk().unwrap();
    let tmc = problem.minimum_torque_change(&options).unwrap();
    let m = options.collocation_intervals;
    let mj_cost = discrete_cost(&arm, &mj, Criterion::TorqueChange, m).unwrap();
    let tmc_cost = tmc.report().cost;
    // Measured: 1761 against 4753 (N·m)²/s.
    assert!(tmc_cost < 0.5 * mj_cost, "{tmc_cost} vs {mj_cost}");
    let mj_path = path_deviation(&sample_motion(&arm, &mj, 1e-3).unwrap());
    let tmc_path = path_deviation(&sample_motion(&arm, &tmc, 1e-3).unwrap());
    assert!(mj_path.max_distance < 1e-9, "{mj_path:?}");
    // Measured: 6.40 cm, 7.32 % of the 0.875 m distance.
    assert!(tmc_path.relative > 0.05, "{tmc_path:?}");
    assert!(tmc_path.max_distance > 0.05, "{tmc_path:?}");
}

#[test]
fn minimum_torque_beats_minimum_jerk() {
    let problem = lecture::side_to_front().unwrap();
    let arm = *problem.arm();
    let options = OptimizeOptions::default();
    let mj = problem.minimum_jerk().unwrap();
    let mt = problem.minimum_torque(&options).unwrap();
    let report = mt.report();
    assert!(report.relative_gradient <= 1e-8, "{report:?}");
    let m = options.collocation_intervals;
    let mj_cost = discrete_cost(&arm, &mj, Criterion::Torque, m).unwrap();
    // Measured: 9.40 against 23.35 N²·m²·s.
    assert!(report.cost < 0.5 * mj_cost, "{} vs {mj_cost}", report.cost);
    assert!(
        (discrete_cost(&arm, &mt, Criterion::Torque, m).unwrap() - report.cost).abs()
            <= 1e-9 * report.cost
    );
    // Position and velocity are fixed at both ends; the acceleration is free.
    let (q0, qt) = ik_ends();
    let a = mt.spline().derivatives(0.0);
    let b = mt.spline().derivatives(DURATION);
    assert!((a[0] - q0).amax() <= 1e-9 && (b[0] - qt).amax() <= 1e-9);
    assert!(a[1].amax() <= 1e-9 && b[1].amax() <= 1e-9);
    assert!(a[2].amax() > 1.0, "the torque jumps at the start: {}", a[2]);
}

/// Refining the grid (M = 100, K = 25 → M = 200, K = 50) changes the costs by less than
/// 0.1 % and the path deviation by less than 0.01 % of the distance.
#[test]
fn grid_refinement_changes_little() {
    let arm = lecture::horizontal_arm();
    for criterion in [Criterion::TorqueChange, Criterion::Torque] {
        let coarse = solve(criterion, &OptimizeOptions::with_intervals(100));
        let fine = solve(criterion, &OptimizeOptions::with_intervals(200));
        let (c, f) = (coarse.report().cost, fine.report().cost);
        assert!((c - f).abs() <= 1e-3 * f, "{criterion:?}: {c} vs {f}");
        let dc = path_deviation(&sample_motion(&arm, &coarse, 1e-3).unwrap());
        let df = path_deviation(&sample_motion(&arm, &fine, 1e-3).unwrap());
        assert!(
            (dc.relative - df.relative).abs() <= 1e-4,
            "{dc:?} vs {df:?}"
        );
    }
}

/// With the centre of mass of link 2 at the elbow (`r₂ = 0`) and no gravity, `M` is constant
/// and `C = 0`, so `τ = M q̈`: minimum torque change is minimum jerk in joint space (the
/// joint quintic `q₀ + Δq (10s³ − 15s⁴ + 6s⁵)`), and minimum torque with free end
/// accelerations is the joint cubic `q₀ + Δq (3s² − 2s³)`. The problem is then linear least
/// squares, solved in a few iterations; the discretized optimum approaches the polynomial as
/// the grid is refined.
#[test]
fn constant_inertia_arm_gives_the_joint_polynomials() {
    let arm = TwoLinkArm::new(TwoLinkArmParams {
        r2: 0.0,
        g: 0.0,
        ..TwoLinkArmParams::default()
    });
    let problem = ReachProblem::two_link(arm, side(), front(), DURATION, Elbow::Negative).unwrap();
    let (q0, qt) = ik_ends();
    let quintic = |s: f64| s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    let cubic = |s: f64| s * s * (3.0 - 2.0 * s);
    // Measured at M = 100 → 200: 3.7e-5 → 9.1e-6 rad (torque change, second order),
    // 1.3e-4 → 7.6e-5 rad (torque: about first order, as the free end accelerations are
    // weighted by half a step only).
    for (criterion, profile, tolerance, ratio) in [
        (
            Criterion::TorqueChange,
            &quintic as &dyn Fn(f64) -> f64,
            1e-4,
            0.3,
        ),
        (Criterion::Torque, &cubic as &dyn Fn(f64) -> f64, 5e-4, 0.7),
    ] {
        let error = |m: usize| {
            let motion = problem
                .optimize(criterion, &OptimizeOptions::with_intervals(m))
                .unwrap();
            assert!(motion.report().iterations <= 10, "{:?}", motion.report());
            let mut worst: f64 = 0.0;
            for k in 0..=600 {
                let t = DURATION * k as f64 / 600.0;
                let expected = q0 + (qt - q0) * profile(t / DURATION);
                worst = worst.max((motion.sample(t).position - expected).amax());
            }
            worst
        };
        let (coarse, fine) = (error(100), error(200));
        assert!(coarse <= tolerance, "{criterion:?}: {coarse} rad");
        assert!(
            fine <= ratio * coarse,
            "{criterion:?}: {coarse} → {fine} rad"
        );
    }
}

/// The vertical-plane lecture arm (with gravity) solves too: the end torques hold the arm
/// against gravity, and minimum torque change still beats minimum jerk.
#[test]
fn with_gravity() {
    let arm = TwoLinkArm::default();
    let problem = ReachProblem::two_link(arm, side(), front(), DURATION, Elbow::Negative).unwrap();
    let options = OptimizeOptions::default();
    let tmc = problem.minimum_torque_change(&options).unwrap();
    assert!(tmc.report().relative_gradient <= 1e-8);
    let samples = sample_motion(&arm, &tmc, 1e-2).unwrap();
    let (q0, _) = ik_ends();
    assert!((samples[0].tau - arm.gravity(&q0)).amax() <= 1e-9);
    let mj = problem.minimum_jerk().unwrap();
    let mj_cost = discrete_cost(&arm, &mj, Criterion::TorqueChange, 100).unwrap();
    assert!(tmc.report().cost < mj_cost);
}

#[test]
fn via_point_reach() {
    let arm = lecture::horizontal_arm();
    let ik = TwoLinkIk::from_arm(&arm).unwrap();
    let seed = ik.solve_branch(&side(), Elbow::Negative).unwrap();
    let via = Vector2::new(0.35, -0.4);
    let knots = [(0.0, side()), (0.3, via), (DURATION, front())];
    let problem = ReachProblem::through(arm, ik, &knots, seed).unwrap();
    let mj = problem.minimum_jerk().unwrap();
    let at_via = sample_at(&arm, &mj, 0.3);
    assert!((at_via.hand - via).norm() < 1e-12);
    let tmc = problem
        .minimum_torque_change(&OptimizeOptions::default())
        .unwrap();
    assert!(tmc.report().relative_gradient <= 1e-8);
    assert!(tmc.report().cost < discrete_cost(&arm, &mj, Criterion::TorqueChange, 100).unwrap());
}

#[test]
fn unreachable_target_is_an_error() {
    let arm = lecture::horizontal_arm();
    let e = ReachProblem::two_link(arm, side(), Vector2::new(0.9, 0.1), 0.6, Elbow::Negative)
        .unwrap_err();
    assert!(
        matches!(
            e,
            ReachError::Ik {
                end: "end",
                source: IkError::OutOfReach { .. }
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "end of the movement: target (0.900, 0.100) is 0.112 m out of reach (max 0.794 m)"
    );
    let e = ReachProblem::two_link(arm, Vector2::new(0.0, 0.9), front(), 0.6, Elbow::Negative)
        .unwrap_err();
    assert!(
        e.to_string().starts_with("start of the movement: target"),
        "{e}"
    );
    // A straight line through the unreachable disc around the shoulder.
    let e = ReachProblem::two_link(
        arm,
        Vector2::new(0.3, 0.0),
        Vector2::new(-0.3, 0.0),
        0.6,
        Elbow::Negative,
    )
    .unwrap()
    .minimum_jerk()
    .unwrap_err();
    assert!(
        matches!(
            e,
            ReachError::Plan(PlanError::Ik {
                source: IkError::TooClose { .. },
                ..
            })
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("too close to the base"), "{e}");
}

#[test]
fn non_positive_duration_is_an_error() {
    let arm = lecture::horizontal_arm();
    for duration in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        let e =
            ReachProblem::two_link(arm, side(), front(), duration, Elbow::Negative).unwrap_err();
        assert!(matches!(e, ReachError::InvalidDuration(_)), "{e:?}");
        assert!(
            e.to_string().contains("is not a positive finite number"),
            "{e}"
        );
    }
}

#[test]
fn no_convergence_is_an_error() {
    let options = OptimizeOptions {
        max_iterations: 3,
        ..OptimizeOptions::default()
    };
    let e = lecture::side_to_front()
        .unwrap()
        .minimum_torque_change(&options)
        .unwrap_err();
    match &e {
        ReachError::NotConverged {
            gradient_norm,
            relative,
            iterations,
            ..
        } => {
            assert_eq!(*iterations, 3);
            assert!(*gradient_norm > 0.0 && *relative > 1e-9 && *relative < 1.0);
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(text.starts_with("did not converge: ‖∇‖ = "), "{text}");
    assert!(
        text.contains("after 3 iterations, the iteration limit"),
        "{text}"
    );
}

#[test]
fn invalid_settings_are_errors() {
    let problem = lecture::side_to_front().unwrap();
    let arm = *problem.arm();
    let bad = [
        OptimizeOptions {
            spline_intervals: 1,
            ..OptimizeOptions::default()
        },
        OptimizeOptions {
            collocation_intervals: 40,
            spline_intervals: 25,
            ..OptimizeOptions::default()
        },
        OptimizeOptions {
            collocation_intervals: 100_000,
            spline_intervals: 25_000,
            ..OptimizeOptions::default()
        },
        OptimizeOptions {
            max_iterations: 0,
            ..OptimizeOptions::default()
        },
        OptimizeOptions {
            gradient_tolerance: f64::NAN,
            ..OptimizeOptions::default()
        },
    ];
    for options in bad {
        let e = problem.minimum_torque_change(&options).unwrap_err();
        assert!(matches!(e, ReachError::InvalidSetting { .. }), "{e:?}");
    }
    let mj = problem.minimum_jerk().unwrap();
    for step in [0.0, -1e-3, f64::NAN] {
        let e = sample_motion(&arm, &mj, step).unwrap_err();
        assert!(e.to_string().starts_with("output step"), "{e}");
    }
    assert!(discrete_cost(&arm, &mj, Criterion::Torque, 0).is_err());
}

/// The oracle: the lecture's closed form written by hand (`TwoLinkClosedForm`, with its own
/// hand-written derivatives) gives the same optima as the generated arm, horizontal and
/// vertical, for both criteria: costs to 1e-9 and motions to 1e-9 rad.
#[test]
fn generated_and_closed_form_arms_reach_alike() {
    for g in [0.0, 9.81] {
        let generated = TwoLinkArm::new(TwoLinkArmParams {
            g,
            ..TwoLinkArmParams::default()
        });
        let closed = TwoLinkClosedForm::new(TwoLinkParams {
            g,
            ..TwoLinkParams::default()
        });
        let a = ReachProblem::two_link(generated, side(), front(), DURATION, Elbow::Negative);
        let b = ReachProblem::two_link(closed, side(), front(), DURATION, Elbow::Negative);
        let (a, b) = (a.unwrap(), b.unwrap());
        let options = OptimizeOptions::default();
        for criterion in [Criterion::TorqueChange, Criterion::Torque] {
            let x = a.optimize(criterion, &options).unwrap();
            let y = b.optimize(criterion, &options).unwrap();
            let (rx, ry) = (x.report(), y.report());
            assert!(
                (rx.cost - ry.cost).abs() <= 1e-9 * ry.cost,
                "g = {g}, {criterion:?}: cost {} vs {}",
                rx.cost,
                ry.cost
            );
            for k in 0..=60 {
                let t = DURATION * k as f64 / 60.0;
                let (p, q) = (x.sample(t).position, y.sample(t).position);
                assert!(
                    (p - q).amax() <= 1e-9,
                    "g = {g}, {criterion:?}, t = {t}: {p} vs {q}"
                );
            }
        }
    }
}
