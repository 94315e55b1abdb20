//! Speed of the generated code, with every baseline measured in the same run:
//!
//! * the 2-link arm against the lecture's closed form written by hand
//!   (`armdyn_runtime::reference::TwoLinkClosedForm`), and
//! * chains of n = 2…10 links against a recursive Newton–Euler implementation (O(n),
//!   `armdyn_runtime::reference::Rnea`).
//!
//! Every implementation is called through the same `#[inline(never)]` wrapper, its whole result
//! (vector or matrix) passed to `black_box`, cycling through 256 pre-drawn random states so
//! that nothing is constant-folded or hoisted out of the loop. Generated code and its baseline
//! run in alternating batches of about 20 ms; each time is the median of 15 batches and each
//! ratio the median of the 15 per-pair ratios. Run with
//! `cargo bench -p armdyn-generated --bench dynamics`; add `RUSTFLAGS="-C target-cpu=native"`
//! (best with its own `CARGO_TARGET_DIR`) to measure with FMA.

#[path = "support/timing.rs"]
mod timing;
use std::hint::black_box;

use timing::{States, compare, forward_dynamics, inverse_dynamics, mass_matrix, states};

use armdyn_generated::TwoLinkArm;
use armdyn_generated::chains::*;
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::reference::{Rnea, TwoLinkClosedForm};

/// (generated ns, baseline ns, ratio) for inverse dynamics, mass matrix, forward dynamics.
fn compare_arms<A: ArmDynamics<f64, N>, B: ArmDynamics<f64, N>, const N: usize>(
    a: &A,
    b: &B,
    s: &States<N>,
) -> [(f64, f64, f64); 3] {
    let (a, b) = (black_box(a), black_box(b));
    [
        compare(
            |i| inverse_dynamics(a, &s.q[i], &s.qd[i], &s.qdd[i]),
            |i| inverse_dynamics(b, &s.q[i], &s.qd[i], &s.qdd[i]),
        ),
        compare(|i| mass_matrix(a, &s.q[i]), |i| mass_matrix(b, &s.q[i])),
        compare(
            |i| forward_dynamics(a, &s.q[i], &s.qd[i], &s.tau[i]),
            |i| forward_dynamics(b, &s.q[i], &s.qd[i], &s.tau[i]),
        ),
    ]
}

/// The same models generated with their parameter values folded in as constants
/// (`ParamsMode::Constants`, written by the build script for this bench): every parameter
/// product is then a literal, the most that computing them once when the parameters are set
/// could gain over computing them on every call.
#[allow(dead_code, unused_imports)]
mod folded {
    macro_rules! folded {
        ($($module:ident: $file:literal),*) => {
            $(pub mod $module {
                include!(concat!(env!("OUT_DIR"), "/", $file));
            })*
        };
    }
    folded!(
        two_link: "two_link_constants.rs",
        chain2: "chain2_constants.rs",
        chain3: "chain3_constants.rs",
        chain4: "chain4_constants.rs",
        chain5: "chain5_constants.rs",
        chain6: "chain6_constants.rs",
        chain7: "chain7_constants.rs",
        chain8: "chain8_constants.rs",
        chain9: "chain9_constants.rs",
        chain10: "chain10_constants.rs"
    );
}

/// A row of the fields-vs-constants table: the generated arm with parameter fields against the
/// same model with its parameters folded in, after checking that both give the same answers.
fn folded_row<A, B, const N: usize>(name: &str, fields: &A, constants: &B, rows: &mut Vec<String>)
where
    A: ArmDynamics<f64, N>,
    B: ArmDynamics<f64, N>,
{
    let s = states::<N>(100 + N as u64, [3.0, 3.0, 10.0, 10.0]);
    let (a, b) = (
        fields.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
        constants.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
    );
    assert!(
        (a - b).amax() <= 1e-9 * a.amax().max(1.0),
        "{name}: fields and constants disagree"
    );
    let [id, m, fd] = compare_arms(fields, constants, &s);
    rows.push(format!(
        "| {name} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} |",
        id.0, id.1, id.2, m.0, m.1, m.2, fd.0, fd.1, fd.2
    ));
}

fn rnea_like<A: ArmDynamics<f64, N>, const N: usize>(arm: &A, file: &str) -> Rnea<f64, N> {
    let _ = arm;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let model = armdyn_model::Model::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let pick = |f: fn(&armdyn_model::Link) -> f64| std::array::from_fn(|i| f(&model.links[i]));
    Rnea::new(
        pick(|l| l.mass),
        pick(|l| l.length),
        pick(|l| l.com),
        pick(|l| l.inertia),
        pick(|l| l.damping),
        model.gravity,
    )
}

fn chain_row<A: ArmDynamics<f64, N> + Default, const N: usize>(rows: &mut Vec<String>) {
    let arm = A::default();
    let rnea = rnea_like(&arm, &format!("chains/chain{N}.toml"));
    let s = states::<N>(N as u64, [3.0, 3.0, 10.0, 10.0]);
    // Same answers before timing.
    let (a, b) = (
        arm.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
        rnea.inverse_dynamics(&s.q[0], &s.qd[0], &s.qdd[0]),
    );
    assert!(
        (a - b).amax() <= 1e-9 * a.amax().max(1.0),
        "chain{N}: generated and RNEA disagree"
    );
    let [id, m, fd] = compare_arms(&arm, &rnea, &s);
    rows.push(format!(
        "| {N} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} |",
        id.0, id.1, id.2, m.0, m.1, m.2, fd.0, fd.1, fd.2
    ));
}

fn main() {
    println!(
        "armdyn generated code benchmark (ns per call; ratio = generated / baseline, median of 15 alternating pairs)\n"
    );

    let s = states::<2>(1, [3.0, 3.0, 10.0, 10.0]);
    let rows = compare_arms(&TwoLinkArm::default(), &TwoLinkClosedForm::default(), &s);
    println!("## 2-link arm: generated vs the lecture's closed form written by hand\n");
    println!("| function | generated (ns) | hand-written (ns) | ratio |");
    println!("|---|---:|---:|---:|");
    for (name, (g, h, r)) in ["inverse_dynamics", "mass_matrix", "forward_dynamics"]
        .into_iter()
        .zip(rows)
    {
        println!("| {name} | {g:.1} | {h:.1} | {r:.2} |");
    }

    println!("\n## n-link chains: generated vs recursive Newton–Euler (RNEA)\n");
    println!(
        "| n | ID gen | ID RNEA | ratio | M gen | M RNEA | ratio | FD gen | FD RNEA | ratio |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    chain_row::<Chain2, 2>(&mut rows);
    chain_row::<Chain3, 3>(&mut rows);
    chain_row::<Chain4, 4>(&mut rows);
    chain_row::<Chain5, 5>(&mut rows);
    chain_row::<Chain6, 6>(&mut rows);
    chain_row::<Chain7, 7>(&mut rows);
    chain_row::<Chain8, 8>(&mut rows);
    chain_row::<Chain9, 9>(&mut rows);
    chain_row::<Chain10, 10>(&mut rows);
    for r in rows {
        println!("{r}");
    }
    println!("\n(ratio < 1: generated is faster.)\n");

    println!("## Parameter products per call (fields) vs folded into constants\n");
    println!(
        "| model | ID fields | ID constants | ratio | M fields | M constants | ratio | FD fields | FD constants | ratio |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    macro_rules! folded_rows {
        ($($name:literal: $fields:ty, $module:ident :: $constants:ident, $n:literal;)*) => {
            $(folded_row::<_, _, $n>(
                $name,
                &<$fields>::default(),
                &<folded::$module::$constants>::default(),
                &mut rows,
            );)*
        };
    }
    folded_rows! {
        "two_link": TwoLinkArm, two_link::TwoLinkArm, 2;
        "chain2": Chain2, chain2::Chain2, 2;
        "chain3": Chain3, chain3::Chain3, 3;
        "chain4": Chain4, chain4::Chain4, 4;
        "chain5": Chain5, chain5::Chain5, 5;
        "chain6": Chain6, chain6::Chain6, 6;
        "chain7": Chain7, chain7::Chain7, 7;
        "chain8": Chain8, chain8::Chain8, 8;
        "chain9": Chain9, chain9::Chain9, 9;
        "chain10": Chain10, chain10::Chain10, 10;
    }
    for r in rows {
        println!("{r}");
    }
    println!("\n(ratio > 1: folding the parameter products in would be faster.)\n");
    println!("## Operation counts of the generated functions (adds/multiplies/sin-cos)\n");
    println!("{}", armdyn_generated::OP_COUNTS);
}
