//! `[[muscles]]` in spatial model files: read with their chain, every mistake located, all at
//! once.

use armdyn_model::{
    AnyModel, MusclePathSpec, PointFrame, SpatialModel, SpatialMuscleModel, SpatialPathPoint,
};

const CHAIN: &str = r#"name = "arm"
[[joints]]
name = "shoulder"
type = "revolute"
axis = [0, -1, 0]
[joints.link]
name = "upper"
mass = 2
com = [0, 0, -0.15]
inertia = { ixx = 0.01, iyy = 0.01, izz = 0.002 }
[[joints]]
name = "elbow"
type = "revolute"
origin = { xyz = [0, 0, -0.3] }
axis = [0, -1, 0]
[joints.link]
name = "fore"
mass = 1
com = [0, 0, -0.12]
inertia = { ixx = 0.006, iyy = 0.006, izz = 0.001 }
[[joints]]
name = "wrist"
type = "fixed"
origin = { xyz = [0, 0, -0.27] }
[joints.link]
name = "hand"
mass = 0.4
com = [0, 0, -0.07]
inertia = { ixx = 0.001, iyy = 0.001, izz = 0.0005 }
"#;

const MUSCLE: &str = r#"
[[muscles]]
name = "flexor"
max_isometric_force = 600
optimal_fiber_length = 0.12
tendon_slack_length = 0.2
path = { points = [ { link = "ground", at = [0.02, 0.01, 0.03] },
                    { link = "upper", at = [0.02, 0, -0.2] },
                    { link = "hand", at = [0.01, 0, -0.05] } ] }
"#;

#[test]
fn points_are_kept_in_their_links_frames() {
    let src = format!("{CHAIN}{MUSCLE}");
    let m = SpatialMuscleModel::from_toml_str(&src, "arm.toml").unwrap();
    assert_eq!(m.model.dof(), 2);
    assert_eq!(m.muscles.len(), 1);
    let MusclePathSpec::SpatialPoints(points) = &m.muscles[0].path else {
        panic!("{:?}", m.muscles[0].path)
    };
    assert_eq!(
        points,
        &vec![
            SpatialPathPoint {
                frame: PointFrame::Ground,
                at: [0.02, 0.01, 0.03]
            },
            SpatialPathPoint {
                frame: PointFrame::Link(0),
                at: [0.02, 0.0, -0.2]
            },
            // The hand is the child of the third joint (fixed).
            SpatialPathPoint {
                frame: PointFrame::Link(2),
                at: [0.01, 0.0, -0.05]
            },
        ]
    );
    // The chain's own readers check the muscles and keep the chain.
    let chain = SpatialModel::from_toml_str(&src, "arm.toml").unwrap();
    assert_eq!(chain, m.model);
    assert!(matches!(
        AnyModel::from_toml_str(&src, "arm.toml").unwrap(),
        AnyModel::Spatial(c) if c == chain
    ));
    // The base's name means the ground.
    let base = src.replace("link = \"ground\"", "link = \"base\"");
    assert_eq!(
        SpatialMuscleModel::from_toml_str(&base, "arm.toml").unwrap(),
        m
    );
}

#[test]
fn every_mistake_is_located_at_once() {
    let bad = MUSCLE
        .replace("600", "-600")
        .replace(
            "\"upper\", at = [0.02, 0, -0.2]",
            "\"uper\", at = [0.02, -0.2]",
        )
        .replace("[0.01, 0, -0.05]", "[0.01, 0, nan]");
    let src = format!("{CHAIN}{bad}");
    let err = SpatialMuscleModel::from_toml_str(&src, "arm.toml").unwrap_err();
    let text = err.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(
        lines[0].starts_with("arm.toml:33:23: muscles[1].max_isometric_force must be > 0"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("arm.toml:37:30: muscles[1].path.points[2].link: no link named"),
        "{text}"
    );
    assert!(lines[1].contains("base, upper, fore, hand"), "{text}");
    assert!(
        lines[2].starts_with(
            "arm.toml:37:43: muscles[1].path.points[2].at needs three coordinates [x, y, z]"
        ),
        "{text}"
    );
    assert!(
        lines[3].starts_with("arm.toml:38:53: muscles[1].path.points[3].at[3]"),
        "{text}"
    );
    // The chain's reader reports the muscles' mistakes too.
    assert_eq!(
        SpatialModel::from_toml_str(&src, "arm.toml")
            .unwrap_err()
            .to_string(),
        text
    );
}

#[test]
fn skeleton_and_muscle_mistakes_come_together() {
    let src = format!("{CHAIN}{MUSCLE}")
        .replacen("mass = 2", "mass = -2", 1)
        .replace("[0.02, 0.01, 0.03]", "[0.02, 0.01]");
    let err = SpatialMuscleModel::from_toml_str(&src, "arm.toml").unwrap_err();
    let text = err.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(
        lines[0].starts_with("arm.toml:8:8: joints[1].link.mass"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("arm.toml:36:45: muscles[1].path.points[1].at needs three"),
        "{text}"
    );
}

#[test]
fn the_shipped_human_arm_has_six_muscles_in_its_links() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/human_arm.toml");
    let m = SpatialMuscleModel::from_file(&path).unwrap();
    let names: Vec<&str> = m.muscles.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]
    );
    // BRA: from the humerus (link of joint 3, shoulder_rotation) to the forearm (joint 4).
    let MusclePathSpec::SpatialPoints(bra) = &m.muscles[5].path else {
        panic!()
    };
    assert_eq!(bra[0].frame, PointFrame::Link(2));
    assert_eq!(bra[1].frame, PointFrame::Link(3));
    assert_eq!(m.muscles[0].max_isometric_force, 798.52);
}
