//! `armdyn import`: the written model file reads back to exactly the model the URDF means
//! (same joints, inertials and forward kinematics), it is written atomically, and every
//! refusal names the element and its line.

use std::path::{Path, PathBuf};

use armdyn_model::urdf::{Selection, import_file};
use armdyn_model::{AnyModel, SpatialModel};
use assert_cmd::Command;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn armdyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armdyn"))
}

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../model/tests/data")
        .join(file)
}

/// Runs `armdyn import` and returns (success, stdout, stderr).
fn import(args: &[&str]) -> (bool, String, String) {
    let out = armdyn()
        .arg("import")
        .args(args)
        .output()
        .expect("armdyn runs");
    (
        out.status.success(),
        String::from_utf8(out.stdout).expect("UTF-8"),
        String::from_utf8(out.stderr).expect("UTF-8"),
    )
}

/// (line, column) of the first occurrence of `needle` in `file`, 1-based.
fn position(file: &Path, needle: &str) -> (usize, usize) {
    let text = std::fs::read_to_string(file).unwrap();
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle} not in file"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |k| k + 1) + 1;
    (line, column)
}

#[test]
fn imported_files_read_back_to_the_same_model() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (file, tip) in [
        ("ur5.urdf", Some("tool0")),
        ("scara.urdf", None),
        ("panda.urdf", Some("panda_hand_tcp")),
    ] {
        let input = data(file);
        let output = dir.path().join(file.replace(".urdf", ".toml"));
        let mut args = vec![
            input.to_str().unwrap().to_string(),
            "-o".to_string(),
            output.to_str().unwrap().to_string(),
        ];
        if let Some(t) = tip {
            args.extend(["--tip".to_string(), t.to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stdout, stderr) = import(&args);
        assert!(ok, "{file}: {stderr}");
        assert!(stdout.is_empty(), "{file}: {stdout}");
        let want = import_file(
            &input,
            &Selection {
                root: None,
                tip: tip.map(String::from),
                ..Default::default()
            },
        )
        .unwrap()
        .model;
        // Exactly the same model, through the dispatching loader too.
        let back = SpatialModel::from_file(&output).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(back, want, "{file}");
        assert_eq!(
            AnyModel::from_file(&output).unwrap(),
            AnyModel::Spatial(want.clone())
        );
        let n = want.dof();
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            assert_eq!(back.tip_pose(&q), want.tip_pose(&q), "{file}");
            assert_eq!(back.forward_kinematics(&q), want.forward_kinematics(&q));
        }
        // The summary names the chain; without -o the file goes to standard output.
        assert!(
            stderr.contains(&format!("{}: {n} joints", want.name)),
            "{file}: {stderr}"
        );
        let (ok, stdout, _) = import(
            &args[..1]
                .iter()
                .chain(&args[3..])
                .copied()
                .collect::<Vec<_>>(),
        );
        assert!(ok);
        assert_eq!(stdout, std::fs::read_to_string(&output).unwrap(), "{file}");
    }
}

#[test]
fn help_says_what_gravity_a_urdf_gets() {
    let out = armdyn().args(["import", "--help"]).output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains("URDF has no gravity: the model gets (0, 0, −9.81) m/s²"),
        "{help}"
    );
    assert!(flat.contains("--tip"), "{help}");
}

#[test]
fn a_refused_import_leaves_the_output_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("ur5.toml");
    std::fs::write(&output, "# an earlier file\n").unwrap();
    let input = data("ur5.urdf");
    let (ok, _, stderr) = import(&[
        input.to_str().unwrap(),
        "--tip",
        "hand",
        "-o",
        output.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("tip link `hand` does not exist"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(&output).unwrap(),
        "# an earlier file\n"
    );
    let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(files.len(), 1, "temporary files left behind");
}

#[test]
fn refusals_name_the_element_and_its_line() {
    let ur5 = data("ur5.urdf");
    let panda = data("panda.urdf");
    let ur5_s = ur5.display().to_string();
    let panda_s = panda.display().to_string();
    let dir = tempfile::tempdir().unwrap();

    // A branching tree without --tip: at the link where it branches.
    let (line, column) = position(&ur5, "<link name=\"base_link\">");
    let (ok, _, err) = import(&[&ur5_s]);
    assert!(!ok);
    assert!(
        err.contains(&format!(
            "{ur5_s}:{line}:{column}: the tree branches at link `base_link`"
        )),
        "{err}"
    );
    assert!(err.contains("--tip LINK"), "{err}");

    // Unknown links.
    let (ok, _, err) = import(&[&ur5_s, "--tip", "hand"]);
    assert!(
        !ok && err.contains("tip link `hand` does not exist (links: `base_link`"),
        "{err}"
    );
    let (ok, _, err) = import(&[&ur5_s, "--root", "pedestal", "--tip", "tool0"]);
    assert!(
        !ok && err.contains("root link `pedestal` does not exist"),
        "{err}"
    );

    // The chain to a finger holds the mimic joint.
    let (line, column) = position(&panda, "<mimic");
    let (ok, _, err) = import(&[&panda_s, "--tip", "panda_rightfinger"]);
    assert!(!ok);
    assert!(
        err.contains(&format!(
            "{panda_s}:{line}:{column}: joint `panda_finger_joint2`: mimic joints are not supported"
        )),
        "{err}"
    );

    // Floating and planar joints, at their type attribute; a loop, at a joint in it.
    let scara = std::fs::read_to_string(data("scara.urdf")).unwrap();
    for (what, from, to, message) in [
        (
            "floating",
            "<joint name=\"elbow\" type=\"revolute\">",
            "<joint name=\"elbow\" type=\"floating\">",
            "joint `elbow`: floating joints are not supported",
        ),
        (
            "planar",
            "<joint name=\"elbow\" type=\"revolute\">",
            "<joint name=\"elbow\" type=\"planar\">",
            "joint `elbow`: planar joints are not supported",
        ),
        (
            "loop",
            "<joint name=\"shoulder\" type=\"revolute\">\n    <parent link=\"base_link\"/>",
            "<joint name=\"shoulder\" type=\"revolute\">\n    <parent link=\"arm2\"/>",
            "form a closed loop",
        ),
    ] {
        assert!(scara.contains(from), "{what}: {from}");
        let path = dir.path().join(format!("{what}.urdf"));
        std::fs::write(&path, scara.replace(from, to)).unwrap();
        let shown = path.display().to_string();
        let (ok, _, err) = import(&[&shown]);
        assert!(!ok, "{what}");
        let line = err
            .lines()
            .find(|l| l.contains(message))
            .unwrap_or_else(|| panic!("{what}: {err}"));
        // `armdyn: error: FILE:LINE:COLUMN: …`, at the joint's line.
        let rest = line
            .strip_prefix(&format!("armdyn: error: {shown}:"))
            .unwrap_or_else(|| panic!("{what}: {line}"));
        let at: usize = rest.split(':').next().unwrap().parse().unwrap();
        let want = if what == "loop" {
            position(&path, "<joint name=\"").0
        } else {
            position(&path, to).0
        };
        assert_eq!(at, want, "{what}: {line}");
    }

    // A file that is not there, and one that is not XML.
    let missing = dir.path().join("missing.urdf");
    let (ok, _, err) = import(&[missing.to_str().unwrap()]);
    assert!(!ok && err.contains("cannot read"), "{err}");
    let broken = dir.path().join("broken.urdf");
    std::fs::write(
        &broken,
        "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n",
    )
    .unwrap();
    let (ok, _, err) = import(&[broken.to_str().unwrap()]);
    assert!(
        !ok && err.contains(&format!("{}:3:", broken.display())),
        "{err}"
    );
    assert!(err.contains("XML syntax error"), "{err}");
}

#[test]
fn planar_commands_say_a_spatial_model_is_spatial() {
    // `optimize` (minimum torque change) takes planar arms only.
    let out = armdyn()
        .args(["optimize", "ur5", "--from", "0,0", "--to", "0.1,0.1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("`ur5` is a spatial model (6 joints in 3-D); this command takes planar arms"),
        "{err}"
    );
    // An unknown name lists the spatial models too.
    let out = armdyn().args(["simulate", "no_such_arm"]).output().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("uno_1989, human_arm, scara, puma560, ur5"),
        "{err}"
    );
}
