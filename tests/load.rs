//! `armdyn::load`: shipped names, model files and URDF files compiled at run time, checked
//! against the lecture's closed-form two-link arm and the runtime's reference chain; its errors.

use armdyn::prelude::*;
use armdyn::runtime::reference::TwoLinkClosedForm;
use armdyn::runtime::reference::spatial::SpatialChain;
use armdyn::{LoadError, LoadOptions, load};

#[test]
fn a_shipped_planar_arm_is_the_lectures_closed_form() {
    let arm = load("two_link", &LoadOptions::default()).unwrap();
    let names: Vec<&str> = arm.parameters().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names[0], "g");
    let view = arm.view::<2>().unwrap();
    let closed = TwoLinkClosedForm::<f64>::default();
    for (q, qd, qdd) in [
        ([0.3, -0.7], [1.1, 0.4], [-0.5, 2.0]),
        ([2.0, 1.0], [-0.3, 0.9], [1.5, -1.0]),
    ] {
        let (q, qd, qdd) = (Vector2::from(q), Vector2::from(qd), Vector2::from(qdd));
        let a = view.inverse_dynamics(&q, &qd, &qdd);
        let b = closed.inverse_dynamics(&q, &qd, &qdd);
        assert!((a - b).amax() < 1e-12 * b.amax().max(1.0), "{a} vs {b}");
        let m = view.mass_matrix(&q);
        assert!((m - closed.mass_matrix(&q)).amax() < 1e-12);
    }
}

#[test]
fn parameters_change_without_recompiling() {
    let mut arm = load("ur5", &LoadOptions::default()).unwrap();
    let q = SVector::<f64, 6>::from([0.2, -0.5, 0.9, 0.1, -0.4, 0.3]);
    let g0 = arm.view::<6>().unwrap().gravity(&q);
    // Gravity scales G linearly.
    arm.set_parameter("g", 2.0 * 9.81).unwrap();
    let g1 = arm.view::<6>().unwrap().gravity(&q);
    assert!((g1 - 2.0 * g0).amax() < 1e-12 * g0.amax());
    // The reference chain of the model with the changed value agrees.
    let mut model = arm.model().clone();
    model.gravity = model.gravity.map(|x| 2.0 * x);
    let chain = SpatialChain::<f64, 6>::from_model(&model).unwrap();
    assert!((chain.gravity(&q) - g1).amax() < 1e-9 * g1.amax());
    let e = arm.set_parameter("m99", 1.0).unwrap_err().to_string();
    assert!(e.contains("has no parameter `m99`"), "{e}");
    let e = arm.set_parameter("m1", f64::NAN).unwrap_err().to_string();
    assert!(e.contains("`m1` must be finite"), "{e}");
}

#[test]
fn a_urdf_with_a_tip_matches_the_reference_chain() {
    let options = LoadOptions {
        tip: Some("panda_hand_tcp".into()),
        derivatives: true,
        ..LoadOptions::default()
    };
    let panda = load("crates/model/tests/data/panda.urdf", &options).unwrap();
    assert_eq!(panda.dof(), 7);
    let arm = panda.view::<7>().unwrap();
    let chain = SpatialChain::<f64, 7>::from_model(panda.model()).unwrap();
    let q = SVector::<f64, 7>::from([0.1, -0.4, 0.2, -1.5, 0.3, 1.2, 0.4]);
    let qd = SVector::<f64, 7>::repeat(0.3);
    let tau = SVector::<f64, 7>::repeat(1.0);
    let a = arm.forward_dynamics(&q, &qd, &tau);
    let b = chain.forward_dynamics(&q, &qd, &tau);
    assert!((a - b).amax() < 1e-10 * b.amax().max(1.0), "{a} vs {b}");
    let d = arm.inverse_dynamics_derivatives(&q, &qd, &a);
    assert!(d.dtau_dq.iter().all(|x| x.is_finite()));
}

#[test]
fn errors_name_the_problem() {
    let e = load("no_such_arm", &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, LoadError::Unknown { .. }));
    let text = e.to_string();
    assert!(
        text.contains("`no_such_arm` is neither a model file nor a shipped model"),
        "{text}"
    );
    assert!(text.contains("ur5"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[[links]]\nmass = -1\nlength = 1\ncom = 0.5\ninertia = 0.1\n",
    )
    .unwrap();
    let e = load(bad.to_str().unwrap(), &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("mass must be > 0"), "{e}");
    let e = load("ur5", &LoadOptions::default())
        .unwrap()
        .view::<3>()
        .unwrap_err()
        .to_string();
    assert!(e.contains("has 6 movable joints, not 3"), "{e}");
    let tiny = LoadOptions {
        compile: armdyn::jit::CompileOptions {
            max_nodes: 100,
            ..Default::default()
        },
        ..LoadOptions::default()
    };
    let e = load("ur5", &tiny).unwrap_err().to_string();
    assert!(e.contains("more than the limit of 100"), "{e}");
}

#[test]
fn urdf_options_apply_to_urdf_files_only() {
    use armdyn::model::urdf::SideBranches;
    use armdyn::{UrdfOption, read};
    let cases = [
        (
            LoadOptions {
                root: Some("base".into()),
                side_branches: Some(SideBranches::Drop),
                ..LoadOptions::default()
            },
            UrdfOption::Root,
        ),
        (
            LoadOptions {
                tip: Some("hand".into()),
                ..LoadOptions::default()
            },
            UrdfOption::Tip,
        ),
        (
            LoadOptions {
                side_branches: Some(SideBranches::Drop),
                ..LoadOptions::default()
            },
            UrdfOption::SideBranches,
        ),
        (
            LoadOptions {
                locked_at: vec![("j".into(), 0.1)],
                ..LoadOptions::default()
            },
            UrdfOption::Lock,
        ),
    ];
    for (options, want) in cases {
        match read("two_link", &options) {
            Err(LoadError::NotUrdf { name, option }) => {
                assert_eq!((name.as_str(), option), ("two_link", want));
            }
            other => panic!("{want:?}: {other:?}"),
        }
    }
}

/// The side-branch options reach the URDF importer: the subtrees behind movable joints off the
/// chain (the antenna, 0.12 kg with a 0.08 kg weight on a fixed joint; the fingers, 0.04 kg
/// and 0.05 kg with a 0.015 kg tip) are merged as payload by default and left out with
/// `Drop`; locking the antenna elsewhere moves its mass and so changes G.
#[test]
fn read_selects_a_urdf_chain_with_its_side_branches() {
    use armdyn::model::AnyModel;
    use armdyn::model::urdf::SideBranches;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/crates/model/tests/data/side_branches.urdf"
    );
    let read = |side_branches, locked_at: Vec<(String, f64)>| {
        let options = LoadOptions {
            tip: Some("tcp".into()),
            side_branches,
            locked_at,
            ..LoadOptions::default()
        };
        let read = armdyn::read(path, &options).unwrap();
        assert_eq!(read.origin, path);
        let AnyModel::Spatial(model) = read.model.clone() else {
            panic!("a URDF chain is spatial")
        };
        (model, read)
    };
    let mass = |m: &armdyn::model::SpatialModel| -> f64 {
        m.merge_fixed().joints.iter().map(|j| j.link.mass).sum()
    };
    let (locked, notes) = read(None, Vec::new());
    let (dropped, _) = read(Some(SideBranches::Drop), Vec::new());
    assert!(
        (mass(&locked) - mass(&dropped) - (0.12 + 0.08 + 0.04 + 0.05 + 0.015)).abs() < 1e-12,
        "{} vs {}",
        mass(&locked),
        mass(&dropped)
    );
    assert!(
        notes.notes_text().contains("antenna"),
        "{}",
        notes.notes_text()
    );
    let (moved, _) = read(None, vec![("antenna_joint".into(), 0.8)]);
    assert!((mass(&moved) - mass(&locked)).abs() < 1e-12);
    let g = |m: &armdyn::model::SpatialModel| {
        SpatialChain::<f64, 4>::from_model(m)
            .unwrap()
            .gravity(&SVector::from([0.3, -0.4, 0.05, 0.2]))
    };
    assert!((g(&moved) - g(&locked)).amax() > 1e-6);
}

/// With the `arms` feature one call gives a planar model its generated arm and a URDF chain its
/// compiled one, each equal to the independent reference at a state.
#[cfg(feature = "arms")]
#[test]
fn any_arm_visits_generated_planar_and_compiled_spatial_arms() {
    use armdyn::arms::select::GeneratedArm;
    use armdyn::jit::select::SpatialArms;
    use armdyn::{ArmVisitor, Engine, load_any};

    /// τ at a fixed state, and whether the arm was compiled.
    struct Tau;
    impl ArmVisitor<'_> for Tau {
        type Output = (Vec<f64>, bool);
        fn planar<A, const N: usize>(self, arm: A) -> Self::Output
        where
            A: GeneratedArm<N>,
        {
            let (q, qd, qdd) = state::<N>();
            (
                arm.inverse_dynamics(&q, &qd, &qdd).as_slice().to_vec(),
                false,
            )
        }
        fn spatial<const N: usize>(self, arms: SpatialArms<'_, N>) -> Self::Output {
            let (q, qd, qdd) = state::<N>();
            let arm = arms.compiled.unwrap();
            let tau = arm.inverse_dynamics(&q, &qd, &qdd);
            let reference = arms.chain.inverse_dynamics(&q, &qd, &qdd);
            assert!((tau - reference).amax() < 1e-12 * reference.amax().max(1.0));
            (tau.as_slice().to_vec(), true)
        }
    }
    fn state<const N: usize>() -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
        (
            SVector::from_fn(|i, _| 0.3 - 0.2 * i as f64),
            SVector::from_fn(|i, _| 0.5 + 0.1 * i as f64),
            SVector::from_fn(|i, _| -1.0 + 0.4 * i as f64),
        )
    }
    let (tau, compiled) = load_any("two_link", &LoadOptions::default(), Engine::Compiled)
        .unwrap()
        .visit(Tau)
        .unwrap();
    assert!(!compiled);
    let (q, qd, qdd) = state::<2>();
    let closed = TwoLinkClosedForm::<f64>::default().inverse_dynamics(&q, &qd, &qdd);
    assert!((tau[0] - closed[0]).abs() < 1e-12 && (tau[1] - closed[1]).abs() < 1e-12);
    let options = LoadOptions {
        tip: Some("ee_link".into()),
        ..LoadOptions::default()
    };
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/crates/model/tests/data/ur5.urdf"
    );
    let (tau, compiled) = load_any(path, &options, Engine::Compiled)
        .unwrap()
        .visit(Tau)
        .unwrap();
    assert!(compiled && tau.len() == 6);
    // The reference engine compiles nothing.
    let reference = load_any(path, &options, Engine::Reference).unwrap();
    assert!(reference.compiled().is_none());
}
