//! Bad model files are rejected with every problem located at the offending
//! text: (line, column, field, message).

use armdyn_model::{Model, ModelError};

struct Case {
    what: &'static str,
    src: &'static str,
    /// (line, column, field, substring of the message), in report order.
    expect: &'static [(usize, usize, &'static str, &'static str)],
}

const CASES: &[Case] = &[
    Case {
        what: "missing mass",
        src: "\
[[links]]
length = 1.0
com = 0.5
inertia = 0.1
",
        expect: &[(1, 1, "links[1].mass", "links[1].mass is missing")],
    },
    Case {
        what: "missing mass in the third link",
        src: "\
[[links]]
mass = 1
length = 1
shape = \"rod\"
[[links]]
mass = 1
length = 1
shape = \"rod\"
  [[links]]
  length = 1
  shape = \"rod\"
",
        expect: &[(9, 3, "links[3].mass", "links[3].mass is missing")],
    },
    Case {
        what: "unknown key",
        src: "\
[[links]]
masss = 2.0
length = 1.0
com = 0.5
inertia = 0.1
",
        // As in spatial files: the misspelt key, and the value it was meant to give.
        expect: &[
            (1, 1, "links[1].mass", "links[1].mass is missing"),
            (
                2,
                1,
                "links[1].masss",
                "unknown key `links[1].masss`; did you mean `mass`?",
            ),
        ],
    },
    Case {
        what: "unknown top-level key",
        src: "\
name = \"arm\"
gravitation = 9.81
",
        expect: &[
            (1, 1, "links", "a model needs at least one link"),
            (
                2,
                1,
                "gravitation",
                "unknown key `gravitation`; expected one of `name`, `gravity`",
            ),
        ],
    },
    Case {
        what: "string where a number belongs",
        src: "\
[[links]]
mass = \"heavy\"
length = 1.0
com = 0.5
inertia = 0.1
",
        expect: &[(
            2,
            8,
            "links[1].mass",
            "links[1].mass: invalid type: string \"heavy\", expected a number",
        )],
    },
    Case {
        what: "string where the name belongs",
        src: "\
name = 42
",
        expect: &[
            (1, 1, "links", "a model needs at least one link"),
            (
                1,
                8,
                "name",
                "invalid type: integer `42`, expected a string",
            ),
        ],
    },
    Case {
        what: "mass 0",
        src: "\
[[links]]
mass = 0
length = 1.0
com = 0.5
inertia = 0.1
",
        expect: &[(2, 8, "links[1].mass", "links[1].mass must be > 0 kg, got 0")],
    },
    Case {
        what: "mass -1 in the second link",
        src: "\
[[links]]
mass = 1
length = 1
shape = \"rod\"

[[links]]
mass = -1
length = 1
shape = \"rod\"
",
        expect: &[(
            7,
            8,
            "links[2].mass",
            "links[2].mass must be > 0 kg, got -1",
        )],
    },
    Case {
        what: "length 0",
        src: "\
[[links]]
mass = 1.0
length = 0.0
com = 0.0
inertia = 0.1
",
        expect: &[(
            3,
            10,
            "links[1].length",
            "links[1].length must be > 0 m, got 0",
        )],
    },
    Case {
        what: "negative inertia",
        src: "\
[[links]]
mass = 1.0
length = 1.0
com = 0.5
inertia = -0.1
",
        expect: &[(
            5,
            11,
            "links[1].inertia",
            "links[1].inertia must be >= 0 kg·m², got -0.1",
        )],
    },
    Case {
        what: "negative damping",
        src: "\
[[links]]
mass = 1.0
length = 1.0
shape = \"rod\"
damping = -0.5
",
        expect: &[(
            5,
            11,
            "links[1].damping",
            "links[1].damping must be >= 0 N·m·s/rad, got -0.5",
        )],
    },
    Case {
        what: "nan",
        src: "\
gravity = nan
[[links]]
mass = nan
length = 1.0
shape = \"rod\"
",
        expect: &[
            (1, 11, "gravity", "gravity must be finite, got NaN"),
            (
                3,
                8,
                "links[1].mass",
                "links[1].mass must be finite, got NaN",
            ),
        ],
    },
    Case {
        what: "inf",
        src: "\
gravity = +inf
[[links]]
mass = 1.0
length = inf
com = 0.5
inertia = -inf
",
        expect: &[
            (1, 11, "gravity", "gravity must be finite, got inf"),
            (
                4,
                10,
                "links[1].length",
                "links[1].length must be finite, got inf",
            ),
            (
                6,
                11,
                "links[1].inertia",
                "links[1].inertia must be finite, got -inf",
            ),
        ],
    },
    Case {
        what: "links = []",
        src: "\
name = \"arm\"
links = []
",
        expect: &[(2, 9, "links", "a model needs at least one link")],
    },
    Case {
        what: "no links key at all",
        src: "\
name = \"arm\"
gravity = 9.81
",
        expect: &[(1, 1, "links", "a model needs at least one link")],
    },
    Case {
        what: "empty file",
        src: "",
        expect: &[(1, 1, "links", "a model needs at least one link")],
    },
    Case {
        what: "both inertia and shape",
        src: "\
[[links]]
mass = 1.0
length = 1.0
inertia = 0.1
shape = \"rod\"
",
        expect: &[(
            5,
            9,
            "links[1]",
            "links[1]: give either `inertia` or `shape`, not both",
        )],
    },
    Case {
        what: "neither inertia nor shape",
        src: "\
[[links]]
mass = 1.0
length = 1.0
com = 0.5
",
        expect: &[(
            1,
            1,
            "links[1].inertia",
            "links[1]: missing `inertia` (or `shape`)",
        )],
    },
    Case {
        what: "com missing without a shape",
        src: "\
[[links]]
mass = 1.0
length = 1.0
inertia = 0.1
",
        expect: &[(1, 1, "links[1].com", "links[1].com is missing")],
    },
    Case {
        what: "com beyond length",
        src: "\
[[links]]
mass = 1.0
length = 0.3
com = 0.5
inertia = 0.1
",
        expect: &[(
            4,
            7,
            "links[1].com",
            "links[1].com = 0.5 m lies beyond the link's length 0.3 m",
        )],
    },
    Case {
        what: "com beyond length with a shape",
        src: "\
[[links]]
mass = 1.0
length = 0.3
com = 0.31
shape = \"point\"
",
        expect: &[(
            4,
            7,
            "links[1].com",
            "links[1].com = 0.31 m lies beyond the link's length 0.3 m",
        )],
    },
    Case {
        what: "negative com",
        src: "\
[[links]]
mass = 1.0
length = 0.3
com = -0.1
inertia = 0.1
",
        expect: &[(
            4,
            7,
            "links[1].com",
            "links[1].com must be >= 0 m, got -0.1",
        )],
    },
    Case {
        what: "bad angles string",
        src: "\
angles = \"cartesian\"
[[links]]
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(
            1,
            10,
            "angles",
            "angles must be \"relative\" or \"absolute\", got \"cartesian\"",
        )],
    },
    Case {
        what: "bad link name",
        src: "\
[[links]]
name = \"2nd-link\"
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(
            2,
            8,
            "links[1].name",
            "links[1].name `2nd-link` is not a valid identifier",
        )],
    },
    Case {
        what: "link name that is a keyword",
        src: "\
[[links]]
name = \"fn\"
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(
            2,
            8,
            "links[1].name",
            "links[1].name `fn` is a Rust keyword",
        )],
    },
    Case {
        what: "empty link name",
        src: "\
[[links]]
name = \"\"
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(2, 8, "links[1].name", "links[1].name \"\" is empty")],
    },
    Case {
        what: "duplicate link names",
        src: "\
[[links]]
name = \"forearm\"
mass = 1.0
length = 1.0
shape = \"rod\"

[[links]]
name = \"forearm\"
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(
            8,
            8,
            "links[2].name",
            "duplicate link name `forearm` (also links[1])",
        )],
    },
    Case {
        what: "explicit name clashing with a default name",
        src: "\
links = [
  { mass = 1, length = 1, shape = \"rod\" },
  { name = \"link1\", mass = 1, length = 1, shape = \"rod\" },
]
",
        expect: &[(
            3,
            12,
            "links[2].name",
            "duplicate link name `link1` (also links[1])",
        )],
    },
    Case {
        what: "bad model name",
        src: "\
name = \"two link\"
[[links]]
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(1, 8, "name", "name `two link` is not a valid identifier")],
    },
    Case {
        what: "negative gravity",
        src: "\
gravity = -9.81
[[links]]
mass = 1.0
length = 1.0
shape = \"rod\"
",
        expect: &[(1, 11, "gravity", "gravity must be >= 0 m/s², got -9.81")],
    },
    Case {
        what: "TOML syntax error",
        src: "\
name = \"arm\"
[[links]]
mass = 1.0
length = = 1.0
",
        expect: &[(4, 10, "", "TOML syntax error")],
    },
    Case {
        what: "unclosed table header",
        src: "\
[[links]
mass = 1.0
",
        expect: &[(1, 9, "", "TOML syntax error: unclosed array table")],
    },
    Case {
        what: "duplicate key",
        src: "\
[[links]]
mass = 1.0
mass = 2.0
",
        expect: &[(3, 1, "", "TOML syntax error: duplicate key")],
    },
    Case {
        what: "cylinder radius 0",
        src: "\
[[links]]
mass = 1.0
length = 1.0
shape = { cylinder = { radius = 0.0 } }
",
        expect: &[(
            4,
            9,
            "links[1].shape.cylinder.radius",
            "links[1].shape.cylinder.radius must be > 0 m, got 0",
        )],
    },
    Case {
        what: "cylinder radius negative",
        src: "\
[[links]]
mass = 1.0
length = 1.0
shape = { cylinder = { radius = -0.04 } }
",
        expect: &[(
            4,
            9,
            "links[1].shape.cylinder.radius",
            "links[1].shape.cylinder.radius must be > 0 m, got -0.04",
        )],
    },
    Case {
        what: "cylinder without radius",
        src: "\
[[links]]
mass = 1.0
length = 1.0
shape = { cylinder = {} }
",
        expect: &[(4, 22, "links[1].shape.cylinder", "missing field `radius`")],
    },
    Case {
        what: "unknown shape",
        src: "\
[[links]]
mass = 1.0
length = 1.0
shape = \"sphere\"
",
        expect: &[(4, 9, "links[1].shape", "unknown variant `sphere`")],
    },
    Case {
        what: "links as a table instead of an array",
        src: "\
[links]
mass = 1.0
",
        expect: &[(1, 1, "links", "invalid type")],
    },
    Case {
        what: "several problems in one file are all reported",
        src: "\
name = \"my arm\"
gravity = -1
angles = \"polar\"

[[links]]
name = \"upper\"
mass = 0
length = 0.3
com = 0.5
inertia = 0.1
shape = \"rod\"

[[links]]
name = \"upper\"
length = -2
damping = nan

[[links]]
mass = 1
length = 1
shape = { cylinder = { radius = 0 } }
",
        expect: &[
            (1, 8, "name", "name `my arm` is not a valid identifier"),
            (2, 11, "gravity", "gravity must be >= 0 m/s², got -1"),
            (3, 10, "angles", "got \"polar\""),
            (7, 8, "links[1].mass", "links[1].mass must be > 0 kg, got 0"),
            (
                9,
                7,
                "links[1].com",
                "links[1].com = 0.5 m lies beyond the link's length 0.3 m",
            ),
            (
                11,
                9,
                "links[1]",
                "links[1]: give either `inertia` or `shape`, not both",
            ),
            (13, 1, "links[2].mass", "links[2].mass is missing"),
            (13, 1, "links[2].com", "links[2].com is missing"),
            (
                13,
                1,
                "links[2].inertia",
                "links[2]: missing `inertia` (or `shape`)",
            ),
            (
                14,
                8,
                "links[2].name",
                "duplicate link name `upper` (also links[1])",
            ),
            (
                15,
                10,
                "links[2].length",
                "links[2].length must be > 0 m, got -2",
            ),
            (
                16,
                11,
                "links[2].damping",
                "links[2].damping must be finite, got NaN",
            ),
            (
                21,
                9,
                "links[3].shape.cylinder.radius",
                "links[3].shape.cylinder.radius must be > 0 m, got 0",
            ),
        ],
    },
    Case {
        what: "unknown keys and values of the wrong kind are reported with everything else",
        src: "\
nmae = \"arm\"
gravity = \"down\"

[[links]]
mass = -1
lenght = 1
shape = \"rod\"
colour = \"red\"

[[links]]
mass = true
length = 1
shape = \"sphere\"
",
        expect: &[
            (1, 1, "nmae", "unknown key `nmae`; did you mean `name`?"),
            (
                2,
                11,
                "gravity",
                "gravity: invalid type: string \"down\", expected a number",
            ),
            (4, 1, "links[1].length", "links[1].length is missing"),
            (
                5,
                8,
                "links[1].mass",
                "links[1].mass must be > 0 kg, got -1",
            ),
            (
                6,
                1,
                "links[1].lenght",
                "unknown key `links[1].lenght`; did you mean `length`?",
            ),
            (
                8,
                1,
                "links[1].colour",
                "unknown key `links[1].colour`; expected one of `name`, `mass`",
            ),
            (
                11,
                8,
                "links[2].mass",
                "links[2].mass: invalid type: boolean `true`, expected a number",
            ),
            (13, 9, "links[2].shape", "unknown variant `sphere`"),
        ],
    },
];

fn check(case: &Case, origin: &str, err: &ModelError) {
    let got: Vec<String> = err
        .problems
        .iter()
        .map(|p| format!("{}:{} [{}] {}", p.line, p.column, p.field, p.message))
        .collect();
    assert_eq!(
        err.problems.len(),
        case.expect.len(),
        "{}: wrong number of problems:\n{}",
        case.what,
        got.join("\n")
    );
    for (p, &(line, column, field, text)) in err.problems.iter().zip(case.expect) {
        assert_eq!(
            (p.line, p.column, p.field.as_str()),
            (line, column, field),
            "{}: {}",
            case.what,
            got.join("\n")
        );
        assert!(
            p.message.contains(text),
            "{}: message {:?} does not contain {:?}",
            case.what,
            p.message,
            text
        );
    }
    assert_eq!(err.origin, origin);
    // Display: one `origin:line:column: message` line per problem.
    let shown = err.to_string();
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(lines.len(), err.problems.len(), "{}: {shown}", case.what);
    for (line, p) in lines.iter().zip(&err.problems) {
        assert_eq!(
            *line,
            format!("{origin}:{}:{}: {}", p.line, p.column, p.message),
            "{}",
            case.what
        );
    }
}

#[test]
fn bad_files_are_rejected_with_located_problems() {
    let origin = "models/bad.toml";
    for case in CASES {
        match Model::from_toml_str(case.src, origin) {
            Ok(model) => panic!("{}: unexpectedly loaded {model:?}", case.what),
            Err(err) => check(case, origin, &err),
        }
    }
}

#[test]
fn display_matches_the_documented_form() {
    let src = "[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n\n[[links]]\nmass = -1\nlength = 1\nshape = \"rod\"\n";
    let err = Model::from_toml_str(src, "models/x.toml").expect_err("bad mass");
    assert_eq!(
        err.to_string(),
        "models/x.toml:7:8: links[2].mass must be > 0 kg, got -1"
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    // "ä" is two bytes in UTF-8 but one column.
    let src = "# é\nlinks = [ { name = \"ä_b\", mass = -1, length = 1, shape = \"rod\" } ]\n";
    let err = Model::from_toml_str(src, "u.toml").expect_err("bad name and mass");
    let at: Vec<_> = err.problems.iter().map(|p| (p.line, p.column)).collect();
    assert_eq!(at, [(2, 20), (2, 34)], "{err}");
    assert!(
        err.problems[0]
            .message
            .contains("`ä_b` is not a valid identifier"),
        "{err}"
    );
}

#[test]
fn crlf_line_endings_give_the_same_positions() {
    let src = "[[links]]\r\nmass = 1\r\nlength = 1\r\ncom = 2\r\ninertia = 0\r\n";
    let err = Model::from_toml_str(src, "crlf.toml").expect_err("com beyond length");
    assert_eq!((err.problems[0].line, err.problems[0].column), (4, 7));
}

#[test]
fn default_name_comes_from_the_origin_stem_and_must_be_an_identifier() {
    let src = "[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n";
    let model = Model::from_toml_str(src, "some/dir/elbow.toml").expect("loads");
    assert_eq!(model.name, "elbow");

    let err = Model::from_toml_str(src, "some/dir/my-arm.toml").expect_err("bad stem");
    assert_eq!(err.problems.len(), 1);
    let p = &err.problems[0];
    assert_eq!(p.field, "name");
    assert!(p.message.contains("`my-arm`"), "{}", p.message);
    assert!(p.message.contains("set `name`"), "{}", p.message);

    // An explicit name makes any origin acceptable.
    let named = format!("name = \"arm\"\n{src}");
    assert_eq!(
        Model::from_toml_str(&named, "<inline>")
            .expect("loads")
            .name,
        "arm"
    );
}
