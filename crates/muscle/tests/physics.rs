//! Physical laws of a muscle-driven arm, independent of the implementation's own formulas.

use armdyn_muscle::arm26::arm26;
use armdyn_muscle::{
    Activation, ConstantMomentArms, Muscle, MuscleArmError, MuscleDrivenArm, MusclePath,
    MusculotendonDeGroote2016, MusculotendonParams, Path,
};
use armdyn_runtime::nalgebra::{SVector, Vector2};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use num_dual::Dual64;
use proptest::prelude::*;

/// `l̇ = d/dt l(q + t q̇)` at `t = 0`, by a dual number along `q̇`.
fn lengthening<P: MusclePath<2>>(path: &P, q: &Vector2<f64>, qd: &Vector2<f64>) -> f64 {
    let qq = Vector2::new(Dual64::new(q[0], qd[0]), Dual64::new(q[1], qd[1]));
    path.length(&qq).eps
}

proptest! {
    /// The muscles' power into the skeleton equals minus the tendon forces times the
    /// lengthening rates, `τ·q̇ = −Σᵢ Fᵢ l̇ᵢ`, with `l̇ᵢ` differentiated from `lᵢ(q)` alone.
    #[test]
    fn muscle_power_equals_joint_power(
        q0 in 0.6f64..2.8, q1 in 0.2f64..2.4, w0 in -3.0f64..3.0, w1 in -3.0f64..3.0,
        a in proptest::array::uniform6(0.0f64..1.0),
    ) {
        let arm = arm26();
        let (q, qd) = (Vector2::new(q0, q1), Vector2::new(w0, w1));
        let m = arm.rigid_tendon_forces(&q, &qd, &SVector::from(a)).unwrap();
        let muscle_power: f64 = arm.muscles.iter().enumerate().map(|(i, mu)| m.forces[i] * lengthening(&mu.path, &q, &qd)).sum();
        let joint_power = m.torque.dot(&qd);
        prop_assert!((joint_power + muscle_power).abs() <= 1e-12 * (1.0 + joint_power.abs()), "τ·q̇ {joint_power}, −ΣF l̇ {}", -muscle_power);
        for i in 0..6 {
            prop_assert!((m.velocities[i] - lengthening(&arm.muscles[i].path, &q, &qd)).abs() < 1e-14);
        }
    }
}

/// Two antagonists with constant moment arms whose fibres sit at their optimal length at
/// `q = (0.5, 1.0)`: no passive force there, so without excitation or activation nothing moves.
fn antagonists() -> MuscleDrivenArm<TwoLinkClosedForm<f64>, Path<2>, 2, 2> {
    let params = TwoLinkParams {
        g: 0.0,
        ..TwoLinkParams::default()
    };
    let q = [0.5, 1.0];
    let muscle = |name: &str, r: [f64; 2]| {
        let p = MusculotendonParams::new(800.0, 0.12, 0.2);
        // l(q) = l₀ − r·q = l_slack + l_opt at q.
        let length_at_zero =
            p.tendon_slack_length + p.optimal_fiber_length + r[0] * q[0] + r[1] * q[1];
        Muscle {
            name: name.into(),
            model: MusculotendonDeGroote2016::new(p).into(),
            path: Path::Constant(ConstantMomentArms {
                length_at_zero,
                moment_arms: r,
            }),
        }
    };
    MuscleDrivenArm {
        skeleton: TwoLinkClosedForm::new(params),
        muscles: [
            muscle("flexor", [0.03, 0.02]),
            muscle("extensor", [-0.025, -0.03]),
        ],
        activation: Activation::default(),
    }
}

#[test]
fn without_excitation_and_passive_force_nothing_moves() {
    let arm = antagonists();
    let (q, qd, zero) = (
        Vector2::new(0.5, 1.0),
        Vector2::zeros(),
        SVector::<f64, 2>::zeros(),
    );
    let rate = arm
        .rigid_tendon_rate(&q, &qd, &zero, &zero, &Vector2::zeros())
        .unwrap();
    // Zero up to the rounding of l(q) − l_slack − l_opt in the passive curve.
    assert!(
        rate.muscles.forces.amax() < 1e-10,
        "{}",
        rate.muscles.forces
    );
    assert!(rate.qdd.amax() < 1e-10, "{}", rate.qdd);
    assert_eq!(rate.activation_rate, zero);
    // Activated, the flexor pulls with a f̃_act(1) F_max and turns both joints positive.
    let a = SVector::<f64, 2>::new(0.5, 0.0);
    let active = arm
        .rigid_tendon_rate(&q, &qd, &a, &a, &Vector2::zeros())
        .unwrap();
    let k = armdyn_muscle::DeGroote2016Curves::default();
    let want = 0.5 * 800.0 * k.active.value(1.0_f64) * k.velocity.value(0.0_f64);
    assert!((active.muscles.forces[0] - want).abs() < 1e-9 * want);
    assert!((active.muscles.torque - Vector2::new(0.03, 0.02) * want).norm() < 1e-9);
}

#[test]
fn bad_states_are_located_errors() {
    let arm = arm26();
    let (q, qd) = (Vector2::new(1.5, 1.0), Vector2::zeros());
    let mut e = SVector::<f64, 6>::repeat(0.1);
    e[3] = 1.5;
    let err = arm
        .rigid_tendon_rate(&q, &qd, &e, &e, &Vector2::zeros())
        .unwrap_err();
    assert!(
        matches!(&err, MuscleArmError::Excitation { index: 3, name, .. } if name == "triceps_lateral"),
        "{err}"
    );
    e[3] = f64::NAN;
    assert!(matches!(
        arm.rigid_tendon_rate(&q, &qd, &e, &e, &Vector2::zeros()),
        Err(MuscleArmError::Excitation { index: 3, .. })
    ));
    // Elastic tendons divide by the activation: zero is an error naming the muscle.
    let zero = SVector::<f64, 6>::zeros();
    let fiber = SVector::<f64, 6>::repeat(1.0);
    let err = arm
        .elastic_tendon_rate(&q, &qd, &zero, &fiber, &zero, &Vector2::zeros())
        .unwrap_err();
    assert!(
        matches!(err, MuscleArmError::Muscle { index: 0, .. }),
        "{err}"
    );
    assert!(
        err.to_string().starts_with("muscle 0 (pectoralis): "),
        "{err}"
    );
    // A posture where a musculotendon is shorter than its tendon.
    let bent = Vector2::new(1.5, 6.0);
    assert!(matches!(
        arm.rigid_tendon_forces(&bent, &qd, &e.map(|_| 0.1)),
        Err(MuscleArmError::Muscle { .. } | MuscleArmError::PathLength { .. })
    ));
}

/// The equilibrium fibre length balances tendon and fibre: the elastic tendon's fibre does not
/// move there, at several postures and activations.
#[test]
fn equilibrium_fibre_lengths_are_at_rest() {
    let arm = arm26();
    for (q, act) in [
        (Vector2::new(2.4, 1.6), 0.05),
        (Vector2::new(1.2, 0.5), 0.6),
        (Vector2::new(2.9, 2.2), 1.0),
    ] {
        for m in &arm.muscles {
            let l = m.path.length(&q);
            let fiber = m.model.equilibrium_fiber_length(l, act).unwrap();
            let rate = m
                .model
                .elastic_tendon(l, fiber, act)
                .unwrap()
                .normalized_fiber_length_rate;
            assert!(
                rate.abs() < 1e-9,
                "{} at {q:?}, a {act}: l̃ᴹ {fiber}, rate {rate}",
                m.name
            );
        }
    }
}

#[test]
fn excitation_tables_interpolate_and_locate_their_errors() {
    use armdyn_muscle::{ExcitationError, ExcitationInput, ExcitationTable};
    let rows = vec![
        (0.0, Vector2::new(0.0, 1.0)),
        (0.5, Vector2::new(1.0, 0.5)),
        (1.0, Vector2::new(0.2, 0.5)),
    ];
    let table = ExcitationTable::from_rows(rows).unwrap();
    assert_eq!(table.at(0.25), Vector2::new(0.5, 0.75));
    assert_eq!(table.at(-1.0), Vector2::new(0.0, 1.0));
    assert_eq!(table.at(7.0), Vector2::new(0.2, 0.5));
    let bad = ExcitationTable::from_rows(vec![
        (0.0, Vector2::new(0.0, 0.3)),
        (1.0, Vector2::new(0.4, 1.2)),
    ])
    .unwrap_err();
    assert_eq!(
        bad,
        ExcitationError::OutOfRange {
            row: 1,
            muscle: 1,
            value: 1.2
        }
    );
    assert_eq!(
        bad.to_string(),
        "row 1: the excitation of muscle 2 is 1.2, outside [0, 1]"
    );
    assert!(ExcitationTable::from_rows(vec![(0.0, Vector2::new(0.0, f64::NAN))]).is_err());
    assert!(matches!(
        ExcitationTable::<2>::from_rows(vec![]),
        Err(ExcitationError::Table(_))
    ));
}

/// A run from rest with every muscle off and passive forces balanced stays put; the wrong state
/// size and a bad option are errors, not panics.
#[test]
fn runs_check_their_inputs() {
    use armdyn_muscle::{
        ConstantExcitation, Integrator, MuscleRunError, MuscleRunOptions, StateSizeError, Tendon,
        simulate_muscles,
    };
    let arm = antagonists();
    let zero = SVector::<f64, 2>::zeros();
    let options = MuscleRunOptions {
        integrator: Integrator::Dopri5,
        rtol: 1e-10,
        atol: 1e-10,
        t_end: 1.0,
        dt: 0.1,
    };
    let mut last = None;
    simulate_muscles::<_, _, _, _, 2, 2, 6>(
        &arm,
        &ConstantExcitation(zero),
        Tendon::Rigid,
        &Vector2::new(0.5, 1.0),
        &Vector2::zeros(),
        None,
        None,
        &options,
        |s| last = Some(*s),
    )
    .unwrap();
    let last = last.unwrap();
    assert_eq!(last.t, 1.0);
    assert!(
        (last.q - Vector2::new(0.5, 1.0)).amax() < 1e-9,
        "{}",
        last.q
    );
    let wrong = simulate_muscles::<_, _, _, _, 2, 2, 7>(
        &arm,
        &ConstantExcitation(zero),
        Tendon::Rigid,
        &Vector2::new(0.5, 1.0),
        &Vector2::zeros(),
        None,
        None,
        &options,
        |_| {},
    );
    assert!(matches!(
        wrong,
        Err(MuscleRunError::StateSize(StateSizeError {
            got: 7,
            want: 6,
            ..
        }))
    ));
    let bad = MuscleRunOptions { dt: 0.0, ..options };
    let err = simulate_muscles::<_, _, _, _, 2, 2, 6>(
        &arm,
        &ConstantExcitation(zero),
        Tendon::Rigid,
        &Vector2::new(0.5, 1.0),
        &Vector2::zeros(),
        None,
        None,
        &bad,
        |_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("output interval"), "{err}");
}

/// The exact Jacobian against central differences of the state derivative, rigid and elastic.
#[test]
fn state_jacobians_equal_central_differences() {
    use armdyn_muscle::Tendon;
    let arm = arm26();
    let e = SVector::<f64, 6>::from_column_slice(&[0.1, 0.5, 0.2, 0.7, 0.3, 0.05]);
    let rate = |tendon: Tendon, x: &[f64]| -> Vec<f64> {
        let q = Vector2::new(x[0], x[1]);
        let qd = Vector2::new(x[2], x[3]);
        let a = SVector::<f64, 6>::from_column_slice(&x[4..10]);
        let r = match tendon {
            Tendon::Rigid => arm
                .rigid_tendon_rate(&q, &qd, &a, &e, &Vector2::zeros())
                .unwrap(),
            Tendon::Elastic => arm
                .elastic_tendon_rate(
                    &q,
                    &qd,
                    &a,
                    &SVector::from_column_slice(&x[10..16]),
                    &e,
                    &Vector2::zeros(),
                )
                .unwrap(),
        };
        let mut out: Vec<f64> = qd
            .iter()
            .chain(r.qdd.iter())
            .chain(r.activation_rate.iter())
            .copied()
            .collect();
        if tendon == Tendon::Elastic {
            out.extend(r.fiber_length_rate.iter());
        }
        out
    };
    let base = [2.2, 1.4, 0.7, -1.1, 0.3, 0.4, 0.2, 0.6, 0.35, 0.1];
    // Fibres a little off their equilibrium, so that every fibre moves.
    let fiber: Vec<f64> = arm
        .muscles
        .iter()
        .enumerate()
        .map(|(i, m)| {
            m.model
                .equilibrium_fiber_length(
                    m.path.length(&Vector2::new(base[0], base[1])),
                    base[4 + i],
                )
                .unwrap()
                + 0.002 * (i as f64 - 2.5)
        })
        .collect();
    let check = |tendon: Tendon, x: Vec<f64>, jac: &[f64], m: usize| {
        for c in 0..m {
            let h = 1e-6 * (1.0 + x[c].abs());
            let (mut up, mut down) = (x.clone(), x.clone());
            up[c] += h;
            down[c] -= h;
            let (fu, fd) = (rate(tendon, &up), rate(tendon, &down));
            for r in 0..m {
                let diff = (fu[r] - fd[r]) / (2.0 * h);
                let exact = jac[r + c * m];
                assert!(
                    (exact - diff).abs() <= 1e-5 * (1.0 + diff.abs()),
                    "{tendon:?} ∂f{r}/∂x{c}: exact {exact}, differences {diff}"
                );
            }
        }
    };
    let x = SVector::<f64, 10>::from_column_slice(&base);
    let (_, jac) = arm.state_jacobian::<10>(Tendon::Rigid, &x, &e).unwrap();
    check(Tendon::Rigid, base.to_vec(), jac.as_slice(), 10);
    let y: Vec<f64> = base.iter().chain(fiber.iter()).copied().collect();
    let (_, jac) = arm
        .state_jacobian::<16>(
            Tendon::Elastic,
            &SVector::<f64, 16>::from_column_slice(&y),
            &e,
        )
        .unwrap();
    check(Tendon::Elastic, y, jac.as_slice(), 16);
    assert!(
        arm.state_jacobian::<11>(Tendon::Rigid, &SVector::zeros(), &e)
            .is_err()
    );
}
