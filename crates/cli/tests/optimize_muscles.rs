//! `armdyn optimize` on muscle-driven models: the muscle criteria, their report and figure,
//! and the errors of muscle options.

use assert_cmd::Command;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

fn armdyn(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(BIN).args(args).output().expect("armdyn runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const REACH: [&str; 8] = [
    "--from-q",
    "2.0,1.4",
    "--to-q",
    "2.6,1.9",
    "--duration",
    "0.6",
    "--intervals",
    "16",
];

/// The report of a number after `key`.
fn after(text: &str, key: &str) -> f64 {
    let rest = text
        .split_once(key)
        .unwrap_or_else(|| panic!("{key} in {text}"))
        .1;
    let number: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.e".contains(*c))
        .collect();
    number.parse().unwrap_or_else(|e| panic!("{rest:?}: {e}"))
}

#[test]
fn minimum_activation_on_arm26_reports_its_solve_and_muscles() {
    let mut args = vec![
        "optimize",
        "arm26",
        "--cost",
        "min-activation",
        "--reserve",
        "1",
        "--bound-excitations",
    ];
    args.extend(REACH);
    let (ok, out, err) = armdyn(&args);
    assert!(ok, "{err}");
    // Rows of the motion on standard output, from rest to rest.
    let rows: Vec<&str> = out.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(rows[0].starts_with("t,"), "{}", rows[0]);
    assert!(rows.len() > 100);
    assert!(err.contains("minimum activation:"), "{err}");
    let relative = {
        let tail = err.split_once("‖∇f‖ = ").unwrap().1;
        after(tail, "(")
    };
    assert!(relative < 1e-8, "{err}");
    assert!(after(&err, "constraint violation") < 1e-9, "{err}");
    assert!(err.contains("peak activation"), "{err}");
    // With --bound-excitations the excitations that activation dynamics need lie in [0, 1].
    assert!(after(&err, "excitations from") >= -1e-6, "{err}");
    assert!(!err.contains("outside [0, 1]"), "{err}");
    assert!(err.contains("reserve actuators (ρ = 1 N·m)"), "{err}");
    // Without reserves the muscles balance the torques to the tolerance.
    let mut args = vec![
        "optimize",
        "arm26",
        "--cost",
        "activation=1,torque-change=0.001",
    ];
    args.extend(REACH);
    let (ok, _, err) = armdyn(&args);
    assert!(ok, "{err}");
    assert!(after(&err, "|τ − Σ r F|") <= 1e-6, "{err}");
    assert!(
        err.contains("activation ") && err.contains("torque-change "),
        "{err}"
    );
}

#[test]
fn muscle_criteria_refuse_models_and_settings_they_cannot_take() {
    for (args, says) in [
        (
            vec!["optimize", "two_link", "--cost", "min-activation"],
            "needs a model with [[muscles]]",
        ),
        (
            vec!["optimize", "ur5", "--cost", "activation"],
            "needs a model with [[muscles]]; model `ur5` has none",
        ),
        (
            vec![
                "optimize",
                "arm26",
                "--cost",
                "min-activation",
                "--exponent",
                "1.5",
            ],
            "--exponent `1.5`",
        ),
        (
            vec![
                "optimize",
                "arm26",
                "--cost",
                "min-activation",
                "--reserve",
                "0",
            ],
            "--reserve",
        ),
        (
            vec!["optimize", "arm26", "--cost", "activations"],
            "unknown criterion `activations`",
        ),
    ] {
        let mut all = args.clone();
        all.extend(REACH);
        let (ok, _, err) = armdyn(&all);
        assert!(!ok, "{args:?}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn compare_on_arm26_draws_the_muscle_criteria_beside_the_torque_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().display().to_string();
    let fig = format!("{dir}/paths.svg");
    let mut args = vec!["optimize", "arm26", "--reserve", "1", "--compare", &fig];
    args.extend(REACH);
    let (ok, out, err) = armdyn(&args);
    assert!(ok, "{err}");
    assert!(out.is_empty(), "{out}");
    for name in [
        "minimum torque change:",
        "minimum torque:",
        "minimum activation:",
        "minimum muscle force:",
        "minimum activation change:",
    ] {
        assert!(err.contains(name), "{name}: {err}");
    }
    let svg = std::fs::read_to_string(&fig).unwrap();
    assert!(
        svg.contains("minimum activation"),
        "the figure names the muscle criteria"
    );
    assert!(std::path::Path::new(&format!("{dir}/paths-speed.svg")).exists());
}

/// A spatial muscle model file: the shipped human_arm with the shoulder's abduction and
/// rotation locked (`type = "fixed"`) and three of its six muscles (triceps and biceps long
/// heads, brachialis), which keeps the debug-build test fast; its paths stay straight segments
/// between 3-D points of the links.
fn small_human_arm(dir: &str) -> String {
    let text = armdyn_test_support::human_arm_with_locked_shoulder();
    // The muscle blocks, each from its `[[muscles]]` to the next.
    let (head, muscles) = text.split_at(text.find("[[muscles]]").unwrap());
    let blocks: Vec<&str> = muscles
        .split("[[muscles]]")
        .filter(|b| !b.trim().is_empty())
        .collect();
    assert_eq!(blocks.len(), 6);
    let mut out = head.to_string();
    for b in blocks.iter().filter(|b| {
        ["TRIlong", "BIClong", "BRA"]
            .iter()
            .any(|n| b.contains(&format!("name = \"{n}\"")))
    }) {
        out.push_str("[[muscles]]");
        out.push_str(b);
    }
    let path = format!("{dir}/human_arm_small.toml");
    std::fs::write(&path, out).unwrap();
    path
}

/// The muscle criteria on a spatial muscle model: minimum activation with reserves converges
/// (first-order optimality 1e-8 of the start), reports its muscles, and its rows start and end
/// at the given postures.
#[test]
fn minimum_activation_on_a_spatial_muscle_model() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().display().to_string();
    let model = small_human_arm(&dir);
    let (ok, out, err) = armdyn(&[
        "optimize",
        &model,
        "--cost",
        "min-activation",
        "--reserve",
        "1",
        "--from-q",
        "0.2,0.6",
        "--to-q",
        "0.7,1.3",
        "--duration",
        "0.5",
        "--intervals",
        "8",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("minimum activation:"), "{err}");
    let relative = after(err.split_once("‖∇f‖ = ").unwrap().1, "(");
    assert!(relative < 1e-8, "{err}");
    assert!(err.contains("peak activation"), "{err}");
    assert!(err.contains("reserve actuators (ρ = 1 N·m)"), "{err}");
    let rows: Vec<Vec<f64>> = out
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    assert!(
        (first[1] - 0.2).abs() < 1e-9 && (first[2] - 0.6).abs() < 1e-9,
        "{first:?}"
    );
    assert!(
        (last[1] - 0.7).abs() < 1e-9 && (last[2] - 1.3).abs() < 1e-9,
        "{last:?}"
    );
}

/// Via points and joint limits with a muscle criterion: the report's via distance is within
/// 1e-6 m and the limit's excess within 1e-6 rad.
#[test]
fn muscle_criteria_take_via_points_and_joint_limits() {
    let args = vec![
        "optimize",
        "arm26",
        "--cost",
        "min-activation",
        "--reserve",
        "1",
        "--via",
        "0.3:0.02,0.45",
        "--joint-limits",
        "-inf:inf,1.3:2.0",
        "--from-q",
        "2.0,1.4",
        "--to-q",
        "2.6,1.9",
        "--duration",
        "0.6",
        "--intervals",
        "8",
    ];
    let (ok, _, err) = armdyn(&args);
    assert!(ok, "{err}");
    assert!(after(&err, "via points missed by") <= 1e-6, "{err}");
    assert!(after(&err, "joint-limit excess") <= 1e-6, "{err}");
}
