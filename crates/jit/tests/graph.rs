//! The graph compiler against the interpreter (`Graph::eval`) on random graphs, its refusals
//! (size, inputs, call arguments) and its allocation-free calls.
#![allow(clippy::single_range_in_vec_init)] // one input slice is a common case here

use std::ops::Range;

use armdyn_expr::{Graph, Id};
use armdyn_jit::{
    CallError, CompileError, CompileOptions, FunctionSpec, Lanes, MAX_INPUTS, OptLevel, Program,
    compile,
};
use armdyn_test_support::{ThreadCounting, allocations_during};
use proptest::prelude::*;

#[global_allocator]
static ALLOCATOR: ThreadCounting = ThreadCounting;

/// A random graph over `symbols` symbols: each step combines earlier nodes by one operation.
fn random_graph(symbols: usize, steps: &[(u8, usize, usize, f64)]) -> (Graph, Vec<Id>) {
    let mut g = Graph::new();
    let mut nodes: Vec<Id> = (0..symbols).map(|k| g.symbol(&format!("x{k}"))).collect();
    for &(op, a, b, c) in steps {
        let (a, b) = (nodes[a % nodes.len()], nodes[b % nodes.len()]);
        let n = match op % 8 {
            0 => g.add(a, b),
            1 => g.mul(a, b),
            2 => g.neg(a),
            3 => g.sub(a, b),
            4 => g.cos(a),
            5 => g.sin(a),
            6 => {
                let c = g.num(c);
                g.mul(c, a)
            }
            _ => {
                let c = g.num(c);
                g.add(c, b)
            }
        };
        nodes.push(n);
    }
    (g, nodes)
}

/// Equal to the interpreter: the same operations in the same order, so the same bits (up to
/// NaN payloads).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn one_slice(g: &Graph) -> Vec<Range<usize>> {
    vec![0..g.symbol_count()]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_graphs_compute_what_the_interpreter_computes(
        symbols in 1usize..5,
        steps in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), -3.0f64..3.0), 1..60),
        picks in prop::collection::vec(any::<usize>(), 1..12),
        x in prop::collection::vec(-4.0f64..4.0, 5),
        split in 0usize..5,
    ) {
        let (g, nodes) = random_graph(symbols, &steps);
        // Outputs: random nodes (constants, symbols and repeats included).
        let outputs: Vec<Id> = picks.iter().map(|p| nodes[p % nodes.len()]).collect();
        // Two input slices when `split` falls inside the symbols, else one.
        let inputs = if split > 0 && split < symbols {
            vec![0..split, split..symbols]
        } else {
            one_slice(&g)
        };
        let spec = FunctionSpec { name: "f".into(), outputs: outputs.clone() };
        for opt_level in [OptLevel::None, OptLevel::Speed] {
            let p = compile(&g, &inputs, std::slice::from_ref(&spec),
                &CompileOptions { opt_level, ..CompileOptions::default() }).unwrap();
            let values = &x[..symbols];
            let slices: Vec<&[f64]> = inputs.iter().map(|r| &values[r.clone()]).collect();
            let mut out = vec![0.0; outputs.len()];
            p.call(0, &slices, &mut out).unwrap();
            let want = g.eval(&outputs, values).unwrap();
            for (k, (a, b)) in out.iter().zip(&want).enumerate() {
                prop_assert!(same(*a, *b), "output {k}: compiled {a} vs interpreted {b}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Two states per call: each lane returns the interpreter's bits for its own state, with
    /// reciprocals and square roots among the operations and one slice shared by both lanes
    /// (as the parameters are).
    #[test]
    fn two_lane_programs_compute_each_state_as_the_interpreter(
        symbols in 2usize..5,
        steps in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), -3.0f64..3.0), 1..60),
        picks in prop::collection::vec(any::<usize>(), 1..12),
        x in prop::collection::vec(-4.0f64..4.0, 5),
        y in prop::collection::vec(-4.0f64..4.0, 5),
    ) {
        let (mut g, mut nodes) = random_graph(symbols, &steps);
        // √(x₀² + 1) and 1/(that) on top of the random nodes.
        let square = g.mul(nodes[0], nodes[0]);
        let one = g.num(1.0);
        let sum = g.add(square, one);
        let root = g.sqrt(sum);
        let recip = g.recip(root);
        nodes.extend([root, recip]);
        let outputs: Vec<Id> = picks.iter().map(|p| nodes[p % nodes.len()]).collect();
        // Slice 0 (symbol 0) is the same for both states; slice 1 is each state's own.
        let inputs = vec![0..1, 1..symbols];
        let spec = FunctionSpec { name: "f".into(), outputs: outputs.clone() };
        for opt_level in [OptLevel::None, OptLevel::Speed] {
            let options = CompileOptions { opt_level, lanes: Lanes::Two, ..CompileOptions::default() };
            let p = compile(&g, &inputs, std::slice::from_ref(&spec), &options).unwrap();
            prop_assert_eq!(p.lanes(), Lanes::Two);
            let mut second = x.clone();
            second[1..].copy_from_slice(&y[1..]);
            let (mut out_a, mut out_b) = (vec![0.0; outputs.len()], vec![0.0; outputs.len()]);
            let mut ptrs_a = [std::ptr::null(); MAX_INPUTS];
            let mut ptrs_b = [std::ptr::null(); MAX_INPUTS];
            ptrs_a[0] = x.as_ptr();
            ptrs_a[1] = x[1..].as_ptr();
            ptrs_b[0] = x.as_ptr();
            ptrs_b[1] = second[1..].as_ptr();
            // SAFETY: function 0 exists; each state's slices hold 1 and `symbols − 1` values
            // and its output `outputs.len()`, and the outputs are separate vectors.
            unsafe {
                p.call_pair_unchecked(
                    0,
                    (ptrs_a, out_a.as_mut_ptr()),
                    (ptrs_b, out_b.as_mut_ptr()),
                );
            }
            for (out, values) in [(&out_a, &x[..symbols]), (&out_b, &second[..symbols])] {
                let want = g.eval(&outputs, values).unwrap();
                for (k, (a, b)) in out.iter().zip(&want).enumerate() {
                    prop_assert!(same(*a, *b), "output {k}: two-lane {a} vs interpreted {b}");
                }
            }
            // The checked one-state call refuses a two-lane program.
            let mut out = vec![0.0; outputs.len()];
            prop_assert_eq!(
                p.call(0, &[&x[..1], &x[1..symbols]], &mut out),
                Err(CallError::TwoLanes)
            );
        }
    }
}

/// `√` lowers to Cranelift's `sqrt`: a distance and its gradient, compiled at both levels,
/// equal the interpreter bit for bit and the closed forms `d = ‖p − c‖`, `∂d/∂x = (x − cₓ)/d`.
#[test]
fn square_roots_compile_to_the_interpreters_bits() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let z = g.symbol("z");
    let c = [0.3, -1.2, 2.5];
    let diffs: Vec<Id> = [x, y, z]
        .iter()
        .zip(c)
        .map(|(s, c)| {
            let c = g.num(-c);
            g.add(*s, c)
        })
        .collect();
    let squares: Vec<Id> = diffs.iter().map(|d| g.mul(*d, *d)).collect();
    let sum = g.sum(&squares);
    let d = g.sqrt(sum);
    let dx = g.partials(&[d], x)[0];
    let cx = g.cos(x);
    let wrapped = g.sqrt(cx);
    let outputs = vec![d, dx, wrapped];
    let spec = FunctionSpec {
        name: "distance".into(),
        outputs: outputs.clone(),
    };
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..50 {
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64 * 3.0 - 1.5
        };
        let v = [next(), next(), next()];
        for opt_level in [OptLevel::None, OptLevel::Speed] {
            let p = compile(
                &g,
                &one_slice(&g),
                std::slice::from_ref(&spec),
                &CompileOptions {
                    opt_level,
                    ..CompileOptions::default()
                },
            )
            .unwrap();
            let mut out = [0.0; 3];
            p.call(0, &[&v], &mut out).unwrap();
            let want = g.eval(&outputs, &v).unwrap();
            for k in 0..3 {
                assert!(same(out[k], want[k]), "{k}: {} vs {}", out[k], want[k]);
            }
            let e = ((v[0] - c[0]).powi(2) + (v[1] - c[1]).powi(2) + (v[2] - c[2]).powi(2)).sqrt();
            assert!((out[0] - e).abs() < 1e-15 * e.max(1.0));
            assert!((out[1] - (v[0] - c[0]) / e).abs() < 1e-14);
            // The runtime's cosine (within 1 ulp of the system library's).
            assert_eq!(out[2], armdyn_runtime::trig::sin_cos(v[0]).1.sqrt());
            assert!((out[2] - v[0].cos().sqrt()).abs() <= 2.0 * f64::EPSILON);
        }
    }
}

#[test]
fn a_program_over_the_node_limit_is_refused_before_compiling_with_an_estimate() {
    let (g, nodes) = random_graph(
        2,
        &(0..500)
            .map(|i| ((i % 6) as u8, i, i + 1, 0.5))
            .collect::<Vec<_>>(),
    );
    let spec = FunctionSpec {
        name: "big".into(),
        outputs: vec![*nodes.last().unwrap()],
    };
    let options = CompileOptions {
        max_nodes: 50,
        ..CompileOptions::default()
    };
    let e = compile(&g, &one_slice(&g), &[spec], &options).unwrap_err();
    match &e {
        CompileError::TooLarge { nodes, limit, .. } => {
            assert!(*nodes > 50);
            assert_eq!(*limit, 50);
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(text.contains("more than the limit of 50"), "{text}");
    assert!(text.contains("would take about"), "{text}");
}

#[test]
fn inputs_must_cover_every_symbol_once() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let s = g.add(x, y);
    let spec = [FunctionSpec {
        name: "f".into(),
        outputs: vec![s],
    }];
    let o = CompileOptions::default();
    let missing = compile(&g, &[0..1], &spec, &o).unwrap_err().to_string();
    assert!(
        missing.contains("symbol 1 (`y`) is in no input slice"),
        "{missing}"
    );
    let twice = compile(&g, &[0..2, 1..2], &spec, &o)
        .unwrap_err()
        .to_string();
    assert!(
        twice.contains("symbol 1 (`y`) is in slices 0 and 1"),
        "{twice}"
    );
    let beyond = compile(&g, &[0..3], &spec, &o).unwrap_err().to_string();
    assert!(beyond.contains("the graph has 2 symbols"), "{beyond}");
    let many = compile(&g, &[0..1, 1..2, 2..2, 2..2, 2..2], &spec, &o)
        .unwrap_err()
        .to_string();
    assert!(many.contains("at most 4 input slices"), "{many}");
    // An output that is not a node of this graph.
    let mut other = Graph::new();
    let z = other.symbol("z");
    let mut far = z;
    for _ in 0..5 {
        far = other.cos(far);
    }
    let bad = [FunctionSpec {
        name: "f".into(),
        outputs: vec![far],
    }];
    let unknown = compile(&g, &[0..2], &bad, &o).unwrap_err().to_string();
    assert!(
        unknown.contains("output 0 is node 5, but the graph has 3 nodes"),
        "{unknown}"
    );
}

fn two_by_two() -> (Program, Graph) {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let y = g.symbol("y");
    let p = g.mul(x, y);
    let c = g.cos(x);
    let s = g.sin(x);
    let spec = [FunctionSpec {
        name: "f".into(),
        outputs: vec![p, c, s],
    }];
    let p = compile(&g, &[0..1, 1..2], &spec, &CompileOptions::default()).unwrap();
    (p, g)
}

#[test]
fn calls_with_the_wrong_arguments_are_refused() {
    let (p, _) = two_by_two();
    let mut out = [0.0; 3];
    assert_eq!(
        p.call(1, &[&[1.0], &[2.0]], &mut out),
        Err(CallError::NoFunction { index: 1, len: 1 })
    );
    assert_eq!(
        p.call(0, &[&[1.0]], &mut out),
        Err(CallError::InputCount {
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        p.call(0, &[&[1.0], &[2.0, 3.0]], &mut out),
        Err(CallError::InputLength {
            slice: 1,
            expected: 1,
            got: 2
        })
    );
    let e = p.call(0, &[&[1.0], &[2.0]], &mut out[..2]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "function `f` writes 3 values, the output slice holds 2"
    );
    p.call(0, &[&[0.5], &[4.0]], &mut out).unwrap();
    let (s, c) = armdyn_runtime::trig::sin_cos(0.5);
    assert_eq!(out, [2.0, c, s]);
    assert!((c - 0.5f64.cos()).abs() <= f64::EPSILON && (s - 0.5f64.sin()).abs() <= f64::EPSILON);
}

#[test]
fn calls_do_not_allocate_and_the_program_is_shared_between_threads() {
    let (p, _) = two_by_two();
    let mut out = [0.0; 3];
    let n = allocations_during(|| {
        for k in 0..100 {
            p.call(0, &[&[f64::from(k)], &[2.0]], &mut out).unwrap();
        }
    });
    assert_eq!(n, 0);
    fn shared<T: Send + Sync>(_: &T) {}
    shared(&p);
    std::thread::scope(|s| {
        for t in 0..2 {
            let p = &p;
            s.spawn(move || {
                let mut out = [0.0; 3];
                p.call(0, &[&[f64::from(t)], &[3.0]], &mut out).unwrap();
                assert_eq!(out[0], 3.0 * f64::from(t));
            });
        }
    });
}

/// Every method of the arm once; the sum of its results.
fn every_method(arm: &armdyn_jit::CompiledArm<'_, 6>) -> f64 {
    use armdyn_runtime::nalgebra::SVector;
    use armdyn_runtime::{ArmDerivatives, ArmDynamics, HandKinematics, TipPose};
    let (q, qd, qdd) = (
        SVector::<f64, 6>::from_fn(|i, _| 0.1 * i as f64),
        SVector::<f64, 6>::repeat(0.3),
        SVector::<f64, 6>::repeat(-0.2),
    );
    let mut sink = arm.mass_matrix(&q).sum();
    sink += arm.coriolis(&q, &qd).sum() + arm.coriolis_matrix(&q, &qd).sum();
    sink += arm.gravity(&q).sum() + arm.damping(&qd).sum();
    sink += arm.kinetic_energy(&q, &qd) + arm.potential_energy(&q);
    sink += arm.inverse_dynamics(&q, &qd, &qdd).sum() + arm.bias_forces(&q, &qd).sum();
    sink += arm.forward_dynamics(&q, &qd, &qdd).sum();
    sink += arm.try_forward_dynamics(&q, &qd, &qdd).unwrap().sum();
    sink += arm.hand_position(&q).sum() + arm.hand_jacobian(&q).sum();
    sink += arm.hand_jacobian_dot(&q, &qd).sum();
    sink += arm.com_positions(&q)[5].sum() + arm.joint_positions(&q)[5].sum();
    sink += arm.tip_pose(&q).translation.vector.sum();
    sink += arm.tip_jacobian(&q).sum() + arm.tip_jacobian_dot(&q, &qd).sum();
    sink += arm
        .inverse_dynamics_derivatives(&q, &qd, &qdd)
        .dtau_dq
        .sum();
    sink += arm
        .forward_dynamics_derivatives(&q, &qd, &qdd)
        .unwrap()
        .dqdd_dq
        .sum();
    sink
}

#[test]
fn compiled_arm_methods_do_not_allocate() {
    use armdyn_jit::{ArmOptions, CompiledSpatial, Functions};
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = armdyn_model::SpatialModel::from_file(&root.join("models/ur5.toml")).unwrap();
    // Everything compiled up front: no call allocates, the first included.
    let eager = ArmOptions {
        eager: Functions::ALL,
        ..ArmOptions::default()
    };
    let code = CompiledSpatial::new(&model, &eager).unwrap();
    fn shared<T: Send + Sync>(_: &T) {}
    shared(&code);
    assert_eq!(code.compiled(), Functions::ALL);
    let arm = code.arm::<6>().unwrap();
    let mut sink = 0.0;
    assert_eq!(allocations_during(|| sink += every_method(&arm)), 0);
    // Compiled on first use: the first calls compile, the later ones do not allocate.
    let lazy = CompiledSpatial::new(&model, &ArmOptions::default()).unwrap();
    assert_eq!(lazy.compiled(), Functions::NONE);
    let arm = lazy.arm::<6>().unwrap();
    let first = every_method(&arm);
    assert_eq!(lazy.compiled(), Functions::ALL);
    assert!(lazy.compile_errors().is_empty());
    assert_eq!(allocations_during(|| sink += every_method(&arm)), 0);
    assert!(sink.is_finite());
    // The same code either way, to the bit.
    assert_eq!(
        first.to_bits(),
        every_method(&code.arm::<6>().unwrap()).to_bits()
    );
}

#[test]
fn functions_generated_on_several_threads_are_each_their_own() {
    let steps: Vec<(u8, usize, usize, f64)> = (0..300)
        .map(|i| ((i * 7 % 8) as u8, i * 3, i * 5 + 1, 0.25 * (i % 5) as f64))
        .collect();
    let (g, nodes) = random_graph(3, &steps);
    let specs: Vec<FunctionSpec> = (0..7)
        .map(|k| FunctionSpec {
            name: format!("f{k}"),
            outputs: nodes.iter().skip(k * 40).step_by(13).copied().collect(),
        })
        .collect();
    let x = [0.3, -1.2, 2.1];
    for threads in [1, 3, 16] {
        let options = CompileOptions {
            threads,
            ..CompileOptions::default()
        };
        let p = compile(&g, &one_slice(&g), &specs, &options).unwrap();
        for (k, spec) in specs.iter().enumerate() {
            let mut out = vec![0.0; spec.outputs.len()];
            p.call(k, &[&x], &mut out).unwrap();
            let want = g.eval(&spec.outputs, &x).unwrap();
            assert!(
                out.iter().zip(&want).all(|(a, b)| same(*a, *b)),
                "{threads} threads, function {k}"
            );
        }
    }
}
