//! A seeded, bounded fuzz run of `armdyn eval`: one process answers a stream of mutated state
//! lines (byte flips, truncation, huge and subnormal numbers, duplicated keys, deep nesting),
//! fed one line at a time. Every line must be answered — with a JSON line of finite numbers,
//! or an error naming its line and a column inside it — within a time bound, and the process
//! must never panic.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::thread;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_armdyn");
const SEED: u64 = 0x0000_E7A1_2026;
const CASES: usize = 400;
/// The most one line may take to be answered.
const CASE_BOUND: Duration = Duration::from_secs(10);
/// The derivation before the first answer, which may wait for other processes' derivations.
const START_BOUND: Duration = Duration::from_secs(600);

const BASES: &[&str] = &[
    r#"{"q": [0.3, -0.7], "qd": [1.1, 0.4], "qdd": [-0.5, 2.0]}"#,
    r#"{"q":[3.141592653589793,0.017453292519943295],"qd":[0,0],"qdd":[0,0]}"#,
    r#"  {"qdd": [1e-3, -2.5e1], "q": [-1.5, 2], "qd": [10, -10]}  "#,
];

const NUMBERS: &[&str] = &[
    "1e308",
    "-1.7976931348623157e308",
    "1e309",
    "1e400",
    "4.9e-324",
    "1e-320",
    "2.2250738585072014e-308",
    "-0.0",
    "1e6",
    "1.0000001e6",
    "1e9",
    "123456789012345678901234567890",
    "0.1e-999",
    "NaN",
    "Infinity",
    "-",
    "01",
    "1.",
    "\"1\"",
    "true",
    "null",
    "[]",
];

/// A line with `NUMBERS`-like replacements at the number starts of `base`.
fn number_starts(s: &str) -> Vec<usize> {
    let b = s.as_bytes();
    (0..b.len())
        .filter(|&i| {
            (b[i].is_ascii_digit() || b[i] == b'-')
                && (i == 0 || matches!(b[i - 1], b'[' | b',' | b' ' | b':'))
        })
        .collect()
}

fn mutate(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let base = BASES[rng.random_range(0..BASES.len())];
    let mut line: Vec<u8> = match rng.random_range(0..6) {
        // Byte flips anywhere in the byte, so invalid UTF-8 too.
        0 => {
            let mut b = base.as_bytes().to_vec();
            for _ in 0..rng.random_range(1..=3) {
                let at = rng.random_range(0..b.len());
                b[at] ^= 1 << rng.random_range(0..8);
            }
            b
        }
        // Truncation.
        1 => base.as_bytes()[..rng.random_range(1..base.len())].to_vec(),
        // Huge, subnormal and malformed numbers.
        2 => {
            let mut s = base.to_string();
            for _ in 0..rng.random_range(1..=2) {
                let starts = number_starts(&s);
                let at = starts[rng.random_range(0..starts.len())];
                let len = s[at..].find([',', ']']).unwrap_or(s.len() - at);
                s.replace_range(at..at + len, NUMBERS[rng.random_range(0..NUMBERS.len())]);
            }
            s.into_bytes()
        }
        // Duplicated keys.
        3 => {
            let key = ["q", "qd", "qdd"][rng.random_range(0..3)];
            let close = base.rfind('}').expect("an object");
            let mut s = base.to_string();
            s.insert_str(close, &format!(r#", "{key}": [0, 0]"#));
            s.into_bytes()
        }
        // Deep nesting.
        4 => {
            let depth = rng.random_range(100..2000);
            format!(r#"{{"q": {}0{}}}"#, "[".repeat(depth), "]".repeat(depth)).into_bytes()
        }
        // A long line: a number of a hundred thousand digits.
        _ => format!(
            r#"{{"q": [{}, 0], "qd": [0, 0], "qdd": [0, 0]}}"#,
            "9".repeat(rng.random_range(1000..100_000))
        )
        .into_bytes(),
    };
    // One line per case: no line breaks inside, and never blank (blank lines get no answer).
    for b in &mut line {
        if *b == b'\n' || *b == b'\r' {
            *b = b'#';
        }
    }
    if line.iter().all(|b| b.is_ascii_whitespace()) {
        line.push(b'x');
    }
    line
}

fn lines_of(reader: impl Read + Send + 'static) -> Receiver<String> {
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || {
        for line in BufReader::new(reader).lines() {
            let Ok(line) = line else { return };
            if tx.send(line).is_err() {
                return;
            }
        }
    });
    rx
}

/// Kills the child when the test fails, so that no process outlives it.
struct Reaper(Child);

impl Drop for Reaper {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The next error line of `line` on stderr, skipping other messages (the licence banner, lock
/// waits), or the next answer on stdout — whichever comes first within `bound`.
enum Response {
    Answer(String),
    Error(String),
}

fn response(
    stdout: &Receiver<String>,
    stderr: &Receiver<String>,
    line: usize,
    bound: Duration,
) -> Option<Response> {
    let deadline = Instant::now() + bound;
    let prefix = format!("armdyn: error: line {line}, ");
    while Instant::now() < deadline {
        if let Ok(answer) = stdout.try_recv() {
            return Some(Response::Answer(answer));
        }
        while let Ok(message) = stderr.try_recv() {
            assert!(!message.contains("panicked"), "{message}");
            if let Some(rest) = message.strip_prefix(&prefix) {
                return Some(Response::Error(rest.to_string()));
            }
            assert!(
                !message.starts_with("armdyn: error: line "),
                "an error for another line than {line}: {message}"
            );
        }
        thread::sleep(Duration::from_millis(1));
    }
    None
}

fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        _ => false,
    }
}

#[test]
fn eval_answers_every_mutated_line_within_a_bound_with_a_located_error_or_finite_numbers() {
    let child = Command::new(BIN)
        .args(["eval", "two_link"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("armdyn runs");
    let mut child = Reaper(child);
    let mut stdin = child.0.stdin.take().expect("stdin");
    let stdout = lines_of(child.0.stdout.take().expect("stdout"));
    let stderr = lines_of(child.0.stderr.take().expect("stderr"));

    // Line 1 waits for the derivation.
    writeln!(stdin, "{}", BASES[0]).expect("write");
    stdin.flush().expect("flush");
    match response(&stdout, &stderr, 1, START_BOUND) {
        Some(Response::Answer(a)) => assert!(all_finite(&serde_json::from_str(&a).unwrap())),
        Some(Response::Error(e)) => panic!("a valid state is refused: {e}"),
        None => panic!("no answer within {START_BOUND:?}"),
    }

    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let (mut answered, mut rejected) = (0usize, 0usize);
    let started = Instant::now();
    let mut slowest = Duration::ZERO;
    for case in 0..CASES {
        let number = case + 2;
        let line = mutate(&mut rng);
        let shown = String::from_utf8_lossy(&line[..line.len().min(300)]).into_owned();
        let begun = Instant::now();
        stdin.write_all(&line).expect("write");
        stdin.write_all(b"\n").expect("write");
        stdin.flush().expect("flush");
        match response(&stdout, &stderr, number, CASE_BOUND) {
            Some(Response::Answer(a)) => {
                let v: Value = serde_json::from_str(&a).unwrap_or_else(|e| panic!("{e}: {a}"));
                assert!(all_finite(&v), "case {case} ({shown}): not finite: {a}");
                answered += 1;
            }
            Some(Response::Error(e)) => {
                // `column C: message`, C within the line (in characters of its valid UTF-8
                // prefix, plus one past the end).
                let column: usize = e
                    .strip_prefix("column ")
                    .and_then(|r| r.split_once(": "))
                    .and_then(|(c, _)| c.parse().ok())
                    .unwrap_or_else(|| panic!("case {case} ({shown}): no column in `{e}`"));
                let width = String::from_utf8_lossy(&line).chars().count();
                assert!(
                    column >= 1 && column <= width + 1,
                    "case {case} ({shown}): column {column} of {width}: {e}"
                );
                rejected += 1;
            }
            None => panic!(
                "case {case} (seed {SEED:#x}) was not answered within {CASE_BOUND:?}: {shown}"
            ),
        }
        slowest = slowest.max(begun.elapsed());
    }
    drop(stdin);
    let deadline = Instant::now() + CASE_BOUND;
    let status = loop {
        if let Some(status) = child.0.try_wait().expect("wait") {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "eval does not end at the end of its input"
        );
        thread::sleep(Duration::from_millis(10));
    };
    // Bad lines make the exit status 1; the count line closes stderr.
    assert_eq!(status.code(), Some(if rejected > 0 { 1 } else { 0 }));
    let rest: Vec<String> = stderr.iter().collect();
    assert!(rest.iter().all(|l| !l.contains("panicked")), "{rest:?}");
    if rejected > 0 {
        let count = format!("armdyn: error: {rejected} input lines could not be evaluated");
        assert!(rest.iter().any(|l| l == &count), "{rest:?}");
    }
    println!(
        "{CASES} mutated eval lines (seed {SEED:#x}) in {:.2?}: {answered} answered, {rejected} \
         rejected with a line and column; slowest {slowest:.2?}",
        started.elapsed()
    );
    assert!(answered > 0 && rejected > 0);
}
