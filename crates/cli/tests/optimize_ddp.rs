//! `armdyn optimize --solver ddp`: minimum torque by differential dynamic programming, against
//! the collocation solver's optimum of the same reach (the two discretize one problem: DDP's
//! rectangle rule over semi-implicit Euler steps with the end at rest by a penalty, collocation's
//! spline with the end at rest exactly, so their costs meet as the steps shrink), on the UR5,
//! and its refusals.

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

/// The number after `key` in `text`.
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

/// The data rows of a CSV on standard output.
fn rows(out: &str) -> Vec<Vec<f64>> {
    out.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

const ENDS: [&str; 6] = [
    "--from-q",
    "-0.6,1.9",
    "--to-q",
    "0.4,1.2",
    "--duration",
    "0.6",
];

/// DDP's torque cost on the two-link arm and collocation's minimum-torque optimum of the same
/// reach approach one value as both discretizations refine (DDP from above: 5.617 → 5.612
/// (N·m)²·s from 25 to 400 steps; collocation from below: 5.607 → 5.611 from 100 to 400
/// intervals): their gap at 200 falls below the gap at 50 and under 10⁻³ of the cost. The end
/// posture is met to 10⁻⁴ rad at rest.
#[test]
fn ddp_meets_the_collocation_optimum_on_the_two_link_arm() {
    let collocation = |intervals: &str| {
        let mut args = vec![
            "optimize",
            "two_link",
            "--cost",
            "min-torque",
            "--intervals",
            intervals,
        ];
        args.extend(ENDS);
        let (ok, _, err) = armdyn(&args);
        assert!(ok, "{err}");
        after(err.split_once("→").unwrap().1, "")
    };
    let ddp = |steps: &str| {
        let mut args = vec![
            "optimize",
            "two_link",
            "--cost",
            "min-torque",
            "--solver",
            "ddp",
            "--intervals",
            steps,
        ];
        args.extend(ENDS);
        let (ok, out, err) = armdyn(&args);
        assert!(ok, "{err}");
        assert!(err.contains("minimum torque (DDP"), "{err}");
        assert!(after(&err, "end posture missed by") < 1e-4, "{err}");
        assert!(after(&err, "end speed") < 1e-4, "{err}");
        let relative = after(
            err.split_once("‖∇_τ J‖ = ")
                .unwrap()
                .1
                .split_once('(')
                .unwrap()
                .1,
            "",
        );
        assert!(relative < 1e-8, "{err}");
        let r = rows(&out);
        assert_eq!(r.len(), steps.parse::<usize>().unwrap() + 1);
        assert!((r[0][1] + 0.6).abs() < 1e-12 && (r[0][2] - 1.9).abs() < 1e-12);
        after(&err, "(torque")
    };
    let coarse = (ddp("50") - collocation("50")).abs();
    let (d, c) = (ddp("200"), collocation("200"));
    let fine = (d - c).abs();
    assert!(fine < 1e-3 * c, "DDP {d} against collocation {c}");
    assert!(fine < coarse, "the gap grows: {coarse} → {fine}");
}

/// On the UR5 (compiled arm) the minimum-torque problem with its end posture held by the
/// default terminal weight does not converge in a few iterations (Gauss–Newton DDP converges
/// slowly there: 640 iterations for w = 10⁴ over 50 steps); the command fails with the
/// iterations and the gradient reached, writes no rows, and does not panic. Without gravity
/// and with a weak end penalty it converges, reporting iterations, cost and gradient.
#[test]
fn ddp_on_the_ur5_converges_or_says_it_did_not() {
    let reach = [
        "optimize",
        "ur5",
        "--solver",
        "ddp",
        "--cost",
        "min-torque",
        "--from-q",
        "0,-1.2,1.0,-1.4,-1.57,0",
        "--to-q",
        "0.2,-1.1,0.9,-1.3,-1.57,0.1",
        "--duration",
        "0.5",
        "--intervals",
        "10",
        "--joint-limits",
        "none",
    ];
    let mut args = reach.to_vec();
    args.extend(["--max-iterations", "5"]);
    let (ok, out, err) = armdyn(&args);
    assert!(!ok, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("--solver ddp: did not converge") && err.contains("after 5 iterations"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let mut args = reach.to_vec();
    args.extend(["--horizontal", "--terminal-weight", "100"]);
    let (ok, out, err) = armdyn(&args);
    assert!(ok, "{err}");
    assert!(err.contains(" iterations, cost "), "{err}");
    let relative = after(
        err.split_once("‖∇_τ J‖ = ")
            .unwrap()
            .1
            .split_once('(')
            .unwrap()
            .1,
        "",
    );
    assert!(relative < 1e-8, "{err}");
    // The rows start at the start posture at rest, one per step and the end state.
    let r = rows(&out);
    assert_eq!(r.len(), 11);
    assert!(
        r[0][1..7]
            .iter()
            .zip([0.0, -1.2, 1.0, -1.4, -1.57, 0.0])
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
}

#[test]
fn ddp_refuses_what_it_does_not_solve_and_says_when_it_fails() {
    for (extra, says) in [
        (
            vec!["--cost", "min-torque-change"],
            "--cost min-torque-change is not taken",
        ),
        (
            vec!["--cost", "min-torque", "--via", "0.3:0.2,0.4"],
            "--via is not taken",
        ),
        (
            vec!["--cost", "min-torque", "--terminal-weight", "-1"],
            "--terminal-weight `-1`",
        ),
        (
            vec!["--cost", "min-torque", "--terminal-weight", "1e3"],
            "--terminal-weight is the end penalty of --solver ddp",
        ),
        (
            vec!["--cost", "min-torque", "--max-iterations", "1"],
            "--solver ddp: did not converge",
        ),
    ] {
        let mut args = vec!["optimize", "two_link", "--solver", "ddp"];
        if extra.contains(&"--terminal-weight") && extra.contains(&"1e3") {
            args.truncate(2);
        }
        args.extend(extra.iter().copied());
        args.extend(ENDS);
        let (ok, _, err) = armdyn(&args);
        assert!(!ok, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
