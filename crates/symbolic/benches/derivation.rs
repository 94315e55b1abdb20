//! Derivation time of armdyn against SymPy's `LagrangesMethod`, measured in the same run.
//!
//! Run with `cargo bench -p armdyn-symbolic --bench derivation`. For n = 1…10 links it times
//! `armdyn_symbolic::derive` (median of several runs), then runs `bench/sympy_lagrange.py`
//! for n = 1, 2, … while each n stays under a time limit, and prints a table, which it also
//! writes as Markdown to `target/derivation-bench.md`.
//!
//! Environment:
//! * `ARMDYN_BENCH_MAX_N` — largest n for armdyn (default 10);
//! * `ARMDYN_BENCH_SYMPY_MAX_N` — largest n for SymPy (default: the same);
//! * `ARMDYN_BENCH_SYMPY_LIMIT` — seconds allowed for one SymPy run (default 120);
//! * `ARMDYN_BENCH_NO_SYMPY=1` — leave SymPy out;
//! * `PYTHON` — the interpreter (default `python3`).

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use armdyn_model::{AngleConvention, DampingConvention, Link, Model};
use armdyn_symbolic::{Dynamics, ParameterKind, TrigPoly};
use armdyn_test_support::sympy::{RunError, Sympy};

/// Time spent on the repeated armdyn runs of one n (the first run decides how many fit).
const ARMDYN_BUDGET: Duration = Duration::from_secs(3);
const ARMDYN_MAX_RUNS: usize = 25;
/// SymPy runs that take less than this are repeated (three runs, median).
const SYMPY_REPEAT_BELOW: f64 = 2.0;

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(default)
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(default)
}

/// An n-link arm with distinct positive values (they stay symbolic in the derivation).
fn arm(n: usize) -> Model {
    let links = (1..=n)
        .map(|i| {
            let k = i as f64;
            let length = 0.5 + 0.05 * k;
            Link {
                name: format!("link{i}"),
                mass: 1.0 + 0.25 * k,
                length,
                com: 0.45 * length,
                inertia: 0.02 + 0.005 * k,
                damping: 0.1,
            }
        })
        .collect();
    Model {
        name: format!("arm{n}"),
        gravity: 9.81,
        angles: AngleConvention::Relative,
        damping: DampingConvention::Relative,
        links,
    }
}

fn derive(model: &Model) -> Dynamics {
    match armdyn_symbolic::derive(model) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("derive failed for {}: {e}", model.name);
            std::process::exit(1);
        }
    }
}

fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let k = xs.len();
    if k % 2 == 1 {
        xs[k / 2]
    } else {
        0.5 * (xs[k / 2 - 1] + xs[k / 2])
    }
}

struct ArmdynRow {
    n: usize,
    seconds: f64,
    runs: usize,
    terms: [usize; 3],
}

fn time_armdyn(n: usize) -> ArmdynRow {
    let model = arm(n);
    let start = Instant::now();
    let first = black_box(derive(&model));
    let first_secs = start.elapsed().as_secs_f64();
    let m: usize = first.mass_matrix.iter().flatten().map(TrigPoly::len).sum();
    let c: usize = first.coriolis.iter().map(TrigPoly::len).sum();
    let g: usize = first.gravity.iter().map(TrigPoly::len).sum();
    drop(first);

    let runs = if first_secs > 15.0 {
        1
    } else {
        ((ARMDYN_BUDGET.as_secs_f64() / first_secs.max(1e-6)).ceil() as usize)
            .clamp(3, ARMDYN_MAX_RUNS)
    };
    let mut samples = vec![first_secs];
    for _ in 1..runs {
        let start = Instant::now();
        let d = black_box(derive(&model));
        samples.push(start.elapsed().as_secs_f64());
        drop(d);
    }
    ArmdynRow {
        n,
        seconds: median(&mut samples),
        runs,
        terms: [m, c, g],
    }
}

/// armdyn's n = 2 result against the textbook closed form at a few states, so that the
/// two columns are known to solve the same problem as the SymPy script's `--check`.
fn check_armdyn_two_link() -> Result<f64, String> {
    let model = arm(2);
    let d = derive(&model);
    let s = &d.symbols;
    let p = |q: ParameterKind, i: usize| s.values()[s.param(q, i) as usize];
    let (m1, m2) = (p(ParameterKind::Mass, 0), p(ParameterKind::Mass, 1));
    let l1 = p(ParameterKind::Length, 0);
    let (r1, r2) = (p(ParameterKind::Com, 0), p(ParameterKind::Com, 1));
    let (i1, i2) = (p(ParameterKind::Inertia, 0), p(ParameterKind::Inertia, 1));
    let g = s.values()[s.gravity() as usize];
    let mut worst: f64 = 0.0;
    for (t1, t2, d1, d2) in [
        (0.3, -1.1, 0.7, -2.0),
        (2.5, 0.4, -1.3, 0.9),
        (-1.7, 2.9, 2.2, 1.4),
    ] {
        let q = [t1, t2];
        let vars = s.state_values(&[d1, d2], &[0.0, 0.0]);
        let (c2, s2) = (f64::cos(t2), f64::sin(t2));
        let m = [
            [
                i1 + i2 + m1 * r1 * r1 + m2 * (l1 * l1 + r2 * r2 + 2.0 * l1 * r2 * c2),
                i2 + m2 * (r2 * r2 + l1 * r2 * c2),
            ],
            [i2 + m2 * (r2 * r2 + l1 * r2 * c2), i2 + m2 * r2 * r2],
        ];
        let c = [
            -m2 * l1 * r2 * s2 * (2.0 * d1 * d2 + d2 * d2),
            m2 * l1 * r2 * s2 * d1 * d1,
        ];
        let gv = [
            g * (m1 * r1 + m2 * l1) * f64::sin(t1) + g * m2 * r2 * f64::sin(t1 + t2),
            g * m2 * r2 * f64::sin(t1 + t2),
        ];
        let got = |e: &TrigPoly| e.eval(&vars, &q);
        let pairs = d.mass_matrix.iter().flatten().zip(m.iter().flatten());
        let pairs = pairs
            .chain(d.coriolis.iter().zip(&c))
            .chain(d.gravity.iter().zip(&gv));
        for (e, want) in pairs {
            worst = worst.max((got(e) - want).abs());
        }
    }
    if worst < 1e-9 {
        Ok(worst)
    } else {
        Err(format!("largest difference {worst:.3e}"))
    }
}

enum SympyCell {
    Seconds { seconds: f64, runs: usize },
    OverLimit,
    Failed(String),
    NotRun,
}

/// The seconds of the script's derivation of the `n`-link chain (its last JSON line).
fn sympy_seconds(sympy: &Sympy, n: usize) -> Result<f64, RunError> {
    let out = sympy.run(&["--n", &n.to_string()])?;
    let line = out
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or_else(|| RunError::Failed(format!("no JSON in output {out:?}")))?;
    parse_seconds(line).ok_or_else(|| RunError::Failed(format!("cannot read {line:?}")))
}

/// The number after `"seconds":` in the script's one-line JSON.
fn parse_seconds(line: &str) -> Option<f64> {
    let rest = &line[line.find("\"seconds\"")? + "\"seconds\"".len()..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')))
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

fn ms(seconds: f64) -> String {
    let v = seconds * 1e3;
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn met(ok: bool) -> &'static str {
    if ok { "met" } else { "NOT met" }
}

fn main() {
    let bench_start = Instant::now();
    let max_n = env_usize("ARMDYN_BENCH_MAX_N", 10).max(1);
    let sympy_max_n = env_usize("ARMDYN_BENCH_SYMPY_MAX_N", max_n);
    let limit = env_f64("ARMDYN_BENCH_SYMPY_LIMIT", 120.0);
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let workspace = workspace.canonicalize().unwrap_or(workspace);
    let sympy = Sympy {
        python: std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string()),
        script: workspace.join("bench/sympy_lagrange.py"),
        limit: Duration::from_secs_f64(limit),
    };

    // Warm-up: the first call starts Symbolica (and prints its banner) and takes the lock.
    println!("armdyn: warming up (the first derive starts Symbolica) …");
    let start = Instant::now();
    drop(derive(&arm(2)));
    println!(
        "armdyn: warm-up derive took {:.0} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    match check_armdyn_two_link() {
        Ok(err) => println!(
            "armdyn: n = 2 M, C and G equal the closed form at 3 states (largest difference {err:.1e})"
        ),
        Err(e) => println!("armdyn: WARNING: n = 2 result differs from the closed form: {e}"),
    }

    let mut rows = Vec::new();
    for n in 1..=max_n {
        let row = time_armdyn(n);
        println!(
            "armdyn: n = {:2}  {:>9} ms  (median of {} runs)  terms M {} C {} G {}",
            n,
            ms(row.seconds),
            row.runs,
            row.terms[0],
            row.terms[1],
            row.terms[2]
        );
        rows.push(row);
    }
    let armdyn_secs = bench_start.elapsed().as_secs_f64();

    // SymPy, in the same run.
    let mut sympy_cells: Vec<SympyCell> = (0..max_n).map(|_| SympyCell::NotRun).collect();
    let mut sympy_note = None;
    let mut sympy_version = None;
    let mut sympy_stopped_at = None;
    if std::env::var_os("ARMDYN_BENCH_NO_SYMPY").is_some_and(|v| !v.is_empty() && v != "0") {
        sympy_note = Some("SymPy left out (ARMDYN_BENCH_NO_SYMPY is set)".to_string());
    } else {
        match sympy.probe() {
            Err(note) => sympy_note = Some(note),
            Ok(version) => {
                println!("sympy: {version}, script {}", sympy.script.display());
                match sympy.run(&["--check"]) {
                    Ok(out) => println!("sympy: {}", out.trim()),
                    Err(RunError::OverLimit) => println!("sympy: WARNING: --check timed out"),
                    Err(RunError::Failed(e)) => println!("sympy: WARNING: --check failed: {e}"),
                }
                sympy_version = Some(version);
                let mut over = false;
                for n in 1..=sympy_max_n.min(max_n) {
                    if over {
                        sympy_cells[n - 1] = SympyCell::OverLimit;
                        continue;
                    }
                    let cell = match sympy_seconds(&sympy, n) {
                        Ok(s) if s < SYMPY_REPEAT_BELOW => {
                            let mut samples = vec![s];
                            let mut failed = None;
                            for _ in 0..2 {
                                match sympy_seconds(&sympy, n) {
                                    Ok(s) => samples.push(s),
                                    Err(RunError::OverLimit) => failed = Some("over limit".into()),
                                    Err(RunError::Failed(e)) => failed = Some(e),
                                }
                            }
                            match failed {
                                None => SympyCell::Seconds {
                                    runs: samples.len(),
                                    seconds: median(&mut samples),
                                },
                                Some(e) => SympyCell::Failed(e),
                            }
                        }
                        Ok(s) => SympyCell::Seconds {
                            seconds: s,
                            runs: 1,
                        },
                        Err(RunError::OverLimit) => {
                            over = true;
                            sympy_stopped_at = Some(n);
                            SympyCell::OverLimit
                        }
                        Err(RunError::Failed(e)) => SympyCell::Failed(e),
                    };
                    match &cell {
                        SympyCell::Seconds { seconds, runs } => println!(
                            "sympy:  n = {:2}  {:>9} ms  ({})",
                            n,
                            ms(*seconds),
                            if *runs == 1 {
                                "1 run".to_string()
                            } else {
                                format!("median of {runs} runs")
                            }
                        ),
                        SympyCell::OverLimit => {
                            println!("sympy:  n = {n:2}  > {limit:.0} s (stopped)")
                        }
                        SympyCell::Failed(e) => println!("sympy:  n = {n:2}  failed: {e}"),
                        SympyCell::NotRun => {}
                    }
                    sympy_cells[n - 1] = cell;
                }
            }
        }
    }
    if let Some(note) = &sympy_note {
        println!("sympy: NOTE: {note}; showing the armdyn column alone");
    }
    let sympy_ran = sympy_note.is_none();

    // The table, as Markdown (printed and written to target/).
    let mut md = String::new();
    if sympy_ran {
        md.push_str("| n | armdyn (ms) | terms in M, C, G | sympy LagrangesMethod (ms) | ratio sympy/armdyn |\n");
        md.push_str("|---:|---:|---:|---:|---:|\n");
    } else {
        md.push_str("| n | armdyn (ms) | terms in M, C, G |\n|---:|---:|---:|\n");
    }
    let mut ratios = Vec::new();
    for (row, cell) in rows.iter().zip(&sympy_cells) {
        let terms = format!("{}, {}, {}", row.terms[0], row.terms[1], row.terms[2]);
        write!(md, "| {} | {} | {} |", row.n, ms(row.seconds), terms).unwrap();
        if sympy_ran {
            let (s, r) = match cell {
                SympyCell::Seconds { seconds, .. } => {
                    let ratio = seconds / row.seconds;
                    ratios.push((row.n, Some(ratio)));
                    (ms(*seconds), format!("{ratio:.0}×"))
                }
                SympyCell::OverLimit => {
                    ratios.push((row.n, None));
                    (
                        format!("> {limit:.0} s"),
                        format!("> {:.0}×", limit / row.seconds),
                    )
                }
                SympyCell::Failed(_) => ("failed".into(), "–".into()),
                SympyCell::NotRun => ("not run".into(), "–".into()),
            };
            write!(md, " {s} | {r} |").unwrap();
        }
        md.push('\n');
    }

    let armdyn_at = |n: usize| rows.iter().find(|r| r.n == n).map(|r| r.seconds);
    let mut targets = Vec::new();
    for (n, bound, label) in [(2, 0.020, "20 ms"), (6, 0.25, "0.25 s"), (10, 5.0, "5 s")] {
        let line = match armdyn_at(n) {
            Some(s) => format!(
                "armdyn n = {n} under {label}: {} ({} ms)",
                met(s < bound),
                ms(s)
            ),
            None => {
                format!("armdyn n = {n} under {label}: not measured (ARMDYN_BENCH_MAX_N < {n})")
            }
        };
        targets.push(line);
    }
    for n in 4..=6 {
        let line = if !sympy_ran {
            format!("ratio ≥ 50× at n = {n}: not measured (no SymPy)")
        } else {
            match ratios.iter().find(|(m, _)| *m == n) {
                Some((_, Some(r))) => {
                    format!("ratio ≥ 50× at n = {n}: {} ({r:.0}×)", met(*r >= 50.0))
                }
                Some((_, None)) => {
                    let lower = limit / armdyn_at(n).unwrap_or(f64::NAN);
                    format!(
                        "ratio ≥ 50× at n = {n}: {} (SymPy over the limit, ratio > {lower:.0}×)",
                        met(lower >= 50.0)
                    )
                }
                None => format!("ratio ≥ 50× at n = {n}: not measured"),
            }
        };
        targets.push(line);
    }

    let runs: Vec<String> = rows.iter().map(|r| r.runs.to_string()).collect();
    let mut notes = vec![format!(
        "armdyn: `armdyn_symbolic::derive`, release build, median of {} runs for n = 1…{} after one warm-up derive; \
             M counts the terms of all n² entries.",
        runs.join("/"),
        max_n
    )];
    if sympy_ran {
        notes.push(format!(
            "SymPy: `bench/sympy_lagrange.py` ({}): kinematics, Lagrangian, `LagrangesMethod(L, q).form_lagranges_equations()`, \
             `mass_matrix` and `forcing`; unsimplified (no `simplify`). Median of 3 runs below {SYMPY_REPEAT_BELOW:.0} s, else 1 run; \
             limit {limit:.0} s per run.",
            sympy_version.as_deref().unwrap_or("")
        ));
        if let Some(n) = sympy_stopped_at.filter(|&n| n < sympy_max_n.min(max_n)) {
            notes.push(format!(
                "SymPy was stopped at n = {n} after {limit:.0} s and not run for larger n, which show `> {limit:.0} s` \
                 (its time only grows with n); their ratios are lower bounds."
            ));
        }
    }
    let cores = std::thread::available_parallelism()
        .map(|c| c.get())
        .unwrap_or(0);
    notes.push(format!(
        "Machine: {cores} cores; one run of `cargo bench -p armdyn-symbolic --bench derivation`."
    ));

    let total = bench_start.elapsed().as_secs_f64();
    println!();
    print!("{md}");
    println!();
    println!("Targets:");
    for t in &targets {
        println!("  {t}");
    }
    println!();
    for note in &notes {
        println!("{note}");
    }
    if sympy_ran {
        println!(
            "Note: LagrangesMethod's result is unsimplified; armdyn's is in canonical trigonometric form."
        );
    }
    println!("Bench took {total:.1} s (armdyn part {armdyn_secs:.1} s).");

    let mut file = String::from("## Derivation time: armdyn vs SymPy `LagrangesMethod`\n\n");
    file.push_str(&md);
    file.push_str("\nTargets:\n\n");
    for t in &targets {
        writeln!(file, "- {t}").unwrap();
    }
    file.push('\n');
    for note in &notes {
        writeln!(file, "{note}\n").unwrap();
    }
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"));
    let path = target_dir.join("derivation-bench.md");
    match std::fs::create_dir_all(&target_dir).and_then(|_| std::fs::write(&path, file)) {
        Ok(()) => println!("Wrote {}", path.display()),
        Err(e) => println!("cannot write {}: {e}", path.display()),
    }
}
