//! Static optimization against closed forms and the optimality conditions of its quadratic
//! programme, built here from the muscles' physical quantities.

use armdyn_muscle::arm26::arm26;
use armdyn_muscle::{
    Activation, ConstantMomentArms, DeGroote2016Curves, Muscle, MuscleDrivenArm, MusclePath,
    MusculotendonDeGroote2016, MusculotendonParams, Path, StaticOptimization,
};
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::{SVector, Vector2};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use num_dual::Dual64;
use proptest::prelude::*;

/// An agonist and an antagonist about the shoulder, moment arms ±r, fibres at optimal length at
/// `q = (0.5, 1.0)`.
fn pair(r: f64) -> MuscleDrivenArm<TwoLinkClosedForm<f64>, Path<2>, 2, 2> {
    let muscle = |name: &str, r: f64| {
        let p = MusculotendonParams::new(600.0, 0.1, 0.2);
        let length_at_zero = p.tendon_slack_length + p.optimal_fiber_length + r * 0.5;
        Muscle {
            name: name.into(),
            model: MusculotendonDeGroote2016::new(p).into(),
            path: Path::Constant(ConstantMomentArms {
                length_at_zero,
                moment_arms: [r, 0.0],
            }),
        }
    };
    MuscleDrivenArm {
        skeleton: TwoLinkClosedForm::new(TwoLinkParams {
            g: 0.0,
            ..TwoLinkParams::default()
        }),
        muscles: [muscle("agonist", r), muscle("antagonist", -r)],
        activation: Activation::default(),
    }
}

#[test]
fn one_agonist_follows_the_closed_form_and_saturates() {
    let (r, rho) = (0.04, 2.0);
    let arm = pair(r);
    let k = DeGroote2016Curves::default();
    // The agonist's active force per unit activation at optimal length and rest.
    let gain = 600.0 * k.active.value(1.0_f64) * k.velocity.value(0.0_f64);
    let (q, qd) = (Vector2::new(0.5, 1.0), Vector2::zeros());
    let options = StaticOptimization {
        reserve_optimal_torque: rho,
        ..Default::default()
    };
    // min a² + u² with r A a + ρ u = τ: a = r A τ / (r² A² + ρ²), u = ρ τ / (r² A² + ρ²).
    let tau = 5.0;
    let s = arm
        .static_optimization(&q, &qd, &Vector2::new(tau, 0.0), &options)
        .unwrap();
    let den = (r * gain).powi(2) + rho * rho;
    assert!(
        (s.activations[0] - r * gain * tau / den).abs() < 1e-9,
        "{}",
        s.activations
    );
    assert!(s.activations[1].abs() < 1e-9);
    assert!((s.reserve_torque[0] - rho * rho * tau / den).abs() < 1e-8);
    // Beyond what the agonist can give, it saturates at 1 and the reserve takes the rest.
    let tau = 3.0 * r * gain;
    let s = arm
        .static_optimization(&q, &qd, &Vector2::new(tau, 0.0), &options)
        .unwrap();
    assert_eq!(s.activations[0], 1.0);
    assert!(
        (s.reserve_torque[0] - (tau - r * gain)).abs() < 1e-6 * tau,
        "{}",
        s.reserve_torque
    );
    // The opposite torque recruits the antagonist alone.
    let s = arm
        .static_optimization(&q, &qd, &Vector2::new(-5.0, 0.0), &options)
        .unwrap();
    assert!(s.activations[0].abs() < 1e-9 && s.activations[1] > 0.0);
}

/// `l̇`-free moment arm `−∂l/∂q` by a dual number.
fn moment_arm<P: MusclePath<2>>(path: &P, q: &Vector2<f64>, j: usize) -> f64 {
    let mut qq = q.map(Dual64::from);
    qq[j].eps = 1.0;
    -path.length(&qq).eps
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// arm26 at random states and torques: the torque is reproduced, the bounds hold, and the
    /// Karush–Kuhn–Tucker conditions of `min ½|z|²` s.t. `Bz = b`, `0 ≤ a ≤ 1` hold with the
    /// multipliers that the reserves' stationarity gives (`u = ρλ`): `aᵢ = clamp((Bᵀλ)ᵢ, 0, 1)`.
    #[test]
    fn arm26_solutions_are_optimal(
        q0 in 0.8f64..2.8, q1 in 0.3f64..2.3, w0 in -2.0f64..2.0, w1 in -2.0f64..2.0,
        t0 in -40.0f64..40.0, t1 in -30.0f64..30.0, rho in 0.5f64..5.0,
    ) {
        let arm = arm26();
        let (q, qd, tau) = (Vector2::new(q0, q1), Vector2::new(w0, w1), Vector2::new(t0, t1));
        let options = StaticOptimization { reserve_optimal_torque: rho, ..Default::default() };
        let s = arm.static_optimization(&q, &qd, &tau, &options).unwrap();
        prop_assert!((s.muscle_torque + s.reserve_torque - tau).amax() < 1e-8, "{} + {} vs {}", s.muscle_torque, s.reserve_torque, tau);
        let lambda = s.reserve_torque / (rho * rho);
        for (i, m) in arm.muscles.iter().enumerate() {
            let a = s.activations[i];
            prop_assert!((0.0..=1.0).contains(&a));
            let l = m.path.length(&q);
            let ldot = -(moment_arm(&m.path, &q, 0) * qd[0] + moment_arm(&m.path, &q, 1) * qd[1]);
            let f = |a: f64| m.model.rigid_tendon(l, ldot, a).unwrap().tendon_force;
            let gain = f(1.0) - f(0.0);
            prop_assert!((s.forces[i] - (f(0.0) + gain * a)).abs() < 1e-8 * (1.0 + gain));
            let s_i = (0..2).map(|j| moment_arm(&m.path, &q, j) * gain * lambda[j]).sum::<f64>();
            prop_assert!((a - s_i.clamp(0.0, 1.0)).abs() < 1e-7, "muscle {i}: a {a}, clamp(Bᵀλ) {}", s_i.clamp(0.0, 1.0));
        }
    }
}

#[test]
fn a_motion_needs_the_torque_of_its_inverse_dynamics() {
    let arm = arm26();
    let (q, qd, qdd) = (
        Vector2::new(1.6, 1.2),
        Vector2::new(0.5, -0.3),
        Vector2::new(2.0, -4.0),
    );
    let s = arm
        .static_optimization_of_motion(
            &q,
            &qd,
            &qdd,
            &Vector2::zeros(),
            &StaticOptimization::default(),
        )
        .unwrap();
    let tau = arm.skeleton.inverse_dynamics(&q, &qd, &qdd);
    assert!((s.muscle_torque + s.reserve_torque - tau).amax() < 1e-9);
    // Six strong muscles produce these few N·m with little activation and almost no reserve.
    assert!(s.activations.amax() < 0.2, "{}", s.activations);
    assert!(
        s.reserve_torque.amax() < 0.05 * tau.amax(),
        "{}",
        s.reserve_torque
    );
    let bad = StaticOptimization {
        reserve_optimal_torque: 0.0,
        ..Default::default()
    };
    assert!(arm.static_optimization(&q, &qd, &tau, &bad).is_err());
    assert!(
        arm.static_optimization(
            &q,
            &qd,
            &Vector2::new(f64::NAN, 0.0),
            &StaticOptimization::default()
        )
        .is_err()
    );
    let _ = SVector::<f64, 6>::zeros();
}
