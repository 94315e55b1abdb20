//! The dynamically sized linearization against closed forms (the one-link pendulum hanging,
//! inverted and damped), against the fixed-size `ForwardDerivatives`, and on non-finite or
//! overflowing input, which must end in an error naming the quantity (the unbounded QR
//! iteration used before never returned on such input).

use armdyn_runtime::linearization::{LinearizationError, ModeKind, OperatingPoint, modes};
use armdyn_runtime::nalgebra::{DMatrix, DVector, Vector2};
use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};
use armdyn_runtime::{ArmDerivatives, ArmDynamics};

/// The one-link pendulum of models/one_link.toml with damping `b`: `J = m r² + I`,
/// `τ = J q̈ + m g r sin q + b q̇`, so `∂τ/∂q = m g r cos q` and `∂τ/∂q̇ = b`.
struct Pendulum {
    m: f64,
    r: f64,
    i: f64,
    g: f64,
    b: f64,
}

const PENDULUM: Pendulum = Pendulum {
    m: 1.65,
    r: 0.5,
    i: 0.025,
    g: 9.81,
    b: 0.0,
};

impl Pendulum {
    fn inertia(&self) -> f64 {
        self.m * self.r * self.r + self.i
    }

    /// `(A, B)` at angle `q` and rate `qd` under the holding torque (`q̈ = 0`).
    fn linearize(&self, q: f64, qd: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let m = DMatrix::from_element(1, 1, self.inertia());
        let bias = DVector::from_element(1, self.m * self.g * self.r * q.sin() + self.b * qd);
        let point = OperatingPoint::new(&m, &bias, &bias).expect("finite, positive definite");
        assert_eq!(point.qdd()[0], 0.0);
        point
            .state_space(
                &DMatrix::from_element(1, 1, self.m * self.g * self.r * q.cos()),
                &DMatrix::from_element(1, 1, self.b),
            )
            .expect("finite")
    }
}

#[test]
fn hanging_pendulum_oscillates_at_the_small_angle_frequency() {
    let p = PENDULUM;
    let (a, b) = p.linearize(0.0, 0.0);
    let omega = (p.m * p.g * p.r / p.inertia()).sqrt();
    assert_eq!(a.shape(), (2, 2));
    assert_eq!((a[(0, 0)], a[(0, 1)]), (0.0, 1.0));
    assert!((a[(1, 0)] + omega * omega).abs() < 1e-12, "{a}");
    assert_eq!(b.shape(), (2, 1));
    assert!((b[(1, 0)] - 1.0 / p.inertia()).abs() < 1e-12, "{b}");
    let modes = modes(&a).unwrap();
    assert_eq!(modes.len(), 2);
    for mode in &modes {
        assert_eq!(mode.re, 0.0);
        let ModeKind::Oscillation { omega: w } = mode.kind else {
            panic!("{mode:?}");
        };
        assert!(
            (w - omega).abs() <= 1e-12 * omega,
            "ω = {w}, expected {omega}"
        );
        let period = mode.kind.period().unwrap();
        assert!((period - std::f64::consts::TAU / omega).abs() < 1e-12);
    }
    // Sorted by decreasing imaginary part: +iω first.
    assert!(modes[0].im > 0.0 && modes[1].im < 0.0);
}

#[test]
fn inverted_pendulum_grows_at_the_same_rate() {
    let p = PENDULUM;
    let (a, _) = p.linearize(std::f64::consts::PI, 0.0);
    let rate = (p.m * p.g * p.r / p.inertia()).sqrt();
    let modes = modes(&a).unwrap();
    let ModeKind::Unstable { rate: found } = modes[0].kind else {
        panic!("{modes:?}");
    };
    assert!((found - rate).abs() <= 1e-9 * rate, "{found} vs {rate}");
    let doubling = modes[0].kind.doubling_time().unwrap();
    assert!((doubling - std::f64::consts::LN_2 / rate).abs() < 1e-9);
    assert!(
        matches!(modes[1].kind, ModeKind::Decaying { time_constant } if (time_constant - 1.0 / rate).abs() < 1e-9)
    );
}

#[test]
fn damped_pendulum_decays_with_time_constant_two_j_over_b() {
    // Underdamped: λ = −b/(2J) ± i·√(k/J − b²/(4J²)), time constant 2J/b.
    let p = Pendulum { b: 0.3, ..PENDULUM };
    let (a, _) = p.linearize(0.0, 0.0);
    let j = p.inertia();
    let k = p.m * p.g * p.r;
    let expected_im = (k / j - p.b * p.b / (4.0 * j * j)).sqrt();
    for mode in modes(&a).unwrap() {
        let ModeKind::Decaying { time_constant } = mode.kind else {
            panic!("{mode:?}");
        };
        assert!((time_constant - 2.0 * j / p.b).abs() < 1e-9);
        assert!((mode.im.abs() - expected_im).abs() < 1e-9);
    }
}

#[test]
fn a_free_joint_is_neutral() {
    // No gravity, no damping: A = [[0, 1], [0, 0]], a double zero eigenvalue.
    let p = Pendulum { g: 0.0, ..PENDULUM };
    let (a, _) = p.linearize(0.3, 0.0);
    let modes = modes(&a).unwrap();
    assert!(
        modes.iter().all(|m| m.kind == ModeKind::Neutral),
        "{modes:?}"
    );
}

#[test]
fn agrees_with_the_fixed_size_forward_derivatives() {
    let arm = TwoLinkClosedForm::new(TwoLinkParams {
        b1: 0.3,
        b2: 0.2,
        ..TwoLinkParams::default()
    });
    let (q, qd, tau) = (
        Vector2::new(0.4, -0.7),
        Vector2::new(1.1, -0.3),
        Vector2::new(2.0, -1.0),
    );
    let fixed = arm.forward_dynamics_derivatives(&q, &qd, &tau).unwrap();
    let (a_fixed, b_fixed) = fixed.state_space();
    let m = arm.mass_matrix(&q);
    let dynamic = |v: &Vector2<f64>| DVector::from_column_slice(v.as_slice());
    let point = OperatingPoint::new(
        &DMatrix::from_column_slice(2, 2, m.as_slice()),
        &dynamic(&arm.bias_forces(&q, &qd)),
        &dynamic(&tau),
    )
    .unwrap();
    assert!((point.qdd() - dynamic(&fixed.qdd)).amax() < 1e-12);
    let qdd = Vector2::from_column_slice(point.qdd().as_slice());
    let d = arm.inverse_dynamics_derivatives(&q, &qd, &qdd);
    let (a, b) = point
        .state_space(
            &DMatrix::from_column_slice(2, 2, d.dtau_dq.as_slice()),
            &DMatrix::from_column_slice(2, 2, d.dtau_dqd.as_slice()),
        )
        .unwrap();
    assert!((a - a_fixed).amax() < 1e-12);
    assert!((b - b_fixed).amax() < 1e-12);
}

fn non_finite(e: LinearizationError) -> (&'static str, usize, Option<usize>) {
    match e {
        LinearizationError::NonFinite {
            quantity,
            row,
            column,
            ..
        } => (quantity, row, column),
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn overflowing_torques_are_named_not_factored() {
    let m = DMatrix::from_row_slice(2, 2, &[0.5, 0.1, 0.1, 0.2]);
    let zero = DVector::zeros(2);
    // τ = 1e308 is finite, but q̈ = M⁻¹ τ overflows.
    let tau = DVector::from_element(2, 1e308);
    let e = OperatingPoint::new(&m, &zero, &tau).unwrap_err();
    assert_eq!(non_finite(e.clone()).0, "q̈ = M⁻¹ (τ − C − G − D)");
    assert!(e.to_string().contains("is not finite: entry"), "{e}");
    // τ − bias overflows.
    let e = OperatingPoint::new(&m, &DVector::from_element(2, -1e308), &tau).unwrap_err();
    assert_eq!(non_finite(e).0, "τ − C − G − D");
    // Non-finite inputs, each named with its entry (1-based in the message).
    let mut bad_m = m.clone();
    bad_m[(1, 0)] = f64::INFINITY;
    let e = OperatingPoint::new(&bad_m, &zero, &zero).unwrap_err();
    assert_eq!(non_finite(e.clone()), ("the mass matrix M", 1, Some(0)));
    assert_eq!(
        e.to_string(),
        "the mass matrix M is not finite: entry (2, 1) is inf"
    );
    let nan_bias = DVector::from_vec(vec![0.0, f64::NAN]);
    let e = OperatingPoint::new(&m, &nan_bias, &zero).unwrap_err();
    assert_eq!(non_finite(e), ("the bias C + G + D", 1, None));
    let point = OperatingPoint::new(&m, &zero, &zero).unwrap();
    let mut dq = DMatrix::zeros(2, 2);
    dq[(0, 1)] = f64::NEG_INFINITY;
    let e = point.state_space(&dq, &DMatrix::zeros(2, 2)).unwrap_err();
    assert_eq!(non_finite(e), ("∂τ/∂q", 0, Some(1)));
    // Finite derivatives whose quotient by M overflows.
    let huge = DMatrix::from_element(2, 2, 1e308);
    let e = point.state_space(&DMatrix::zeros(2, 2), &huge).unwrap_err();
    assert_eq!(non_finite(e).0, "A");
}

#[test]
fn indefinite_and_misshaped_input_is_refused() {
    let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    let zero = DVector::zeros(2);
    assert_eq!(
        OperatingPoint::new(&m, &zero, &zero),
        Err(LinearizationError::NotPositiveDefinite { pivot: 1 })
    );
    assert!(matches!(
        OperatingPoint::new(&DMatrix::identity(2, 2), &DVector::zeros(3), &zero),
        Err(LinearizationError::Shape { .. })
    ));
    assert!(matches!(
        modes(&DMatrix::zeros(2, 3)),
        Err(LinearizationError::Shape { .. })
    ));
}

#[test]
fn eigenvalues_of_non_finite_or_huge_matrices_end_promptly() {
    let mut a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
    a[(1, 1)] = f64::NAN;
    assert_eq!(non_finite(modes(&a).unwrap_err()), ("A", 1, Some(1)));
    a[(1, 1)] = f64::INFINITY;
    assert_eq!(non_finite(modes(&a).unwrap_err()), ("A", 1, Some(1)));

    // Finite entries near the top of the range: λ = ±1e300 exactly, by the power-of-two scaling.
    let big = DMatrix::from_row_slice(2, 2, &[1e300, 0.0, 0.0, -1e300]);
    let found = modes(&big).unwrap();
    assert_eq!(found[0].re, 1e300);
    assert_eq!(found[1].re, -1e300);
    // [[0, 1], [−k, 0]] with k = 1e200: ω = 1e100 (the scaled iteration must not overflow).
    let stiff = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e200, 0.0]);
    let found = modes(&stiff).unwrap();
    for m in &found {
        let ModeKind::Oscillation { omega } = m.kind else {
            panic!("{found:?}");
        };
        assert!((omega - 1e100).abs() <= 1e-9 * 1e100, "{omega}");
    }
    // Entries spanning 400 orders of magnitude: converged or a bounded failure, never a hang.
    let wide = DMatrix::from_fn(6, 6, |i, j| {
        10f64.powi(((i * 7 + j * 13) % 9) as i32 * 75 - 300)
            * if (i + j) % 2 == 0 { 1.0 } else { -1.0 }
    });
    match modes(&wide) {
        Ok(found) => assert_eq!(found.len(), 6),
        Err(e) => assert!(
            matches!(
                e,
                LinearizationError::NoConvergence { .. } | LinearizationError::NonFinite { .. }
            ),
            "{e}"
        ),
    }
}

#[test]
fn a_perturbed_jordan_block_of_a_free_joint_counts_as_neutral() {
    // A free joint (no stiffness, no damping) beside a pendulum, with round-off in the free
    // joint's stiffness: the double zero eigenvalue splits into ±√ε-sized parts, which are
    // round-off, not a mode.
    let mut a = DMatrix::zeros(4, 4);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    a[(2, 0)] = -3e-16;
    a[(3, 1)] = -25.0;
    let modes = modes(&a).unwrap();
    let neutral = modes
        .iter()
        .filter(|m| matches!(m.kind, ModeKind::Neutral))
        .count();
    assert_eq!(neutral, 2, "{modes:?}");
    let omega: Vec<f64> = modes
        .iter()
        .filter_map(|m| match m.kind {
            ModeKind::Oscillation { omega } => Some(omega),
            _ => None,
        })
        .collect();
    assert_eq!(omega.len(), 2);
    assert!(omega.iter().all(|w| (w - 5.0).abs() < 1e-12), "{omega:?}");
}
