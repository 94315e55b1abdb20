//! Model files that are not UTF-8 and values of the wrong TOML type (dates): each reported
//! once, at its place.

use std::path::PathBuf;

use armdyn_model::Model;

fn temp_file(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

#[test]
fn invalid_utf8_is_located_at_its_first_bad_byte() {
    // Line 3, after `name = "é` (the é is one character, two bytes): column 10.
    let mut bytes = b"gravity = 9.81\n[[links]]\nname = \"\xC3\xA9".to_vec();
    bytes.extend_from_slice(b"\xFF\xFEx\"\nmass = 1\nlength = 1\nshape = \"rod\"\n");
    let (_dir, path) = temp_file("latin.toml", &bytes);
    let err = Model::from_file(&path).unwrap_err();
    assert_eq!(err.problems.len(), 1, "{err}");
    let p = &err.problems[0];
    assert_eq!((p.line, p.column), (3, 10), "{err}");
    assert!(p.message.contains("not UTF-8"), "{}", p.message);
    assert!(p.message.contains("0xFF"), "{}", p.message);
    assert!(p.message.contains("byte offset 35"), "{}", p.message);
    let shown = err.to_string();
    let origin = path.display().to_string();
    assert!(shown.starts_with(&format!("{origin}:3:10: ")), "{shown}");
    assert_eq!(
        shown.matches(&origin).count(),
        1,
        "path printed once: {shown}"
    );
}

#[test]
fn a_bad_first_byte_is_at_line_one_column_one() {
    let (_dir, path) = temp_file("bom16.toml", b"\xFF\xFEg\x00");
    let err = Model::from_file(&path).unwrap_err();
    let p = &err.problems[0];
    assert_eq!((p.line, p.column), (1, 1), "{err}");
    assert!(p.message.contains("byte offset 0"), "{}", p.message);
}

#[test]
fn a_date_where_a_number_belongs_is_called_a_date() {
    let src = "gravity = 2024-01-01\n[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n";
    let err = Model::from_toml_str(src, "dated.toml").unwrap_err();
    let p = &err.problems[0];
    assert_eq!(
        (p.line, p.column, p.field.as_str()),
        (1, 11, "gravity"),
        "{err}"
    );
    assert_eq!(
        p.message,
        "gravity: expected a number, found a date `2024-01-01`"
    );
    assert!(!err.to_string().contains("map"), "{err}");

    let src = "[[links]]\nmass = 07:30:00\nlength = 1\nshape = \"rod\"\n";
    let err = Model::from_toml_str(src, "timed.toml").unwrap_err();
    assert_eq!(
        err.problems[0].message,
        "links[1].mass: expected a number, found a time `07:30:00`"
    );
    let src = "[[links]]\nmass = 1\nlength = 1979-05-27T07:32:00Z\nshape = \"rod\"\n";
    let err = Model::from_toml_str(src, "stamped.toml").unwrap_err();
    assert_eq!(
        err.problems[0].message,
        "links[1].length: expected a number, found a date-time `1979-05-27T07:32:00Z`"
    );
    // A date where a string belongs.
    let src = "name = 2024-01-01\n[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n";
    let err = Model::from_toml_str(src, "named.toml").unwrap_err();
    assert!(
        err.problems[0]
            .message
            .contains("found a date `2024-01-01`"),
        "{err}"
    );
}
