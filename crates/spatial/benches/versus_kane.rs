//! Spatial derivation time of armdyn against sympy.physics.mechanics' `KanesMethod`, measured
//! in the same run on the same URDF arms.
//!
//! Run with `cargo bench -p armdyn-spatial --bench versus_kane`. For the UR5 (to `tool0`) and the
//! Franka Panda (to `panda_hand_tcp`, the hand merged into link 7), both from
//! `crates/model/tests/data`, with numeric geometry and every inertial parameter symbolic:
//!
//! * armdyn: `armdyn_spatial::derive(&model, &Options::default())` after one warm-up call, the
//!   median of the runs that fit in a budget (at least 5), each on the model with its masses
//!   scaled by a different factor, every result passed to `black_box`. `derive` forms every
//!   output (M, C, G, D, τ, the Christoffel matrix, T, U, tip pose, J, J̇), not only M, C, G.
//! * SymPy: `bench/sympy_kane.py` (a subprocess): building the kinematics and bodies,
//!   `KanesMethod.kanes_equations`, `mass_matrix` and `forcing`, unsimplified; the median of 3
//!   runs when a run takes under 5 s, else one run.
//!
//! Then it prints, per arm: both times and their ratio, the operation counts of M, C and G on
//! both sides (armdyn: its expression graph, every shared intermediate once; SymPy: `count_ops`
//! of the expression trees, and after `sympy.cse` of M, C, G together, a straight-line program
//! like armdyn's), the peak resident memory of both processes, and the largest relative
//! difference between the two results' M, C and G at a random state (so that both are known to
//! solve the same problem). The table is also written as Markdown to
//! `$CARGO_TARGET_DIR/versus-kane-bench.md`.
//!
//! Environment:
//! * `ARMDYN_BENCH_NO_SYMPY=1` — leave SymPy out (armdyn's columns only);
//! * `ARMDYN_BENCH_SYMPY_LIMIT` — seconds allowed for one SymPy run (default 600);
//! * `ARMDYN_BENCH_LAGRANGE=1` — also time `LagrangesMethod` (one run each; minutes on the Panda);
//! * `PYTHON` — the interpreter (default `python3`).

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};
use armdyn_spatial::{Options, Output, ParameterKind, SpatialDynamics, derive};
use armdyn_test_support::sympy::{RunError, Sympy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Time spent on the repeated armdyn runs of one arm.
const ARMDYN_BUDGET: Duration = Duration::from_secs(3);
const ARMDYN_MIN_RUNS: usize = 5;
const ARMDYN_MAX_RUNS: usize = 100;
/// SymPy runs shorter than this are repeated (three runs, median).
const SYMPY_REPEAT_BELOW: f64 = 5.0;

struct Arm {
    label: &'static str,
    file: &'static str,
    tip: &'static str,
    /// The bound on armdyn's derivation time, in seconds.
    bound: f64,
}

const ARMS: [Arm; 2] = [
    Arm {
        label: "UR5",
        file: "ur5.urdf",
        tip: "tool0",
        bound: 0.2,
    },
    Arm {
        label: "Panda",
        file: "panda.urdf",
        tip: "panda_hand_tcp",
        bound: 2.0,
    },
];

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../model/tests/data")
}

fn load(arm: &Arm) -> SpatialModel {
    let path = data_dir().join(arm.file);
    import_file(
        &path,
        &Selection {
            root: None,
            tip: Some(arm.tip.into()),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    .model
}

fn derive_or_exit(model: &SpatialModel) -> SpatialDynamics {
    derive(model, &Options::default()).unwrap_or_else(|e| {
        eprintln!("derive failed for {}: {e}", model.name);
        std::process::exit(1);
    })
}

/// Peak resident set size of this process in bytes (Linux `VmHWM`), if known.
fn peak_rss_bytes() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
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
    seconds: f64,
    runs: usize,
    ops: [usize; 4],
    dynamics: SpatialDynamics,
}

fn time_armdyn(model: &SpatialModel) -> ArmdynRow {
    let mut samples = Vec::new();
    let start = Instant::now();
    while samples.len() < ARMDYN_MAX_RUNS
        && (samples.len() < ARMDYN_MIN_RUNS || start.elapsed() < ARMDYN_BUDGET)
    {
        // Inputs varied: masses scaled differently in every run (they stay symbols, so the
        // work is the same, but no run can reuse another's result).
        let mut m = model.clone();
        let scale = 1.0 + 1e-3 * samples.len() as f64;
        for j in &mut m.joints {
            j.link.mass *= scale;
        }
        let t = Instant::now();
        let d = black_box(derive_or_exit(black_box(&m)));
        samples.push(t.elapsed().as_secs_f64());
        drop(d);
    }
    let dynamics = derive_or_exit(model);
    let ops = [
        dynamics.count(&[Output::M]).total(),
        dynamics.count(&[Output::C]).total(),
        dynamics.count(&[Output::G]).total(),
        dynamics.count(&[Output::M, Output::C, Output::G]).total(),
    ];
    ArmdynRow {
        runs: samples.len(),
        seconds: median(&mut samples),
        ops,
        dynamics,
    }
}

/// Runs the script with `args` and reads its JSON.
fn run_json(sympy: &Sympy, args: &[String]) -> Result<serde_json::Value, RunError> {
    let stdout = sympy.run(args)?;
    serde_json::from_str(stdout.trim())
        .map_err(|e| RunError::Failed(format!("cannot read the script's JSON: {e}")))
}

struct SympyRow {
    seconds: f64,
    runs: usize,
    ops: [Option<u64>; 3],
    cse_ops: Option<u64>,
    peak_rss: Option<f64>,
    /// Largest relative difference of M, C, G against armdyn's at the state.
    agreement: Result<f64, String>,
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(xs) => xs.iter().flat_map(numbers).collect(),
        x => x.as_f64().into_iter().collect(),
    }
}

/// Largest difference of two flattened quantities, relative to the largest entry of `want`.
fn relative(got: &[f64], want: &[f64]) -> Result<f64, String> {
    if got.len() != want.len() {
        return Err(format!("{} values against {}", got.len(), want.len()));
    }
    let scale = want.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
    Ok(got
        .iter()
        .zip(want)
        .fold(0.0f64, |a, (g, w)| a.max((g - w).abs()))
        / scale)
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn time_sympy(
    sympy: &Sympy,
    arm: &Arm,
    armdyn: &SpatialDynamics,
    rng: &mut ChaCha8Rng,
) -> Result<SympyRow, RunError> {
    let n = armdyn.dof();
    let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
    let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let base = vec![
        data_dir().join(arm.file).display().to_string(),
        format!("--tip={}", arm.tip),
    ];
    // The first run also counts (with cse) and evaluates at the state; the time and the peak
    // memory it reports are taken before that.
    let mut first = base.clone();
    first.extend([
        "--cse".to_string(),
        format!("--q={}", list(&q)),
        format!("--qd={}", list(&qd)),
    ]);
    let r = run_json(sympy, &first)?;
    let seconds_of = |r: &serde_json::Value| {
        r["seconds"]
            .as_f64()
            .ok_or_else(|| RunError::Failed("no `seconds` in the script's JSON".into()))
    };
    let mut samples = vec![seconds_of(&r)?];
    if samples[0] < SYMPY_REPEAT_BELOW {
        let mut again = base.clone();
        again.push("--no-ops".into());
        for _ in 0..2 {
            samples.push(seconds_of(&run_json(sympy, &again)?)?);
        }
    }

    // Both sides at the same state and the model's parameter values.
    let agreement = (|| {
        let names: Vec<String> = r["parameters"]
            .as_array()
            .ok_or("no parameters")?
            .iter()
            .map(|p| p["name"].as_str().unwrap_or("").to_string())
            .collect();
        // The script leaves damping out (it is not part of M, C, G).
        let ours: Vec<String> = armdyn
            .parameters()
            .iter()
            .filter(|p| p.kind != ParameterKind::Damping)
            .map(|p| p.name.clone())
            .collect();
        if names != ours {
            return Err(format!("parameters differ: {names:?} vs {ours:?}"));
        }
        let e = armdyn
            .evaluate(&armdyn.default_parameters(), &q, &qd, &vec![0.0; n])
            .map_err(|e| e.to_string())?;
        let m: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |k| (i, k)))
            .map(|(i, k)| e.m[(i, k)])
            .collect();
        let pairs = [
            (numbers(&r["M"]), m),
            (numbers(&r["C"]), e.c.iter().copied().collect()),
            (numbers(&r["G"]), e.g.iter().copied().collect()),
        ];
        let mut worst = 0.0f64;
        for (got, want) in &pairs {
            worst = worst.max(relative(got, want)?);
        }
        Ok(worst)
    })();

    let op = |k: &str| r["ops"][k].as_u64();
    Ok(SympyRow {
        runs: samples.len(),
        seconds: median(&mut samples),
        ops: [op("M"), op("C"), op("G")],
        cse_ops: r["cse_ops"]["M_C_G"].as_u64(),
        peak_rss: r["peak_rss_bytes"].as_f64(),
        agreement,
    })
}

fn lagrange_seconds(sympy: &Sympy, arm: &Arm) -> Result<f64, RunError> {
    let args = vec![
        data_dir().join(arm.file).display().to_string(),
        format!("--tip={}", arm.tip),
        "--lagrange".to_string(),
        "--no-ops".to_string(),
    ];
    run_json(sympy, &args)?["seconds"]
        .as_f64()
        .ok_or_else(|| RunError::Failed("no `seconds` in the script's JSON".into()))
}

fn ms(seconds: f64) -> String {
    let v = seconds * 1e3;
    if v >= 100.0 {
        format!("{v:.0} ms")
    } else if v >= 10.0 {
        format!("{v:.1} ms")
    } else {
        format!("{v:.2} ms")
    }
}

fn mib(bytes: f64) -> String {
    format!("{:.0} MiB", bytes / (1024.0 * 1024.0))
}

fn met(ok: bool) -> &'static str {
    if ok { "met" } else { "NOT met" }
}

fn env_set(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| !v.is_empty() && v != "0")
}

fn main() {
    let bench_start = Instant::now();
    let limit = std::env::var("ARMDYN_BENCH_SYMPY_LIMIT")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .unwrap_or(600.0);
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let workspace = workspace.canonicalize().unwrap_or(workspace);
    let sympy = Sympy {
        python: std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string()),
        script: workspace.join("bench/sympy_kane.py"),
        limit: Duration::from_secs_f64(limit),
    };

    let models: Vec<SpatialModel> = ARMS.iter().map(load).collect();
    println!("armdyn: warming up …");
    drop(black_box(derive_or_exit(&models[0])));
    let mut armdyn_rows = Vec::new();
    for (arm, model) in ARMS.iter().zip(&models) {
        let row = time_armdyn(model);
        println!(
            "armdyn: {:6} {:>10}  (median of {} runs)  ops M {} C {} G {}, together {}",
            arm.label,
            ms(row.seconds),
            row.runs,
            row.ops[0],
            row.ops[1],
            row.ops[2],
            row.ops[3]
        );
        armdyn_rows.push(row);
    }
    // Measured before any subprocess: the peak of this process holds armdyn's work only.
    let armdyn_peak = peak_rss_bytes();
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into());

    let mut sympy_rows: Vec<Option<Result<SympyRow, RunError>>> = Vec::new();
    let mut lagrange: Vec<Option<Result<f64, RunError>>> = Vec::new();
    let mut note = None;
    let mut version = None;
    if env_set("ARMDYN_BENCH_NO_SYMPY") {
        note = Some("SymPy left out (ARMDYN_BENCH_NO_SYMPY is set)".to_string());
    } else {
        match sympy.probe() {
            Err(n) => note = Some(n),
            Ok(v) => {
                println!("sympy: {v}, script {}", sympy.script.display());
                version = Some(v);
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    for (arm, row) in ARMS.iter().zip(&armdyn_rows) {
        if note.is_some() {
            sympy_rows.push(None);
            lagrange.push(None);
            continue;
        }
        let result = time_sympy(&sympy, arm, &row.dynamics, &mut rng);
        match &result {
            Ok(s) => println!(
                "sympy:  {:6} {:>10.2} s  ({})  count_ops M {} C {} G {}; after cse {}; peak {}",
                arm.label,
                s.seconds,
                if s.runs == 1 {
                    "1 run".to_string()
                } else {
                    format!("median of {} runs", s.runs)
                },
                s.ops[0].map_or("?".into(), |v| v.to_string()),
                s.ops[1].map_or("?".into(), |v| v.to_string()),
                s.ops[2].map_or("?".into(), |v| v.to_string()),
                s.cse_ops.map_or("?".into(), |v| v.to_string()),
                s.peak_rss.map_or("?".into(), mib),
            ),
            Err(RunError::OverLimit) => {
                println!("sympy:  {:6} > {limit:.0} s (stopped)", arm.label)
            }
            Err(RunError::Failed(e)) => println!("sympy:  {:6} failed: {e}", arm.label),
        }
        sympy_rows.push(Some(result));
        if env_set("ARMDYN_BENCH_LAGRANGE") {
            let l = lagrange_seconds(&sympy, arm);
            match &l {
                Ok(s) => println!("sympy:  {:6} LagrangesMethod {s:.1} s", arm.label),
                Err(RunError::OverLimit) => println!(
                    "sympy:  {:6} LagrangesMethod > {limit:.0} s (stopped)",
                    arm.label
                ),
                Err(RunError::Failed(e)) => {
                    println!("sympy:  {:6} LagrangesMethod failed: {e}", arm.label)
                }
            }
            lagrange.push(Some(l));
        } else {
            lagrange.push(None);
        }
    }
    if let Some(n) = &note {
        println!("sympy: NOTE: {n}; showing armdyn's columns alone");
    }

    // The table.
    let mut md = String::new();
    md.push_str(
        "| arm | armdyn `derive` | SymPy `KanesMethod` | KanesMethod / armdyn | ops M, C, G: armdyn (together) | \
         ops M, C, G: SymPy `count_ops` | SymPy after `cse` (together) | peak memory armdyn / SymPy |\n",
    );
    md.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    let mut targets = Vec::new();
    for ((arm, a), s) in ARMS.iter().zip(&armdyn_rows).zip(&sympy_rows) {
        let ours = format!("{}, {}, {} ({})", a.ops[0], a.ops[1], a.ops[2], a.ops[3]);
        let peak = armdyn_peak.map_or("?".into(), mib);
        let (theirs, ratio, counts, cse, their_peak) = match s {
            Some(Ok(s)) => {
                let r = s.seconds / a.seconds;
                targets.push(format!(
                    "{}: KanesMethod / armdyn ≥ 10×: {} ({r:.0}×)",
                    arm.label,
                    met(r >= 10.0)
                ));
                let c = |v: Option<u64>| v.map_or("?".into(), |v| v.to_string());
                if let (Some(sm), Some(sc), Some(sg)) = (s.ops[0], s.ops[1], s.ops[2]) {
                    let smaller = [a.ops[0], a.ops[1], a.ops[2]]
                        .iter()
                        .zip([sm, sc, sg])
                        .all(|(&x, y)| (x as u64) < y);
                    targets.push(format!(
                        "{}: armdyn's M, C, G each smaller than SymPy's (count_ops): {}",
                        arm.label,
                        met(smaller)
                    ));
                }
                if let Some(cse) = s.cse_ops {
                    targets.push(format!(
                        "{}: armdyn's M, C, G together smaller than SymPy's after cse: {} ({} vs {cse})",
                        arm.label,
                        met((a.ops[3] as u64) < cse),
                        a.ops[3]
                    ));
                }
                match &s.agreement {
                    Ok(d) => targets.push(format!(
                        "{}: armdyn and KanesMethod agree at a random state: largest relative difference of M, C, G {d:.1e} ({})",
                        arm.label,
                        met(*d < 1e-9)
                    )),
                    Err(e) => targets.push(format!(
                        "{}: armdyn and KanesMethod NOT compared: {e}",
                        arm.label
                    )),
                }
                (
                    format!("{:.2} s", s.seconds),
                    format!("{r:.0}×"),
                    format!("{}, {}, {}", c(s.ops[0]), c(s.ops[1]), c(s.ops[2])),
                    s.cse_ops.map_or("?".into(), |v| v.to_string()),
                    s.peak_rss.map_or("?".into(), mib),
                )
            }
            Some(Err(RunError::OverLimit)) => (
                format!("> {limit:.0} s"),
                format!("> {:.0}×", limit / a.seconds),
                "–".into(),
                "–".into(),
                "–".into(),
            ),
            Some(Err(RunError::Failed(_))) => (
                "failed".into(),
                "–".into(),
                "–".into(),
                "–".into(),
                "–".into(),
            ),
            None => (
                "not run".into(),
                "–".into(),
                "–".into(),
                "–".into(),
                "–".into(),
            ),
        };
        writeln!(
            md,
            "| {} | {} | {theirs} | {ratio} | {ours} | {counts} | {cse} | {peak} / {their_peak} |",
            arm.label,
            ms(a.seconds),
        )
        .unwrap();
        targets.push(format!(
            "{}: armdyn under {} s: {} ({})",
            arm.label,
            arm.bound,
            met(a.seconds < arm.bound),
            ms(a.seconds)
        ));
    }
    if let Some(p) = armdyn_peak {
        targets.push(format!(
            "armdyn's peak memory under 1 GB: {} ({})",
            met(p < 1e9),
            mib(p)
        ));
    }
    let mut lagrange_lines = Vec::new();
    for (arm, l) in ARMS.iter().zip(&lagrange) {
        match l {
            Some(Ok(s)) => {
                lagrange_lines.push(format!("{}: SymPy `LagrangesMethod` {s:.1} s", arm.label))
            }
            Some(Err(RunError::OverLimit)) => lagrange_lines.push(format!(
                "{}: SymPy `LagrangesMethod` > {limit:.0} s",
                arm.label
            )),
            Some(Err(RunError::Failed(e))) => lagrange_lines.push(format!(
                "{}: SymPy `LagrangesMethod` failed: {e}",
                arm.label
            )),
            None => {}
        }
    }

    let runs: Vec<String> = ARMS
        .iter()
        .zip(&armdyn_rows)
        .map(|(arm, a)| format!("{} {}", arm.label, a.runs))
        .collect();
    let cores = std::thread::available_parallelism().map_or(0, |c| c.get());
    let mut notes = vec![
        format!(
            "armdyn: `armdyn_spatial::derive` (every output, not only M, C, G), release build, median of {} runs \
             after one warm-up; operation counts of its expression graph, every shared intermediate once.",
            runs.join(", ")
        ),
        "UR5 to `tool0`, Panda to `panda_hand_tcp` (hand merged into link 7); numeric geometry, every inertial \
         parameter symbolic (masses, centres of mass, inertia tensors; exact zeros stay 0), gravity symbol g."
            .to_string(),
    ];
    if let Some(v) = &version {
        notes.push(format!(
            "SymPy: `bench/sympy_kane.py` ({v}): kinematics, `KanesMethod.kanes_equations`, `mass_matrix`, `forcing`; \
             unsimplified. Median of 3 runs below {SYMPY_REPEAT_BELOW:.0} s, else 1 run. `count_ops` counts \
             the expression trees (every entry of M); `cse` is `sympy.cse` of M, C, G together. Peak memory: \
             each process's own peak resident set (the bench process after armdyn's runs; the Python process \
             when the equations are formed, SymPy imported)."
        ));
    }
    notes.push(format!(
        "Machine: {cores} cores, 1-minute load average {load} at the end of the armdyn runs; one run of \
         `cargo bench -p armdyn-spatial --bench versus_kane`."
    ));

    let total = bench_start.elapsed().as_secs_f64();
    println!();
    print!("{md}");
    println!();
    for l in &lagrange_lines {
        println!("{l}");
    }
    println!("Targets:");
    for t in &targets {
        println!("  {t}");
    }
    println!();
    for n in &notes {
        println!("{n}");
    }
    println!("Bench took {total:.1} s.");

    let mut file = String::from("## Spatial derivation: armdyn vs SymPy `KanesMethod`\n\n");
    file.push_str(&md);
    file.push('\n');
    for l in &lagrange_lines {
        writeln!(file, "{l}\n").unwrap();
    }
    file.push_str("Targets:\n\n");
    for t in &targets {
        writeln!(file, "- {t}").unwrap();
    }
    file.push('\n');
    for n in &notes {
        writeln!(file, "{n}\n").unwrap();
    }
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"));
    let path = target_dir.join("versus-kane-bench.md");
    match std::fs::create_dir_all(&target_dir).and_then(|_| std::fs::write(&path, file)) {
        Ok(()) => println!("Wrote {}", path.display()),
        Err(e) => println!("cannot write {}: {e}", path.display()),
    }
}
