//! URDF import: real arms (UR5, SCARA) against their closed-form and DH
//! kinematics, fixed-joint merging against a hand computation, the TOML
//! round trip, and one bad file per refusal with its message and line.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::path::PathBuf;

use armdyn_model::dh::{DhConvention, DhRow, DhTable};
use armdyn_model::urdf::{Selection, SideBranches, import, import_file, to_toml};
use armdyn_model::{AnyModel, JointType, Limits, SpatialLink, SpatialModel};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file)
}

fn select(tip: &str) -> Selection {
    Selection {
        root: None,
        tip: Some(tip.into()),
        ..Default::default()
    }
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

/// The UR5's DH table (standard convention) as Universal Robots publish it.
fn ur5_dh() -> DhTable {
    let a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    DhTable {
        convention: DhConvention::Standard,
        rows: (0..6)
            .map(|i| DhRow {
                name: format!("j{i}"),
                joint: JointType::Revolute,
                a: a[i],
                alpha: alpha[i],
                d: d[i],
                theta: 0.0,
                damping: 0.0,
                limits: Limits::default(),
                link: SpatialLink::massless(format!("l{i}")),
            })
            .collect(),
    }
}

#[test]
#[allow(clippy::approx_constant)]
fn ur5_matches_its_dh_table() {
    let loaded = import_file(&data("ur5.urdf"), &select("tool0")).unwrap();
    let m = &loaded.model;
    assert_eq!(m.name, "ur5");
    assert_eq!(m.base, "base_link");
    assert_eq!(m.dof(), 6);
    assert_eq!(m.gravity, [0.0, 0.0, -9.81]);
    let names: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    let masses: Vec<f64> = m.joints.iter().map(|j| j.link.mass).collect();
    assert_eq!(masses, [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879]);
    // The file's π is 3.14159265: its quarter turns are exact all the same.
    for j in &m.joints {
        assert!(
            j.origin.is_exact_quarter_turn(),
            "{}: {:?}",
            j.name,
            j.origin
        );
    }
    assert!(m.tip.is_exact_quarter_turn());
    assert_eq!(
        m.joints[0].limits,
        Limits {
            // 2π with the file's π = 3.14159265.
            lower: Some(-2.0 * 3.14159265),
            upper: Some(2.0 * 3.14159265),
            velocity: Some(3.15),
            effort: Some(150.0)
        }
    );
    // The massless tool frame is noted, nothing else on the chain.
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.message == "link `tool0` has no <inertial>; treated as a massless frame"),
        "{:?}",
        loaded.notes
    );

    // The URDF's `base` frame is base_link turned by −π about z, and tool0
    // is the controller's tool frame: base → tool0 is the DH product.
    let to_base = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
    );
    let dh = ur5_dh();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..100 {
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-PI..PI)).collect();
        let urdf = to_base * m.tip_pose(&q);
        let table = dh.frames(&q)[5];
        let d = (urdf.to_homogeneous() - table.to_homogeneous()).abs().max();
        assert!(d < 1e-9, "q = {q:?}: differ by {d:e}\n{urdf}\n{table}");
    }
}

#[test]
fn ur5_tree_needs_a_tip() {
    let err = import_file(&data("ur5.urdf"), &Selection::default()).unwrap_err();
    assert_eq!(err.problems.len(), 1);
    let p = &err.problems[0];
    assert!(
        p.message
            .starts_with("the tree branches at link `base_link`; choose the chain's end"),
        "{}",
        p.message
    );
    assert!(p.message.contains("`tool0`") && p.message.contains("`ee_link`"));
    assert_eq!(p.line, 14, "{p}");
    // With ee_link as the tip, the tip frame is turned by π/2 about z.
    let ee = import_file(&data("ur5.urdf"), &select("ee_link"))
        .unwrap()
        .model;
    let tool0 = import_file(&data("ur5.urdf"), &select("tool0"))
        .unwrap()
        .model;
    assert_eq!(ee.joints, tool0.joints);
    assert_eq!(ee.tip.xyz, [0.0, 0.0823, 0.0]);
    assert_eq!(ee.tip.quarter_turns(), [Some(0), Some(0), Some(1)]);
    // A root below the arm gives the rest of the chain.
    let lower = import_file(
        &data("ur5.urdf"),
        &Selection {
            root: Some("forearm_link".into()),
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    // A root that does not exist, and a tip that is not below the root.
    let err = import_file(
        &data("ur5.urdf"),
        &Selection {
            root: Some("pedestal".into()),
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        err.problems[0].message.starts_with(
            "root link `pedestal` does not exist (links: `base_link`, `shoulder_link`"
        ),
        "{err}"
    );
    let err = import_file(
        &data("ur5.urdf"),
        &Selection {
            root: Some("forearm_link".into()),
            tip: Some("shoulder_link".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err.problems[0].message,
        "tip link `shoulder_link` does not lie below the root link `forearm_link`"
    );
    assert_eq!(err.problems[0].line, 42);
    assert_eq!(lower.base, "forearm_link");
    assert_eq!(lower.dof(), 3);
    assert_eq!(lower.joints[..], tool0.joints[3..]);
}

#[test]
fn scara_matches_its_closed_form() {
    let loaded = import_file(&data("scara.urdf"), &Selection::default()).unwrap();
    let m = &loaded.model;
    assert_eq!(m.dof(), 4);
    let kinds: Vec<JointType> = m.joints.iter().map(|j| j.kind).collect();
    use JointType::{Prismatic, Revolute};
    assert_eq!(kinds, [Revolute, Revolute, Prismatic, Revolute]);
    assert_eq!(m.joints[2].damping, 5.0);
    assert_eq!(m.joints[2].limits.upper, Some(0.15));
    // arm2's cylinder, given along its inertial z, lies along the link's x.
    let i = m.joints[1].link.inertia;
    close(i.ixx, 0.0024, 1e-18, "arm2 ixx");
    close(i.iyy, 0.0237, 1e-18, "arm2 iyy");
    close(i.izz, 0.0237, 1e-18, "arm2 izz");
    assert_eq!(m.joints[1].link.com, [0.14, 0.0, 0.0]);
    // Flange (0.3 kg at z = −0.01) and gripper (0.5 kg at z = −0.07 in the
    // flange frame, turned by π about x) merge into one body.
    let f = &m.joints[3].link;
    assert_eq!(f.name, "flange");
    close(f.mass, 0.8, 1e-15, "flange mass");
    let zc = (0.3 * -0.01 + 0.5 * -0.07) / 0.8;
    close(f.com[2], zc, 1e-15, "flange com");
    let izz = 0.0003 + 0.0002;
    let ixx = 0.0002 + 0.3 * (zc + 0.01).powi(2) + 0.0004 + 0.5 * (zc + 0.07).powi(2);
    close(f.inertia.izz, izz, 1e-17, "flange izz");
    close(f.inertia.ixx, ixx, 1e-17, "flange ixx");
    close(f.inertia.iyy, ixx, 1e-17, "flange iyy");
    // The tcp is 0.1 m below the flange, z pointing down.
    assert_eq!(m.tip.xyz, [0.0, 0.0, -0.1]);
    assert_eq!(m.tip.quarter_turns(), [Some(2), Some(0), Some(0)]);

    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..100 {
        let q = [
            rng.random_range(-2.6..2.6),
            rng.random_range(-2.6..2.6),
            rng.random_range(0.0..0.15),
            rng.random_range(-PI..PI),
        ];
        let tip = m.tip_pose(&q);
        let (a1, a2) = (0.325, 0.275);
        let p = tip.translation.vector;
        close(p.x, a1 * q[0].cos() + a2 * (q[0] + q[1]).cos(), 1e-14, "x");
        close(p.y, a1 * q[0].sin() + a2 * (q[0] + q[1]).sin(), 1e-14, "y");
        close(p.z, 0.4 - q[2] - 0.05 - 0.1, 1e-14, "z");
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0] + q[1] - q[3])
            * Rotation3::from_axis_angle(&Vector3::x_axis(), PI);
        let got = tip.rotation.to_rotation_matrix();
        assert!((got.matrix() - r.matrix()).abs().max() < 1e-14);
        // The quill's centre of mass rides 0.1 m above its joint frame.
        let quill = m.forward_kinematics(&q)[2] * Point3::from(m.joints[2].link.com);
        close(quill.z, 0.4 - q[2] + 0.1, 1e-14, "quill com");
    }
}

#[test]
fn fixed_joint_merge_by_hand() {
    // Parent: 2 kg at its origin, diag(0.01, 0.02, 0.03). Child, fixed at
    // (0, 0, 0.5) turned by π/2 about z: 1 kg at (0.1, 0, 0) of its own
    // frame, diag(0.004, 0.005, 0.006) with ixy = 0.001.
    let urdf = r#"<robot name="merge">
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="parent"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="parent">
    <inertial><mass value="2"/><inertia ixx="0.01" iyy="0.02" izz="0.03"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="parent"/><child link="child"/>
    <origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="child">
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="0.004" iyy="0.005" izz="0.006" ixy="0.001" ixz="0" iyz="0"/></inertial>
  </link>
</robot>"#;
    let m = import(urdf, "merge.urdf", &Selection::default())
        .unwrap()
        .model;
    assert_eq!(m.joints.len(), 1);
    let l = &m.joints[0].link;
    // By hand: the child's centre of mass in the parent frame is
    // (0, 0, 0.5) + Rz(π/2)(0.1, 0, 0) = (0, 0.1, 0.5); the sum is 3 kg at
    // (0, 1/30, 1/6). Offsets from it: parent d₁ = (0, −1/30, −1/6),
    // child d₂ = (0, 1/15, 1/3); |d₁|² = 26/900, |d₂|² = 26/225.
    // Rz(π/2) swaps the child's ixx and iyy and negates ixy.
    assert_eq!(l.mass, 3.0);
    close(l.com[0], 0.0, 1e-17, "com x");
    close(l.com[1], 1.0 / 30.0, 1e-16, "com y");
    close(l.com[2], 1.0 / 6.0, 1e-16, "com z");
    let i = l.inertia;
    // Ixx = 0.01 + 2·26/900 + 0.005 + 26/225
    close(i.ixx, 0.015 + 156.0 / 900.0, 1e-15, "ixx");
    // Iyy = 0.02 + 2·(26 − 1)/900 + 0.004 + (26 − 1)/225
    close(i.iyy, 0.024 + 50.0 / 900.0 + 25.0 / 225.0, 1e-15, "iyy");
    // Izz = 0.03 + 2·(26 − 25)/900 + 0.006 + (26 − 25)/225
    close(i.izz, 0.036 + 2.0 / 900.0 + 1.0 / 225.0, 1e-15, "izz");
    close(i.ixy, -0.001, 1e-17, "ixy");
    close(i.ixz, 0.0, 1e-17, "ixz");
    // Iyz = −2·(1/30)(1/6) − (1/15)(1/3) = −1/30
    close(i.iyz, -1.0 / 30.0, 1e-15, "iyz");
    assert_eq!(m.tip.xyz, [0.0, 0.0, 0.5]);
    assert_eq!(m.tip.quarter_turns(), [Some(0), Some(0), Some(1)]);
}

/// Craig's (modified) DH transform of one row: `Rx(α) · Tx(a) · Rz(θ) · Tz(d)`.
fn craig(a: f64, alpha: f64, d: f64, theta: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::x() * alpha)
        * Isometry3::translation(a, 0.0, 0.0)
        * Isometry3::rotation(Vector3::z() * theta)
        * Isometry3::translation(0.0, 0.0, d)
}

/// The Panda's flange (panda_link8) by the modified DH table Franka publish
/// (a, d, α per joint, then the flange's d = 0.107).
fn panda_flange(q: &[f64]) -> Isometry3<f64> {
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
    ];
    let mut t = Isometry3::identity();
    for i in 0..7 {
        t *= craig(a[i], alpha[i], d[i], q[i]);
    }
    t * Isometry3::translation(0.0, 0.0, 0.107)
}

#[test]
fn panda_matches_its_dh_table() {
    // The link inertials of the file (link 1 … 7) and the hand's.
    let link_masses = [
        4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522,
    ];
    let hand = 0.73;
    let finger = 0.015;

    // To the flange: the hand hangs off it on a fixed joint (rigid payload),
    // the fingers behind prismatic joints (locked at 0 by default).
    let flange = import_file(&data("panda.urdf"), &select("panda_link8")).unwrap();
    let m = &flange.model;
    assert_eq!(m.name, "panda");
    assert_eq!(m.base, "panda_link0");
    assert_eq!(m.dof(), 7);
    assert!(m.joints.iter().all(|j| j.kind == JointType::Revolute));
    assert!(m.joints.iter().all(|j| j.axis == [0.0, 0.0, 1.0]));
    let masses: Vec<f64> = m.joints.iter().map(|j| j.link.mass).collect();
    assert_eq!(masses[..6], link_masses[..6]);
    close(
        masses[6],
        link_masses[6] + hand + 2.0 * finger,
        1e-15,
        "link 7 + hand + fingers",
    );
    assert_eq!(m.joints[0].link.com, [0.003875, 0.002081, -0.04762]);
    assert_eq!(m.joints[3].link.inertia.ixy, 0.007796);
    assert_eq!(m.joints[0].damping, 0.003);
    assert_eq!(m.joints[3].limits.upper, Some(-0.0698));
    assert_eq!(m.validate(), Ok(()));
    let notes: Vec<String> = flange.notes.iter().map(|n| n.message.clone()).collect();
    for note in [
        "link `panda_link0` is the fixed base: its <inertial> does not enter the dynamics",
        "link `panda_link8` has mass 0 and a zero inertia; treated as a massless frame",
        "link `panda_hand` (0.73 kg) hangs off the chain through fixed joints: merged into the chain as rigid payload",
        "joints `panda_finger_joint1`, `panda_finger_joint2` off the chain are locked at q = 0, links `panda_leftfinger`, `panda_rightfinger` (0.03 kg) merged into the chain as rigid payload (`--side-branches drop` leaves them out)",
    ] {
        assert!(notes.contains(&note.to_string()), "{note}\n{notes:?}");
    }
    // The same chain to the tool centre point: the same links (link 7's
    // payload summed in another order).
    let tcp = import_file(&data("panda.urdf"), &select("panda_hand_tcp")).unwrap();
    assert_eq!(tcp.model.joints[..6], m.joints[..6]);
    let (a, b) = (&tcp.model.joints[6].link, &m.joints[6].link);
    close(a.mass, b.mass, 1e-15, "link 7 mass");
    for k in 0..3 {
        close(a.com[k], b.com[k], 1e-15, "link 7 com");
    }
    for (x, y) in a.inertia.values().iter().zip(b.inertia.values()) {
        close(*x, y, 1e-15, "link 7 inertia");
    }

    // With the finger joints' branches dropped: the hand alone is merged
    // into link 7.
    let dropped = import_file(
        &data("panda.urdf"),
        &Selection {
            side_branches: SideBranches::Drop,
            ..select("panda_hand_tcp")
        },
    )
    .unwrap();
    let notes: Vec<String> = dropped.notes.iter().map(|n| n.message.clone()).collect();
    let note = "joints `panda_finger_joint1`, `panda_finger_joint2` off the chain and what hangs behind them are not imported (`--side-branches drop`): the mass of links `panda_leftfinger`, `panda_rightfinger` (0.03 kg) is left out";
    assert!(notes.contains(&note.to_string()), "{notes:?}");
    let t = &dropped.model;
    assert_eq!(t.dof(), 7);
    assert_eq!(t.joints[..6], m.joints[..6]);
    let l7 = &t.joints[6].link;
    close(l7.mass, link_masses[6] + hand, 1e-15, "link 7 + hand");
    let total: f64 = t.joints.iter().map(|j| j.link.mass).sum();
    close(
        total,
        link_masses.iter().sum::<f64>() + hand,
        1e-14,
        "total mass",
    );
    // The hand's centre of mass (−0.01, 0, 0.03) in its frame, which is
    // link 7's moved by 0.107 along z and turned by −π/4 about z.
    let (c, s) = ((-FRAC_PI_4).cos(), (-FRAC_PI_4).sin());
    let ch = [-0.01 * c, -0.01 * s, 0.107 + 0.03];
    let c7 = [1.0517e-02, -4.252e-03, 6.1597e-02];
    for k in 0..3 {
        close(
            l7.com[k],
            (link_masses[6] * c7[k] + hand * ch[k]) / (link_masses[6] + hand),
            1e-15,
            "link 7 com",
        );
    }
    assert!(l7.inertia.check().is_ok());

    // Zero posture: the flange 0.088 m ahead of the base and 0.926 m up,
    // pointing down.
    let zero = [0.0; 7];
    let p0 = m.tip_pose(&zero);
    close(p0.translation.x, 0.088, 1e-15, "x at 0");
    close(p0.translation.y, 0.0, 1e-15, "y at 0");
    close(
        p0.translation.z,
        0.333 + 0.316 + 0.384 - 0.107,
        1e-15,
        "z at 0",
    );
    let down = p0.rotation * Vector3::z();
    assert!((down + Vector3::z()).norm() < 1e-15, "{down}");

    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..100 {
        let q: Vec<f64> = (0..7).map(|_| rng.random_range(-PI..PI)).collect();
        let want = panda_flange(&q);
        for (got, tail) in [
            (m.tip_pose(&q), Isometry3::identity()),
            (
                t.tip_pose(&q),
                Isometry3::rotation(Vector3::z() * -FRAC_PI_4)
                    * Isometry3::translation(0.0, 0.0, 0.1034),
            ),
        ] {
            let want = want * tail;
            let d = (got.to_homogeneous() - want.to_homogeneous()).abs().max();
            assert!(d < 1e-14, "q = {q:?}: differ by {d:e}");
        }
    }

    // Without a tip the tree branches at the hand.
    let err = import_file(&data("panda.urdf"), &Selection::default()).unwrap_err();
    assert!(
        err.problems[0]
            .message
            .starts_with("the tree branches at link `panda_hand`"),
        "{err}"
    );
    // The chain to a finger holds the mimic joint.
    let err = import_file(&data("panda.urdf"), &select("panda_rightfinger")).unwrap_err();
    assert!(
        err.problems.iter().any(|p| p.message
            == "joint `panda_finger_joint2`: mimic joints are not supported (every joint of the chain has its own coordinate)"),
        "{err}"
    );
}

#[test]
fn imports_round_trip_through_toml() {
    for (file, tip) in [
        ("ur5.urdf", Some("tool0")),
        ("scara.urdf", None),
        ("panda.urdf", Some("panda_hand_tcp")),
    ] {
        let selection = Selection {
            root: None,
            tip: tip.map(String::from),
            ..Default::default()
        };
        let loaded = import_file(&data(file), &selection).unwrap();
        assert_eq!(loaded.model.validate(), Ok(()));
        let text = to_toml(&loaded, file);
        assert!(
            text.starts_with(&format!("# Imported from {file}")),
            "{text}"
        );
        let back = SpatialModel::from_toml_str(&text, "imported.toml")
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, loaded.model);
        assert_eq!(
            AnyModel::from_toml_str(&text, "imported.toml"),
            Ok(AnyModel::Spatial(back))
        );
    }
    // AnyModel reads .urdf files directly.
    let any = AnyModel::from_file(&data("scara.urdf")).unwrap();
    assert_eq!(any.to_spatial().dof(), 4);
}

#[test]
fn names_become_identifiers() {
    let urdf = r#"<robot name="my-robot">
  <link name="base link"/>
  <joint name="1st" type="continuous"><parent link="base link"/><child link="arm"/></joint>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
</robot>"#;
    let loaded = import(urdf, "r.urdf", &Selection::default()).unwrap();
    let m = &loaded.model;
    assert_eq!(m.name, "my_robot");
    assert_eq!(m.base, "base_link");
    assert_eq!(m.joints[0].name, "_1st");
    // The default axis is x.
    assert_eq!(m.joints[0].axis, [1.0, 0.0, 0.0]);
    assert_eq!(m.validate(), Ok(()));
    let notes: Vec<String> = loaded.notes.iter().map(|n| n.to_string()).collect();
    assert!(
        notes.contains(
            &"3:3: joint `1st` is called `_1st` in the model (names are identifiers)".to_string()
        ),
        "{notes:?}"
    );
}

const TEMPLATE: &str = r#"<robot name="t">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <link name="a">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="a"/>
    <child link="b"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="b">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001"/>
    </inertial>
  </link>
</robot>
"#;

#[test]
fn the_template_imports() {
    let m = import(TEMPLATE, "t.urdf", &Selection::default())
        .unwrap()
        .model;
    assert_eq!(m.dof(), 2);
}

/// (what, replace this, with this, tip, expected line, message substring)
type BadCase = (
    &'static str,
    &'static str,
    &'static str,
    Option<&'static str>,
    usize,
    &'static str,
);

const BAD: &[BadCase] = &[
    (
        "XML syntax error",
        "</joint>\n  <link name=\"a\">",
        "\n  <link name=\"a\">",
        None,
        28,
        "XML syntax error",
    ),
    (
        "not a robot",
        "robot",
        "model",
        None,
        1,
        "the root element is <model>, not <robot>: not a URDF file",
    ),
    (
        "mimic joint",
        "<axis xyz=\"1 0 0\"/>",
        "<axis xyz=\"1 0 0\"/>\n    <mimic joint=\"j1\"/>",
        None,
        21,
        "joint `j2`: mimic joints are not supported",
    ),
    (
        "floating joint",
        "type=\"prismatic\"",
        "type=\"floating\"",
        None,
        17,
        "joint `j2`: floating joints are not supported",
    ),
    (
        "planar joint",
        "type=\"revolute\"",
        "type=\"planar\"",
        None,
        3,
        "joint `j1`: planar joints are not supported",
    ),
    (
        "unknown joint type",
        "type=\"revolute\"",
        "type=\"spherical\"",
        None,
        3,
        "joint `j1`: unknown joint type \"spherical\"",
    ),
    (
        "a link with two parents",
        "<parent link=\"a\"/>",
        "<parent link=\"base\"/>\n    <child link=\"a\"/>\n  </joint>\n  <joint name=\"j3\" type=\"fixed\">\n    <parent link=\"a\"/>",
        None,
        17,
        "link `a` has two parents: joint `j1` (line 3) and joint `j2`; closed loops are not supported",
    ),
    (
        "a loop",
        "<parent link=\"base\"/>",
        "<parent link=\"b\"/>",
        None,
        3,
        "joints `j1`, `j2` form a closed loop",
    ),
    (
        "zero mass",
        "<mass value=\"1.5\"/>",
        "<mass value=\"0\"/>",
        None,
        13,
        "link `a`: mass must be > 0 kg, got 0",
    ),
    (
        "negative mass",
        "<mass value=\"0.5\"/>",
        "<mass value=\"-0.5\"/>",
        None,
        24,
        "link `b`: mass must be > 0 kg, got -0.5",
    ),
    (
        "inertial without mass",
        "<mass value=\"0.5\"/>",
        "",
        None,
        23,
        "link `b`: <inertial> has no <mass>",
    ),
    (
        "non-PSD inertia",
        "ixy=\"0\" ixz",
        "ixy=\"0.05\" ixz",
        None,
        14,
        "link `a`: the inertia is not positive semi-definite",
    ),
    (
        "triangle inequality",
        "ixx=\"0.01\" iyy=\"0.02\" izz=\"0.02\"",
        "ixx=\"0.01\" iyy=\"0.01\" izz=\"0.05\"",
        None,
        14,
        "link `a`: the inertia violates the triangle inequality",
    ),
    (
        "inertial without inertia",
        "<inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"/>",
        "",
        None,
        23,
        "link `b`: <inertial> has no <inertia>",
    ),
    (
        "a mass that is not a number",
        "<mass value=\"0.5\"/>",
        "<mass value=\"nan\"/>",
        None,
        24,
        "link `b`.mass: value=\"nan\" is not a finite number",
    ),
    (
        "origins that overflow",
        "<axis xyz=\"1 0 0\"/>",
        "<origin xyz=\"1.7e308 1.7e308 0\"/><axis xyz=\"1 0 0\"/>",
        None,
        20,
        "joint `j2`.origin.xyz = 1.7e308 m is too large: model values must be at most 1e50 (products of larger ones overflow)",
    ),
    (
        "an axis too long",
        "<axis xyz=\"0 0 1\"/>",
        "<axis xyz=\"1.7e308 1.7e308 0\"/>",
        None,
        7,
        "joint `j1`.axis.xyz = 1.7e308 is too large: model values must be at most 1e50",
    ),
    // The magnitude bounds of planar and spatial TOML files, with their message.
    (
        "a mass beyond the bound",
        "<mass value=\"0.5\"/>",
        "<mass value=\"1e308\"/>",
        None,
        24,
        "link `b`.mass = 1e308 kg is too large: model values must be at most 1e50 (products of larger ones overflow)",
    ),
    (
        "an inertia beyond the bound",
        "ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"",
        "ixx=\"1e308\" iyy=\"1e308\" izz=\"1e308\"",
        None,
        25,
        "link `b`.inertia.ixx = 1e308 kg·m² is too large",
    ),
    (
        "an origin beyond the bound",
        "<origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"0 0 1e200\" rpy=\"0 0 0\"/>",
        None,
        6,
        "joint `j1`.origin.xyz = 1e200 m is too large",
    ),
    (
        "a centre of mass below the bound",
        "<origin xyz=\"0.1 0 0\"/>",
        "<origin xyz=\"1e-320 0 0\"/>",
        None,
        12,
        "link `a`.inertial.origin.xyz = 1e-320 m is too small: non-zero model values must be at least 1e-50 (write 0 for none)",
    ),
    (
        "a limit beyond the bound",
        "effort=\"10\"",
        "effort=\"1e60\"",
        None,
        8,
        "joint `j1`.limit.effort = 1e60 is too large",
    ),
    (
        "missing moment",
        "<inertia ixx=\"0.001\" ",
        "<inertia ",
        None,
        25,
        "link `b`.inertia: <inertia> has no `ixx` attribute",
    ),
    (
        "zero axis",
        "<axis xyz=\"0 0 1\"/>",
        "<axis xyz=\"0 0 0\"/>",
        None,
        7,
        "joint `j1`: the axis must be a nonzero direction",
    ),
    (
        "bad number",
        "xyz=\"0 0 0.1\"",
        "xyz=\"0 0 zero\"",
        None,
        6,
        "joint `j1`.origin: xyz=\"0 0 zero\" must be three finite numbers",
    ),
    (
        "tip that does not exist",
        "",
        "",
        Some("hand"),
        1,
        "tip link `hand` does not exist (links: `base`, `a`, `b`)",
    ),
    (
        "no movable joint",
        "type=\"revolute\"",
        "type=\"fixed\"",
        Some("a"),
        10,
        "the chain from link `base` to link `a` has no movable joint",
    ),
    (
        "nothing moves mass",
        "<inertial>\n      <mass value=\"0.5\"/>\n      <inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"/>\n    </inertial>",
        "",
        None,
        17,
        "joint `j2` moves no mass",
    ),
    (
        "unknown child link",
        "<child link=\"b\"/>",
        "<child link=\"c\"/>",
        None,
        19,
        "joint `j2`: child link `c` does not exist",
    ),
    (
        "missing child",
        "<child link=\"b\"/>",
        "",
        None,
        17,
        "joint `j2` has no <child link=\"…\"/>",
    ),
    (
        "two roots",
        "<link name=\"base\"/>",
        "<link name=\"base\"/>\n  <link name=\"stray\"/>",
        None,
        1,
        "several links are no joint's child (`base`, `stray`)",
    ),
    (
        "upper below lower",
        "lower=\"-1\" upper=\"1\"",
        "lower=\"1\" upper=\"-1\"",
        None,
        8,
        "joint `j1`: the upper limit -1 lies below the lower limit 1",
    ),
    (
        "negative damping",
        "<axis xyz=\"1 0 0\"/>",
        "<axis xyz=\"1 0 0\"/><dynamics damping=\"-2\"/>",
        None,
        20,
        "joint `j2`: damping must be >= 0, got -2",
    ),
];

#[test]
fn bad_urdfs_are_refused_at_their_line() {
    for (what, from, to, tip, line, message) in BAD {
        let src = if from.is_empty() {
            TEMPLATE.to_string()
        } else {
            assert!(TEMPLATE.contains(from), "{what}: template lacks {from:?}");
            TEMPLATE.replace(from, to)
        };
        let selection = Selection {
            root: None,
            tip: tip.map(String::from),
            ..Default::default()
        };
        let err = match import(&src, "bad.urdf", &selection) {
            Ok(m) => panic!("{what}: imported\n{src}\n{:?}", m.model),
            Err(e) => e,
        };
        let p = err
            .problems
            .iter()
            .find(|p| p.message.contains(message))
            .unwrap_or_else(|| panic!("{what}: no problem says {message:?}:\n{err}"));
        if *line != 0 {
            assert_eq!(p.line, *line, "{what}: {p}");
        }
        assert!(p.line >= 1, "{what}: every problem has a line: {p}");
        assert!(err.to_string().starts_with("bad.urdf:"), "{what}: {err}");
    }
}

#[test]
fn a_massless_link_is_noted() {
    // Link a without inertial: b still carries mass, so the chain is fine.
    let src = TEMPLATE.replacen(
        "<inertial>\n      <origin xyz=\"0.1 0 0\"/>\n      <mass value=\"1.5\"/>\n      <inertia ixx=\"0.01\" iyy=\"0.02\" izz=\"0.02\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\n    </inertial>",
        "",
        1,
    );
    let loaded = import(&src, "t.urdf", &Selection::default()).unwrap();
    assert!(loaded.model.joints[0].link.is_massless());
    assert_eq!(loaded.notes.len(), 1);
    assert_eq!(
        loaded.notes[0].to_string(),
        "10:3: link `a` has no <inertial>; treated as a massless frame"
    );
}

#[test]
fn a_file_that_is_not_utf8_is_refused_at_its_byte() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.urdf");
    let mut bytes = TEMPLATE.as_bytes().to_vec();
    // `<link name="a">` on line 10 becomes `<link name="\xE4">`.
    let at = TEMPLATE.find("<link name=\"a\">").unwrap() + "<link name=\"".len();
    bytes[at] = 0xE4;
    std::fs::write(&path, &bytes).unwrap();
    let err = import_file(&path, &Selection::default()).unwrap_err();
    assert_eq!(err.problems.len(), 1);
    let p = &err.problems[0];
    assert_eq!((p.line, p.column), (10, 15), "{p}");
    assert!(
        p.message.starts_with("not UTF-8 text: invalid byte 0xE4"),
        "{p}"
    );
    // The same for a spatial model file read by the dispatching loader.
    let toml = dir.path().join("latin1.toml");
    std::fs::write(&toml, b"[[joints]]\ntype = \"revolute\"\nname = \"\xE4\"\n").unwrap();
    let err = AnyModel::from_file(&toml).unwrap_err();
    assert_eq!((err.problems[0].line, err.problems[0].column), (3, 9));
}

/// Found by fuzzing: an axis that is normalised on import must read back bit for bit from the
/// written model file (normalising a normalised vector again can move its last digit).
#[test]
fn normalised_axes_read_back_exactly() {
    let source = std::fs::read_to_string(data("scara.urdf")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..200 {
        let axis: [f64; 3] = if case == 0 {
            [1.0, 0.0, -1.0] // the fuzzer's case
        } else {
            [
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ]
        };
        let text = source.replacen(
            "<axis xyz=\"0 0 -1\"/>",
            &format!("<axis xyz=\"{} {} {}\"/>", axis[0], axis[1], axis[2]),
            1,
        );
        assert_ne!(text, source, "the SCARA's quill axis is the one replaced");
        let loaded = import(&text, "scara.urdf", &Selection::default()).unwrap();
        let written = loaded.model.to_toml_string();
        let back = SpatialModel::from_toml_str(&written, "scara.toml").unwrap();
        assert_eq!(back, loaded.model, "axis {axis:?}");
        let a = Vector3::from(loaded.model.joints[2].axis);
        assert!(
            (a.norm() - 1.0).abs() <= 1e-15,
            "axis {axis:?}: |a| = {}",
            a.norm()
        );
    }
}

/// Masses of `side_branches.urdf` (kg): the chain's links, the rigid payload
/// on fixed joints, and the subtrees behind movable joints off the chain.
const CHAIN_MASS: f64 = 2.1 + 1.6 + 0.9 + 0.6;
const FIXED_PAYLOAD: f64 = 0.35 + 0.05 + 0.3 + 0.45;
const BEHIND_MOVABLE: f64 = 0.12 + 0.08 + 0.04 + 0.05 + 0.015;

fn moving_mass(m: &SpatialModel) -> f64 {
    m.joints.iter().map(|j| j.link.mass).sum()
}

#[test]
fn side_branches_are_merged_as_rigid_payload() {
    let locked = import_file(&data("side_branches.urdf"), &select("tcp")).unwrap();
    let m = &locked.model;
    assert_eq!(m.dof(), 4);
    // The base's sensor belongs to the fixed base.
    close(
        moving_mass(m),
        CHAIN_MASS + FIXED_PAYLOAD + BEHIND_MOVABLE,
        1e-14,
        "locked",
    );
    let notes: Vec<String> = locked.notes.iter().map(|n| n.to_string()).collect();
    for note in [
        "48:3: links `camera_link`, `camera_optical_frame`, `tool_plate`, `gripper_base` (1.15 kg) hang off the chain through fixed joints: merged into the chain as rigid payload",
        "88:3: joints `antenna_joint`, `finger_left_joint`, `finger_right_joint` off the chain are locked at q = 0, links `antenna`, `antenna_weight`, `finger_left`, `finger_right`, `fingertip` (0.305 kg) merged into the chain as rigid payload (`--side-branches drop` leaves them out)",
    ] {
        assert!(
            notes.iter().any(|n| n.ends_with(note)),
            "{note}\n{notes:#?}"
        );
    }
    assert!(!notes.iter().any(|n| n.contains("left out")), "{notes:#?}");

    let dropped = import_file(
        &data("side_branches.urdf"),
        &Selection {
            side_branches: SideBranches::Drop,
            ..select("tcp")
        },
    )
    .unwrap();
    let d = &dropped.model;
    close(moving_mass(d), CHAIN_MASS + FIXED_PAYLOAD, 1e-14, "dropped");
    let notes: Vec<String> = dropped.notes.iter().map(|n| n.message.clone()).collect();
    let note = "joints `antenna_joint`, `finger_left_joint`, `finger_right_joint` off the chain and what hangs behind them are not imported (`--side-branches drop`): the mass of links `antenna`, `antenna_weight`, `finger_left`, `finger_right`, `fingertip` (0.305 kg) is left out";
    assert!(notes.contains(&note.to_string()), "{notes:#?}");
    // Links 1 and 3 carry nothing behind a movable joint: the same in both.
    assert_eq!(d.joints[0].link, m.joints[0].link);
    assert_eq!(d.joints[2].link, m.joints[2].link);

    // Link 4 with the tool plate and the gripper body, by hand: the plate's
    // frame is link 4's moved 0.06 along z and turned π/4 about z, the
    // gripper's 0.02 further along z; the gripper's inertial frame is
    // turned 0.1 about z.
    let l4 = &d.joints[3].link;
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let plate = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.06), rz(FRAC_PI_4).into());
    let gripper = plate * Translation3::new(0.0, 0.0, 0.02);
    // (mass, centre of mass in link 4, inertia about it in link 4's axes)
    let diag = |a: f64, b: f64, c: f64| nalgebra::Matrix3::from_diagonal(&Vector3::new(a, b, c));
    let i4 = diag(0.0006, 0.0007, 0.0004)
        + nalgebra::Matrix3::new(0.0, 0.00003, 0.0, 0.00003, 0.0, 0.0, 0.0, 0.0, 0.0);
    let ig = diag(0.0004, 0.0006, 0.0003)
        + nalgebra::Matrix3::new(0.0, 0.00001, 0.0, 0.00001, 0.0, 0.0, 0.0, 0.0, 0.0);
    let rg =
        (gripper.rotation * UnitQuaternion::from_rotation_matrix(&rz(0.1))).to_rotation_matrix();
    let rp = plate.rotation.to_rotation_matrix();
    let bodies = [
        (0.6, Point3::new(0.0, 0.0, 0.03), i4),
        (
            0.3,
            plate * Point3::new(0.005, 0.0, 0.01),
            rp.matrix() * diag(0.0003, 0.0003, 0.0005) * rp.matrix().transpose(),
        ),
        (
            0.45,
            gripper * Point3::new(0.0, 0.0, 0.03),
            rg.matrix() * ig * rg.matrix().transpose(),
        ),
    ];
    let mass: f64 = bodies.iter().map(|b| b.0).sum();
    let com = bodies
        .iter()
        .fold(Vector3::zeros(), |s, b| s + b.1.coords * b.0)
        / mass;
    let inertia = bodies.iter().fold(nalgebra::Matrix3::zeros(), |s, b| {
        let r = b.1.coords - com;
        s + b.2 + (nalgebra::Matrix3::identity() * r.norm_squared() - r * r.transpose()) * b.0
    });
    close(l4.mass, mass, 1e-15, "link 4 mass");
    for k in 0..3 {
        close(l4.com[k], com[k], 1e-15, "link 4 com");
    }
    let got = l4.inertia.matrix();
    for (a, b) in got.iter().zip(inertia.iter()) {
        close(*a, *b, 1e-15, "link 4 inertia");
    }
}

#[test]
fn deeply_nested_xml_is_refused_at_its_line() {
    let depth = 20_000;
    let mut src = String::from("<robot name=\"deep\">\n");
    for _ in 0..depth {
        src.push_str("<x>\n");
    }
    for _ in 0..depth {
        src.push_str("</x>");
    }
    src.push_str("</robot>\n");
    let err = import(&src, "deep.urdf", &Selection::default()).unwrap_err();
    // The robot is level 1: the 256th <x> is the first element below level 256.
    assert_eq!(
        err.to_string(),
        "deep.urdf:257:1: XML elements nest deeper than 256 levels here (a URDF file needs a few); refused"
    );
    // Comments, CDATA and quoted `>` do not count; 255 levels below the robot import.
    let mut ok = TEMPLATE.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"/>\n  <!-- <x><x><x> --><![CDATA[<x><x>]]><g a=\"x>\" b='/>'/>",
    );
    let nest = "<x>".repeat(255) + &"</x>".repeat(255);
    ok = ok.replace("</robot>", &format!("{nest}</robot>"));
    assert!(import(&ok, "ok.urdf", &Selection::default()).is_ok());
    let deeper = ok.replace(&nest, &("<x>".repeat(256) + &"</x>".repeat(256)));
    assert!(import(&deeper, "d.urdf", &Selection::default()).is_err());
}

/// A chain of two links with `n` fixed leaves of 1 g on link `a`.
fn with_leaves(n: usize) -> String {
    let mut leaves = String::with_capacity(n * 200);
    for k in 0..n {
        leaves.push_str(&format!(
            "  <link name=\"leaf{k}\"><inertial><mass value=\"0.001\"/><inertia ixx=\"1e-6\" iyy=\"1e-6\" izz=\"1e-6\"/></inertial></link>\n  <joint name=\"fix{k}\" type=\"fixed\"><parent link=\"a\"/><child link=\"leaf{k}\"/><origin xyz=\"0 0.1 0\"/></joint>\n"
        ));
    }
    TEMPLATE.replace("</robot>", &format!("{leaves}</robot>"))
}

#[global_allocator]
static ALLOCATIONS: armdyn_test_support::ThreadCounting = armdyn_test_support::ThreadCounting;

/// Import work grows linearly with the number of side branches: measured by what load cannot
/// change, the allocations of the importing thread (each leaf costs a fixed number; a quadratic
/// import of 120 000 leaves took 411 MB), and by the time at n and 4n in the same run, whose
/// ratio is about 4 when linear and 16 when quadratic.
#[test]
fn many_side_branches_import_in_linear_time_with_a_short_note() {
    let n = 400;
    let (small, large) = (with_leaves(n), with_leaves(4 * n));
    // Allocations and the fastest time of two interleaved runs of each size.
    let mut loaded = None;
    let mut allocations = [0; 2];
    let mut fastest = [f64::INFINITY; 2];
    for _ in 0..2 {
        for (k, src) in [&small, &large].into_iter().enumerate() {
            let started = std::time::Instant::now();
            allocations[k] = armdyn_test_support::allocations_during(|| {
                loaded = Some(import(src, "many.urdf", &select("b")).unwrap());
            });
            fastest[k] = fastest[k].min(started.elapsed().as_secs_f64());
        }
    }
    let ratio = allocations[1] as f64 / allocations[0] as f64;
    assert!(
        (3.5..4.4).contains(&ratio),
        "allocations {allocations:?} at {n} and {} leaves: ratio {ratio}",
        4 * n
    );
    assert!(
        fastest[1] / fastest[0] < 10.0,
        "{fastest:?} s at {n} and {} leaves",
        4 * n
    );

    let loaded = loaded.expect("imported");
    close(
        loaded.model.joints[0].link.mass,
        1.5 + 0.001 * (4 * n) as f64,
        1e-10,
        "link a with its leaves",
    );
    let note = loaded
        .notes
        .iter()
        .find(|n| n.message.contains("fixed joints"))
        .expect("a note on the leaves");
    assert_eq!(
        note.message,
        "links `leaf0`, `leaf1`, `leaf2`, `leaf3`, `leaf4` and 1595 more (1.6 kg) hang off the chain through fixed joints: merged into the chain as rigid payload"
    );
}

#[test]
fn the_ur_base_convention_is_noted() {
    let loaded = import_file(&data("ur5.urdf"), &select("tool0")).unwrap();
    let notes: Vec<String> = loaded.notes.iter().map(|n| n.to_string()).collect();
    let note = "229:3: link `base` is the root `base_link` turned by 180° about z (the Universal Robots convention); the shipped `ur5` model is written in `base`'s frame, so the same q gives it postures turned by 180° about z against this chain's";
    assert!(notes.contains(&note.to_string()), "{notes:#?}");
    // And it is so: the shipped model's flange is this chain's turned by π about z.
    let shipped = SpatialModel::from_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/ur5.toml"),
    )
    .unwrap();
    let q = [0.3, -1.1, 1.4, -0.6, 1.2, 0.4];
    let (a, b) = (
        loaded.model.tip_pose(&q).translation.vector,
        shipped.tip_pose(&q).translation.vector,
    );
    for (x, y) in [(a.x, -b.x), (a.y, -b.y), (a.z, b.z)] {
        close(x, y, 1e-8, "flange turned by π");
    }
    // No such note for a chain without that frame.
    let scara = import_file(&data("scara.urdf"), &Selection::default()).unwrap();
    assert!(!scara.notes.iter().any(|n| n.message.contains("180°")));
}

#[test]
fn side_branch_joints_lock_at_given_positions() {
    let with = |locked_at: Vec<(String, f64)>, mode| {
        import_file(
            &data("side_branches.urdf"),
            &Selection {
                side_branches: mode,
                locked_at,
                ..select("tcp")
            },
        )
    };
    // The prismatic finger moved 0.03 m along y of the gripper body: link 4's
    // first moment moves by 0.04 kg · 0.03 m along that direction, turned by
    // the tool plate's π/4 about z into link 4's axes.
    let zero = with(vec![], SideBranches::Lock).unwrap().model;
    let moved = with(vec![("finger_left_joint".into(), 0.03)], SideBranches::Lock).unwrap();
    let (a, b) = (&zero.joints[3].link, &moved.model.joints[3].link);
    close(a.mass, b.mass, 1e-15, "mass");
    let shift = 0.04 * 0.03;
    let want = [-shift * FRAC_PI_4.sin(), shift * FRAC_PI_4.cos(), 0.0];
    for ((cb, ca), w) in b.com.iter().zip(&a.com).zip(want) {
        close(cb * b.mass - ca * a.mass, w, 1e-15, "first moment");
    }
    assert!(
        moved.notes.iter().any(|n| n
            .message
            .contains("are locked at q = 0 or the position given")),
        "{:?}",
        moved.notes
    );
    // Names that are no movable joint off the chain, and bad values, are refused.
    for (locked_at, mode, message) in [
        (
            vec![("j2".to_string(), 0.1)],
            SideBranches::Lock,
            "joint `j2` cannot be locked at a given position: it is no movable joint in a side branch of the chain",
        ),
        (
            vec![("camera_mount_joint".to_string(), 0.1)],
            SideBranches::Lock,
            "joint `camera_mount_joint` cannot be locked at a given position: it is no movable joint in a side branch of the chain",
        ),
        (
            vec![("antenna_joint".to_string(), 0.1)],
            SideBranches::Drop,
            "joint `antenna_joint` cannot be locked at a given position: side branches are dropped, not locked",
        ),
        (
            vec![("antenna_joint".to_string(), f64::NAN)],
            SideBranches::Lock,
            "joint `antenna_joint`: the lock position must be finite, got NaN",
        ),
    ] {
        let err = with(locked_at, mode).unwrap_err();
        assert!(
            err.problems
                .iter()
                .any(|p| p.message == message && p.line == 14),
            "{message}\n{err}"
        );
    }
}
