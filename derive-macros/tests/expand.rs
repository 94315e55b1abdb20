//! Both forms of `arm_dynamics!` expand to working arms: the generated dynamics are checked
//! against the lecture's closed forms and the hand-written reference implementation.
//!
//! Compiling this file derives the models below inside `rustc` (or reads them from the
//! derivation cache).

use armdyn::prelude::*;
use armdyn::runtime::reference::{TwoLinkClosedForm, TwoLinkParams};

arm_dynamics! {
    /// The lecture's two-link arm.
    pub struct TwoLinkArm {
        gravity: 9.81,
        angles: relative,
        links: [
            { name: upper_arm, mass: 2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
            { name: forearm, mass: 1.65, length: 0.4554, com: 0.2277, inertia: 0.075, damping: 0.1 },
        ],
    }
}

arm_dynamics! {
    /// The same arm with its values folded into the code.
    #[armdyn(constants)]
    pub(crate) struct TwoLinkConstants {
        links: [
            { name: upper_arm, mass: 2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
            { name: forearm, mass: 1.65, length: 0.4554, com: 0.2277, inertia: 0.075, damping: 0.1 },
        ],
    }
}

// Relative to this crate's directory.
arm_dynamics!(pub struct ThreeLinkArm = "../models/three_link.toml");

arm_dynamics! {
    /// ME 328's double pendulum: absolute angles, point masses.
    struct DoublePendulum {
        angles: absolute,
        gravity: 9.81,
        links: [
            { mass: 1, length: 1, shape: point },
            { mass: 2, length: 0.5, shape: point },
        ],
    }
}

arm_dynamics! {
    struct Rods {
        links: [
            { mass: 3, length: 0.6, shape: rod },
            { mass: 2, length: 0.4, shape: cylinder { radius: 0.05 }, com: 0.1 },
        ],
    }
}

/// The number of joints of an arm, from its `ArmDynamics` implementation.
fn dof<A: ArmDynamics<f64, N>, const N: usize>(_: &A) -> usize {
    N
}

fn assert_close(a: f64, b: f64, tolerance: f64, what: &str) {
    assert!(
        (a - b).abs() <= tolerance * (1.0 + b.abs()),
        "{what}: {a} vs {b}"
    );
}

const STATES: [([f64; 2], [f64; 2], [f64; 2]); 3] = [
    ([0.3, -0.7], [1.1, 0.4], [-0.5, 2.0]),
    ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
    ([-2.1, 1.3], [-0.8, 3.0], [1.5, -0.25]),
];

#[test]
fn inline_two_link_mass_matrix_is_the_lectures_closed_form() {
    let arm = TwoLinkArm::default();
    let q = SVector::<f64, 2>::new(0.3, -0.7);
    let m = arm.mass_matrix(&q);

    let (i1, i2, m1, m2) = (0.025, 0.075, 2.1, 1.65);
    let (l1, r1, r2) = (0.3384, 0.1692, 0.2277);
    let c2 = q[1].cos();
    let m11 = i1 + i2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2 + 2.0 * l1 * r2 * c2);
    let m12 = i2 + m2 * (r2 * r2 + l1 * r2 * c2);
    let m22 = i2 + m2 * r2 * r2;
    assert_close(m[(0, 0)], m11, 1e-12, "M11");
    assert_close(m[(0, 1)], m12, 1e-12, "M12");
    assert_close(m[(1, 0)], m12, 1e-12, "M21");
    assert_close(m[(1, 1)], m22, 1e-12, "M22");
    assert_eq!(dof(&arm), 2);
}

#[test]
fn inline_two_link_matches_the_reference_implementation() {
    let arm = TwoLinkArm::default();
    let reference = TwoLinkClosedForm::new(TwoLinkParams {
        b2: 0.1,
        ..TwoLinkParams::default()
    });
    for (q, qd, qdd) in STATES {
        let (q, qd, qdd) = (Vector2::from(q), Vector2::from(qd), Vector2::from(qdd));
        let pairs = [
            ("C", arm.coriolis(&q, &qd), reference.coriolis(&q, &qd)),
            ("G", arm.gravity(&q), reference.gravity(&q)),
            ("D", arm.damping(&qd), reference.damping(&qd)),
            (
                "tau",
                arm.inverse_dynamics(&q, &qd, &qdd),
                reference.inverse_dynamics(&q, &qd, &qdd),
            ),
            ("hand", arm.hand_position(&q), reference.hand_position(&q)),
        ];
        for (what, ours, theirs) in pairs {
            for j in 0..2 {
                assert_close(ours[j], theirs[j], 1e-12, what);
            }
        }
        assert_close(
            arm.kinetic_energy(&q, &qd),
            reference.kinetic_energy(&q, &qd),
            1e-12,
            "T",
        );
        assert_close(
            arm.potential_energy(&q),
            reference.potential_energy(&q),
            1e-12,
            "U",
        );
        // The macro's arms implement ArmDerivatives too: ∂τ/∂q and ∂τ/∂q̇.
        let (ours, theirs) = (
            arm.inverse_dynamics_derivatives(&q, &qd, &qdd),
            reference.inverse_dynamics_derivatives(&q, &qd, &qdd),
        );
        for j in 0..2 {
            for k in 0..2 {
                assert_close(ours.dtau_dq[(j, k)], theirs.dtau_dq[(j, k)], 1e-12, "∂τ/∂q");
                assert_close(
                    ours.dtau_dqd[(j, k)],
                    theirs.dtau_dqd[(j, k)],
                    1e-12,
                    "∂τ/∂q̇",
                );
            }
        }
    }
}

#[test]
fn constants_mode_computes_the_same_as_fields() {
    let fields = TwoLinkArm::default();
    let constants = TwoLinkConstants::<f64>::default();
    for (q, qd, qdd) in STATES {
        let (q, qd, qdd) = (Vector2::from(q), Vector2::from(qd), Vector2::from(qdd));
        let a = fields.inverse_dynamics(&q, &qd, &qdd);
        let b = constants.inverse_dynamics(&q, &qd, &qdd);
        for j in 0..2 {
            assert_close(a[j], b[j], 1e-12, "tau");
        }
        let (ma, mb) = (fields.mass_matrix(&q), constants.mass_matrix(&q));
        for (x, y) in ma.iter().zip(mb.iter()) {
            assert_close(*x, *y, 1e-12, "M");
        }
    }
    // Generic over the scalar: the same arm in single precision.
    let single = TwoLinkConstants::<f32>::default();
    let m = single.mass_matrix(&SVector::<f32, 2>::new(0.3, -0.7));
    let m64 = fields.mass_matrix(&SVector::<f64, 2>::new(0.3, -0.7));
    assert!((f64::from(m[(0, 0)]) - m64[(0, 0)]).abs() < 1e-5);
}

#[test]
fn file_form_has_three_links() {
    let arm = ThreeLinkArm::default();
    assert_eq!(dof(&arm), 3);
    let q = SVector::<f64, 3>::zeros();
    // Hanging straight down, the hand is the sum of the lengths below the base.
    let hand = arm.hand_position(&q);
    assert_close(hand[0], 0.0, 1e-15, "hand x");
    assert_close(hand[1], -(0.3384 + 0.4554 + 0.19), 1e-12, "hand y");
    assert_eq!(arm.joint_positions(&q).len(), 3);
    // The first two links are the two-link arm's, so with a massless hand the upper-left
    // block of M would be the two-link M; with the hand, M33 = I3 + m3 r3².
    let m = arm.mass_matrix(&SVector::<f64, 3>::new(0.3, -0.7, 0.2));
    assert_close(m[(2, 2)], 0.001433 + 0.45 * 0.09614 * 0.09614, 1e-12, "M33");
}

#[test]
fn absolute_angles_and_point_masses() {
    let arm = DoublePendulum::default();
    let (m1, m2, l1, l2) = (1.0, 2.0, 1.0, 0.5);
    let q = Vector2::new(0.4, -1.2);
    let m = arm.mass_matrix(&q);
    assert_close(m[(0, 0)], (m1 + m2) * l1 * l1, 1e-12, "M11");
    assert_close(m[(0, 1)], m2 * l1 * l2 * (q[0] - q[1]).cos(), 1e-12, "M12");
    assert_close(m[(1, 1)], m2 * l2 * l2, 1e-12, "M22");
    let g = arm.gravity(&q);
    assert_close(g[0], (m1 + m2) * 9.81 * l1 * q[0].sin(), 1e-12, "G1");
    assert_close(g[1], m2 * 9.81 * l2 * q[1].sin(), 1e-12, "G2");
}

#[test]
fn shapes_give_their_inertia_and_com() {
    let arm = Rods::default();
    // At q2 = π/2 the cross terms of M vanish: M22 = I2 + m2 r2².
    let m = arm.mass_matrix(&Vector2::new(0.0, std::f64::consts::FRAC_PI_2));
    let i2 = 2.0 * (3.0 * 0.05 * 0.05 + 0.4 * 0.4) / 12.0;
    assert_close(m[(1, 1)], i2 + 2.0 * 0.1 * 0.1, 1e-12, "M22");
    // M11 − M22 − 2·0 = I1 + m1 r1² + m2 l1² with a rod: m1 l1²/12 + m1 l1²/4 = m1 l1²/3.
    let rod = 3.0 * 0.6 * 0.6 / 3.0;
    assert_close(
        m[(0, 0)] - m[(1, 1)],
        rod + 2.0 * 0.6 * 0.6,
        1e-12,
        "M11 - M22",
    );
}

// Spatial chains: a DH model file, the same folded into constants, and a URDF file's chain.
arm_dynamics!(pub struct Ur5 = "../models/ur5.toml");
arm_dynamics!(#[armdyn(constants)] struct Ur5Constants = "../models/ur5.toml");
arm_dynamics!(#[armdyn(tip = "panda_hand_tcp")] struct Panda = "../crates/model/tests/data/panda.urdf");

/// The runtime's reference chain of a spatial model (fixed joints merged).
fn reference<const N: usize>(
    model: &armdyn::model::SpatialModel,
) -> armdyn::runtime::reference::spatial::SpatialChain<f64, N> {
    use armdyn::runtime::nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
    use armdyn::runtime::reference::spatial::{JointKind, SpatialChain, SpatialJoint, SpatialLink};
    let m = model.merge_fixed();
    let iso = |o: &armdyn::model::Origin| {
        IsometryMatrix3::from_parts(
            Translation3::from(Vector3::from(o.xyz)),
            Rotation3::from_matrix_unchecked(o.rotation()),
        )
    };
    let joints = std::array::from_fn(|i| SpatialJoint {
        kind: match m.joints[i].kind {
            armdyn::model::JointType::Prismatic => JointKind::Prismatic,
            _ => JointKind::Revolute,
        },
        origin: iso(&m.joints[i].origin),
        axis: Vector3::from(m.joints[i].axis),
        damping: m.joints[i].damping,
    });
    let links = std::array::from_fn(|i| SpatialLink {
        mass: m.joints[i].link.mass,
        com: Vector3::from(m.joints[i].link.com),
        inertia: m.joints[i].link.inertia.matrix(),
    });
    SpatialChain::new(joints, links, Vector3::from(m.gravity), iso(&m.tip)).unwrap()
}

#[test]
fn spatial_files_expand_to_arms_that_match_the_reference_chain() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let ur5 = armdyn::model::SpatialModel::from_file(&root.join("models/ur5.toml")).unwrap();
    let chain = reference::<6>(&ur5);
    let panda = armdyn::model::urdf::import_file(
        &root.join("crates/model/tests/data/panda.urdf"),
        &armdyn::model::urdf::Selection {
            root: None,
            tip: Some("panda_hand_tcp".into()),
            ..Default::default()
        },
    )
    .unwrap()
    .model;
    let panda_chain = reference::<7>(&panda);
    for k in 0..5 {
        let x = k as f64;
        let q = SVector::<f64, 7>::from_fn(|i, _| 0.3 * x - 0.2 * i as f64);
        let qd = SVector::<f64, 7>::from_fn(|i, _| 0.5 - 0.1 * x * i as f64);
        let qdd = SVector::<f64, 7>::from_fn(|i, _| 1.0 - 0.3 * i as f64);
        let (q6, qd6, qdd6) = (
            q.fixed_rows::<6>(0).into_owned(),
            qd.fixed_rows::<6>(0).into_owned(),
            qdd.fixed_rows::<6>(0).into_owned(),
        );
        let tau = Ur5::default().inverse_dynamics(&q6, &qd6, &qdd6);
        let expected = chain.inverse_dynamics(&q6, &qd6, &qdd6);
        assert!((tau - expected).amax() <= 1e-10 * expected.amax().max(1.0));
        let folded = Ur5Constants::new().inverse_dynamics(&q6, &qd6, &qdd6);
        assert!((folded - expected).amax() <= 1e-10 * expected.amax().max(1.0));
        let tau = Panda::default().inverse_dynamics(&q, &qd, &qdd);
        let expected = panda_chain.inverse_dynamics(&q, &qd, &qdd);
        assert!((tau - expected).amax() <= 1e-10 * expected.amax().max(1.0));
        let tip = Panda::default().tip_pose(&q).translation.vector;
        assert!((tip - panda_chain.tip_pose(&q).translation.vector).amax() <= 1e-12);
    }
}

// An inline spatial chain: a revolute joint with a turned origin, a prismatic joint with
// damping and limits, a fixed tool flange, a tool frame; the same folded into constants.
arm_dynamics! {
    /// A yaw joint and a slide.
    pub struct Slider {
        gravity: [0.0, -1.5, -9.81],
        base: stand,
        tip: { xyz: [0.05, 0, 0], rpy: [0, pi/2, 0] },
        joints: [
            { name: yaw, type: revolute, origin: { xyz: [0, 0, 0.1], rpy: [0.1, -pi/4, 0] },
              axis: [0, 0, 1], damping: 0.2,
              link: { name: turret, mass: 1.5, com: [0.02, 0, 0.05],
                      inertia: { ixx: 0.01, iyy: 0.012, izz: 0.008, ixy: 0.001, iyz: -0.0005 } } },
            { name: slide, type: prismatic, origin: { xyz: [0.1, 0, 0.2] }, axis: [1, 0.5, 0],
              damping: 3, limits: { lower: 0, upper: 0.3, effort: 80 },
              link: { name: carriage, mass: 0.8, com: [0.1, 0, -0.02],
                      shape: { box: { size: [0.2, 0.05, 0.04] } } } },
            { name: flange, type: fixed, origin: { xyz: [0.2, 0, 0] },
              link: { name: tool, mass: 0.3, shape: { sphere: { radius: 0.03 } } } },
        ],
    }
}

arm_dynamics! {
    #[armdyn(constants)]
    struct SliderConstants {
        gravity: [0.0, -1.5, -9.81],
        base: stand,
        tip: { xyz: [0.05, 0, 0], rpy: [0, pi/2, 0] },
        joints: [
            { name: yaw, type: revolute, origin: { xyz: [0, 0, 0.1], rpy: [0.1, -pi/4, 0] },
              axis: [0, 0, 1], damping: 0.2,
              link: { name: turret, mass: 1.5, com: [0.02, 0, 0.05],
                      inertia: { ixx: 0.01, iyy: 0.012, izz: 0.008, ixy: 0.001, iyz: -0.0005 } } },
            { name: slide, type: prismatic, origin: { xyz: [0.1, 0, 0.2] }, axis: [1, 0.5, 0],
              damping: 3, limits: { lower: 0, upper: 0.3, effort: 80 },
              link: { name: carriage, mass: 0.8, com: [0.1, 0, -0.02],
                      shape: { box: { size: [0.2, 0.05, 0.04] } } } },
            { name: flange, type: fixed, origin: { xyz: [0.2, 0, 0] },
              link: { name: tool, mass: 0.3, shape: { sphere: { radius: 0.03 } } } },
        ],
    }
}

/// The same chain as a model file, key for key.
const SLIDER_TOML: &str = r#"
name = "slider"
gravity = [0.0, -1.5, -9.81]
base = "stand"
tip = { xyz = [0.05, 0, 0], rpy = [0, "pi/2", 0] }

[[joints]]
name = "yaw"
type = "revolute"
origin = { xyz = [0, 0, 0.1], rpy = [0.1, "-pi/4", 0] }
axis = [0, 0, 1]
damping = 0.2
[joints.link]
name = "turret"
mass = 1.5
com = [0.02, 0, 0.05]
inertia = { ixx = 0.01, iyy = 0.012, izz = 0.008, ixy = 0.001, iyz = -0.0005 }

[[joints]]
name = "slide"
type = "prismatic"
origin = { xyz = [0.1, 0, 0.2] }
axis = [1, 0.5, 0]
damping = 3
limits = { lower = 0, upper = 0.3, effort = 80 }
[joints.link]
name = "carriage"
mass = 0.8
com = [0.1, 0, -0.02]
shape = { box = { size = [0.2, 0.05, 0.04] } }

[[joints]]
name = "flange"
type = "fixed"
origin = { xyz = [0.2, 0, 0] }
[joints.link]
name = "tool"
mass = 0.3
shape = { sphere = { radius = 0.03 } }
"#;

/// A uniform number in [-1, 1) from a 64-bit xorshift state.
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

#[test]
fn an_inline_chain_with_a_prismatic_joint_matches_the_reference_chain() {
    let model = armdyn::model::SpatialModel::from_toml_str(SLIDER_TOML, "slider.toml").unwrap();
    let chain = reference::<2>(&model);
    let (arm, folded) = (Slider::default(), SliderConstants::new());
    assert_eq!(dof(&arm), 2);
    let mut state = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..20 {
        let mut draw = |scale: f64| {
            SVector::<f64, 2>::from_fn(|i, _| {
                // The slide's coordinate within its limits [0, 0.3] m.
                let x = uniform(&mut state);
                if i == 1 { 0.15 + 0.15 * x } else { scale * x }
            })
        };
        let (q, qd, qdd) = (draw(3.0), draw(2.0), draw(5.0));
        let m = arm.mass_matrix(&q);
        let m_ref = chain.mass_matrix(&q);
        assert!((m - m_ref).amax() <= 1e-12 * m_ref.amax(), "M at {q:?}");
        assert!((folded.mass_matrix(&q) - m_ref).amax() <= 1e-12 * m_ref.amax());
        let tau = arm.inverse_dynamics(&q, &qd, &qdd);
        let tau_ref = chain.inverse_dynamics(&q, &qd, &qdd);
        let scale = tau_ref.amax().max(1.0);
        assert!((tau - tau_ref).amax() <= 1e-11 * scale, "tau at {q:?}");
        assert!((folded.inverse_dynamics(&q, &qd, &qdd) - tau_ref).amax() <= 1e-11 * scale);
        let tip = arm.tip_pose(&q);
        let tip_ref = chain.tip_pose(&q);
        assert!((tip.translation.vector - tip_ref.translation.vector).amax() <= 1e-12);
        assert!((tip.rotation.matrix() - tip_ref.rotation.matrix()).amax() <= 1e-12);
    }
}
