//! Muscle-driven arms on the command line: `armdyn simulate MODEL --excitation E` against the
//! muscle crate's own run of MotorNet's arm26 on its hand-written closed-form skeleton, and
//! physical laws on the rows it writes.

use crate::common;

use std::path::Path;

use armdyn_muscle::arm26::arm26;
use armdyn_muscle::simulate::{
    ConstantExcitation, Integrator, MuscleRunOptions, MuscleSample, Tendon, simulate_muscles,
};
use armdyn_runtime::nalgebra::{SVector, Vector2};
use common::{Csv, contains, fails, ok};

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

const MUSCLES: [&str; 6] = [
    "pectoralis",
    "deltoid",
    "brachioradialis",
    "triceps_lateral",
    "biceps",
    "triceps_long",
];

/// The last sample of arm26 run directly by `simulate_muscles`.
fn direct(
    tendon: Tendon,
    integrator: Integrator,
    e: SVector<f64, 6>,
    q0: Vector2<f64>,
    tol: f64,
) -> MuscleSample<2, 6> {
    let arm = arm26();
    let options = MuscleRunOptions {
        integrator,
        rtol: tol,
        atol: tol,
        t_end: 1.0,
        dt: 0.1,
    };
    let mut last = None;
    let excitation = ConstantExcitation(e);
    let sink = |s: &MuscleSample<2, 6>| last = Some(*s);
    match tendon {
        Tendon::Rigid => simulate_muscles::<_, _, _, _, 2, 6, 10>(
            &arm,
            &excitation,
            tendon,
            &q0,
            &Vector2::zeros(),
            None,
            None,
            &options,
            sink,
        ),
        Tendon::Elastic => simulate_muscles::<_, _, _, _, 2, 6, 16>(
            &arm,
            &excitation,
            tendon,
            &q0,
            &Vector2::zeros(),
            None,
            None,
            &options,
            sink,
        ),
    }
    .unwrap();
    last.unwrap()
}

fn compare(csv: &Csv, want: &MuscleSample<2, 6>, tol: f64) {
    let last = csv.rows.len() - 1;
    assert_eq!(csv.get(last, "t"), 1.0);
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= tol * (1.0 + want.abs()),
            "{what}: CLI {got} vs direct {want}"
        );
    };
    for j in 0..2 {
        close(csv.get(last, &format!("q{}", j + 1)), want.q[j], "q");
        close(csv.get(last, &format!("qd{}", j + 1)), want.qd[j], "qd");
        close(
            csv.get(last, &format!("tau{}", j + 1)),
            want.muscles.torque[j],
            "tau",
        );
    }
    for (i, m) in MUSCLES.iter().enumerate() {
        close(csv.get(last, &format!("a_{m}")), want.activations[i], "a");
        close(
            csv.get(last, &format!("l_{m}")),
            want.muscles.lengths[i],
            "l",
        );
        close(
            csv.get(last, &format!("v_{m}")),
            want.muscles.velocities[i],
            "v",
        );
        close(
            csv.get(last, &format!("F_{m}")) / 1000.0,
            want.muscles.forces[i] / 1000.0,
            "F (kN)",
        );
    }
}

/// The shipped arm26 through the CLI (generated skeleton, model file) ends where the muscle
/// crate's arm26 (hand-written skeleton, Rust data) ends: both integrated to 1e-11, the state
/// at t = 1 s agrees to 1e-8.
#[test]
fn simulate_arm26_matches_the_muscle_crate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let e = [0.05, 0.3, 0.1, 0.02, 0.4, 0.05];
    let text: Vec<String> = e.iter().map(|v| v.to_string()).collect();
    let run = ok(&[
        "simulate",
        "arm26",
        "--excitation",
        &text.join(","),
        "--q0",
        "2.4,1.6",
        "--t-end",
        "1",
        "--dt",
        "0.1",
        "--method",
        "dop853",
        "--rtol",
        "1e-11",
        "--atol",
        "1e-11",
        "-o",
        path_str(&out),
    ]);
    contains(
        &run.stderr,
        "simulated arm26 with 6 muscles (rigid tendons, dop853",
    );
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 11);
    let want = direct(
        Tendon::Rigid,
        Integrator::Dop853,
        SVector::from(e),
        Vector2::new(2.4, 1.6),
        1e-11,
    );
    compare(&csv, &want, 1e-8);
    // It moved: the check is not about a resting arm.
    assert!((csv.get(10, "q2") - 1.6).abs() > 0.1);
    // The model file beside the CSV is the skeleton, for `plot` and `animate`.
    assert!(dir.path().join("run.csv.model.toml").exists());

    // Every row: the muscles' power into the skeleton τ·q̇ is −Σ F l̇ (to rounding), and
    // τ = M q̈ + C (no gravity, no damping): the kinetic energy changes at the rate τ·q̇.
    for r in 0..csv.rows.len() {
        let joint: f64 = (1..=2)
            .map(|j| csv.get(r, &format!("tau{j}")) * csv.get(r, &format!("qd{j}")))
            .sum();
        let muscle: f64 = MUSCLES
            .iter()
            .map(|m| csv.get(r, &format!("F_{m}")) * csv.get(r, &format!("v_{m}")))
            .sum();
        assert!(
            (joint + muscle).abs() <= 1e-9 * (1.0 + muscle.abs()),
            "row {r}: τ·q̇ {joint} vs −ΣF·l̇ {}",
            -muscle
        );
    }
}

/// `--a0`: activations start where asked and relax towards the excitation with De Groote's
/// time constants: from a = 0.6 under e = 0.1 the rate at t = 0 is De Groote's
/// (f/(τ_a s) + s(1 − f)/τ_d)(e − a), s = ½ + 1.5a, f = ½ tanh(b(e − a)) + ½ (almost 0 here:
/// deactivation), and a falls monotonically.
#[test]
fn initial_activations_relax_towards_the_excitation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.csv");
    ok(&[
        "simulate",
        "arm26",
        "--excitation",
        "0.1",
        "--a0",
        "0.6",
        "--q0",
        "2.4,1.6",
        "--t-end",
        "0.5",
        "--dt",
        "0.001",
        "-o",
        path_str(&out),
    ]);
    let csv = Csv::read(&out);
    let a = csv.col("a_biceps");
    assert_eq!(a[0], 0.6);
    assert!(a.windows(2).all(|w| w[1] < w[0]), "{a:?}");
    assert!(a[500] > 0.1 && a[500] < 0.11, "{}", a[500]);
    // The first step's slope against the law at t = 0 (forward difference, O(h) error).
    let (e, a0, tau_d, b) = (0.1_f64, 0.6_f64, 0.060, 10.0);
    let f = 0.5 * (b * (e - a0)).tanh() + 0.5;
    let s = 0.5 + 1.5 * a0;
    let rate = (f / (0.015 * s) + s * (1.0 - f) / tau_d) * (e - a0);
    let slope = (a[1] - a[0]) / 0.001;
    assert!(
        (slope - rate).abs() < 0.03 * rate.abs(),
        "{slope} vs {rate}"
    );
    let e = fails(
        &["simulate", "arm26", "--excitation", "0.1", "--a0", "0.1,2"],
        2,
    );
    contains(&e, "--a0: 2 values for 6 muscles");
    let e = fails(&["simulate", "arm26", "--a0", "0.1"], 2);
    contains(&e, "--excitation");
}

/// Elastic tendons through radau5 with the exact Jacobian (`--method auto`), against the
/// muscle crate's radau5 run of the same arm.
#[test]
fn elastic_arm26_runs_through_radau5() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/arm26.toml");
    let model = dir.path().join("arm26_elastic.toml");
    let text = std::fs::read_to_string(root)
        .unwrap()
        .replace("tendon = \"rigid\"", "tendon = \"elastic\"");
    std::fs::write(&model, text).unwrap();
    let out = dir.path().join("run.csv");
    let run = ok(&[
        "simulate",
        path_str(&model),
        "--excitation",
        "0.2",
        "--q0",
        "2.4,1.6",
        "--t-end",
        "1",
        "--dt",
        "0.1",
        "--method",
        "auto",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
        "-o",
        path_str(&out),
    ]);
    contains(
        &run.stderr,
        "(elastic tendons, radau5 with the exact Jacobian",
    );
    let csv = Csv::read(&out);
    assert!(csv.names.iter().any(|n| n == "lm_biceps"));
    let want = direct(
        Tendon::Elastic,
        Integrator::Radau5,
        SVector::repeat(0.2),
        Vector2::new(2.4, 1.6),
        1e-10,
    );
    compare(&csv, &want, 1e-7);
    let last = csv.rows.len() - 1;
    for (i, m) in MUSCLES.iter().enumerate() {
        let got = csv.get(last, &format!("lm_{m}"));
        assert!((got - want.fiber_lengths[i]).abs() < 1e-7, "{m}: {got}");
    }
}

/// With no excitation, no activation and each fibre at its optimal length (no passive force,
/// f̃ᴹ_pas(1) = 0), at rest and without gravity, nothing moves: every row is the first.
#[test]
fn zero_excitation_and_no_passive_force_nothing_moves() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("flexor.toml");
    // l(0) = tendon slack + optimal fibre length, exactly in binary: normalized fibre
    // length 1 at q = 0.
    std::fs::write(
        &model,
        "\
name = \"antagonists\"
gravity = 0
[[links]]
mass = 1.5
length = 0.3
com = 0.15
inertia = 0.01
[[links]]
mass = 1.0
length = 0.3
shape = \"rod\"
[[muscles]]
name = \"flexor\"
max_isometric_force = 800
optimal_fiber_length = 0.125
tendon_slack_length = 0.1875
path = { constant = { length = 0.3125, moment_arms = [0.03, 0.02] } }
[[muscles]]
name = \"extensor\"
max_isometric_force = 600
optimal_fiber_length = 0.125
tendon_slack_length = 0.25
path = { polynomial = { a0 = 0.375, a1 = [0.02, 0.025], a2 = [0.0, -0.004] } }
",
    )
    .unwrap();
    let out = dir.path().join("rest.csv");
    ok(&[
        "simulate",
        path_str(&model),
        "--excitation",
        "0",
        "--t-end",
        "2",
        "--dt",
        "0.5",
        "-o",
        path_str(&out),
    ]);
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 5);
    for row in &csv.rows[1..] {
        assert_eq!(row[1..], csv.rows[0][1..]);
    }
    for name in ["q1", "q2", "qd1", "tau1", "tau2", "F_flexor", "F_extensor"] {
        assert_eq!(csv.get(4, name), 0.0, "{name}");
    }
    // The lengths are the paths' at q = 0.
    assert_eq!(csv.get(4, "l_flexor"), 0.3125);
    assert_eq!(csv.get(4, "l_extensor"), 0.375);

    // The same arm driven by the flexor alone: its torques are its moment arms times its
    // force (about F_max at optimal length and rest), and it flexes the elbow.
    let out = dir.path().join("flex.csv");
    ok(&[
        "simulate",
        path_str(&model),
        "--excitation",
        "1,0",
        "--t-end",
        "0.1",
        "--dt",
        "0.1",
        "-o",
        path_str(&out),
    ]);
    let csv = Csv::read(&out);
    let f = csv.get(0, "F_flexor");
    assert!((0.99 * 800.0..800.0).contains(&f), "{f}");
    assert!((csv.get(0, "tau1") - 0.03 * f).abs() < 1e-12);
    assert!((csv.get(0, "tau2") - 0.02 * f).abs() < 1e-12);
    assert_eq!(csv.get(0, "F_extensor"), 0.0);
    assert!(csv.get(1, "q2") > 0.5);
    assert_eq!(
        (csv.get(1, "a_flexor"), csv.get(1, "a_extensor")),
        (1.0, 0.0)
    );
}

/// Bad excitations: each problem of a CSV at its line (and column), all at once; values,
/// counts and models that cannot take them named.
#[test]
fn bad_excitations_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("e.csv");
    std::fs::write(
        &file,
        "# excitations\nt,e1,e2,e3,e4,e5,e6\n0,0,0,0,0,0,0\n0.5,1,1,1,1,1,1.5\n0.4,1,1,1,1,1,1\n1,x,1\n0.7,0,0,0,0,0,nan\n",
    )
    .unwrap();
    let f = path_str(&file);
    let e = fails(
        &["simulate", "arm26", "--excitation", f, "--q0", "2.4,1.6"],
        2,
    );
    contains(
        &e,
        &format!("{f}:4:15: the excitation of triceps_long is 1.5, outside [0, 1]"),
    );
    contains(
        &e,
        &format!("{f}:5:1: t = 0.4 s is not after t = 0.5 s of line 4; times must increase"),
    );
    contains(
        &e,
        &format!("{f}:6: 3 values; each row needs t and 6 excitations"),
    );
    contains(
        &e,
        &format!("{f}:7:15: the excitation of triceps_long is NaN, outside [0, 1]"),
    );

    // Columns count characters of the line as written, spaces included.
    std::fs::write(&file, "t, e1, e2, e3, e4, e5, e6\n 0, 0, 0, 0, 0, 0, −1\n").unwrap();
    let e = fails(&["simulate", "arm26", "--excitation", f], 2);
    contains(&e, &format!("{f}:2:20: `−1` is not a number"));

    std::fs::write(&file, "time,a\n0,1\n").unwrap();
    let e = fails(&["simulate", "arm26", "--excitation", f], 2);
    contains(
        &e,
        &format!("{f}:1: the header `time,a` must be `t` and one column per muscle (6: pectoralis"),
    );

    let e = fails(&["simulate", "arm26", "--excitation", "0.1,0.2"], 2);
    contains(
        &e,
        "--excitation: 2 values for 6 muscles (pectoralis, deltoid,",
    );
    let e = fails(&["simulate", "arm26", "--excitation", "1.2"], 2);
    contains(
        &e,
        "the excitation of muscle 1 (pectoralis) is 1.2, outside [0, 1]",
    );
    let e = fails(&["simulate", "arm26", "--excitation", "lots"], 2);
    contains(&e, "--excitation: `lots` is neither a file nor excitations");
    let e = fails(&["simulate", "two_link", "--excitation", "0.1"], 2);
    contains(&e, "model `two_link_arm` has no [[muscles]]");
    let e = fails(&["simulate", "ur5", "--excitation", "0.1"], 2);
    contains(&e, "model `ur5` has no [[muscles]]");
    let e = fails(
        &["simulate", "arm26", "--excitation", "0.1", "--torque", "1"],
        2,
    );
    contains(&e, "cannot be used with");
    let e = fails(
        &[
            "simulate",
            "arm26",
            "--excitation",
            "0.1",
            "--method",
            "rk4",
        ],
        2,
    );
    contains(&e, "not rk4");
    // q = 0 stretches the arm behind the back: a path shorter than its tendon is named.
    let e = fails(&["simulate", "arm26", "--excitation", "0.1"], 1);
    contains(&e, "muscle 5 (triceps_long): the musculotendon length");
    contains(&e, "(choose another initial posture with --q0)");
}

/// `armdyn muscles`: the table at a posture holds arm26's lengths and moment arms (the muscle
/// crate's paths, OpenSim's sign: the biceps flexes the elbow, the triceps extend it), and
/// F_max·r; the CSV's moment arms are minus the central differences of its lengths (exact for
/// MotorNet's quadratic paths, to rounding).
#[test]
fn muscles_table_and_sweep() {
    use armdyn_muscle::MusclePath as _;
    let reference = arm26();
    let q = Vector2::new(2.4, 1.6);
    let text = ok(&["muscles", "arm26", "--at", "2.4,1.6"]).stdout;
    for m in &reference.muscles {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(m.name.as_str()))
            .unwrap_or_else(|| panic!("no row for {} in:\n{text}", m.name));
        let cells: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|c| c.parse().unwrap())
            .collect();
        let r = m.path.moment_arms(&q);
        assert!((cells[0] - m.path.length(&q)).abs() < 1e-5, "{line}");
        assert!((cells[2] - r[0]).abs() < 1e-5 && (cells[3] - r[1]).abs() < 1e-5);
        let f_max = m.model.params().max_isometric_force;
        assert!((cells[4] - f_max * r[0]).abs() < 1e-3 && (cells[5] - f_max * r[1]).abs() < 1e-3);
        // τ_iso = F_iso·r, and F_iso at most F_max with the passive force of a long fibre.
        assert!((cells[7] - cells[6] * r[0]).abs() < 0.01, "{line}");
        assert!(cells[6] > 0.0 && cells[6] < 1.5 * f_max, "{line}");
    }
    let row = |name: &str| -> Vec<f64> {
        let line = text.lines().find(|l| l.starts_with(name)).unwrap();
        line.split_whitespace()
            .skip(1)
            .map(|c| c.parse().unwrap())
            .collect()
    };
    assert!(row("biceps ")[3] > 0.0 && row("triceps_long")[3] < 0.0);
    assert!(row("pectoralis")[2] > 0.0 && row("deltoid")[2] < 0.0);

    let points = 201;
    let csv_text = ok(&[
        "muscles",
        "arm26",
        "--format",
        "csv",
        "--at",
        "2.4,1.6",
        "--range",
        "90deg:225deg,0:155deg",
        "--points",
        &points.to_string(),
    ])
    .stdout;
    // Empty cells (no isometric force) are not numbers: read the geometry columns only.
    let header: Vec<&str> = csv_text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = csv_text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2 * points);
    let num = |r: &Vec<&str>, c: usize| -> f64 { r[c].parse().unwrap() };
    let mut checked = 0;
    for joint in 1..=2 {
        let sweep: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == joint.to_string()).collect();
        let qc = col(&format!("q{joint}"));
        for m in &reference.muscles {
            let (lc, rc) = (col(&format!("l_{}", m.name)), col(&format!("r_{}", m.name)));
            let tc = col(&format!("tau_max_{}", m.name));
            for k in 1..sweep.len() - 1 {
                let h = num(sweep[k + 1], qc) - num(sweep[k - 1], qc);
                let fd = -(num(sweep[k + 1], lc) - num(sweep[k - 1], lc)) / h;
                let r = num(sweep[k], rc);
                assert!(
                    (r - fd).abs() < 1e-9,
                    "{} joint {joint}: r {r} vs {fd}",
                    m.name
                );
                let t = num(sweep[k], tc);
                assert!((t - m.model.params().max_isometric_force * r).abs() < 1e-9);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * 6 * (points - 2));

    let e = fails(
        &["muscles", "arm26", "--format", "csv", "--range", "1:0"],
        2,
    );
    contains(&e, "--range: `1:0` is empty");
    let e = fails(&["muscles", "arm26", "--at", "1,2,3"], 2);
    contains(&e, "--at");
    let e = fails(&["muscles", "two_link"], 2);
    contains(&e, "has no [[muscles]]");
}

/// `armdyn inverse arm26 --motion FILE --muscles`: at every row the torques come from the
/// hand-written skeleton's inverse dynamics, the muscles and reserves produce them, and the
/// activations meet the optimality conditions of least Σa² + Σu²: with λ = reserve/ρ² (the
/// multipliers of the torque constraints), aᵢ = clamp(Σⱼ λⱼ rⱼᵢ Aᵢ, 0, 1), Aᵢ the muscle's
/// active force at full activation at the row's length and velocity.
#[test]
fn static_optimization_of_a_planned_motion() {
    use armdyn_runtime::ArmDynamics;
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.csv");
    ok(&[
        "plan",
        "arm26",
        "--from",
        "2.4,1.6",
        "--to",
        "1.6,2.3",
        "--duration",
        "0.4",
        "--dt",
        "0.01",
        "-o",
        path_str(&plan),
    ]);
    let out = dir.path().join("so.csv");
    let rho = 0.5;
    let run = ok(&[
        "inverse",
        "arm26",
        "--motion",
        path_str(&plan),
        "--derivatives",
        "recorded",
        "--muscles",
        "--reserve",
        &rho.to_string(),
        "-o",
        path_str(&out),
    ]);
    contains(&run.stderr, "static optimization of arm26: 41 rows");
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 41);
    let arm = arm26();
    let mut active_rows = 0;
    let mut reserve_rows = 0;
    for r in 0..csv.rows.len() {
        let v = |p: &str| Vector2::new(csv.get(r, &format!("{p}1")), csv.get(r, &format!("{p}2")));
        let (q, qd, qdd, tau) = (v("q"), v("qd"), v("qdd"), v("tau"));
        let id = arm.skeleton.inverse_dynamics(&q, &qd, &qdd);
        assert!((id - tau).norm() < 1e-10 * (1.0 + tau.norm()), "row {r}");
        let a = SVector::<f64, 6>::from_fn(|i, _| csv.get(r, &format!("a_{}", MUSCLES[i])));
        let f = SVector::<f64, 6>::from_fn(|i, _| csv.get(r, &format!("F_{}", MUSCLES[i])));
        let reserve = v("reserve");
        let passive = arm.rigid_tendon_forces(&q, &qd, &SVector::zeros()).unwrap();
        let full = arm
            .rigid_tendon_forces(&q, &qd, &SVector::repeat(1.0))
            .unwrap();
        let gain = full.forces - passive.forces;
        let arms = passive.moment_arms;
        // The forces are the muscles' at these activations, and they and the reserves make τ.
        let forces = passive.forces + gain.component_mul(&a);
        assert!((forces - f).amax() < 1e-9 * (1.0 + f.amax()), "row {r}");
        assert!((arms * f + reserve - tau).amax() < 1e-8, "row {r}");
        assert!((v("muscle_tau") - arms * f).amax() < 1e-9, "row {r}");
        let lambda = reserve / (rho * rho);
        for i in 0..6 {
            let s = (arms.column(i).dot(&lambda)) * gain[i];
            assert!(
                (a[i] - s.clamp(0.0, 1.0)).abs() < 1e-8,
                "row {r} muscle {i}: a {} vs clamp({s})",
                a[i]
            );
            assert!((0.0..=1.0).contains(&a[i]));
        }
        active_rows += usize::from(a.amax() > 1e-3);
        reserve_rows += usize::from(reserve.amax() > 1e-6);
    }
    assert!(active_rows > 30, "{active_rows}");
    assert!(reserve_rows > 0);

    // A reach too fast for the muscles: the report names the joint, the rows and the reserve.
    let fast = dir.path().join("fast.csv");
    ok(&[
        "plan",
        "arm26",
        "--from",
        "2.4,1.6",
        "--to",
        "1.0,2.6",
        "--duration",
        "0.2",
        "--dt",
        "0.01",
        "-o",
        path_str(&fast),
    ]);
    let run = ok(&[
        "inverse",
        "arm26",
        "--motion",
        path_str(&fast),
        "--muscles",
        "-o",
        path_str(&dir.path().join("fast_so.csv")),
    ]);
    contains(&run.stderr, "joint 1: reserves needed in");
    contains(&run.stderr, "rows have a fully active muscle (a = 1)");

    let e = fails(&["inverse", "arm26", "--muscles"], 2);
    contains(&e, "--motion");
    let e = fails(
        &[
            "inverse",
            "two_link",
            "--motion",
            path_str(&plan),
            "--muscles",
        ],
        2,
    );
    contains(&e, "has no [[muscles]]");
    let e = fails(
        &[
            "inverse",
            "arm26",
            "--motion",
            path_str(&plan),
            "--muscles",
            "--reserve",
            "-1",
        ],
        2,
    );
    contains(&e, "--reserve");
}
