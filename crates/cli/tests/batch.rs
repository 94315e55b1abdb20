//! `armdyn simulate MODEL --batch runs.csv`: each run's rows are those of the same single run,
//! byte for byte, whatever the number of threads; a failing row is reported and the others
//! complete; bad batch files are refused with located errors before anything runs.

use std::fs;
use std::path::Path;

use assert_cmd::Command;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

fn armdyn(dir: &Path) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.current_dir(dir);
    cmd
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const RUNS: &str = "\
run,m2,q1,q2,qd1,t_end,step
# a comment line and a blank line are skipped

upright,1.65,180deg,1deg,0,1,
heavy,2.5,90deg,0,1,,
fine, 1.2 ,1.0,0.5,0,0.5,5e-4
";

#[test]
fn each_run_equals_the_single_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("runs.csv"), RUNS).unwrap();
    let common = ["--method", "rk4", "--dt", "0.05", "--t-end", "0.8"];
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "--out-dir",
            "out",
        ])
        .args(common)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stderr(&out);
    assert!(text.contains("simulated 3 runs of two_link_arm"), "{text}");
    assert!(text.contains("3 completed, 0 failed"), "{text}");
    // Standard error is a pipe here: no progress bar.
    assert!(!text.contains("simulating"), "{text}");
    // The same runs one at a time, with the values written as options and a model file.
    let model = fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/two_link.toml"),
    )
    .unwrap();
    let singles = [
        ("upright", "1.65", "180deg,1deg", "0,0", "1", "1e-3"),
        ("heavy", "2.5", "90deg,0", "1,0", "0.8", "1e-3"),
        ("fine", "1.2", "1.0,0.5", "0,0", "0.5", "5e-4"),
    ];
    for (name, m2, q0, qd0, t_end, step) in singles {
        // The forearm's mass is the second `mass =` line of the model file.
        let mut count = 0;
        let varied: String = model
            .lines()
            .map(|line| {
                if line.trim_start().starts_with("mass") {
                    count += 1;
                    if count == 2 {
                        return format!("mass = {m2}\n");
                    }
                }
                format!("{line}\n")
            })
            .collect();
        assert_eq!(count, 2);
        let model_file = dir.path().join(format!("{name}.toml"));
        fs::write(&model_file, varied).unwrap();
        let single = dir.path().join(format!("{name}-single.csv"));
        let out = armdyn(dir.path())
            .args(["simulate", model_file.to_str().unwrap(), "--method", "rk4"])
            .args(["--dt", "0.05", "--t-end", t_end, "--step", step])
            .args(["--q0", q0, "--qd0", qd0, "-o", single.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let batch = fs::read(dir.path().join("out").join(format!("{name}.csv"))).unwrap();
        assert_eq!(batch, fs::read(&single).unwrap(), "run {name}");
    }
    let summary = fs::read_to_string(dir.path().join("out/summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert!(lines[0].starts_with("run,line,status,reason,rows,t,q1,q2,qd1,qd2,energy_initial"));
    assert!(
        lines[1].starts_with("upright,4,completed,,21,1,"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("heavy,5,completed,,17,0.8,"),
        "{}",
        lines[2]
    );
    assert!(
        lines[3].starts_with("fine,6,completed,,11,0.5,"),
        "{}",
        lines[3]
    );
    // The summary's final state is the last row of the run's file.
    let fine = fs::read_to_string(dir.path().join("out/fine.csv")).unwrap();
    let last: Vec<&str> = fine.lines().last().unwrap().split(',').collect();
    let cells: Vec<&str> = lines[3].split(',').collect();
    let value = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(value(cells[6]), value(last[1]));
    assert_eq!(value(cells[9]), value(last[4]));
    // A free run (no damping, no torque): the drift is small against the energy.
    let drift = value(cells[12]);
    assert!(drift < 1e-6 * value(cells[10]).abs(), "{}", lines[3]);
}

#[test]
fn the_long_file_holds_every_run_in_order_whatever_the_threads() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("runs.csv"), RUNS).unwrap();
    let common = ["--method", "rk4", "--dt", "0.1", "--t-end", "0.6"];
    for threads in ["1", "2", "3"] {
        let long = format!("long{threads}.csv");
        let out = armdyn(dir.path())
            .args(["simulate", "two_link", "--batch", "runs.csv", "-o", &long])
            .args(["--threads", threads])
            .args(common)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let one = fs::read(dir.path().join("long1.csv")).unwrap();
    assert_eq!(one, fs::read(dir.path().join("long2.csv")).unwrap());
    assert_eq!(one, fs::read(dir.path().join("long3.csv")).unwrap());
    assert_eq!(
        fs::read(dir.path().join("long1-summary.csv")).unwrap(),
        fs::read(dir.path().join("long2-summary.csv")).unwrap()
    );
    // The per-run files, with the run column in front, in run order.
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "--out-dir",
            "each",
        ])
        .args(common)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let mut want = String::new();
    for name in ["upright", "heavy", "fine"] {
        let text = fs::read_to_string(dir.path().join("each").join(format!("{name}.csv"))).unwrap();
        let mut lines = text.lines();
        let head = lines.next().unwrap();
        if want.is_empty() {
            want = format!("run,{head}\n");
        }
        for line in lines {
            want += &format!("{name},{line}\n");
        }
    }
    assert_eq!(String::from_utf8(one).unwrap(), want);
    // Nothing but the outputs is left behind (no part files).
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "each",
            "long1-summary.csv",
            "long1.csv",
            "long2-summary.csv",
            "long2.csv",
            "long3-summary.csv",
            "long3.csv",
            "runs.csv"
        ]
    );
}

#[test]
fn a_failing_row_is_reported_and_the_others_complete() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("runs.csv"),
        "m1,r2,tau2,q1\n2.1,,,0.5\n-3,,,0.5\n2.1,0.9,,0.5\n2.1,,1e9,0.5\n1.5,,,1.0\n",
    )
    .unwrap();
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "--out-dir",
            "out",
        ])
        .args(["--method", "rk4", "--dt", "0.1", "--t-end", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stderr(&out);
    assert!(
        text.contains("3 of 5 runs failed (the others completed)"),
        "{text}"
    );
    assert!(
        text.contains("run run02 (runs.csv:3): not run: links[1].mass must be > 0 kg"),
        "{text}"
    );
    let summary = fs::read_to_string(dir.path().join("out/summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert!(
        lines[1].starts_with("run01,2,completed,,11,1,"),
        "{}",
        lines[1]
    );
    assert!(lines[2].starts_with("run02,3,rejected,"), "{}", lines[2]);
    // r2 = 0.9 beyond l2 = 0.4554: the centre of mass is off the link.
    assert!(
        lines[3].starts_with("run03,4,rejected,") && lines[3].contains("links[2].com"),
        "{}",
        lines[3]
    );
    // An enormous torque: the state overflows; the rows before are kept.
    assert!(lines[4].starts_with("run04,5,"), "{}", lines[4]);
    assert!(!lines[4].contains(",completed,"), "{}", lines[4]);
    assert!(
        lines[5].starts_with("run05,6,completed,,11,1,"),
        "{}",
        lines[5]
    );
    assert!(dir.path().join("out/run01.csv").exists());
    assert!(!dir.path().join("out/run02.csv").exists());
    assert!(dir.path().join("out/run05.csv").exists());
}

/// Runs a batch file that must be refused, returns stderr; nothing is written.
fn refused(batch: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("runs.csv"), batch).unwrap();
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "--out-dir",
            "out",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(!dir.path().join("out").exists());
    stderr(&out)
}

#[test]
fn bad_batch_files_are_refused_with_located_errors() {
    let e = refused("m1,mass3,q1\n1,2,3\n");
    assert!(
        e.contains("runs.csv:1:4: unknown column `mass3`; the columns are run, g, m1, l1"),
        "{e}"
    );
    let e = refused("q1,q1\n1,2\n");
    assert!(e.contains("runs.csv:1:4: column `q1` is repeated"), "{e}");
    let e = refused("q1, m2,t_end\n0.5,1,2\n0.5, heavy,2\n0.5,1,-1\n0.5,1\n");
    assert!(
        e.contains("runs.csv:3:6: column `m2`: `heavy` is not a number"),
        "{e}"
    );
    assert!(
        e.contains("runs.csv:4:7: column `t_end`: must be > 0, got `-1`"),
        "{e}"
    );
    assert!(
        e.contains("runs.csv:5: 2 cells; the header has 3 columns (q1,m2,t_end)"),
        "{e}"
    );
    let e = refused("run,q1\na,1\nA,2\n../x,3\n");
    assert!(
        e.contains("runs.csv:4:1: column `run`: `../x` cannot name a file"),
        "{e}"
    );
    assert!(
        e.contains("runs.csv:3: run `A` is named on line 2 already"),
        "{e}"
    );
    let e = refused("q1,rtol\n1,-5\n");
    assert!(
        e.contains("runs.csv:2:3: --rtol: must be > 0, got `-5`"),
        "{e}"
    );
    let e = refused("q1,\"q2\"\n1,2\n");
    assert!(
        e.contains("runs.csv:1:4: quoted cells are not supported"),
        "{e}"
    );
    let e = refused("# only a comment\n");
    assert!(e.contains("runs.csv: no header line"), "{e}");
    let e = refused("t_end,dt\n1e6,1e-6\n");
    assert!(
        e.contains("runs.csv:2:1: ") && e.contains("--max-rows"),
        "{e}"
    );
}

#[test]
fn batch_needs_a_destination_and_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("runs.csv"), "q1\n1\n").unwrap();
    let out = armdyn(dir.path())
        .args(["simulate", "two_link", "--batch", "runs.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--batch needs --out-dir DIR"),
        "{}",
        stderr(&out)
    );
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "missing.csv",
            "-o",
            "x.csv",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--batch missing.csv: "),
        "{}",
        stderr(&out)
    );
    let out = armdyn(dir.path())
        .args(["simulate", "two_link", "--out-dir", "d"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--batch"), "{}", stderr(&out));
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "-o",
            "x.csv",
            "--threads",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_summary_has_the_torques_work_and_cells_warn_as_the_options_do() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("runs.csv"),
        "run,q1,q2,tau1,tau2,rtol\nbare,180,0.5,0.5,-0.2,\npushed,1.0,0.5,0.5,-0.2,1e-100\n",
    )
    .unwrap();
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "two_link",
            "--batch",
            "runs.csv",
            "--out-dir",
            "out",
        ])
        .args(["--t-end", "1"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stderr(&out);
    // A bare 180 in a q cell is radians, with the warning `--q0 180` gives.
    assert!(
        text.contains(
            "warning: runs.csv:2:6: column `q1`: `180` has no unit and is read as 180 rad"
        ),
        "{text}"
    );
    // A tolerance below double precision is raised, and said so at its cell.
    assert!(
        text.contains(
            "warning: runs.csv:3:25: rtol 1e-100 is below what double precision can meet"
        ),
        "{text}"
    );
    let summary = fs::read_to_string(dir.path().join("out/summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for (line, name) in lines[1..].iter().zip(["bare", "pushed"]) {
        let cells: Vec<&str> = line.split(',').collect();
        let value = |c: &str| cells[col(c)].parse::<f64>().unwrap();
        // No damping: the torques' work is the energy gained, E(end) − E(0).
        let work = value("work");
        let gained = value("energy_final") - value("energy_initial");
        assert!(work.abs() > 0.01, "{name}: {line}");
        assert!(
            (work - gained).abs() < 1e-6,
            "{name}: W = {work}, ΔE = {gained}"
        );
        // τ·(q(end) − q(0)) from the run's own rows.
        let rows = fs::read_to_string(dir.path().join(format!("out/{name}.csv"))).unwrap();
        let row = |r: &str| -> Vec<f64> { r.split(',').map(|v| v.parse().unwrap()).collect() };
        let (first, last) = (
            row(rows.lines().nth(1).unwrap()),
            row(rows.lines().last().unwrap()),
        );
        let by_rows = 0.5 * (last[1] - first[1]) - 0.2 * (last[2] - first[2]);
        assert!(
            (work - by_rows).abs() < 1e-12,
            "{name}: {work} vs {by_rows}"
        );
    }
}

/// A spatial pendulum: one revolute joint about x, its centre of mass `r` below the axis,
/// inertia `i` about the centre of mass, gravity `g` down the z axis.
fn pendulum(m: f64, r: f64, i: f64, g: f64) -> String {
    format!(
        "name = \"pendulum\"\ngravity = [0.0, 0.0, -{g}]\nbase = \"base\"\n\n[[joints]]\n\
         name = \"hinge\"\ntype = \"revolute\"\naxis = [1, 0, 0]\n[joints.link]\n\
         name = \"bob\"\nmass = {m}\ncom = [0, 0, -{r}]\n\
         inertia = {{ ixx = {i}, iyy = {i}, izz = {i} }}\n"
    )
}

/// The rows of a run's CSV as numbers, with its header.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// Each row of a spatial batch is the single run of the model with that row's parameter values,
/// byte for byte (the chain compiled once, each row on its own values), for fixed-step RK4 and
/// the adaptive Dormand–Prince; the small swings follow the linear pendulum's closed form
/// `q(t) = q₀ cos ωt`, `ω² = m g r / (I + m r²)`, with each row's values, and a large swing
/// conserves `T + U`.
#[test]
fn spatial_runs_equal_the_single_runs_and_the_pendulum_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("pendulum.toml"),
        pendulum(1.0, 0.4, 0.05, 9.81),
    )
    .unwrap();
    // run, m1, c1z (the centre of mass lies at z = −r), I1xx = I1yy = I1zz, g, q1.
    let rows = [
        ("a", 2.0, 0.5, 0.1, 9.81, 1e-3),
        ("b", 0.5, 0.3, 0.02, 3.7, 1e-3),
        ("c", 1.0, 0.4, 0.05, 9.81, 1e-3),
        ("swing", 3.0, 0.25, 0.2, 9.81, 2.0),
    ];
    let mut file = String::from("run,m1,c1z,I1xx,I1yy,I1zz,g,q1\n");
    for (name, m, r, i, g, q) in rows {
        // Row c leaves the parameters to the model.
        if name == "c" {
            file += &format!("{name},,,,,,,{q}\n");
        } else {
            file += &format!("{name},{m},-{r},{i},{i},{i},{g},{q}\n");
        }
    }
    fs::write(dir.path().join("runs.csv"), file).unwrap();
    let t_end = 1.2;
    for method in ["rk4", "dopri5"] {
        let out = armdyn(dir.path())
            .args(["simulate", "pendulum.toml", "--batch", "runs.csv"])
            .args(["--out-dir", method, "--method", method, "--dt", "0.05"])
            .args(["--t-end", &t_end.to_string(), "--threads", "2"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let text = stderr(&out);
        assert!(text.contains("simulated 4 runs of pendulum"), "{text}");
        assert!(text.contains("4 completed, 0 failed"), "{text}");
        for (name, m, r, i, g, q) in rows {
            let model = dir.path().join(format!("{name}.toml"));
            fs::write(&model, pendulum(m, r, i, g)).unwrap();
            let single = dir.path().join(format!("{name}-{method}.csv"));
            let out = armdyn(dir.path())
                .args(["simulate", model.to_str().unwrap(), "--method", method])
                .args(["--dt", "0.05", "--t-end", &t_end.to_string()])
                .args(["--q0", &q.to_string(), "-o", single.to_str().unwrap()])
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", stderr(&out));
            let batch = dir.path().join(method).join(format!("{name}.csv"));
            assert_eq!(
                fs::read(&batch).unwrap(),
                fs::read(&single).unwrap(),
                "{method} run {name}"
            );
            let (head, table) = table(&batch);
            assert_eq!(head.last().map(String::as_str), Some("hand_z"));
            let col = |c: &str| head.iter().position(|h| h == c).unwrap();
            let (t, q1, total) = (col("t"), col("q1"), col("total"));
            assert_eq!(table.len(), 25, "{method} run {name}");
            if q < 0.01 {
                let omega = (m * g * r / (i + m * r * r)).sqrt();
                for row in &table {
                    let want = q * (omega * row[t]).cos();
                    // The nonlinearity is (q₀²/16) of the period, the integrator's error smaller.
                    assert!(
                        (row[q1] - want).abs() < 2e-3 * q,
                        "{method} run {name} at t = {}: {} vs {want}",
                        row[t],
                        row[q1]
                    );
                }
            } else {
                // The swing's energy m g r (1 − cos q₀) is kept to 1e-7 of itself.
                let energy = m * g * r * (1.0 - q.cos());
                for row in &table {
                    let drift = (row[total] - table[0][total]).abs();
                    assert!(drift < 1e-7 * energy, "{method} at t = {}: {drift}", row[t]);
                }
            }
        }
    }
}

/// The shipped UR5 (a DH table) in a batch: rows varying gravity and the start equal the
/// single runs of the model file with that gravity, whatever the number of threads.
#[test]
fn ur5_batch_rows_equal_single_runs() {
    let dir = tempfile::tempdir().unwrap();
    let model =
        fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/ur5.toml"))
            .unwrap();
    assert_eq!(model.matches("gravity = [0.0, 0.0, -9.81]").count(), 1);
    fs::write(
        dir.path().join("runs.csv"),
        "run,g,q2,qd3\nmoon,1.62,-0.5,0.3\nearth,,0.2,\n",
    )
    .unwrap();
    for threads in ["1", "2"] {
        let out = armdyn(dir.path())
            .args([
                "simulate",
                "ur5",
                "--batch",
                "runs.csv",
                "--out-dir",
                threads,
            ])
            .args(["--method", "rk4", "--t-end", "0.2", "--dt", "0.05"])
            .args(["--threads", threads])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    for (name, g, q0, qd0) in [
        ("moon", "1.62", "0,-0.5,0,0,0,0", "0,0,0.3,0,0,0"),
        ("earth", "9.81", "0,0.2,0,0,0,0", "0,0,0,0,0,0"),
    ] {
        let varied = model.replace(
            "gravity = [0.0, 0.0, -9.81]",
            &format!("gravity = [0.0, 0.0, -{g}]"),
        );
        let file = dir.path().join(format!("{name}.toml"));
        fs::write(&file, varied).unwrap();
        let single = dir.path().join(format!("{name}-single.csv"));
        let out = armdyn(dir.path())
            .args(["simulate", file.to_str().unwrap(), "--method", "rk4"])
            .args(["--t-end", "0.2", "--dt", "0.05", "--q0", q0, "--qd0", qd0])
            .args(["-o", single.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let single = fs::read(&single).unwrap();
        for threads in ["1", "2"] {
            let batch = fs::read(dir.path().join(threads).join(format!("{name}.csv"))).unwrap();
            assert_eq!(batch, single, "run {name} on {threads} threads");
        }
    }
}

/// A spatial batch's errors: an unknown or folded parameter names the valid ones at its
/// header cell; a row of the wrong length is located; a negative mass or inertia rejects its
/// run alone, naming the column and the field; a URDF chain runs like a model file.
#[test]
fn spatial_batch_errors_are_located() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("pendulum.toml"),
        pendulum(1.0, 0.4, 0.05, 9.81),
    )
    .unwrap();
    let batch = |file: &str| {
        fs::write(dir.path().join("runs.csv"), file).unwrap();
        armdyn(dir.path())
            .args([
                "simulate",
                "pendulum.toml",
                "--batch",
                "runs.csv",
                "-o",
                "long.csv",
            ])
            .args(["--t-end", "0.1", "--method", "rk4"])
            .output()
            .unwrap()
    };
    // c1x is 0 in the model: folded into the code, no parameter.
    let out = batch("q1,c1x\n0.1,0.2\n");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains(
            "runs.csv:1:4: unknown column `c1x`; the columns are run, g, m1, c1z, I1xx, I1yy, \
             I1zz, q1…q1"
        ),
        "{e}"
    );
    let out = batch("q1,m1\n0.1,2\n0.2\n");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains("runs.csv:3: 1 cells; the header has 2 columns (q1,m1)"),
        "{e}"
    );
    assert!(!dir.path().join("long.csv").exists());
    let out = batch("run,m1,I1yy\nok,2,\nlight,-2,\nflat,,-0.5\n");
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains("2 of 3 runs failed (the others completed)"),
        "{e}"
    );
    assert!(
        e.contains("run light (runs.csv:3): not run: m1 = -2: joints[1].link.mass"),
        "{e}"
    );
    assert!(
        e.contains("run flat (runs.csv:4): not run: I1yy = -0.5: joints[1].link.inertia"),
        "{e}"
    );
    let summary = fs::read_to_string(dir.path().join("long-summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert!(lines[1].starts_with("ok,2,completed,,11,0.1,"), "{summary}");
    assert!(lines[2].starts_with("light,3,rejected,"), "{summary}");
    assert!(lines[3].starts_with("flat,4,rejected,"), "{summary}");
    // --engine reference runs one simulation at a time.
    let out = armdyn(dir.path())
        .args([
            "simulate",
            "pendulum.toml",
            "--batch",
            "runs.csv",
            "-o",
            "x.csv",
        ])
        .args(["--engine", "reference"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--engine reference runs one"),
        "{}",
        stderr(&out)
    );
    // A URDF chain: the row equals the single run.
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../model/tests/data/scara.urdf");
    let urdf = urdf.to_str().unwrap();
    fs::write(dir.path().join("runs.csv"), "run,q1,q2\narm,0.3,-0.2\n").unwrap();
    let out = armdyn(dir.path())
        .args(["simulate", urdf, "--batch", "runs.csv", "--out-dir", "urdf"])
        .args(["--t-end", "0.1", "--method", "rk4"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let out = armdyn(dir.path())
        .args(["simulate", urdf, "--t-end", "0.1", "--method", "rk4"])
        .args(["--q0", "0.3,-0.2,0,0", "-o", "single.csv"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        fs::read(dir.path().join("urdf/arm.csv")).unwrap(),
        fs::read(dir.path().join("single.csv")).unwrap()
    );
}
