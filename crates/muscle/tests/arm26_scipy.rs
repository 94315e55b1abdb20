//! arm26 driven by De Groote (2016) muscles, rigid and elastic tendons, against an independent
//! re-creation in SciPy (`tests/arm26_scipy.py`, written from the published equations in
//! MotorNet's angles), both integrated at tight tolerances: the states agree within 1e-8.
//!
//! Without SciPy the test is skipped, except under `CI=true`, where it fails.

use std::convert::Infallible;
use std::io::Write;
use std::process::{Command, Stdio};

use armdyn_muscle::MusclePath;
use armdyn_muscle::arm26::{SHOULDER_OFFSET, arm26};
use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector2};
use armdyn_sim::dop853::integrate_dop853;
use armdyn_sim::ode::{Dopri5Params, OdeSystem, Stats};
use serde_json::{Value, json};

fn scipy_or_skip() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import scipy.integrate, numpy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        return true;
    }
    let ci = std::env::var("CI").unwrap_or_default();
    assert!(
        ci.is_empty() || ci == "false" || ci == "0",
        "CI={ci} but python3 cannot import scipy: install it (python3 -m pip install scipy)"
    );
    println!("note: skipped, python3 with scipy is not installed (pip install scipy)");
    false
}

const EXCITATION: [f64; 6] = [0.05, 0.3, 0.1, 0.2, 0.15, 0.05];
const ACTIVATION0: f64 = 0.02;
/// MotorNet's angles at the start: shoulder 45° from +x, elbow 90°.
const THETA0: [f64; 2] = [std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_2];
const TIMES: [f64; 3] = [0.05, 0.2, 1.0];

type Arm26 = armdyn_muscle::MuscleDrivenArm<
    armdyn_runtime::reference::TwoLinkClosedForm<f64>,
    armdyn_muscle::PolynomialPath<2>,
    2,
    6,
>;

struct Rigid(Arm26);
struct Elastic(Arm26);

impl OdeSystem<10, 1> for Rigid {
    type Error = Infallible;
    fn rhs(&self, _t: f64, x: &SMatrix<f64, 10, 1>) -> Result<SMatrix<f64, 10, 1>, Infallible> {
        let arm = &self.0;
        let (q, qd) = (
            x.fixed_rows::<2>(0).into_owned(),
            x.fixed_rows::<2>(2).into_owned(),
        );
        let a: SVector<f64, 6> = x.fixed_rows::<6>(4).into_owned();
        let rate = arm
            .rigid_tendon_rate(&q, &qd, &a, &SVector::from(EXCITATION), &Vector2::zeros())
            .expect("a valid state");
        let mut dx = SMatrix::<f64, 10, 1>::zeros();
        dx.fixed_rows_mut::<2>(0).copy_from(&qd);
        dx.fixed_rows_mut::<2>(2).copy_from(&rate.qdd);
        dx.fixed_rows_mut::<6>(4).copy_from(&rate.activation_rate);
        Ok(dx)
    }
}

impl OdeSystem<16, 1> for Elastic {
    type Error = Infallible;
    fn rhs(&self, _t: f64, x: &SMatrix<f64, 16, 1>) -> Result<SMatrix<f64, 16, 1>, Infallible> {
        let arm = &self.0;
        let (q, qd) = (
            x.fixed_rows::<2>(0).into_owned(),
            x.fixed_rows::<2>(2).into_owned(),
        );
        let a: SVector<f64, 6> = x.fixed_rows::<6>(4).into_owned();
        let fiber: SVector<f64, 6> = x.fixed_rows::<6>(10).into_owned();
        let rate = arm
            .elastic_tendon_rate(
                &q,
                &qd,
                &a,
                &fiber,
                &SVector::from(EXCITATION),
                &Vector2::zeros(),
            )
            .expect("a valid state");
        let mut dx = SMatrix::<f64, 16, 1>::zeros();
        dx.fixed_rows_mut::<2>(0).copy_from(&qd);
        dx.fixed_rows_mut::<2>(2).copy_from(&rate.qdd);
        dx.fixed_rows_mut::<6>(4).copy_from(&rate.activation_rate);
        dx.fixed_rows_mut::<6>(10)
            .copy_from(&rate.fiber_length_rate);
        Ok(dx)
    }
}

fn scipy(elastic: bool) -> Vec<Value> {
    let request = json!({"excitation": EXCITATION, "activation0": [ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0], "theta0": THETA0, "times": TIMES, "elastic": elastic});
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/arm26_scipy.py");
    let mut child = Command::new("python3")
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run python3");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(request.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the SciPy script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice::<Vec<Value>>(&out.stdout).expect("JSON from the SciPy script")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Compares armdyn's state (in armdyn's angles) with SciPy's (MotorNet's angles).
fn compare<const R: usize>(label: &str, rows: &[(f64, SMatrix<f64, R, 1>)], want: &[Value]) {
    assert_eq!(rows.len(), want.len());
    for ((t, x), w) in rows.iter().zip(want) {
        let theta = floats(&w["theta"]);
        let mut expected = vec![theta[0] + SHOULDER_OFFSET, theta[1]];
        expected.extend(floats(&w["omega"]));
        expected.extend(floats(&w["activation"]));
        if R == 16 {
            expected.extend(floats(&w["fiber"]));
        }
        for (k, (got, e)) in x.iter().zip(&expected).enumerate() {
            assert!(
                (got - e).abs() <= 1e-8,
                "{label} t = {t}: state {k}: armdyn {got}, SciPy {e} (difference {:e})",
                got - e
            );
        }
    }
}

#[test]
fn rigid_and_elastic_arm26_agree_with_scipy() {
    if !scipy_or_skip() {
        return;
    }
    let q0 = Vector2::new(THETA0[0] + SHOULDER_OFFSET, THETA0[1]);
    let mut x0 = SMatrix::<f64, 10, 1>::zeros();
    x0.fixed_rows_mut::<2>(0).copy_from(&q0);
    x0.fixed_rows_mut::<6>(4).fill(ACTIVATION0);
    let params = Dopri5Params::dop853(1e-12, 1e-12);
    let mut rows: Vec<(f64, SMatrix<f64, 10, 1>)> = Vec::new();
    integrate_dop853(
        &Rigid(arm26()),
        &params,
        0.0,
        &x0,
        1.0,
        &TIMES,
        &mut rows,
        &mut Stats::default(),
    )
    .expect("the rigid run");
    compare("rigid", &rows, &scipy(false));

    // Elastic tendons start at the rigid-tendon fibre lengths (each tendon at slack length).
    let arm = arm26();
    let mut y0 = SMatrix::<f64, 16, 1>::zeros();
    y0.fixed_rows_mut::<10>(0).copy_from(&x0);
    for (i, m) in arm.muscles.iter().enumerate() {
        let p = &m.model.params;
        y0[10 + i] = (m.path.length(&q0) - p.tendon_slack_length) / p.optimal_fiber_length;
    }
    let mut rows: Vec<(f64, SMatrix<f64, 16, 1>)> = Vec::new();
    integrate_dop853(
        &Elastic(arm26()),
        &params,
        0.0,
        &y0,
        1.0,
        &TIMES,
        &mut rows,
        &mut Stats::default(),
    )
    .expect("the elastic run");
    compare("elastic", &rows, &scipy(true));
}
