//! Muscle-driven arms beyond 3 planar links, 4 spatial joints and 8 muscles, whose muscles
//! are padded to 4, 8 or 16 inside the CLI: a 4-link planar arm with 7 muscles and a 7-joint
//! human arm with 12 muscles, in `armdyn muscles` (moment arms against central differences of
//! the lengths it prints) and `armdyn simulate --excitation` (the power balance on every row,
//! and the motion of 12 muscles in duplicated pairs equal to that of the 6 muscles with twice
//! the force, run unpadded).

use crate::common;

use std::path::Path;

use common::{Csv, contains, fails, ok};

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../models/{name}.toml")),
    )
    .unwrap()
}

/// The `[[muscles]]` of `text` (everything from the first one on) with every name suffixed
/// by `suffix`.
fn renamed_muscles(text: &str, suffix: &str) -> String {
    let muscles = &text[text.find("[[muscles]]").unwrap()..];
    muscles
        .lines()
        .map(|l| match l.strip_prefix("name = \"") {
            Some(rest) => format!("name = \"{}{suffix}\"", rest.trim_end_matches('"')),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The names of the `F_` columns of a run.
fn forces(csv: &Csv) -> Vec<String> {
    csv.names
        .iter()
        .filter_map(|n| n.strip_prefix("F_").map(str::to_string))
        .collect()
}

/// `r = −∂l/∂qⱼ` of every muscle equals the fourth-order central difference
/// `−(−l₊₂ + 8 l₊₁ − 8 l₋₁ + l₋₂) / 12h` of the lengths `armdyn muscles --format csv` prints
/// along joint `j`'s sweep, at every posture two steps from its ends.
fn moment_arms_match_differences(csv: &Csv, names: &[String], joints: usize, points: usize) {
    for j in 1..=joints {
        let rows: Vec<usize> = (0..csv.rows.len())
            .filter(|&r| csv.get(r, "joint") == j as f64)
            .collect();
        assert_eq!(rows.len(), points, "joint {j}");
        let q = |r: usize| csv.get(r, &format!("q{j}"));
        for w in rows.windows(5) {
            let h = q(w[1]) - q(w[0]);
            for m in names {
                let l = |r: usize| csv.get(r, &format!("l_{m}"));
                let fd = -(-l(w[4]) + 8.0 * l(w[3]) - 8.0 * l(w[1]) + l(w[0])) / (12.0 * h);
                let r = csv.get(w[2], &format!("r_{m}"));
                assert!(
                    (fd - r).abs() < 1e-7,
                    "joint {j} {m} at q = {}: r {r} vs −Δl/Δq {fd}",
                    q(w[2])
                );
            }
        }
    }
}

/// Every row keeps the power balance: the muscles' torques do the work the musculotendons
/// lose, `τ·q̇ = −Σ F l̇`.
fn power_balance(csv: &Csv, names: &[String], joints: usize) {
    for r in 0..csv.rows.len() {
        let joint: f64 = (1..=joints)
            .map(|j| csv.get(r, &format!("tau{j}")) * csv.get(r, &format!("qd{j}")))
            .sum();
        let muscle: f64 = names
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

/// arm26_paths with a hand and a finger (4 links) and a seventh muscle from the forearm over
/// the wrist to the hand: 7 muscles, padded to 8.
fn four_link_arm(dir: &Path) -> std::path::PathBuf {
    let text = shipped("arm26_paths");
    let first = text.find("[[muscles]]").unwrap();
    let links = "[[links]]\nname = \"hand\"\nmass = 0.45\nlength = 0.09\ncom = 0.05\n\
                 inertia = 0.0005\n\n[[links]]\nname = \"finger\"\nmass = 0.05\nlength = 0.06\n\
                 com = 0.03\ninertia = 0.00002\n\n";
    let wrist = "\n[[muscles]]\nname = \"FCR\"\nmax_isometric_force = 400\n\
                 optimal_fiber_length = 0.06\ntendon_slack_length = 0.2\n\
                 activation = \"thelen2003\"\n[muscles.path]\npoints = [\n\
                 { link = \"forearm\", at = [0.02, 0.015] },\n\
                 { link = \"forearm\", at = [0.22, 0.012] },\n\
                 { link = \"hand\", at = [0.03, 0.008] },\n]\n";
    let model = dir.join("four.toml");
    std::fs::write(
        &model,
        format!(
            "{}{links}{}{wrist}",
            &text[..first].replace("name = \"arm26_paths\"", "name = \"four\""),
            &text[first..]
        ),
    )
    .unwrap();
    model
}

#[test]
fn a_four_link_planar_arm_with_seven_muscles_runs() {
    let dir = tempfile::tempdir().unwrap();
    let model = four_link_arm(dir.path());
    let file = path_str(&model);
    let table = ok(&[
        "muscles",
        file,
        "--format",
        "csv",
        "--at",
        "0.3,1.2,0.2,0.1",
        "--range",
        "0:1,0.8:1.6,-0.3:0.3,-0.3:0.3",
        "--points",
        "41",
    ]);
    let csv = Csv::parse(&table.stdout);
    let names: Vec<String> = csv
        .names
        .iter()
        .filter_map(|n| n.strip_prefix("l_").map(str::to_string))
        .collect();
    assert_eq!(
        names,
        [
            "TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "FCR"
        ],
        "the model's muscles, no padding"
    );
    moment_arms_match_differences(&csv, &names, 4, 41);
    // Only FCR crosses the wrist (joint 3); nothing crosses joint 4.
    let at_wrist = |m: &str| csv.col(&format!("r_{m}"))[2 * 41 + 20];
    assert!(at_wrist("FCR").abs() > 1e-3, "{}", at_wrist("FCR"));
    for m in &names[..6] {
        assert_eq!(at_wrist(m), 0.0, "{m}");
        assert_eq!(csv.col(&format!("r_{m}"))[3 * 41 + 20], 0.0, "{m}");
    }
    let text = ok(&["muscles", file, "--at", "0.3,1.2,0.2,0.1"]).stdout;
    contains(&text, "FCR");
    assert!(!text.contains("padding"), "{text}");

    let out = dir.path().join("run.csv");
    let run = ok(&[
        "simulate",
        file,
        "--excitation",
        "0.05,0.05,0.05,0.4,0.4,0.3,0.5",
        "--q0",
        "0.3,1.2,0.2,0.1",
        "--t-end",
        "0.1",
        "--dt",
        "0.005",
        "--method",
        "dop853",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
        "-o",
        path_str(&out),
    ]);
    contains(&run.stderr, "simulated four with 7 muscles (rigid tendons");
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 21);
    assert_eq!(forces(&csv), names);
    power_balance(&csv, &names, 4);
    // FCR pulls the wrist into flexion against gravity's pull on the hand.
    assert!(csv.get(20, "qd3") != 0.0);
}

/// human_arm with a pronation joint and a two-axis wrist (7 movable joints), its six muscles
/// and a second copy of each (suffix `2`): 12 muscles, padded to 16.
fn seven_joint_arm(dir: &Path, doubled: bool) -> std::path::PathBuf {
    let text = shipped("human_arm");
    let wrist = "[[joints]]\nname = \"wrist\"\ntype = \"fixed\"\n";
    let at = text.find(wrist).unwrap();
    let joints = "[[joints]]\nname = \"pronation\"\ntype = \"continuous\"\naxis = [0, 0, 1]\n\
                  [joints.link]\nname = \"forearm_rot\"\n\n\
                  [[joints]]\nname = \"wrist_flexion\"\ntype = \"continuous\"\n\
                  axis = [0, -1, 0]\n";
    let rest = &text[at + wrist.len()..];
    // The origin and the hand follow as in the shipped file; a massless frame between the
    // two wrist axes.
    let (origin, hand) = rest.split_once("[joints.link]\n").unwrap();
    let skeleton = format!(
        "{}{joints}{origin}[joints.link]\nname = \"wrist_frame\"\n\n[[joints]]\n\
         name = \"wrist_deviation\"\ntype = \"continuous\"\naxis = [-1, 0, 0]\n\
         [joints.link]\n{}",
        &text[..at],
        &hand[..hand.find("[[muscles]]").unwrap()]
    );
    let mut model = skeleton.replace("name = \"human_arm\"", "name = \"arm7\"");
    model.push_str(&renamed_muscles(&text, ""));
    if doubled {
        model.push('\n');
        model.push_str(&renamed_muscles(&text, "2"));
    }
    let path = dir.join(if doubled { "arm7x2.toml" } else { "arm7.toml" });
    std::fs::write(&path, model).unwrap();
    path
}

#[test]
fn a_seven_joint_human_arm_with_twelve_muscles_runs() {
    let dir = tempfile::tempdir().unwrap();
    let model = seven_joint_arm(dir.path(), true);
    let file = path_str(&model);
    let table = ok(&[
        "muscles",
        file,
        "--format",
        "csv",
        "--at",
        "0.2,0.3,0.1,0.8,0.1,0.1,0.1",
        "--range",
        "0:0.4",
        "--points",
        "21",
    ]);
    let csv = Csv::parse(&table.stdout);
    let names: Vec<String> = csv
        .names
        .iter()
        .filter_map(|n| n.strip_prefix("l_").map(str::to_string))
        .collect();
    assert_eq!(names.len(), 12, "{names:?}");
    moment_arms_match_differences(&csv, &names, 7, 21);
    // No muscle crosses pronation or the wrist.
    for m in &names {
        for j in 5..=7 {
            assert_eq!(
                csv.col(&format!("r_{m}"))[(j - 1) * 21 + 10],
                0.0,
                "{m} joint {j}"
            );
        }
    }

    let out = dir.path().join("run.csv");
    let run = ok(&[
        "simulate",
        file,
        "--excitation",
        "0.3",
        "--q0",
        "0.2,0.3,0.1,0.8,0.1,0.1,0.1",
        "--t-end",
        "0.02",
        "--dt",
        "0.005",
        "--method",
        "dop853",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
        "-o",
        path_str(&out),
    ]);
    contains(&run.stderr, "simulated arm7 with 12 muscles (rigid tendons");
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 5);
    assert_eq!(forces(&csv), names);
    power_balance(&csv, &names, 7);
}

/// Twelve muscles in identical pairs (padded to 16) move the arm as the six with twice the
/// maximal force (unpadded, human_arm's four joints): the same motion, and each pair's forces
/// sum to the single muscle's.
#[test]
fn twelve_paired_muscles_move_as_six_with_twice_the_force() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("human_arm");
    let skeleton = &text[..text.find("[[muscles]]").unwrap()];
    let six = renamed_muscles(&text, "");
    let mut doubled = String::new();
    for line in six.lines() {
        match line.strip_prefix("max_isometric_force = ") {
            Some(v) => {
                let f: f64 = v.split('#').next().unwrap().trim().parse().unwrap();
                doubled.push_str(&format!("max_isometric_force = {}\n", 2.0 * f));
            }
            None => {
                doubled.push_str(line);
                doubled.push('\n');
            }
        }
    }
    let strong = dir.path().join("strong.toml");
    std::fs::write(&strong, format!("{skeleton}{doubled}")).unwrap();
    let pairs = dir.path().join("pairs.toml");
    std::fs::write(
        &pairs,
        format!("{skeleton}{six}\n{}", renamed_muscles(&text, "2")),
    )
    .unwrap();
    let run = |model: &Path, excitation: &str, name: &str| {
        let out = dir.path().join(name);
        ok(&[
            "simulate",
            path_str(model),
            "--excitation",
            excitation,
            "--q0",
            "0.2,0.3,0.1,0.5",
            "--t-end",
            "0.05",
            "--dt",
            "0.01",
            "--method",
            "dop853",
            "--rtol",
            "1e-11",
            "--atol",
            "1e-11",
            "-o",
            path_str(&out),
        ]);
        Csv::read(&out)
    };
    let e = "0.05,0.05,0.05,0.6,0.6,0.3";
    let (a, b) = (
        run(&strong, e, "strong.csv"),
        run(&pairs, &format!("{e},{e}"), "pairs.csv"),
    );
    assert_eq!(a.rows.len(), 6);
    assert_eq!(b.rows.len(), 6);
    // The motion is not trivial: the elbow flexes.
    assert!(a.get(5, "q4") - a.get(0, "q4") > 1e-3, "{}", a.get(5, "q4"));
    for r in 0..6 {
        for j in 1..=4 {
            for p in ["q", "qd", "tau"] {
                let c = format!("{p}{j}");
                let (x, y) = (a.get(r, &c), b.get(r, &c));
                assert!(
                    (x - y).abs() < 1e-7 * (1.0 + x.abs()),
                    "row {r} {c}: {x} vs {y}"
                );
            }
        }
        for m in ["TRIlong", "BIClong", "BRA"] {
            let single = a.get(r, &format!("F_{m}"));
            let pair = b.get(r, &format!("F_{m}")) + b.get(r, &format!("F_{m}2"));
            assert!(
                (single - pair).abs() < 1e-6 * (1.0 + single.abs()),
                "row {r} {m}: {single} vs {pair}"
            );
        }
    }
}

/// Beyond the limits: 7 planar links, 8 spatial joints or 17 muscles, refused before any
/// work, naming the file, the size and the limit.
#[test]
fn muscle_models_beyond_the_limits_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("seven.toml");
    let link = "[[links]]\nmass = 1.0\nlength = 0.3\nshape = \"rod\"\n";
    std::fs::write(
        &model,
        format!(
            "name = \"seven\"\ngravity = 0\n{}[[muscles]]\nname = \"flexor\"\n\
             max_isometric_force = 800\noptimal_fiber_length = 0.125\n\
             tendon_slack_length = 0.1875\n\
             path = {{ constant = {{ length = 0.3125, moment_arms = [0.03, 0.02, 0.01, 0.01, \
             0.0, 0.0, 0.0] }} }}\n",
            link.repeat(7)
        ),
    )
    .unwrap();
    let file = path_str(&model);
    for args in [
        vec!["muscles", file],
        vec!["simulate", file, "--excitation", "0.2", "--t-end", "0.1"],
    ] {
        let e = fails(&args, 2);
        contains(
            &e,
            &format!("{file}: model `seven` has 7 links and 1 muscle;"),
        );
        contains(&e, "for up to 6 links and 16 muscles");
    }
    let text = shipped("human_arm");
    let mut many = text.clone();
    for s in ["2", "3"] {
        many.push('\n');
        many.push_str(&renamed_muscles(&text, s));
    }
    let model = dir.path().join("many.toml");
    std::fs::write(&model, many).unwrap();
    let file = path_str(&model);
    let e = fails(
        &["simulate", file, "--excitation", "0.2", "--t-end", "0.1"],
        2,
    );
    contains(
        &e,
        &format!("{file}: model `human_arm` has 4 movable joints and 18 muscles;"),
    );
    contains(&e, "up to 16 muscles");
}

/// Static optimization on the padded 4-link arm (7 muscles, padded to 8): at every row of a
/// planned motion the muscles' torques and the reserves add up to the inverse-dynamics torques,
/// the activations are in [0, 1] and only the model's muscles are written; no muscle crosses
/// joint 4, so its reserve carries its whole torque.
#[test]
fn static_optimization_runs_on_a_padded_arm() {
    let dir = tempfile::tempdir().unwrap();
    let model = four_link_arm(dir.path());
    let file = path_str(&model);
    let (plan, out) = (dir.path().join("plan.csv"), dir.path().join("so.csv"));
    ok(&[
        "plan",
        file,
        "--from",
        "0.3,1.2,0.2,0.1",
        "--to",
        "0.6,1.5,0.1,0.0",
        "--duration",
        "0.3",
        "--dt",
        "0.03",
        "-o",
        path_str(&plan),
    ]);
    let run = ok(&[
        "inverse",
        file,
        "--motion",
        path_str(&plan),
        "--derivatives",
        "recorded",
        "--muscles",
        "-o",
        path_str(&out),
    ]);
    contains(&run.stderr, "static optimization of four: 11 rows");
    let csv = Csv::read(&out);
    let activations: Vec<&String> = csv.names.iter().filter(|n| n.starts_with("a_")).collect();
    assert_eq!(activations.len(), 7, "{activations:?}");
    for r in 0..csv.rows.len() {
        for j in 1..=4 {
            let tau = csv.get(r, &format!("tau{j}"));
            let sum = csv.get(r, &format!("muscle_tau{j}")) + csv.get(r, &format!("reserve{j}"));
            assert!(
                (tau - sum).abs() < 1e-6 * (1.0 + tau.abs()),
                "row {r} joint {j}: τ {tau} vs muscles + reserve {sum}"
            );
        }
        assert_eq!(csv.get(r, "muscle_tau4"), 0.0, "row {r}");
        for a in &activations {
            let v = csv.get(r, a);
            assert!((0.0..=1.0).contains(&v), "row {r} {a} = {v}");
        }
    }
}
