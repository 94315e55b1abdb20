//! Derivation time of the structured engine on the URDF arms, with every inertial parameter
//! symbolic (`Options::default()`), and the size of the result.
//!
//! Run with `cargo bench -p armdyn-spatial --bench derive`. For the UR5 and the Franka Panda
//! (`crates/model/tests/data`) it times `armdyn_spatial::derive` (median of the runs that fit in
//! a budget, each on the model with its masses scaled by a different factor so that no run
//! repeats another, every result passed to `black_box`), and prints the operation counts of
//! `M`, `C`, `G` (each alone and the three together, every shared intermediate once; see
//! `armdyn_expr::OpCount`), the graph's size and the process's peak resident memory. The
//! issue's targets: UR5 under 0.2 s, Panda under 2 s, peak memory under 1 GB.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use armdyn_model::SpatialModel;
use armdyn_model::urdf::{Selection, import_file};
use armdyn_spatial::{Options, Output, SpatialDynamics, derive};

const BUDGET: Duration = Duration::from_secs(2);
const MAX_RUNS: usize = 200;

fn urdf(file: &str, tip: &str) -> SpatialModel {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../model/tests/data")
        .join(file);
    import_file(
        &path,
        &Selection {
            root: None,
            tip: Some(tip.into()),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    .model
}

/// Peak resident set size of this process in MiB (Linux `VmHWM`), if known.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn time(model: &SpatialModel) -> (Duration, usize, SpatialDynamics) {
    let mut times = Vec::new();
    let start = Instant::now();
    let mut last = None;
    while times.len() < MAX_RUNS && (times.len() < 5 || start.elapsed() < BUDGET) {
        let mut m = model.clone();
        let scale = 1.0 + 1e-3 * times.len() as f64;
        for j in &mut m.joints {
            j.link.mass *= scale;
        }
        let t = Instant::now();
        let d = black_box(derive(black_box(&m), &Options::default()).expect("derives"));
        times.push(t.elapsed());
        last = Some(d);
    }
    times.sort();
    (times[times.len() / 2], times.len(), last.expect("one run"))
}

fn main() {
    println!(
        "{:<6} {:>3} {:>7} {:>12} {:>5} {:>8} {:>8} {:>8} {:>10} {:>8}",
        "arm",
        "n",
        "params",
        "derive (ms)",
        "runs",
        "ops M",
        "ops C",
        "ops G",
        "ops M,C,G",
        "nodes"
    );
    for (name, file, tip, target) in [
        ("UR5", "ur5.urdf", "tool0", 0.2),
        ("Panda", "panda.urdf", "panda_hand_tcp", 2.0),
    ] {
        let model = urdf(file, tip);
        let (median, runs, d) = time(&model);
        let count = |q: &[Output]| d.count(q).total();
        println!(
            "{name:<6} {:>3} {:>7} {:>12.3} {runs:>5} {:>8} {:>8} {:>8} {:>10} {:>8}",
            d.dof(),
            d.parameters().len(),
            median.as_secs_f64() * 1e3,
            count(&[Output::M]),
            count(&[Output::C]),
            count(&[Output::G]),
            count(&[Output::M, Output::C, Output::G]),
            d.graph().len(),
        );
        println!(
            "       M, C, G: {}; target {target} s: {}",
            d.count(&[Output::M, Output::C, Output::G]),
            if median.as_secs_f64() < target {
                "met"
            } else {
                "MISSED"
            }
        );
    }
    match peak_memory_mib() {
        Some(mib) => {
            println!("peak resident memory of the whole run: {mib:.1} MiB (target < 1024)")
        }
        None => println!("peak resident memory: unknown on this platform"),
    }
}
