//! DH tables: the translated chain's forward kinematics and inertials equal
//! the textbook DH product, for both conventions, for the PUMA 560 and for
//! random tables with prismatic rows.

use std::f64::consts::{FRAC_PI_2, PI};

use armdyn_model::dh::{DhConvention, DhRow, DhTable};
use armdyn_model::{Inertia, JointType, Limits, Origin, SpatialLink, SpatialModel};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn row(joint: JointType, a: f64, alpha: f64, d: f64, theta: f64, link: SpatialLink) -> DhRow {
    DhRow {
        name: format!("{}_joint", link.name),
        joint,
        a,
        alpha,
        d,
        theta,
        damping: 0.0,
        limits: Limits::default(),
        link,
    }
}

fn body(name: &str, mass: f64, com: [f64; 3], i: [f64; 3]) -> SpatialLink {
    SpatialLink {
        name: name.into(),
        mass,
        com,
        inertia: Inertia::diagonal(i[0], i[1], i[2]),
    }
}

/// PUMA 560 kinematics (Corke, `mdl_puma560`: a₂ = 0.4318, a₃ = 0.0203,
/// d₃ = 0.15005, d₄ = 0.4318 m) with inertials after Armstrong, Khatib &
/// Burdick (1986) as Corke lists them, except where they are not a rigid
/// body's: link 1 (massless in the list) gets 0.01 kg and an isotropic
/// tensor, and link 3's iyy of 0.086 kg·m², which exceeds ixx + izz =
/// 0.0785, is lowered to 0.075 (see `published_puma_link_3_is_refused`).
fn puma_standard() -> DhTable {
    let links = [
        body("link1", 0.01, [0.0, 0.0, 0.0], [0.35, 0.35, 0.35]),
        body(
            "link2",
            17.4,
            [-0.3638, 0.006, 0.2275],
            [0.13, 0.524, 0.539],
        ),
        body(
            "link3",
            4.8,
            [-0.0203, -0.0141, 0.070],
            [0.066, 0.075, 0.0125],
        ),
        body("link4", 0.82, [0.0, 0.019, 0.0], [1.8e-3, 1.3e-3, 1.8e-3]),
        body("link5", 0.34, [0.0, 0.0, 0.0], [0.3e-3, 0.4e-3, 0.3e-3]),
        body(
            "link6",
            0.09,
            [0.0, 0.0, 0.032],
            [0.15e-3, 0.15e-3, 0.04e-3],
        ),
    ];
    let [l1, l2, l3, l4, l5, l6] = links;
    let r = JointType::Revolute;
    DhTable {
        convention: DhConvention::Standard,
        rows: vec![
            row(r, 0.0, FRAC_PI_2, 0.0, 0.0, l1),
            row(r, 0.4318, 0.0, 0.0, 0.0, l2),
            row(r, 0.0203, -FRAC_PI_2, 0.15005, 0.0, l3),
            row(r, 0.0, FRAC_PI_2, 0.4318, 0.0, l4),
            row(r, 0.0, -FRAC_PI_2, 0.0, 0.0, l5),
            row(r, 0.0, 0.0, 0.0, 0.0, l6),
        ],
    }
}

/// The PUMA 560 in Craig's modified convention (*Introduction to Robotics*,
/// Table 3.4 layout: αᵢ₋₁, aᵢ₋₁, dᵢ, θᵢ).
fn puma_modified() -> DhTable {
    let mut t = puma_standard();
    t.convention = DhConvention::Modified;
    let rows = [
        (0.0, 0.0, 0.0),
        (-FRAC_PI_2, 0.0, 0.0),
        (0.0, 0.4318, 0.15005),
        (-FRAC_PI_2, 0.0203, 0.4318),
        (FRAC_PI_2, 0.0, 0.0),
        (-FRAC_PI_2, 0.0, 0.0),
    ];
    for (r, (alpha, a, d)) in t.rows.iter_mut().zip(rows) {
        r.alpha = alpha;
        r.a = a;
        r.d = d;
    }
    t
}

fn random_table(rng: &mut ChaCha8Rng, convention: DhConvention, n: usize) -> DhTable {
    let angle = |rng: &mut ChaCha8Rng| {
        if rng.random_bool(0.4) {
            f64::from(rng.random_range(-2i32..=2)) * FRAC_PI_2
        } else {
            rng.random_range(-PI..PI)
        }
    };
    DhTable {
        convention,
        rows: (0..n)
            .map(|i| {
                let joint = if rng.random_bool(0.3) {
                    JointType::Prismatic
                } else {
                    JointType::Revolute
                };
                let principal = principal_moments(rng);
                let r = Rotation3::from_euler_angles(
                    rng.random_range(-PI..PI),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-PI..PI),
                );
                let link = SpatialLink {
                    name: format!("l{i}"),
                    mass: rng.random_range(0.1..5.0),
                    com: [
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                    ],
                    inertia: principal.rotated(r.matrix()),
                };
                let a = rng.random_range(-0.5..0.5);
                let alpha = angle(rng);
                let d = rng.random_range(-0.5..0.5);
                let theta = angle(rng);
                row(joint, a, alpha, d, theta, link)
            })
            .collect(),
    }
}

fn motion(joint: JointType, q: f64) -> Isometry3<f64> {
    if joint == JointType::Prismatic {
        Isometry3::from_parts(Translation3::new(0.0, 0.0, q), UnitQuaternion::identity())
    } else {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q),
        )
    }
}

fn same(a: &Isometry3<f64>, b: &Isometry3<f64>, what: &str) {
    let d = (a.to_homogeneous() - b.to_homogeneous()).abs().max();
    assert!(d < 1e-12, "{what}: differ by {d:e}\n{a}\n{b}");
}

/// Checks the translated chain against the textbook product at random q.
fn check(table: &DhTable, rng: &mut ChaCha8Rng) {
    let tool = Origin {
        xyz: [0.01, -0.02, 0.1],
        rpy: [0.0, FRAC_PI_2, 0.3],
    };
    let model = table.to_model("t", "base", [0.0, 0.0, -9.81], tool);
    assert_eq!(model.validate(), Ok(()), "{table:?}");
    assert!(model.joints.iter().all(|j| j.axis == [0.0, 0.0, 1.0]));
    let n = table.rows.len();
    for _ in 0..50 {
        let q: Vec<f64> = table
            .rows
            .iter()
            .map(|r| {
                if r.joint == JointType::Prismatic {
                    rng.random_range(-0.3..0.3)
                } else {
                    rng.random_range(-PI..PI)
                }
            })
            .collect();
        let dh = table.frames(&q);
        let chain = model.forward_kinematics(&q);
        for i in 0..n {
            // The URDF link frame i and DH frame i.
            let dh_link_frame = match table.convention {
                DhConvention::Standard => {
                    let previous = if i == 0 {
                        Isometry3::identity()
                    } else {
                        dh[i - 1]
                    };
                    previous * motion(table.rows[i].joint, q[i])
                }
                DhConvention::Modified => dh[i],
            };
            same(&chain[i], &dh_link_frame, &format!("link frame {}", i + 1));
            // The body is where the table puts it, with the same tensor.
            let row = &table.rows[i].link;
            let link = &model.joints[i].link;
            let c_dh = dh[i] * Point3::from(row.com);
            let c = chain[i] * Point3::from(link.com);
            assert!((c_dh - c).norm() < 1e-12, "com of link {}", i + 1);
            let r_dh = dh[i].rotation.to_rotation_matrix();
            let r = chain[i].rotation.to_rotation_matrix();
            let i_dh = r_dh.matrix() * row.inertia.matrix() * r_dh.matrix().transpose();
            let i_ch = r.matrix() * link.inertia.matrix() * r.matrix().transpose();
            assert!(
                (i_dh - i_ch).abs().max() < 1e-12,
                "inertia of link {}",
                i + 1
            );
            assert_eq!(link.mass, row.mass);
        }
        same(&model.tip_pose(&q), &(dh[n - 1] * tool.isometry()), "tip");
    }
}

#[test]
fn puma_560_both_conventions() {
    let mut rng = ChaCha8Rng::seed_from_u64(560);
    check(&puma_standard(), &mut rng);
    check(&puma_modified(), &mut rng);
    // Every fixed rotation of the PUMA is a quarter turn, so the translated
    // chain is exact.
    for table in [puma_standard(), puma_modified()] {
        let model = table.to_model("puma560", "base", [0.0, 0.0, -9.81], Origin::IDENTITY);
        for j in &model.joints {
            assert!(j.origin.is_exact_quarter_turn(), "{:?}", j.origin);
        }
    }
}

#[test]
fn published_puma_link_3_is_refused() {
    // Corke's list of Armstrong, Khatib & Burdick's link 3: principal
    // moments 0.066, 0.086, 0.0125 kg·m², and 0.066 + 0.0125 < 0.086.
    let err = Inertia::diagonal(0.066, 0.086, 0.0125)
        .check()
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "violates the triangle inequality: its principal moments 1.250000e-2 + 6.600000e-2 < 8.600000e-2 kg·m², which no rigid body has"
    );
}

#[test]
fn random_tables_both_conventions() {
    let mut rng = ChaCha8Rng::seed_from_u64(1955);
    for convention in [DhConvention::Standard, DhConvention::Modified] {
        for n in 1..=7 {
            for _ in 0..5 {
                let table = random_table(&mut rng, convention, n);
                check(&table, &mut rng);
            }
        }
    }
}

#[test]
fn dh_files_read_as_their_tables() {
    let src = r#"
name = "puma560"
convention = "standard"
base = "base_link"

[[dh]]
name = "link1_joint"
joint = "revolute"
a = 0
alpha = "pi/2"
d = 0
theta = 0
[dh.link]
name = "link1"
mass = 0.01
inertia = { ixx = 0.35, iyy = 0.35, izz = 0.35 }

[[dh]]
name = "link2_joint"
joint = "revolute"
a = 0.4318
alpha = 0
d = 0
theta = 0
[dh.link]
name = "link2"
mass = 17.4
com = [-0.3638, 0.006, 0.2275]
inertia = { ixx = 0.13, iyy = 0.524, izz = 0.539 }

[[dh]]
name = "link3_joint"
joint = "revolute"
a = 0.0203
alpha = "-pi/2"
d = 0.15005
theta = 0
[dh.link]
name = "link3"
mass = 4.8
com = [-0.0203, -0.0141, 0.070]
inertia = { ixx = 0.066, iyy = 0.075, izz = 0.0125 }

[[dh]]
name = "link4_joint"
joint = "revolute"
a = 0
alpha = "pi/2"
d = 0.4318
theta = 0
[dh.link]
name = "link4"
mass = 0.82
com = [0, 0.019, 0]
inertia = { ixx = 1.8e-3, iyy = 1.3e-3, izz = 1.8e-3 }

[[dh]]
name = "link5_joint"
joint = "revolute"
a = 0
alpha = "-pi/2"
d = 0
theta = 0
[dh.link]
name = "link5"
mass = 0.34
inertia = { ixx = 0.3e-3, iyy = 0.4e-3, izz = 0.3e-3 }

[[dh]]
name = "link6_joint"
joint = "revolute"
a = 0
alpha = 0
d = 0
theta = 0
[dh.link]
name = "link6"
mass = 0.09
com = [0, 0, 0.032]
inertia = { ixx = 0.15e-3, iyy = 0.15e-3, izz = 0.04e-3 }
"#;
    let model = SpatialModel::from_toml_str(src, "puma560.toml").unwrap();
    let expected =
        puma_standard().to_model("puma560", "base_link", [0.0, 0.0, -9.81], Origin::IDENTITY);
    assert_eq!(model, expected);
    // Written as joints, it reads back equal.
    let text = model.to_toml_string();
    assert_eq!(SpatialModel::from_toml_str(&text, "p.toml"), Ok(model));

    // The modified convention and a prismatic row.
    let craig = r#"
convention = "modified"
[[dh]]
joint = "revolute"
a = 0
alpha = 0
d = 0.4
theta = 0
[dh.link]
mass = 2
shape = { rod = { length = 0.5, axis = [1, 0, 0] } }
com = [0.25, 0, 0]
[[dh]]
joint = "prismatic"
a = 0.5
alpha = "pi"
d = 0.1
theta = "pi/2"
limits = { lower = 0, upper = 0.3 }
[dh.link]
mass = 1
shape = "point"
"#;
    let m = SpatialModel::from_toml_str(craig, "rp.toml").unwrap();
    assert_eq!(m.name, "rp");
    assert_eq!(m.joints[1].kind, JointType::Prismatic);
    assert_eq!(m.joints[1].limits.upper, Some(0.3));
    // Craig: ¹T₂ = Rx(π)·Tx(0.5)·Rz(π/2)·Tz(0.1 + q).
    let q = [0.7, 0.05];
    let p = m.forward_kinematics(&q)[1].translation.vector;
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    // Frame 1: Rz(0.7) at height 0.4; frame 2 origin: 0.5 along x₁, then
    // 0.15 along z₂ = −z₁.
    let expected = Vector3::new(0.5 * c, 0.5 * s, 0.4 - 0.15);
    assert!((p - expected).norm() < 1e-15, "{p} vs {expected}");
}

/// Random principal moments of a rigid body: `a, b` and `|a − b| ≤ c ≤ a + b`.
fn principal_moments(rng: &mut ChaCha8Rng) -> Inertia {
    let a = rng.random_range(0.01..0.1);
    let b = rng.random_range(0.01..0.1);
    let c = rng.random_range(f64::abs(a - b)..a + b);
    Inertia::diagonal(a, b, c)
}
