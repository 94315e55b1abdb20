//! arm26 driven by De Groote (2016) muscles, rigid and elastic tendons, against an independent
//! re-creation in SciPy (`tests/arm26_scipy.py`, written from the published equations in
//! MotorNet's angles), both integrated at tight tolerances: the states agree within 1e-8.
//!
//! Without SciPy the test is skipped, except under `CI=true`, where it fails.

use armdyn_muscle::arm26::{SHOULDER_OFFSET, arm26};
use armdyn_muscle::{
    ConstantExcitation, Integrator, MusclePath, MuscleRunOptions, MuscleSample, Tendon,
    simulate_muscles,
};
use armdyn_runtime::nalgebra::{SVector, Vector2};
use armdyn_test_support::{python_output, python_peer_or_skip, spawn_python};
use serde_json::{Value, json};

const EXCITATION: [f64; 6] = [0.05, 0.3, 0.1, 0.2, 0.15, 0.05];
const ACTIVATION0: f64 = 0.02;
/// MotorNet's angles at the start: shoulder 45° from +x, elbow 90°.
const THETA0: [f64; 2] = [std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_2];
const TIMES: [f64; 3] = [0.05, 0.2, 1.0];

/// Starts the SciPy re-creation (rigid or elastic tendons); [`scipy_states`] collects it.
fn spawn_scipy(elastic: bool) -> std::process::Child {
    let request = json!({"excitation": EXCITATION, "activation0": [ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0, ACTIVATION0], "theta0": THETA0, "times": TIMES, "elastic": elastic});
    spawn_python(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/arm26_scipy.py"),
        &request.to_string(),
    )
}

fn scipy_states(child: std::process::Child) -> Vec<Value> {
    let out = python_output(child, "the SciPy script");
    serde_json::from_slice::<Vec<Value>>(&out).expect("JSON from the SciPy script")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Compares armdyn's samples at `TIMES` (in armdyn's angles) with SciPy's (MotorNet's angles).
fn compare(
    label: &str,
    rows: &[MuscleSample<2, 6>],
    want: &[Value],
    elastic: bool,
    tolerance: f64,
) {
    let picked: Vec<&MuscleSample<2, 6>> = TIMES
        .iter()
        .map(|t| {
            rows.iter()
                .find(|r| (r.t - t).abs() < 1e-12)
                .expect("an output at each compared time")
        })
        .collect();
    assert_eq!(picked.len(), want.len());
    for (r, w) in picked.iter().zip(want) {
        let theta = floats(&w["theta"]);
        let mut expected = vec![theta[0] + SHOULDER_OFFSET, theta[1]];
        expected.extend(floats(&w["omega"]));
        expected.extend(floats(&w["activation"]));
        let mut got: Vec<f64> =
            r.q.iter()
                .chain(r.qd.iter())
                .chain(r.activations.iter())
                .copied()
                .collect();
        if elastic {
            expected.extend(floats(&w["fiber"]));
            got.extend(r.fiber_lengths.iter());
        }
        for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert!(
                (g - e).abs() <= tolerance,
                "{label} t = {}: state {k}: armdyn {g}, SciPy {e} (difference {:e})",
                r.t,
                g - e
            );
        }
    }
}

#[test]
fn rigid_and_elastic_arm26_agree_with_scipy() {
    if !python_peer_or_skip(
        "scipy.integrate, numpy",
        "numpy scipy",
        "arm26 is checked against SciPy",
    ) {
        return;
    }
    // Both SciPy runs go on while armdyn integrates.
    let (rigid, elastic) = (spawn_scipy(false), spawn_scipy(true));
    let arm = arm26();
    let q0 = Vector2::new(THETA0[0] + SHOULDER_OFFSET, THETA0[1]);
    let a0 = SVector::<f64, 6>::repeat(ACTIVATION0);
    let e = ConstantExcitation(SVector::from(EXCITATION));
    let options = |integrator, tol| MuscleRunOptions {
        integrator,
        rtol: tol,
        atol: tol,
        t_end: 1.0,
        dt: 0.05,
    };
    let mut rows = Vec::new();
    simulate_muscles::<_, _, _, _, 2, 6, 10>(
        &arm,
        &e,
        Tendon::Rigid,
        &q0,
        &Vector2::zeros(),
        Some(&a0),
        None,
        &options(Integrator::Dop853, 1e-12),
        |s| rows.push(*s),
    )
    .expect("the rigid run");
    assert_eq!(rows.len(), 21);
    compare("rigid", &rows, &scipy_states(rigid), false, 1e-8);

    // Elastic tendons start at the rigid-tendon fibre lengths (each tendon at slack length).
    let fiber0 = SVector::<f64, 6>::from_fn(|i, _| {
        let m = &arm.muscles[i];
        (m.path.length(&q0) - m.model.params().tendon_slack_length)
            / m.model.params().optimal_fiber_length
    });
    let want = scipy_states(elastic);
    // The stiff tendons with the implicit method: far fewer steps than SciPy's explicit
    // DOP853 needs, the same states.
    let mut rows = Vec::new();
    let implicit = simulate_muscles::<_, _, _, _, 2, 6, 16>(
        &arm,
        &e,
        Tendon::Elastic,
        &q0,
        &Vector2::zeros(),
        Some(&a0),
        Some(&fiber0),
        &options(Integrator::Radau5, 1e-11),
        |s| rows.push(*s),
    )
    .expect("the elastic radau5 run");
    compare("elastic, radau5", &rows, &want, true, 1e-8);
    let explicit = want[0]["steps"].as_u64().unwrap();
    assert!(
        implicit.accepted * 5 < explicit,
        "radau5 {} steps, SciPy's DOP853 {explicit}",
        implicit.accepted
    );
}
