//! What the CLI's test files share: running the built `armdyn` binary and reading the CSV it
//! writes. Each test file uses part of it.
#![allow(dead_code)]

use std::path::Path;

use assert_cmd::Command;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

/// A finished run: exit code and output.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `armdyn args…`.
pub fn run(args: &[&str]) -> Run {
    let out = Command::new(BIN).args(args).output().expect("armdyn runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).expect("UTF-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    }
}

/// Runs a command that must succeed.
pub fn ok(args: &[&str]) -> Run {
    let r = run(args);
    assert_eq!(r.code, 0, "armdyn {args:?} failed:\n{}", r.stderr);
    r
}

/// Runs a command that must fail with `code` without panicking; returns its stderr.
pub fn fails(args: &[&str], code: i32) -> String {
    let r = run(args);
    assert_eq!(
        r.code,
        code,
        "armdyn {args:?}: exit {} (stdout {} bytes):\n{}",
        r.code,
        r.stdout.len(),
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    r.stderr
}

/// Asserts that `needle` is in `haystack`, showing the haystack if not.
pub fn contains(haystack: &str, needle: &str) {
    assert!(
        haystack.contains(needle),
        "expected {needle:?} in:\n{haystack}"
    );
}

/// A parsed CSV: header and numeric rows.
pub struct Csv {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Csv {
    /// Parses a header line and rows of numbers, all as long as the header.
    pub fn parse(text: &str) -> Csv {
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .expect("a header line")
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| {
                let row: Vec<f64> = l
                    .split(',')
                    .map(|c| {
                        c.parse()
                            .unwrap_or_else(|_| panic!("not a number: {c} in {l}"))
                    })
                    .collect();
                assert_eq!(row.len(), names.len(), "ragged row {l}");
                row
            })
            .collect();
        Csv { names, rows }
    }

    /// Reads and parses a CSV file.
    pub fn read(path: &Path) -> Csv {
        Csv::parse(&std::fs::read_to_string(path).expect("the CSV was written"))
    }

    /// The column `name`.
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// Row `row` of column `name`.
    pub fn get(&self, row: usize, name: &str) -> f64 {
        self.col(name)[row]
    }

    /// Row `row` of the columns `{prefix}1 … {prefix}n`.
    pub fn joints(&self, prefix: &str, row: usize, n: usize) -> Vec<f64> {
        (1..=n)
            .map(|j| self.get(row, &format!("{prefix}{j}")))
            .collect()
    }
}

/// The spatial trajectory header for `n` joints: the planar one plus `hand_z`.
pub fn spatial_header(n: usize) -> String {
    let mut names = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd", "tau"] {
        names.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    names.extend(
        [
            "kinetic",
            "potential",
            "total",
            "hand_x",
            "hand_y",
            "hand_z",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    names.join(",")
}
