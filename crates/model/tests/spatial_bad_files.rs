//! Bad spatial model files: every problem is reported at once, at its line
//! and column, with the field and a message naming it.

use armdyn_model::{AnyModel, SpatialModel};

struct Case {
    what: &'static str,
    src: &'static str,
    /// (line, column, field, substring of the message), in report order.
    expect: &'static [(usize, usize, &'static str, &'static str)],
}

const CASES: &[Case] = &[
    Case {
        what: "unknown keys with suggestions, all at once",
        src: "\
nmae = \"x\"
[[joints]]
type = \"revolute\"
axes = [0, 0, 1]
[joints.link]
mas = 1
shape = \"point\"
",
        expect: &[
            (1, 1, "nmae", "unknown key `nmae`; did you mean `name`?"),
            (2, 1, "joints[1].axis", "joints[1].axis is missing"),
            (
                4,
                1,
                "joints[1].axes",
                "unknown key `joints[1].axes`; did you mean `axis`?",
            ),
            (
                5,
                1,
                "joints[1].link.mass",
                "joints[1].link.mass is missing",
            ),
            (
                6,
                1,
                "joints[1].link.mas",
                "unknown key `joints[1].link.mas`; did you mean `mass`?",
            ),
        ],
    },
    Case {
        what: "bad values",
        src: "\
gravity = 9.81
[[joints]]
type = \"screw\"
axis = [0, 0, 0]
damping = -1
origin = { xyz = [0, 0], rpy = [0, \"pi/0\", 0] }
[joints.link]
mass = -2
com = [0, 0, \"x\"]
inertia = { ixx = 1, iyy = 1, izz = 3 }
",
        expect: &[
            (1, 11, "gravity", "gravity of a spatial model is a vector"),
            (
                3,
                8,
                "joints[1].type",
                "joints[1].type must be \"revolute\", \"continuous\", \"prismatic\" or \"fixed\", got \"screw\"",
            ),
            (
                4,
                8,
                "joints[1].axis",
                "joints[1].axis must be a nonzero direction",
            ),
            (
                5,
                11,
                "joints[1].damping",
                "joints[1].damping must be >= 0 N·m·s/rad, got -1",
            ),
            (
                6,
                18,
                "joints[1].origin.xyz",
                "joints[1].origin.xyz must be an array of 3 numbers, got 2 entries",
            ),
            (
                6,
                36,
                "joints[1].origin.rpy[2]",
                "must be a number (rad) or an expression like \"pi/2\"",
            ),
            (
                8,
                8,
                "joints[1].link.mass",
                "joints[1].link.mass must be > 0 kg, got -2",
            ),
            (
                9,
                14,
                "joints[1].link.com[3]",
                "joints[1].link.com[3] must be a number, got a string",
            ),
            (
                10,
                11,
                "joints[1].link.inertia",
                "joints[1].link.inertia violates the triangle inequality",
            ),
        ],
    },
    Case {
        what: "limits and joint types",
        src: "\
[[joints]]
type = \"continuous\"
axis = [1, 0, 0]
limits = { lower = -1, velocity = -3 }
[[joints]]
type = \"revolute\"
axis = [1, 0, 0]
limits = { lower = 1, upper = 0, effrot = 3 }
[[joints]]
type = \"fixed\"
axis = [1, 0, 0]
[[joints]]
type = \"floating\"
",
        expect: &[
            (
                4,
                20,
                "joints[1].limits.lower",
                "joints[1].limits.lower is not allowed: a continuous joint has no position limits",
            ),
            (
                4,
                35,
                "joints[1].limits.velocity",
                "joints[1].limits.velocity must be >= 0",
            ),
            (
                8,
                31,
                "joints[2].limits.upper",
                "joints[2].limits.upper = 0 lies below the lower limit 1",
            ),
            (
                8,
                34,
                "joints[2].limits.effrot",
                "unknown key `joints[2].limits.effrot`; did you mean `effort`?",
            ),
            (
                11,
                8,
                "joints[3].axis",
                "joints[3].axis is not allowed: a fixed joint does not move",
            ),
            (
                13,
                8,
                "joints[4].type",
                "joints[4].type \"floating\" is not supported",
            ),
        ],
    },
    Case {
        what: "duplicate names and no movable joint",
        src: "\
base = \"arm\"
[[joints]]
name = \"j\"
type = \"fixed\"
[joints.link]
name = \"arm\"
[[joints]]
name = \"j\"
type = \"fixed\"
",
        expect: &[
            (
                2,
                1,
                "joints",
                "a spatial model needs at least one movable joint",
            ),
            (
                2,
                1,
                "joints[1].link.name",
                "duplicate link name `arm` (also the base)",
            ),
            (
                7,
                1,
                "joints[2].name",
                "duplicate joint name `j` (also joints[1])",
            ),
        ],
    },
    Case {
        what: "a joint that moves nothing",
        src: "\
[[joints]]
type = \"revolute\"
axis = [0, 0, 1]
[joints.link]
mass = 1
shape = \"point\"
com = [1, 0, 0]
[[joints]]
type = \"revolute\"
axis = [0, 0, 1]
",
        expect: &[(
            8,
            1,
            "joints[2]",
            "joints[2] (joint `joint2`) moves no mass",
        )],
    },
    Case {
        what: "DH table problems",
        src: "\
convention = \"denavit\"
[[dh]]
joint = \"fixed\"
a = 0
alpha = 0
d = 0
[dh.link]
mass = 1
shape = { cone = { radius = 1 } }
",
        expect: &[
            (
                1,
                14,
                "convention",
                "convention must be \"standard\" or \"modified\" (Craig), got \"denavit\"",
            ),
            (
                2,
                1,
                "dh[1].theta",
                "dh[1].theta is missing (write 0 for a zero entry)",
            ),
            (
                3,
                9,
                "dh[1].joint",
                "dh[1].joint must be \"revolute\", \"continuous\" or \"prismatic\", got \"fixed\"",
            ),
            (
                9,
                11,
                "dh[1].link.shape.cone",
                "unknown key `dh[1].link.shape.cone`",
            ),
        ],
    },
    Case {
        what: "DH without a convention, joints beside it",
        src: "\
[[joints]]
type = \"revolute\"
[[dh]]
joint = \"revolute\"
a = 0
alpha = 0
d = 0
theta = 0
",
        expect: &[
            (
                1,
                1,
                "joints",
                "a model is either `[[joints]]` or a DH table",
            ),
            (1, 3, "joints", "unknown key `joints`"),
            (3, 1, "convention", "convention is missing"),
        ],
    },
    Case {
        what: "shape problems",
        src: "\
[[joints]]
type = \"prismatic\"
axis = [0, 0, 1]
[joints.link]
mass = 1
inertia = { ixx = 1, iyy = 1 }
shape = { box = { size = [1, 0, 1] } }
[[joints]]
type = \"prismatic\"
axis = [0, 0, 1]
[joints.link]
mass = 1
shape = { cylinder = { radius = 0.1, axis = [0, 0, 0] } }
",
        expect: &[
            (
                7,
                9,
                "joints[1].link",
                "joints[1].link: give either `inertia` or `shape`, not both",
            ),
            (
                13,
                22,
                "joints[2].link.shape.cylinder.length",
                "joints[2].link.shape.cylinder.length is missing",
            ),
            (
                13,
                45,
                "joints[2].link.shape.cylinder.axis",
                "must be a nonzero direction",
            ),
        ],
    },
    Case {
        what: "zero mass, a tensor that is not positive semi-definite, a missing tensor",
        src: "\
[[joints]]
type = \"revolute\"
axis = [0, 0, 1]
[joints.link]
mass = 0
inertia = { ixx = 1, iyy = 1, izz = 1, ixy = 2 }
[[joints]]
type = \"revolute\"
axis = [0, 0, 1]
[joints.link]
mass = 1
com = [0.1, 0, 0]
",
        expect: &[
            (
                5,
                8,
                "joints[1].link.mass",
                "joints[1].link.mass must be > 0 kg, got 0",
            ),
            (
                6,
                11,
                "joints[1].link.inertia",
                "joints[1].link.inertia is not positive semi-definite",
            ),
            (
                10,
                1,
                "joints[2].link.inertia",
                "joints[2].link: missing `inertia` (or `shape`)",
            ),
        ],
    },
    Case {
        what: "values beyond the bounds of every model file (planar files' message)",
        src: "\
[[joints]]
type = \"revolute\"
origin = { xyz = [1.7e308, 0, 0] }
axis = [0, 0, 1]
[[joints]]
type = \"revolute\"
origin = { xyz = [0, 0, 1e200] }
axis = [0, 0, 1]
[joints.link]
mass = 1e308
com = [1e-320, 0, 0]
inertia = { ixx = 1e308, iyy = 1e308, izz = 1e308 }
",
        expect: &[
            (
                3,
                19,
                "joints[1].origin.xyz[1]",
                "joints[1].origin.xyz[1] = 1.7e308 m is too large: model values must be at most 1e50 (products of larger ones overflow)",
            ),
            (
                7,
                25,
                "joints[2].origin.xyz[3]",
                "joints[2].origin.xyz[3] = 1e200 m is too large",
            ),
            (
                10,
                8,
                "joints[2].link.mass",
                "joints[2].link.mass = 1e308 kg is too large: model values must be at most 1e50",
            ),
            (
                11,
                8,
                "joints[2].link.com[1]",
                "joints[2].link.com[1] = 1e-320 m is too small: non-zero model values must be at least 1e-50 (write 0 for none)",
            ),
            (
                12,
                19,
                "joints[2].link.inertia.ixx",
                "joints[2].link.inertia.ixx = 1e308 kg·m² is too large",
            ),
            (
                12,
                32,
                "joints[2].link.inertia.iyy",
                "joints[2].link.inertia.iyy = 1e308 kg·m² is too large",
            ),
            (
                12,
                45,
                "joints[2].link.inertia.izz",
                "joints[2].link.inertia.izz = 1e308 kg·m² is too large",
            ),
        ],
    },
];

#[test]
fn bad_spatial_files_are_reported_in_full() {
    for case in CASES {
        let err = SpatialModel::from_toml_str(case.src, "bad.toml").unwrap_err();
        let got: Vec<(usize, usize, &str, &str)> = err
            .problems
            .iter()
            .map(|p| (p.line, p.column, p.field.as_str(), p.message.as_str()))
            .collect();
        assert_eq!(got.len(), case.expect.len(), "{}: got\n{err}", case.what);
        for (g, e) in got.iter().zip(case.expect) {
            assert_eq!(
                (g.0, g.1, g.2),
                (e.0, e.1, e.2),
                "{}: {g:?}\n{err}",
                case.what
            );
            assert!(
                g.3.contains(e.3),
                "{}: {:?} lacks {:?}",
                case.what,
                g.3,
                e.3
            );
        }
        // The same through the dispatching loader.
        assert_eq!(
            AnyModel::from_toml_str(case.src, "bad.toml").unwrap_err(),
            err,
            "{}",
            case.what
        );
    }
}

#[test]
fn syntax_errors_have_a_position() {
    let err = SpatialModel::from_toml_str("[[joints]]\ntype = \n", "s.toml").unwrap_err();
    assert_eq!(err.problems.len(), 1);
    assert_eq!(err.problems[0].line, 2);
    assert!(err.problems[0].message.starts_with("TOML syntax error"));
}

/// Every problem of a bad spatial file carries its kind, with the values it is about.
#[test]
fn every_problem_has_a_kind() {
    use armdyn_model::IssueKind;
    use armdyn_model::spatial_issue::{AxisProblem, InertiaProblem, ReadIssue, SpatialIssue};

    for case in CASES {
        let err = SpatialModel::from_toml_str(case.src, "bad.toml").unwrap_err();
        for p in &err.problems {
            assert!(p.kind.is_some(), "{}: {p:?} has no kind", case.what);
        }
    }
    let src = "\
nmae = \"x\"
[[joints]]
type = \"floating\"
[[joints]]
type = \"revolute\"
axis = [0, 0]
damping = -2
[joints.link]
mass = -1
com = [0, \"a\", 0]
[[joints]]
type = \"fixed\"
axis = [0, 0, 0]
[[joints]]
type = \"prismatic\"
axis = [0, 0, 0]
[joints.link]
mass = 1
inertia = { ixx = 1, iyy = 1, izz = 3 }
";
    let err = SpatialModel::from_toml_str(src, "bad.toml").unwrap_err();
    let kinds: Vec<(usize, &str, &IssueKind)> = err
        .problems
        .iter()
        .map(|p| (p.line, p.field.as_str(), p.kind.as_ref().expect("a kind")))
        .collect();
    let read = |k: &IssueKind| match k {
        IssueKind::Spatial(SpatialIssue::Read(r)) => Some(r.clone()),
        _ => None,
    };
    assert_eq!(kinds.len(), 10, "{err}");
    assert_eq!(
        read(kinds[0].2),
        Some(ReadIssue::UnknownKey {
            field: "nmae".into(),
            suggestion: Some("name")
        })
    );
    assert_eq!(
        read(kinds[1].2),
        Some(ReadIssue::UnsupportedJointType {
            field: "joints[1].type".into(),
            got: "floating".into()
        })
    );
    assert_eq!(
        (kinds[2].0, read(kinds[2].2)),
        (
            6,
            Some(ReadIssue::Count {
                field: "joints[2].axis".into(),
                expected: 3,
                got: 2
            })
        )
    );
    assert_eq!(
        kinds[3].2,
        &IssueKind::Negative {
            field: "joints[2].damping".into(),
            unit: "N·m·s/rad",
            value: -2.0
        }
    );
    assert_eq!(
        kinds[4].2,
        &IssueKind::NoInertia {
            link: "joints[2].link".into()
        }
    );
    assert_eq!(
        kinds[5].2,
        &IssueKind::NotPositive {
            field: "joints[2].link.mass".into(),
            unit: "kg",
            value: -1.0
        }
    );
    assert_eq!(
        read(kinds[6].2),
        Some(ReadIssue::WrongKind {
            field: "joints[2].link.com[2]".into(),
            expected: "must be a number".into(),
            got: "a string"
        })
    );
    assert_eq!(
        read(kinds[7].2),
        Some(ReadIssue::OnFixedJoint {
            field: "joints[3].axis".into()
        })
    );
    assert_eq!(
        kinds[8].2,
        &IssueKind::Spatial(SpatialIssue::Axis {
            field: "joints[4].axis".into(),
            problem: AxisProblem::Zero([0.0; 3])
        })
    );
    assert!(
        matches!(
            kinds[9].2,
            IssueKind::Spatial(SpatialIssue::Inertia {
                field,
                problem: InertiaProblem::Triangle([a, b, c]),
            }) if field == "joints[4].link.inertia" && (*a, *b, *c) == (1.0, 1.0, 3.0)
        ),
        "{:?}",
        kinds[9]
    );
}

/// A URDF file's problems carry their kinds too.
#[test]
fn every_urdf_problem_has_a_kind() {
    use armdyn_model::IssueKind;
    use armdyn_model::spatial_issue::{LimitProblem, NameOf, ReadIssue, SpatialIssue, UrdfIssue};
    use armdyn_model::urdf::{Selection, import};

    let urdf = r#"<robot name="r">
  <link name="base"/>
  <link name="a">
    <inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1"/></inertial>
  </link>
  <link name="a"/>
  <link name="b">
    <inertial><mass value="1"/><inertia ixx="x" iyy="1" izz="1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="1" upper="0" velocity="-2" effort="1"/>
  </joint>
  <joint name="j2" type="spherical">
    <parent link="a"/><child link="b"/>
  </joint>
</robot>"#;
    let err = import(urdf, "r.urdf", &Selection::default()).unwrap_err();
    let kinds: Vec<&IssueKind> = err
        .problems
        .iter()
        .map(|p| p.kind.as_ref().expect("a kind"))
        .collect();
    // The structure is checked first: the link defined twice stops the import.
    assert_eq!(
        kinds,
        [&IssueKind::from(UrdfIssue::DefinedTwice {
            of: NameOf::Link,
            name: "a".into()
        })],
        "{err}"
    );
    let err = import(
        &urdf.replace(r#"<link name="a"/>"#, ""),
        "r.urdf",
        &Selection::default(),
    )
    .unwrap_err();
    let kinds: Vec<&IssueKind> = err
        .problems
        .iter()
        .map(|p| p.kind.as_ref().expect("a kind"))
        .collect();
    assert_eq!(
        kinds,
        [
            &IssueKind::Spatial(SpatialIssue::Limit {
                field: "joint `j1`.limit.upper".into(),
                problem: LimitProblem::BelowLower {
                    upper: 0.0,
                    lower: 1.0
                }
            }),
            &IssueKind::Spatial(SpatialIssue::Limit {
                field: "joint `j1`.limit.velocity".into(),
                problem: LimitProblem::Negative {
                    value: -2.0,
                    unit: "rad/s"
                }
            }),
            &IssueKind::NotPositive {
                field: "link `a`.mass".into(),
                unit: "kg",
                value: -1.0
            },
            &IssueKind::from(ReadIssue::UnknownJointType {
                field: "joint `j2`.type".into(),
                got: "spherical".into()
            }),
            &IssueKind::from(ReadIssue::NotANumber {
                field: "link `b`.inertia.ixx".into(),
                text: "x".into()
            }),
        ],
        "{err}"
    );
}
