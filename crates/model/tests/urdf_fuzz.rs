//! Mutated real URDF files (byte flips, truncation, deleted attributes and
//! elements) never make the importer panic; every error has a line inside
//! the file, and whatever imports is valid and round-trips through TOML.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import, to_toml};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn source(file: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file);
    std::fs::read_to_string(path).unwrap()
}

/// Byte ranges of every `name="value"` attribute and of every element.
fn attributes(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    for (i, _) in src.match_indices("=\"") {
        let start = b[..i]
            .iter()
            .rposition(|c| c.is_ascii_whitespace())
            .map_or(0, |k| k + 1);
        if let Some(len) = src[i + 2..].find('"') {
            out.push((start, i + 2 + len + 1));
        }
    }
    out
}

fn elements(src: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (i, _) in src.match_indices('<') {
        if let Some(len) = src[i..].find("/>") {
            out.push((i, i + len + 2));
        }
    }
    out
}

fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let mut bytes = src.as_bytes().to_vec();
    let rounds = rng.random_range(1..=3);
    for _ in 0..rounds {
        match rng.random_range(0..6) {
            0 => {
                // Flip a byte to a printable ASCII character or a digit.
                let i = rng.random_range(0..bytes.len());
                bytes[i] = *b"0123456789-.e \"<>/=abcxyz"
                    .get(rng.random_range(0..25))
                    .unwrap();
            }
            1 => {
                let i = rng.random_range(0..bytes.len());
                bytes.truncate(i);
            }
            2 | 3 => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let attrs = attributes(&text);
                if !attrs.is_empty() {
                    let (s, e) = attrs[rng.random_range(0..attrs.len())];
                    bytes.drain(s..e);
                }
            }
            4 => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let els = elements(&text);
                if !els.is_empty() {
                    let (s, e) = els[rng.random_range(0..els.len())];
                    bytes.drain(s..e);
                }
            }
            _ => {
                // Replace a number-like attribute value by a strange one.
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let attrs = attributes(&text);
                if !attrs.is_empty() {
                    let (s, e) = attrs[rng.random_range(0..attrs.len())];
                    let eq = text[s..e].find('=').map_or(s, |k| s + k);
                    let odd = [
                        "\"nan\"",
                        "\"-1\"",
                        "\"0\"",
                        "\"1e400\"",
                        "\"\"",
                        "\"0 0\"",
                        "\"fixed\"",
                        "\"floating\"",
                    ];
                    let with = odd[rng.random_range(0..odd.len())];
                    bytes.splice(eq + 1..e, with.bytes());
                }
            }
        }
        if bytes.is_empty() {
            break;
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

#[test]
fn mutated_urdfs_never_panic() {
    let files = [("ur5.urdf", Some("tool0")), ("scara.urdf", None)];
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_215);
    let deadline = Instant::now() + Duration::from_secs(3);
    let (mut loaded, mut refused) = (0usize, 0usize);
    for case in 0..3000 {
        if Instant::now() > deadline {
            break;
        }
        let (file, tip) = files[case % files.len()];
        let src = mutate(&source(file), &mut rng);
        let selection = Selection {
            root: None,
            tip: tip.map(String::from),
        };
        let lines = src.lines().count() + 1;
        match import(&src, "fuzz.urdf", &selection) {
            Ok(l) => {
                loaded += 1;
                assert_eq!(l.model.validate(), Ok(()), "case {case}:\n{src}");
                let text = to_toml(&l, "fuzz.urdf");
                let back = SpatialModel::from_toml_str(&text, "fuzz.toml");
                assert_eq!(back, Ok(l.model), "case {case}:\n{src}\n{text}");
                for n in &l.notes {
                    assert!(n.line >= 1 && n.line <= lines, "case {case}: note {n}");
                }
            }
            Err(e) => {
                refused += 1;
                assert!(!e.problems.is_empty());
                for p in &e.problems {
                    assert!(
                        p.line >= 1 && p.line <= lines,
                        "case {case}: problem without a line in the file: {p}\n{src}"
                    );
                    assert!(!p.message.is_empty());
                }
            }
        }
    }
    // Both outcomes are exercised.
    assert!(
        loaded > 10 && refused > 10,
        "{loaded} loaded, {refused} refused"
    );
}
