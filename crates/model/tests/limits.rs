//! Hostile sizes and values: a model file with 100 000 empty links is rejected with every
//! problem located and a capped report; values whose products would overflow, and subnormal
//! values, are refused with the bound.

use armdyn_model::{AngleConvention, IssueKind, Link, MAX_VALUE, MIN_VALUE, Model, SHOWN_ALIKE};

/// 100 000 empty `[[links]]` tables (1 MB): four problems per link, all located, and a report
/// that shows ten of each kind and summarises the rest. Locating goes through one line index
/// (see the model crate's `lines` module, whose own tests bound the work per problem), so this
/// finishes in time linear in the file; scanning from the start for each of the 400 000
/// problems, as before, took minutes.
#[test]
fn a_hundred_thousand_empty_links_are_reported_in_full_and_summarised() {
    let n = 100_000;
    let src = "[[links]]\n".repeat(n);
    assert!(src.len() >= 1_000_000);
    let err = Model::from_toml_str(&src, "many.toml").unwrap_err();
    assert_eq!(err.problems.len(), 4 * n);
    // Every problem sits on its link's header, in reading order.
    for (i, p) in err.problems.iter().enumerate() {
        let link = i / 4 + 1;
        assert_eq!((p.line, p.column), (link, 1), "{p:?}");
        assert!(p.field.starts_with(&format!("links[{link}].")), "{p:?}");
    }
    let last = &err.problems[4 * n - 1];
    assert_eq!(
        last.message,
        "links[100000]: missing `inertia` (or `shape`)"
    );

    let text = err.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4 * (SHOWN_ALIKE + 1), "{text}");
    assert_eq!(lines[0], "many.toml:1:1: links[1].mass is missing");
    let more = format!("many.toml: … and {} more like it", n - SHOWN_ALIKE);
    assert_eq!(lines.iter().filter(|l| **l == more).count(), 4, "{text}");
    // The summary follows the tenth problem of its kind.
    let tenth = lines
        .iter()
        .position(|l| *l == "many.toml:10:1: links[10]: missing `inertia` (or `shape`)")
        .unwrap();
    assert_eq!(lines[tenth + 1], more);
}

/// A report with few alike problems is not shortened; one with more than ten of a kind keeps
/// every other problem in full.
#[test]
fn the_report_caps_only_repeated_problems() {
    let mut src = String::from("gravity = -1\n");
    for i in 0..12 {
        src.push_str(&format!(
            "[[links]]\nlength = 1\nshape = \"rod\"\ndamping = {}\n",
            -i - 1
        ));
    }
    let err = Model::from_toml_str(&src, "m.toml").unwrap_err();
    assert_eq!(err.problems.len(), 1 + 12 + 12);
    let text = err.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "m.toml:1:11: gravity must be >= 0 m/s², got -1");
    let missing = lines
        .iter()
        .filter(|l| l.ends_with("mass is missing"))
        .count();
    let damping = lines
        .iter()
        .filter(|l| l.contains("damping must be >= 0"))
        .count();
    assert_eq!((missing, damping), (10, 10), "{text}");
    assert_eq!(
        lines
            .iter()
            .filter(|l| **l == "m.toml: … and 2 more like it")
            .count(),
        2,
        "{text}"
    );
    assert_eq!(lines.len(), 1 + 2 * (SHOWN_ALIKE + 1));

    // Exactly ten alike: all shown, no summary.
    let ten = "[[links]]\nlength = 1\nshape = \"rod\"\n".repeat(SHOWN_ALIKE);
    let text = Model::from_toml_str(&ten, "t.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(text.lines().count(), SHOWN_ALIKE);
    assert!(!text.contains("more like it"));
}

fn one_link(field: &str, value: &str) -> String {
    let mut values = vec![
        ("mass", "1.0"),
        ("length", "0.5"),
        ("com", "0.25"),
        ("inertia", "0.02"),
        ("damping", "0.1"),
    ];
    let mut src = String::new();
    if field == "gravity" {
        src.push_str(&format!("gravity = {value}\n"));
    }
    src.push_str("[[links]]\n");
    for (k, v) in &mut values {
        if *k == field {
            *v = value;
        }
        src.push_str(&format!("{k} = {v}\n"));
    }
    src
}

#[test]
fn values_beyond_the_bounds_are_refused_with_the_bound() {
    let cases = [
        (
            "mass",
            "1e308",
            "links[1].mass = 1e308 kg is too large: model values must be at most 1e50 \
             (products of larger ones overflow)",
        ),
        (
            "gravity",
            "1e308",
            "gravity = 1e308 m/s² is too large: model values must be at most 1e50 \
             (products of larger ones overflow)",
        ),
        (
            "damping",
            "1e-320",
            "links[1].damping = 1e-320 N·m·s/rad is too small: non-zero model values must be \
             at least 1e-50 (write 0 for none)",
        ),
        (
            "inertia",
            "4.9e-324",
            "links[1].inertia = 5e-324 kg·m² is too small: non-zero model values must be at \
             least 1e-50 (write 0 for none)",
        ),
        (
            "com",
            "1e-60",
            "links[1].com = 1e-60 m is too small: non-zero model values must be at least 1e-50 \
             (write 0 for none)",
        ),
        (
            "length",
            "2e50",
            "links[1].length = 2e50 m is too large: model values must be at most 1e50 \
             (products of larger ones overflow)",
        ),
    ];
    for (field, value, message) in cases {
        let src = one_link(field, value);
        let err = Model::from_toml_str(&src, "x.toml").unwrap_err();
        assert_eq!(err.problems.len(), 1, "{field}: {err}");
        assert_eq!(err.problems[0].message, message);
        assert!(matches!(
            err.problems[0].kind,
            Some(IssueKind::TooLarge { .. } | IssueKind::TooSmall { .. })
        ));
    }
    // A cylinder's radius is bounded too.
    let src = "[[links]]\nmass = 1\nlength = 1\nshape = { cylinder = { radius = 1e300 } }\n";
    let err = Model::from_toml_str(src, "c.toml").unwrap_err();
    assert!(
        err.to_string()
            .contains("links[1].shape.cylinder.radius = 1e300 m is too large"),
        "{err}"
    );
}

#[test]
fn the_bounds_themselves_and_zero_are_accepted() {
    for (field, value) in [
        ("mass", MAX_VALUE),
        ("mass", MIN_VALUE),
        ("gravity", MAX_VALUE),
        ("gravity", 0.0),
        ("damping", 0.0),
        ("inertia", 0.0),
        ("inertia", MIN_VALUE),
        ("com", 0.0),
    ] {
        let src = one_link(field, &format!("{value:e}"));
        let model = Model::from_toml_str(&src, "x.toml")
            .unwrap_or_else(|e| panic!("{field} = {value:e}: {e}"));
        assert_eq!(model.links.len(), 1);
    }
}

/// The same bounds hold for models built in Rust code.
#[test]
fn hand_built_models_are_bounded_too() {
    let model = Model {
        name: "huge".into(),
        gravity: 9.81,
        angles: AngleConvention::Relative,
        damping: armdyn_model::DampingConvention::Relative,
        links: vec![Link {
            name: "l".into(),
            mass: 1e308,
            length: 1.0,
            com: 0.5,
            inertia: 1e-320,
            damping: 0.0,
        }],
    };
    let errors = model.validate().unwrap_err();
    let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
    assert_eq!(fields, ["links[1].mass", "links[1].inertia"]);
    assert!(matches!(errors[0].kind, IssueKind::TooLarge { value, .. } if value == 1e308));
    assert!(matches!(errors[1].kind, IssueKind::TooSmall { value, .. } if value == 1e-320));
}
