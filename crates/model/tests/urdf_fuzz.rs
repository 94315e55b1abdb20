//! Mutated real URDF files (UR5, SCARA, Panda: byte flips, truncation,
//! deleted and duplicated attributes and elements, huge, subnormal and
//! non-finite numbers, odd attribute values, mimic tags) never make the
//! importer panic or hang; every error has a line inside the file, and
//! whatever imports is valid, finite and round-trips through TOML.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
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

/// Byte ranges of every `name="value"` attribute.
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

/// Byte ranges of every self-closing element `<… />`.
fn empty_elements(src: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (i, _) in src.match_indices('<') {
        if let Some(len) = src[i..].find("/>")
            && !src[i + 1..i + len].contains('<')
        {
            out.push((i, i + len + 2));
        }
    }
    out
}

/// Byte ranges of every `<tag …>…</tag>` block of the tags that matter.
fn blocks(src: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for tag in ["link", "joint", "inertial", "origin", "limit"] {
        let open = format!("<{tag} ");
        let open_bare = format!("<{tag}>");
        let close = format!("</{tag}>");
        for (i, _) in src
            .match_indices(&open)
            .chain(src.match_indices(&open_bare))
        {
            if let Some(len) = src[i..].find(&close) {
                out.push((i, i + len + close.len()));
            }
        }
    }
    out
}

const ODD: &[&str] = &[
    "nan",
    "-nan",
    "NaN 0 0",
    "inf",
    "-inf",
    "1e400",
    "1e308",
    "-1e308",
    "1e308 1e308 1e308",
    "1e300 0 0",
    "1e154",
    "4.9e-324",
    "1e-310 1e-310 1e-310",
    "2.2250738585072014e-308",
    "-0",
    "-0 -0 -0",
    "0",
    "-1",
    "0 0",
    "0 0 0 0",
    "",
    " ",
    "0x10",
    " 1 ",
    "1,2,3",
    "１",
    "é",
    "pi",
    "99999999999999999999999999999999999999999999999999999999999999999999999999",
    "fixed",
    "floating",
    "planar",
    "continuous",
    "prismatic",
    "base_link",
    "tool0",
    "a b",
    "&amp;",
];

fn pick<'a, T>(items: &'a [T], rng: &mut ChaCha8Rng) -> Option<&'a T> {
    (!items.is_empty()).then(|| &items[rng.random_range(0..items.len())])
}

fn mutate(src: &str, rng: &mut ChaCha8Rng) -> String {
    let mut text = src.to_string();
    for _ in 0..rng.random_range(1..=3) {
        if text.is_empty() {
            break;
        }
        match rng.random_range(0..10) {
            0 => {
                // Flip a byte to a printable ASCII character, a digit or a
                // character outside ASCII.
                let mut bytes = text.into_bytes();
                let i = rng.random_range(0..bytes.len());
                bytes[i] = *pick(b"0123456789-.e \"<>/=abcxyz\xc3", rng).unwrap();
                text = String::from_utf8_lossy(&bytes).into_owned();
            }
            1 => {
                let mut i = rng.random_range(0..text.len());
                while !text.is_char_boundary(i) {
                    i -= 1;
                }
                text.truncate(i);
            }
            2 => {
                if let Some(&(s, e)) = pick(&attributes(&text), rng) {
                    text.replace_range(s..e, "");
                }
            }
            3 => {
                if let Some(&(s, e)) = pick(&empty_elements(&text), rng) {
                    text.replace_range(s..e, "");
                }
            }
            4 => {
                // Delete a whole element with its content.
                if let Some(&(s, e)) = pick(&blocks(&text), rng) {
                    text.replace_range(s..e, "");
                }
            }
            5 => {
                // Duplicate an element, empty or with its content.
                let mut all = blocks(&text);
                all.extend(empty_elements(&text));
                if let Some(&(s, e)) = pick(&all, rng) {
                    let copy = text[s..e].to_string();
                    text.insert_str(e, &copy);
                }
            }
            6 => {
                // A joint that mimics another.
                if let Some(&(s, e)) = pick(&blocks(&text), rng)
                    && text[s..].starts_with("<joint")
                {
                    let end = e - "</joint>".len();
                    text.insert_str(end, "<mimic joint=\"x\"/>");
                }
            }
            _ => {
                // Replace an attribute value by an odd one.
                if let Some(&(s, e)) = pick(&attributes(&text), rng) {
                    let eq = text[s..e].find('=').map_or(s, |k| s + k);
                    let with = format!("\"{}\"", pick(ODD, rng).unwrap());
                    text.replace_range(eq + 1..e, &with);
                }
            }
        }
    }
    text
}

/// One mutated file: imported, and checked whatever the outcome. Returns whether it loaded.
fn check_case(case: usize, src: &str, tip: Option<&str>) -> bool {
    let selection = Selection {
        root: None,
        tip: tip.map(String::from),
        ..Default::default()
    };
    let lines = src.lines().count() + 1;
    let started = Instant::now();
    let result = import(src, "fuzz.urdf", &selection);
    // A case is a few milliseconds; a second means a hang.
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "case {case} took {:?}:\n{src}",
        started.elapsed()
    );
    match result {
        Ok(l) => {
            let m = &l.model;
            assert_eq!(m.validate(), Ok(()), "case {case}:\n{src}");
            // Nothing that imports holds a value that is not finite.
            let zero = vec![0.0; m.dof()];
            let tip = m.tip_pose(&zero).to_homogeneous();
            assert!(tip.iter().all(|v| v.is_finite()), "case {case}:\n{src}");
            let text = to_toml(&l, "fuzz.urdf");
            let back = SpatialModel::from_toml_str(&text, "fuzz.toml");
            assert_eq!(back.as_ref(), Ok(m), "case {case}:\n{src}\n{text}");
            for n in &l.notes {
                assert!(n.line >= 1 && n.line <= lines, "case {case}: note {n}");
            }
            true
        }
        Err(e) => {
            assert!(!e.problems.is_empty());
            for p in &e.problems {
                assert!(
                    p.line >= 1 && p.line <= lines,
                    "case {case}: problem without a line in the file: {p}\n{src}"
                );
                assert!(!p.message.is_empty());
                assert!(e.to_string().starts_with("fuzz.urdf:"));
            }
            false
        }
    }
}

#[test]
fn mutated_urdfs_never_panic() {
    let files = [
        ("ur5.urdf", Some("tool0")),
        ("scara.urdf", None),
        ("panda.urdf", Some("panda_hand_tcp")),
    ];
    let sources: Vec<String> = files.iter().map(|(f, _)| source(f)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_215);
    let deadline = Instant::now() + Duration::from_secs(4);
    let (loaded, refused) = (AtomicUsize::new(0), AtomicUsize::new(0));
    // The cases are made in order from one generator (the same files every run) and checked
    // on two threads, so that both cores work through them before the deadline.
    let (send, receive) = mpsc::sync_channel::<(usize, String)>(16);
    // The checkers own the receiver: should both panic, the next send fails instead of
    // blocking.
    let receive = Arc::new(Mutex::new(receive));
    let (loaded_ref, refused_ref, files_ref) = (&loaded, &refused, &files);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            let receive = Arc::clone(&receive);
            scope.spawn(move || {
                loop {
                    let next = receive.lock().unwrap_or_else(|e| e.into_inner()).recv();
                    let Ok((case, src)) = next else { break };
                    let tip = files_ref[case % files_ref.len()].1;
                    let counter = if check_case(case, &src, tip) {
                        loaded_ref
                    } else {
                        refused_ref
                    };
                    counter.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
        drop(receive);
        for case in 0..3000 {
            if Instant::now() > deadline {
                break;
            }
            let k = case % files.len();
            let src = mutate(&sources[k], &mut rng);
            if send.send((case, src)).is_err() {
                break; // a checker panicked: the scope reports it
            }
        }
        drop(send);
    });
    let (loaded, refused) = (loaded.into_inner(), refused.into_inner());
    // Both outcomes are exercised, on enough cases.
    assert!(
        loaded > 50 && refused > 50,
        "{loaded} loaded, {refused} refused"
    );
}
