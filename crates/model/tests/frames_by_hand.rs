//! `Origin::rotation()` and `SpatialModel::merge_fixed()` against sources that share no code
//! with them. Both the runtime's `SpatialChain::from_model` and `armdyn-spatial` build on these
//! two functions, so a mistake in either would pass every comparison between the engines.
//!
//! - URDF's `rpy` is roll about x, then pitch about y, then yaw about z, all about the fixed
//!   (parent) axes: `R = Rz(yaw) Ry(pitch) Rx(roll)`. nalgebra's
//!   `Rotation3::from_euler_angles(roll, pitch, yaw)` documents the same convention; a few
//!   rotations are also written out by hand as the images of the coordinate axes.
//! - A merged body is compared with the same bodies made of point masses: the mass, the centre
//!   of mass and the inertia tensor `Σ mᵢ (|rᵢ|² E − rᵢ rᵢᵀ)` of the union of the points are
//!   sums over points (no parallel-axis theorem, no rotated tensors), with the child's points
//!   carried into the parent frame by nalgebra's isometry.

use std::f64::consts::{FRAC_PI_2, PI};

use armdyn_model::{Inertia, Joint, JointType, Limits, Origin, SpatialLink, SpatialModel};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The transform of `origin` built by nalgebra from its Euler angles (not `Origin::isometry`).
fn nalgebra_isometry(origin: &Origin) -> Isometry3<f64> {
    let [roll, pitch, yaw] = origin.rpy;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(origin.xyz)),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

#[test]
fn rotation_is_nalgebras_roll_pitch_yaw() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    for _ in 0..500 {
        let rpy = [
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
        ];
        let origin = Origin { xyz: [0.0; 3], rpy };
        let expected = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let error = (origin.rotation() - expected.matrix()).abs().max();
        assert!(error < 1e-15, "rpy {rpy:?}: off by {error:e}");
    }
}

#[test]
fn rotations_written_out_by_hand() {
    // Each case: rpy and the images of x, y, z (the columns of R).
    let x = Vector3::x();
    let y = Vector3::y();
    let z = Vector3::z();
    let cases: [([f64; 3], [Vector3<f64>; 3]); 6] = [
        // Yaw a quarter turn: x → y, y → −x.
        ([0.0, 0.0, FRAC_PI_2], [y, -x, z]),
        // Roll a quarter turn: y → z, z → −y.
        ([FRAC_PI_2, 0.0, 0.0], [x, z, -y]),
        // Pitch a quarter turn: z → x, x → −z.
        ([0.0, FRAC_PI_2, 0.0], [-z, y, x]),
        // Roll, then pitch about the fixed y: x stays x under the roll, then goes to −z;
        // y → z (roll) → x (pitch); z → −y (roll), untouched by the pitch.
        ([FRAC_PI_2, FRAC_PI_2, 0.0], [-z, x, -y]),
        // Roll, pitch and yaw a quarter turn each about the fixed axes: x → x → −z → −z;
        // y → z → x → y; z → −y → −y → x.
        ([FRAC_PI_2, FRAC_PI_2, FRAC_PI_2], [-z, y, x]),
        // A half turn of yaw.
        ([0.0, 0.0, PI], [-x, -y, z]),
    ];
    for (rpy, images) in cases {
        let r = Origin { xyz: [0.0; 3], rpy }.rotation();
        for (k, image) in images.iter().enumerate() {
            // Quarter turns are exact: compare bit for bit.
            assert_eq!(r.column(k).into_owned(), *image, "rpy {rpy:?}, axis {k}");
        }
    }
    // A general angle about one axis: yaw θ maps x to (cos θ, sin θ, 0).
    let theta = 0.3f64;
    let r = Origin {
        xyz: [0.0; 3],
        rpy: [0.0, 0.0, theta],
    }
    .rotation();
    let image = r * x;
    assert!((image - Vector3::new(theta.cos(), theta.sin(), 0.0)).norm() < 1e-16);
    // And the origin moves a point by the rotation, then the translation.
    let origin = Origin {
        xyz: [1.0, 2.0, 3.0],
        rpy: [0.0, 0.0, FRAC_PI_2],
    };
    let p = origin.isometry() * Point3::new(1.0, 0.0, 0.0);
    assert!((p - Point3::new(1.0, 3.0, 3.0)).norm() < 1e-15, "{p}");
}

/// A rigid body as point masses `(mass, position in the body's frame)`.
type Cloud = Vec<(f64, Vector3<f64>)>;

fn random_cloud(rng: &mut ChaCha8Rng) -> Cloud {
    (0..6)
        .map(|_| {
            (
                rng.random_range(0.1..2.0),
                Vector3::new(
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                ),
            )
        })
        .collect()
}

/// Mass, centre of mass and the inertia tensor about it, summed over the points.
fn mass_properties(cloud: &Cloud) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = cloud.iter().map(|(m, _)| m).sum();
    let com = cloud.iter().map(|(m, p)| *m * p).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for (m, p) in cloud {
        let r = p - com;
        // The tensor entry by entry: I_xx = Σ m (y² + z²), I_xy = −Σ m x y, …
        for i in 0..3 {
            for j in 0..3 {
                let diagonal = if i == j { r.norm_squared() } else { 0.0 };
                inertia[(i, j)] += m * (diagonal - r[i] * r[j]);
            }
        }
    }
    (mass, com, inertia)
}

fn link_of(name: &str, cloud: &Cloud) -> SpatialLink {
    let (mass, com, inertia) = mass_properties(cloud);
    SpatialLink {
        name: name.into(),
        mass,
        com: com.into(),
        inertia: Inertia::from_matrix(&inertia),
    }
}

fn joint(name: &str, kind: JointType, origin: Origin, link: SpatialLink) -> Joint {
    Joint {
        name: name.into(),
        kind,
        origin,
        axis: if kind.is_movable() {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        },
        damping: 0.0,
        limits: Limits::default(),
        link,
    }
}

fn random_origin(rng: &mut ChaCha8Rng) -> Origin {
    Origin {
        xyz: [
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        ],
        rpy: [
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
        ],
    }
}

fn same_isometry(a: &Origin, b: &Isometry3<f64>, what: &str) {
    let error = (nalgebra_isometry(a).to_homogeneous() - b.to_homogeneous())
        .abs()
        .max();
    assert!(error < 1e-12, "{what}: off by {error:e}");
}

/// base —revolute→ A —fixed(o₁)→ B —fixed(o₂)→ C —revolute(o₃)→ D, tip o₄; with a body fixed
/// to the base in front. Merged: A ∪ B ∪ C as one body, joint 2 at o₁·o₂·o₃, the tip at o₄,
/// the base's body gone.
#[test]
fn merged_bodies_are_the_union_of_their_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(328);
    for case in 0..50 {
        let clouds: Vec<Cloud> = (0..5).map(|_| random_cloud(&mut rng)).collect();
        let [o0, o1, o2, o3, o4] = [(); 5].map(|_| random_origin(&mut rng));
        let o_a = random_origin(&mut rng);
        let model = SpatialModel {
            name: "by_hand".into(),
            gravity: [0.0, 0.0, -9.81],
            base: "base".into(),
            joints: vec![
                joint("pedestal", JointType::Fixed, o0, link_of("P", &clouds[4])),
                joint("j1", JointType::Revolute, o_a, link_of("A", &clouds[0])),
                joint("f1", JointType::Fixed, o1, link_of("B", &clouds[1])),
                joint("f2", JointType::Fixed, o2, link_of("C", &clouds[2])),
                joint("j2", JointType::Prismatic, o3, link_of("D", &clouds[3])),
            ],
            tip: o4,
        };
        let merged = model.merge_fixed();
        assert_eq!(merged.joints.len(), 2, "case {case}");
        let (first, second) = (&merged.joints[0], &merged.joints[1]);

        // The union of A's points, B's carried by o₁ and C's by o₁·o₂, in A's frame.
        let to_b = nalgebra_isometry(&o1);
        let to_c = to_b * nalgebra_isometry(&o2);
        let mut union = clouds[0].clone();
        let carried = |to: &Isometry3<f64>, cloud: &Cloud| -> Cloud {
            cloud
                .iter()
                .map(|(m, p)| (*m, (to * Point3::from(*p)).coords))
                .collect()
        };
        union.extend(carried(&to_b, &clouds[1]));
        union.extend(carried(&to_c, &clouds[2]));
        let (mass, com, inertia) = mass_properties(&union);
        let body = &first.link;
        assert_eq!(body.name, "A");
        assert!((body.mass - mass).abs() < 1e-12 * mass, "case {case}: mass");
        let com_error = (Vector3::from(body.com) - com).norm();
        assert!(com_error < 1e-12, "case {case}: com off by {com_error:e}");
        let inertia_error = (body.inertia.matrix() - inertia).abs().max();
        assert!(
            inertia_error < 1e-12 * inertia.abs().max(),
            "case {case}: inertia off by {inertia_error:e}\n{}\n{inertia}",
            body.inertia.matrix()
        );

        // The pedestal fixed to the base drops out: joint 1 is where o₀·o_A puts it.
        same_isometry(
            &first.origin,
            &(nalgebra_isometry(&o0) * nalgebra_isometry(&o_a)),
            "joint 1's origin",
        );
        // Joint 2 sits at o₁·o₂·o₃ in A's frame and carries D unchanged; the tip stays.
        same_isometry(
            &second.origin,
            &(to_c * nalgebra_isometry(&o3)),
            "joint 2's origin",
        );
        assert_eq!(second.link, link_of("D", &clouds[3]));
        assert_eq!(second.kind, JointType::Prismatic);
        same_isometry(&merged.tip, &nalgebra_isometry(&o4), "tip");
    }
}

/// Two point masses fixed to each other, by hand: 1 kg at the parent's origin, 3 kg on the
/// child link's x axis 0.4 m out, the child's frame 1 m along the parent's y and turned a
/// quarter turn about z (so the child's x is the parent's y). The child's mass sits at
/// (0, 1.4, 0) in the parent frame; the centre of mass is ¾ of the way, at (0, 1.05, 0); the
/// tensor about it has I_xx = I_zz = 1·1.05² + 3·0.35² = 1.47 and I_yy = 0 (both masses on the
/// y axis).
#[test]
fn two_point_masses_by_hand() {
    let point = |name: &str, mass: f64, com: [f64; 3]| SpatialLink {
        name: name.into(),
        mass,
        com,
        inertia: Inertia::ZERO,
    };
    let model = SpatialModel {
        name: "dumbbell".into(),
        gravity: [0.0, 0.0, -9.81],
        base: "base".into(),
        joints: vec![
            joint(
                "j1",
                JointType::Revolute,
                Origin::IDENTITY,
                point("parent", 1.0, [0.0; 3]),
            ),
            joint(
                "weld",
                JointType::Fixed,
                Origin {
                    xyz: [0.0, 1.0, 0.0],
                    rpy: [0.0, 0.0, FRAC_PI_2],
                },
                point("child", 3.0, [0.4, 0.0, 0.0]),
            ),
        ],
        tip: Origin::IDENTITY,
    };
    let body = &model.merge_fixed().joints[0].link;
    assert_eq!(body.mass, 4.0);
    let com = Vector3::from(body.com);
    assert!((com - Vector3::new(0.0, 1.05, 0.0)).norm() < 1e-15, "{com}");
    let expected = 1.0 * 1.05f64.powi(2) + 3.0 * 0.35f64.powi(2);
    let i = body.inertia;
    for (what, got, want) in [
        ("ixx", i.ixx, expected),
        ("iyy", i.iyy, 0.0),
        ("izz", i.izz, expected),
        ("ixy", i.ixy, 0.0),
        ("ixz", i.ixz, 0.0),
        ("iyz", i.iyz, 0.0),
    ] {
        assert!((got - want).abs() < 1e-14, "{what}: {got} vs {want}");
    }
}
