//! `Model::validate` on hand-built models, and the generic `validate` with a
//! front end's own location type.

use armdyn_model::{
    AngleConvention, DampingConvention, FieldError, IdentifierError, Issue, IssueKind, Link,
    Located, Model, RawLink, RawModel, RawShape, validate,
};

fn link(name: &str, mass: f64, length: f64, com: f64, inertia: f64, damping: f64) -> Link {
    Link {
        name: name.into(),
        mass,
        length,
        com,
        inertia,
        damping,
    }
}

#[test]
fn a_good_hand_built_model_validates() {
    let model = Model {
        name: "arm".into(),
        gravity: 9.81,
        angles: AngleConvention::Relative,
        damping: DampingConvention::Relative,
        links: vec![link("upper", 2.0, 0.3, 0.15, 0.02, 0.1)],
    };
    assert_eq!(model.validate(), Ok(()));
}

#[test]
fn validate_reports_the_same_problems_as_the_toml_loader() {
    let model = Model {
        name: "my arm".into(),
        gravity: f64::NAN,
        angles: AngleConvention::Absolute,
        damping: DampingConvention::Absolute,
        links: vec![
            link("forearm", -1.0, 0.3, 0.5, -0.1, 0.0),
            link("forearm", 1.0, 0.0, -0.2, 0.0, f64::INFINITY),
            link("fn", 1.0, 1.0, 0.5, 0.1, -2.0),
        ],
    };
    let errors = model.validate().expect_err("many problems");

    let expected = [
        ("name", "name `my arm` is not a valid identifier"),
        ("gravity", "gravity must be finite, got NaN"),
        ("links[1].mass", "links[1].mass must be > 0 kg, got -1"),
        (
            "links[1].com",
            "links[1].com = 0.5 m lies beyond the link's length 0.3 m",
        ),
        (
            "links[1].inertia",
            "links[1].inertia must be >= 0 kg·m², got -0.1",
        ),
        (
            "links[2].name",
            "duplicate link name `forearm` (also links[1])",
        ),
        ("links[2].length", "links[2].length must be > 0 m, got 0"),
        ("links[2].com", "links[2].com must be >= 0 m, got -0.2"),
        (
            "links[2].damping",
            "links[2].damping must be finite, got inf",
        ),
        ("links[3].name", "links[3].name `fn` is a Rust keyword"),
        (
            "links[3].damping",
            "links[3].damping must be >= 0 N·m·s/rad, got -2",
        ),
    ];
    let got: Vec<(&str, &str)> = errors
        .iter()
        .map(|e| (e.field.as_str(), e.message.as_str()))
        .collect();
    assert_eq!(got.len(), expected.len(), "{got:#?}");
    for ((field, message), (want_field, want_text)) in got.iter().zip(expected) {
        assert_eq!(*field, want_field);
        assert!(
            message.starts_with(want_text),
            "{message:?} vs {want_text:?}"
        );
    }

    // The same model written as TOML gives the same (field, message) pairs.
    let src = r#"
name = "my arm"
gravity = nan
angles = "absolute"

[[links]]
name = "forearm"
mass = -1.0
length = 0.3
com = 0.5
inertia = -0.1

[[links]]
name = "forearm"
mass = 1.0
length = 0.0
com = -0.2
inertia = 0.0
damping = inf

[[links]]
name = "fn"
mass = 1.0
length = 1.0
com = 0.5
inertia = 0.1
damping = -2.0
"#;
    let err = Model::from_toml_str(src, "same.toml").expect_err("many problems");
    let mut from_toml: Vec<FieldError> = err
        .problems
        .into_iter()
        .map(|p| FieldError {
            field: p.field,
            message: p.message,
            kind: p.kind.expect("a validation problem has a kind"),
        })
        .collect();
    let mut from_rust = errors;
    let key = |e: &FieldError| (e.field.clone(), e.message.clone());
    from_toml.sort_by_key(key);
    from_rust.sort_by_key(key);
    // NaN ≠ NaN: compare the gravity kind by its rendering, the rest in full.
    assert_eq!(from_toml.len(), from_rust.len());
    for (t, r) in from_toml.iter().zip(&from_rust) {
        assert_eq!((&t.field, &t.message), (&r.field, &r.message));
        if t.field != "gravity" {
            assert_eq!(t.kind, r.kind);
        }
    }
    // The kinds say what is wrong without parsing the messages.
    let kind_of = |field: &str| {
        from_rust
            .iter()
            .find(|e| e.field == field)
            .map(|e| &e.kind)
            .unwrap()
    };
    assert_eq!(
        kind_of("links[3].name"),
        &IssueKind::LinkName {
            field: "links[3].name".into(),
            name: "fn".into(),
            reason: IdentifierError::Keyword
        }
    );
    assert_eq!(
        kind_of("links[2].name"),
        &IssueKind::DuplicateLinkName {
            name: "forearm".into(),
            first: 1
        }
    );
    assert!(matches!(
        kind_of("gravity"),
        IssueKind::NotFinite { value, .. } if value.is_nan()
    ));
}

#[test]
fn validate_rejects_an_empty_model_and_bad_angles_cannot_be_built() {
    let model = Model {
        name: "empty".into(),
        gravity: 9.81,
        angles: AngleConvention::Relative,
        damping: DampingConvention::Relative,
        links: vec![],
    };
    let errors = model.validate().expect_err("no links");
    assert_eq!(
        errors,
        vec![FieldError {
            field: "links".into(),
            message: "a model needs at least one link".into(),
            kind: IssueKind::NoLinks,
        }]
    );
    assert_eq!(errors[0].to_string(), "a model needs at least one link");
}

/// A location type of a hypothetical token-based front end.
#[derive(Debug, Clone, PartialEq)]
struct Token(&'static str);

fn at<T>(value: T, token: &'static str) -> Option<Located<T, Token>> {
    Some(Located::new(value, Token(token)))
}

fn raw_link(table: &'static str) -> RawLink<Token> {
    RawLink {
        at: Token(table),
        name: None,
        mass: None,
        length: None,
        com: None,
        inertia: None,
        damping: None,
        shape: None,
    }
}

#[test]
fn generic_validate_applies_defaults_and_resolves_shapes() {
    let raw = RawModel {
        name: None,
        gravity: None,
        angles: None,
        damping: None,
        links: vec![
            RawLink {
                mass: at(2.0, "m1"),
                length: at(0.5, "l1"),
                shape: at(RawShape::Rod, "s1"),
                ..raw_link("link1")
            },
            RawLink {
                name: at("tip".to_string(), "n2"),
                mass: at(1.0, "m2"),
                length: at(0.4, "l2"),
                shape: at(RawShape::Cylinder { radius: 0.1 }, "s2"),
                damping: at(0.3, "b2"),
                ..raw_link("link2")
            },
            RawLink {
                mass: at(0.5, "m3"),
                length: at(0.2, "l3"),
                shape: at(RawShape::Point, "s3"),
                ..raw_link("link3")
            },
        ],
        links_at: Token("links"),
    };
    let model = validate(raw, "from_macro").expect("valid");
    assert_eq!(model.name, "from_macro");
    assert_eq!(model.gravity, 9.81);
    assert_eq!(model.angles, AngleConvention::Relative);
    assert_eq!(model.dof(), 3);
    let names: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["link1", "tip", "link3"]);
    assert_eq!(model.links[0].inertia, 2.0 * 0.25 / 12.0);
    assert_eq!(model.links[0].com, 0.25);
    assert_eq!(model.links[1].inertia, 1.0 * (3.0 * 0.01 + 0.16) / 12.0);
    assert_eq!(model.links[1].com, 0.2);
    assert_eq!(model.links[1].damping, 0.3);
    assert_eq!(model.links[2].inertia, 0.0);
    assert_eq!(model.links[2].com, 0.2);
}

#[test]
fn generic_validate_reports_each_issue_at_its_token() {
    let raw = RawModel {
        name: at("ok_name".to_string(), "name"),
        gravity: at(-1.0, "g"),
        angles: at("sideways".to_string(), "angles"),
        damping: at("viscous".to_string(), "damping"),
        links: vec![
            RawLink {
                mass: at(0.0, "m1"),
                length: at(1.0, "l1"),
                inertia: at(0.1, "i1"),
                shape: at(RawShape::Rod, "s1"),
                ..raw_link("link1")
            },
            RawLink {
                length: at(1.0, "l2"),
                shape: at(RawShape::Cylinder { radius: -1.0 }, "s2"),
                ..raw_link("link2")
            },
        ],
        links_at: Token("links"),
    };
    let issues = validate(raw, "unused").expect_err("invalid");
    let messages: Vec<String> = issues.iter().map(Issue::message).collect();
    let got: Vec<(&str, &str, &str)> = issues
        .iter()
        .zip(&messages)
        .map(|(i, m): (&Issue<Token>, _)| (i.at.0, i.field.as_str(), m.as_str()))
        .collect();
    assert_eq!(
        got,
        [
            ("g", "gravity", "gravity must be >= 0 m/s², got -1"),
            (
                "angles",
                "angles",
                "angles must be \"relative\" or \"absolute\", got \"sideways\""
            ),
            (
                "damping",
                "damping",
                "damping must be \"relative\" (joint rates) or \"absolute\" (link rates), got \
                 \"viscous\""
            ),
            ("m1", "links[1].mass", "links[1].mass must be > 0 kg, got 0"),
            (
                "s1",
                "links[1]",
                "links[1]: give either `inertia` or `shape`, not both"
            ),
            ("link2", "links[2].mass", "links[2].mass is missing"),
            (
                "s2",
                "links[2].shape.cylinder.radius",
                "links[2].shape.cylinder.radius must be > 0 m, got -1"
            ),
        ]
    );
}

#[test]
fn generic_validate_reports_no_links_at_links_at() {
    let raw: RawModel<Token> = RawModel {
        name: None,
        gravity: None,
        angles: None,
        damping: None,
        links: vec![],
        links_at: Token("links"),
    };
    let issues = validate(raw, "m").expect_err("no links");
    assert_eq!(
        issues,
        vec![Issue {
            at: Token("links"),
            field: "links".into(),
            kind: IssueKind::NoLinks,
        }]
    );
}
