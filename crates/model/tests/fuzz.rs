//! Arbitrary and mutated input never makes the loader panic; whatever loads
//! is valid and round-trips, and every reported position lies in the source.

mod common;

use armdyn_model::{Model, ModelError};
use common::{SHIPPED, source};
use proptest::prelude::*;

/// Pieces of model-file syntax, for inputs that get past the TOML parser.
const TOKENS: &[&str] = &[
    "[[links]]\n",
    "[links]\n",
    "[links.shape]\n",
    "[links.shape.cylinder]\n",
    "links = []\n",
    "links = [{ mass = 1, length = 1, shape = \"rod\" }]\n",
    "name = ",
    "mass = ",
    "length = ",
    "com = ",
    "inertia = ",
    "damping = ",
    "gravity = ",
    "angles = ",
    "shape = ",
    "radius = ",
    "masss = ",
    "\"rod\"",
    "\"point\"",
    "\"relative\"",
    "\"absolute\"",
    "\"link1\"",
    "\"fn\"",
    "\"é\"",
    "{ cylinder = { radius = 0.04 } }",
    "{ cylinder = { radius = -1 } }",
    "{ cylinder = {} }",
    "{}",
    "[]",
    "[1, 2]",
    "1",
    "0",
    "-1",
    "0.5",
    "1e308",
    "-0.0",
    "nan",
    "+inf",
    "-inf",
    "9223372036854775807",
    "true",
    "1979-05-27",
    "'lit'",
    "\"\"\"multi\nline\"\"\"",
    "\n",
    "\r\n",
    " ",
    "# comment\n",
    "=",
    ",",
    "\"",
    "[",
    "]",
    "{",
    "}",
];

/// Checks the loader's contract on one input.
fn check(src: &str) -> Result<(), TestCaseError> {
    match Model::from_toml_str(src, "fuzz.toml") {
        Ok(model) => {
            prop_assert_eq!(model.validate(), Ok(()));
            prop_assert!(model.dof() >= 1);
            let text = model.to_toml_string();
            let back = Model::from_toml_str(&text, "fuzz.toml");
            prop_assert_eq!(back, Ok(model), "written:\n{}", text);
        }
        Err(err) => check_error(src, &err)?,
    }
    Ok(())
}

fn check_error(src: &str, err: &ModelError) -> Result<(), TestCaseError> {
    prop_assert!(!err.problems.is_empty());
    let line_count = src.split('\n').count();
    for p in &err.problems {
        prop_assert!(!p.message.is_empty());
        prop_assert!(
            p.line >= 1 && p.line <= line_count,
            "line {} of {}",
            p.line,
            line_count
        );
        let width = src
            .split('\n')
            .nth(p.line - 1)
            .map_or(0, |l| l.chars().count());
        prop_assert!(
            p.column >= 1 && p.column <= width + 1,
            "column {} of {}",
            p.column,
            width
        );
    }
    prop_assert_eq!(err.to_string().lines().count(), err.problems.len());
    Ok(())
}

const HEADERS: &[&str] = &["[[links]]", "[links.shape.cylinder]", "[links]", "[shape]"];
const KEYS: &[&str] = &[
    "name", "mass", "length", "com", "inertia", "damping", "gravity", "angles", "shape", "radius",
    "links", "masss",
];
const VALUES: &[&str] = &[
    "1",
    "0",
    "-1",
    "0.25",
    "2.5",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e-300",
    "1e300",
    "\"rod\"",
    "\"point\"",
    "\"relative\"",
    "\"absolute\"",
    "\"polar\"",
    "\"link1\"",
    "\"arm\"",
    "\"fn\"",
    "\"a-b\"",
    "\"\"",
    "{ cylinder = { radius = 0.1 } }",
    "{ cylinder = { radius = 0 } }",
    "{ cylinder = {} }",
    "{ cube = 1 }",
    "[]",
    "[{ mass = 1, length = 1, shape = \"rod\" }]",
    "[{ mass = 1 }, { length = -1 }]",
    "true",
    "{}",
];

/// One line of a plausible model file: a table header or `key = value`.
fn line() -> impl Strategy<Value = String> {
    prop_oneof![
        1 => prop::sample::select(HEADERS).prop_map(|h| format!("{h}\n")),
        4 => (prop::sample::select(KEYS), prop::sample::select(VALUES))
            .prop_map(|(k, v)| format!("{k} = {v}\n")),
    ]
}

#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, String),
    Delete(usize, usize),
    Replace(usize, usize, String),
}

fn edit() -> impl Strategy<Value = Edit> {
    let text = prop_oneof![
        prop::sample::select(TOKENS).prop_map(str::to_string),
        any::<char>().prop_map(String::from),
        "[a-z0-9=\\[\\]{}\".,\\- \n]{1,4}",
    ];
    prop_oneof![
        (any::<usize>(), text.clone()).prop_map(|(at, s)| Edit::Insert(at, s)),
        (any::<usize>(), 1usize..12).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), 1usize..8, text).prop_map(|(at, n, s)| Edit::Replace(at, n, s)),
    ]
}

/// Byte index at or before `i % (len + 1)` that is a char boundary.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(mut s: String, edits: &[Edit]) -> String {
    for e in edits {
        match e {
            Edit::Insert(at, text) => {
                let at = boundary(&s, *at);
                s.insert_str(at, text);
            }
            Edit::Delete(at, n) | Edit::Replace(at, n, _) => {
                let start = boundary(&s, *at);
                let end = boundary(&s, start.saturating_add(*n).min(s.len()));
                let end = end.max(start);
                let with = match e {
                    Edit::Replace(_, _, text) => text.as_str(),
                    _ => "",
                };
                s.replace_range(start..end, with);
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_strings_do_not_panic(src in any::<String>()) {
        check(&src)?;
    }

    #[test]
    fn token_soup_does_not_panic(tokens in prop::collection::vec(prop::sample::select(TOKENS), 0..40)) {
        check(&tokens.concat())?;
    }

    #[test]
    fn random_key_value_lines_do_not_panic(lines in prop::collection::vec(line(), 0..16)) {
        check(&lines.concat())?;
    }

    #[test]
    fn mutated_shipped_files_do_not_panic(
        file in prop::sample::select(SHIPPED),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let src = apply(source(file), &edits);
        check(&src)?;
    }
}

#[test]
fn deeply_nested_input_does_not_overflow_the_stack() {
    for open in ["[", "{ a = "] {
        let src = format!("links = {}", open.repeat(10_000));
        let err = Model::from_toml_str(&src, "deep.toml").expect_err("not a model");
        assert!(!err.problems.is_empty());
    }
}
