#![allow(clippy::needless_range_loop)]
//! Static optimization with an activation exponent `p ≠ 2` (`min Σ aᵢᵖ + Σ |uⱼ|ᵖ`): against a
//! closed form for one joint with two agonists, the Karush–Kuhn–Tucker conditions on arm26, and
//! SciPy's SLSQP on the same problems (`tests/static_optimization_scipy.py`; skipped without
//! SciPy except under `CI=true`, where it fails).

use armdyn_muscle::arm26::arm26;
use armdyn_muscle::{
    Activation, ConstantMomentArms, DeGroote2016Curves, Muscle, MuscleDrivenArm, MusclePath,
    MusculotendonDeGroote2016, MusculotendonParams, MusculotendonThelen2003, Path,
    StaticOptimization, StaticOptimizationError,
};
use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector2};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use armdyn_test_support::{python_output, python_peer_or_skip, spawn_python};
use num_dual::Dual64;
use serde_json::{Value, json};

/// Two agonists of the shoulder with moment arms `r₁`, `r₂`, fibres at optimal length at
/// `q = (0.5, 1.0)`.
fn agonists(r: [f64; 2]) -> MuscleDrivenArm<TwoLinkClosedForm<f64>, Path<2>, 2, 2> {
    let muscle = |name: &str, r: f64, f_max: f64| {
        let p = MusculotendonParams::new(f_max, 0.1, 0.2);
        Muscle {
            name: name.into(),
            model: MusculotendonDeGroote2016::new(p).into(),
            path: Path::Constant(ConstantMomentArms {
                length_at_zero: p.tendon_slack_length + p.optimal_fiber_length + r * 0.5,
                moment_arms: [r, 0.0],
            }),
        }
    };
    MuscleDrivenArm {
        skeleton: TwoLinkClosedForm::new(TwoLinkParams {
            g: 0.0,
            ..TwoLinkParams::default()
        }),
        muscles: [muscle("near", r[0], 600.0), muscle("far", r[1], 900.0)],
        activation: Activation::default(),
    }
}

/// Stationarity `aᵢ^{p−1} = bᵢ λ`, `|u|^{p−1} = ρ λ` with `bᵢ = rᵢ Aᵢ` and the constraint
/// `Σ bᵢ aᵢ + ρ u = τ` give, with `e = 1/(p−1)`, `λᵉ = τ / (Σ bᵢ^{1+e} + ρ^{1+e})`,
/// `aᵢ = (bᵢ λ)ᵉ` while no bound is active.
#[test]
fn two_agonists_follow_the_closed_form() {
    let r = [0.03, 0.05];
    let arm = agonists(r);
    let k = DeGroote2016Curves::default();
    let unit = k.active.value(1.0_f64) * k.velocity.value(0.0_f64);
    let b = [r[0] * 600.0 * unit, r[1] * 900.0 * unit];
    let (q, qd) = (Vector2::new(0.5, 1.0), Vector2::zeros());
    for (p, rho, tau) in [
        (3.0, 2.0, 12.0),
        (1.5, 1.0, 8.0),
        (4.0, 5.0, 20.0),
        (2.0, 1.0, 9.0),
    ] {
        let options = StaticOptimization {
            reserve_optimal_torque: rho,
            exponent: p,
            ..Default::default()
        };
        let s = arm
            .static_optimization(&q, &qd, &Vector2::new(tau, 0.0), &options)
            .unwrap();
        let e = 1.0 / (p - 1.0);
        let lambda_e = tau / (b[0].powf(1.0 + e) + b[1].powf(1.0 + e) + rho.powf(1.0 + e));
        let lambda = lambda_e.powf(p - 1.0);
        for i in 0..2 {
            let want = (b[i] * lambda).powf(e);
            assert!(want < 1.0);
            assert!(
                (s.activations[i] - want).abs() < 1e-9,
                "p {p}: a{i} {} vs {want}",
                s.activations[i]
            );
        }
        let u = (rho * lambda).powf(e);
        assert!((s.reserve_torque[0] - rho * u).abs() < 1e-8, "p {p}");
        let cost = s.activations.iter().map(|a| a.powf(p)).sum::<f64>() + u.powf(p);
        assert!((s.cost - cost).abs() < 1e-9 * (1.0 + cost), "p {p}");
    }
    // A larger exponent shares the load more evenly: the weaker muscle's share grows.
    let share = |p: f64| {
        let options = StaticOptimization {
            exponent: p,
            ..Default::default()
        };
        let s = arm
            .static_optimization(&q, &qd, &Vector2::new(10.0, 0.0), &options)
            .unwrap();
        s.activations[0] / s.activations[1]
    };
    assert!(share(1.5) < share(2.0) && share(2.0) < share(3.0));
}

#[test]
fn bad_exponents_and_thelen_muscles_are_refused() {
    let arm = agonists([0.03, 0.05]);
    let (q, qd, tau) = (
        Vector2::new(0.5, 1.0),
        Vector2::zeros(),
        Vector2::new(1.0, 0.0),
    );
    for p in [1.0, 0.5, -2.0, f64::NAN, f64::INFINITY, 101.0] {
        let options = StaticOptimization {
            exponent: p,
            ..Default::default()
        };
        let err = arm
            .static_optimization(&q, &qd, &tau, &options)
            .unwrap_err();
        assert!(
            matches!(err, StaticOptimizationError::Exponent(_)),
            "{p}: {err}"
        );
    }
    let mut thelen = arm.clone();
    thelen.muscles[1].model =
        MusculotendonThelen2003::new(MusculotendonParams::new(900.0, 0.1, 0.2)).into();
    let err = thelen
        .static_optimization(&q, &qd, &tau, &StaticOptimization::default())
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "muscle 1 (far): static optimization needs forces affine in the activation (De Groote \
         2016); its family is Thelen 2003"
    );
}

fn moment_arm<P: MusclePath<2>>(path: &P, q: &Vector2<f64>, j: usize) -> f64 {
    let mut qq = q.map(Dual64::from);
    qq[j].eps = 1.0;
    -path.length(&qq).eps
}

/// arm26's problem at a state: `B = [R diag(A) | ρ I]` (muscle columns only) and `b = τ − R P`,
/// from the muscles' forces at activations 0 and 1.
fn problem(
    q: &Vector2<f64>,
    qd: &Vector2<f64>,
    tau: &Vector2<f64>,
) -> (SMatrix<f64, 2, 6>, Vector2<f64>) {
    let arm = arm26();
    let mut bm = SMatrix::<f64, 2, 6>::zeros();
    let mut b = *tau;
    for (i, m) in arm.muscles.iter().enumerate() {
        let l = m.path.length(q);
        let arms = [moment_arm(&m.path, q, 0), moment_arm(&m.path, q, 1)];
        let ldot = -(arms[0] * qd[0] + arms[1] * qd[1]);
        let f = |a: f64| m.model.rigid_tendon(l, ldot, a).unwrap().tendon_force;
        for j in 0..2 {
            bm[(j, i)] = arms[j] * (f(1.0) - f(0.0));
            b[j] -= arms[j] * f(0.0);
        }
    }
    (bm, b)
}

const STATES: [([f64; 2], [f64; 2], [f64; 2]); 5] = [
    ([1.6, 1.2], [0.5, -0.3], [12.0, -4.0]),
    ([1.0, 2.0], [-1.0, 1.5], [-25.0, 10.0]),
    ([2.4, 0.6], [0.0, 0.0], [30.0, 20.0]),
    ([0.9, 1.7], [1.5, 0.5], [3.0, -15.0]),
    ([2.0, 1.0], [-0.5, -0.5], [60.0, -40.0]),
];

/// The KKT conditions at arm26 states with `p = 1.5, 3, 4`: with `ρλⱼ = sign(uⱼ)|uⱼ|^{p−1}`
/// and `s = Bᵀλ`, free muscles have `aᵢ^{p−1} = sᵢ`, those at 0 have `sᵢ ≤ 0`, those at 1
/// have `sᵢ ≥ 1`; and the torque is produced.
#[test]
fn arm26_solutions_satisfy_the_kkt_conditions() {
    let arm = arm26();
    for p in [1.5, 3.0, 4.0] {
        for (k, (q, qd, tau)) in STATES.iter().enumerate() {
            let (q, qd, tau) = (Vector2::from(*q), Vector2::from(*qd), Vector2::from(*tau));
            let rho = 1.0;
            let options = StaticOptimization {
                reserve_optimal_torque: rho,
                exponent: p,
                ..Default::default()
            };
            let s = arm.static_optimization(&q, &qd, &tau, &options).unwrap();
            assert!((s.muscle_torque + s.reserve_torque - tau).amax() < 1e-8);
            let (bm, _) = problem(&q, &qd, &tau);
            let u = s.reserve_torque / rho;
            let lambda = u.map(|u| u.signum() * u.abs().powf(p - 1.0) / rho);
            let sv = bm.transpose() * lambda;
            let mut free = 0;
            for i in 0..6 {
                let a = s.activations[i];
                let tol = 1e-6 * (1.0 + sv[i].abs());
                if a == 0.0 {
                    assert!(sv[i] <= tol, "p {p} state {k} muscle {i}: a 0, s {}", sv[i]);
                } else if a == 1.0 {
                    assert!(
                        sv[i] >= 1.0 - tol,
                        "p {p} state {k} muscle {i}: a 1, s {}",
                        sv[i]
                    );
                } else {
                    free += 1;
                    assert!(
                        (a.powf(p - 1.0) - sv[i]).abs() < tol,
                        "p {p} state {k} muscle {i}: a^(p-1) {} vs s {}",
                        a.powf(p - 1.0),
                        sv[i]
                    );
                }
            }
            assert!(free >= 1, "p {p} state {k}");
        }
    }
}

/// SciPy's SLSQP on the same problems reaches the same cost and activations.
#[test]
fn arm26_solutions_equal_scipy_slsqp() {
    if !python_peer_or_skip(
        "scipy.optimize, numpy",
        "numpy scipy",
        "static optimization with p ≠ 2 is checked against SciPy",
    ) {
        return;
    }
    let arm = arm26();
    let mut problems = Vec::new();
    let mut ours = Vec::new();
    for p in [1.5, 3.0] {
        for (q, qd, tau) in STATES {
            let (q, qd, tau) = (Vector2::from(q), Vector2::from(qd), Vector2::from(tau));
            let (bm, b) = problem(&q, &qd, &tau);
            let rows: Vec<Vec<f64>> = (0..2)
                .map(|j| bm.row(j).iter().copied().collect())
                .collect();
            problems.push(json!({"B": rows, "b": [b[0], b[1]], "rho": 2.0, "p": p}));
            let options = StaticOptimization {
                reserve_optimal_torque: 2.0,
                exponent: p,
                ..Default::default()
            };
            ours.push(arm.static_optimization(&q, &qd, &tau, &options).unwrap());
        }
    }
    let child = spawn_python(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/static_optimization_scipy.py"
        ),
        &Value::from(problems).to_string(),
    );
    let out: Vec<Value> =
        serde_json::from_slice(&python_output(child, "the SciPy script")).unwrap();
    assert_eq!(out.len(), ours.len());
    for (k, (theirs, s)) in out.iter().zip(&ours).enumerate() {
        let a: Vec<f64> = theirs["a"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let cost = theirs["cost"].as_f64().unwrap();
        // armdyn's optimum is at least as good, and the same point.
        assert!(
            s.cost <= cost + 1e-9 * (1.0 + cost),
            "problem {k}: {} vs SciPy {cost}",
            s.cost
        );
        assert!(
            (s.cost - cost).abs() < 1e-6 * (1.0 + cost),
            "problem {k}: {} vs SciPy {cost}",
            s.cost
        );
        for i in 0..6 {
            assert!(
                (s.activations[i] - a[i]).abs() < 1e-4,
                "problem {k} muscle {i}: {} vs SciPy {}",
                s.activations[i],
                a[i]
            );
        }
    }
    let _ = SVector::<f64, 6>::zeros();
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// At random arm26 states, torques, reserves and exponents the solver converges, meets the
    /// torque and keeps the bounds.
    #[test]
    fn arm26_converges_for_any_exponent(
        q0 in 0.8f64..2.8, q1 in 0.3f64..2.3, w0 in -2.0f64..2.0, w1 in -2.0f64..2.0,
        t0 in -60.0f64..60.0, t1 in -40.0f64..40.0, rho in 0.2f64..5.0, p in 1.2f64..6.0,
    ) {
        let arm = arm26();
        let (q, qd, tau) = (Vector2::new(q0, q1), Vector2::new(w0, w1), Vector2::new(t0, t1));
        let options = StaticOptimization { reserve_optimal_torque: rho, exponent: p, ..Default::default() };
        let s = arm.static_optimization(&q, &qd, &tau, &options).unwrap();
        proptest::prop_assert!((s.muscle_torque + s.reserve_torque - tau).amax() < 1e-7);
        proptest::prop_assert!(s.activations.iter().all(|a| (0.0..=1.0).contains(a)));
    }
}

/// Cases the random test found: large torques with expensive reserves (ρ = 0.2) at high
/// exponents, where the dual's multipliers reach 10¹⁰ and Newton's method on it stalls. The
/// solver still meets the torque, keeps the bounds and satisfies the KKT conditions (as in
/// `arm26_solutions_satisfy_the_kkt_conditions`, from `problem`'s independent B).
#[test]
fn arm26_converges_with_expensive_reserves_at_high_exponents() {
    let arm = arm26();
    let cases = [
        (
            [0.8, 0.8990761107314095],
            [-1.9991410834573233, -1.0672135576876676],
            [41.97784649347404, -39.809734767529825],
            5.814711750779823,
        ),
        (
            [0.8, 2.1203261094628667],
            [-1.1735987412520377, -1.7305256380880687],
            [37.25267889636965, -34.12846690466568],
            5.295653819030355,
        ),
        (
            [2.772154765564936, 1.8614593829506518],
            [1.486775481270494, 1.8149362683423695],
            [-34.56389906522888, 36.31105804925939],
            4.932110866929022,
        ),
    ];
    let rho = 0.2;
    for (k, (q, qd, tau, p)) in cases.into_iter().enumerate() {
        let (q, qd, tau) = (Vector2::from(q), Vector2::from(qd), Vector2::from(tau));
        let options = StaticOptimization {
            reserve_optimal_torque: rho,
            exponent: p,
            ..Default::default()
        };
        let s = arm.static_optimization(&q, &qd, &tau, &options).unwrap();
        assert!(
            (s.muscle_torque + s.reserve_torque - tau).amax() < 1e-7,
            "case {k}"
        );
        assert!(
            s.activations.iter().all(|a| (0.0..=1.0).contains(a)),
            "case {k}"
        );
        // The multipliers are too large here (10¹⁰) for the dual KKT test to resolve Bᵀλ, so
        // optimality is checked in the primal: moving any one activation by ±10⁻⁶ within its
        // bounds, with the reserves taking the torque difference, does not lower the cost.
        let (bm, b) = problem(&q, &qd, &tau);
        let cost = |a: &SVector<f64, 6>| -> f64 {
            let u = (b - bm * a) / rho;
            a.iter().chain(u.iter()).map(|z| z.abs().powf(p)).sum()
        };
        let at = cost(&s.activations);
        assert!(
            (at - s.cost).abs() <= 1e-9 * at,
            "case {k}: {at} vs {}",
            s.cost
        );
        for i in 0..6 {
            for delta in [-1e-6, 1e-6] {
                let mut moved = s.activations;
                moved[i] += delta;
                if (0.0..=1.0).contains(&moved[i]) {
                    let c = cost(&moved);
                    assert!(
                        c >= at * (1.0 - 1e-12),
                        "case {k} muscle {i} δ {delta}: {c} < {at}"
                    );
                }
            }
        }
    }
}
