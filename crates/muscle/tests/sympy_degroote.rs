//! The De Groote (2016) curves, activation dynamics and musculotendon forces against
//! `sympy.physics.biomechanics` itself, at many points, to 1e-12 relative.
//!
//! Runs `tests/sympy_degroote.py` with `python3`; without SymPy the test is skipped, except
//! under `CI=true`, where a missing SymPy fails it.

use armdyn_muscle::{
    DeGroote2016Activation, DeGroote2016Curves, MusculotendonDeGroote2016, MusculotendonParams,
};
use armdyn_test_support::{python_output, python_peer_or_skip, spawn_python};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

fn close(what: &str, got: f64, want: f64) {
    let err = (got - want).abs() / want.abs().max(1e-3);
    assert!(
        err <= 1e-12,
        "{what}: armdyn {got:e}, SymPy {want:e} (relative {err:e})"
    );
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn params(rng: &mut ChaCha8Rng, pennate: bool) -> MusculotendonParams {
    let mut p = MusculotendonParams::new(
        rng.random_range(50.0..2000.0),
        rng.random_range(0.05..0.2),
        rng.random_range(0.05..0.3),
    );
    p.max_contraction_velocity = rng.random_range(5.0..15.0);
    p.fiber_damping = rng.random_range(0.0..0.2);
    if pennate {
        p.optimal_pennation_angle = rng.random_range(0.0..0.5);
    }
    p
}

fn params_json(p: &MusculotendonParams) -> Value {
    json!({
        "max_isometric_force": p.max_isometric_force,
        "optimal_fiber_length": p.optimal_fiber_length,
        "tendon_slack_length": p.tendon_slack_length,
        "max_contraction_velocity": p.max_contraction_velocity,
        "optimal_pennation_angle": p.optimal_pennation_angle,
        "fiber_damping": p.fiber_damping,
    })
}

#[test]
fn degroote_2016_matches_sympy_biomechanics() {
    if !python_peer_or_skip(
        "sympy.physics.biomechanics",
        "sympy",
        "the muscle curves are checked against SymPy",
    ) {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2016);
    let grid = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let curve_points = json!({
        "tendon": grid(0.98, 1.06, 17),
        "tendon_inverse": grid(-0.2, 1.5, 18),
        "passive": grid(0.4, 1.8, 15),
        "passive_inverse": grid(0.0, 2.0, 11),
        "active": grid(0.3, 1.8, 31),
        "velocity": grid(-1.2, 1.2, 25),
        "velocity_inverse": grid(0.0, 1.7, 18),
    });
    let pairs: Vec<(f64, f64)> = (0..40)
        .map(|_| (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)))
        .collect();
    let mut rigid = Vec::new();
    for k in 0..30 {
        let p = params(&mut rng, k % 2 == 1);
        let length = p.tendon_slack_length + p.optimal_fiber_length * rng.random_range(0.5..1.6);
        let velocity =
            rng.random_range(-1.0..1.0) * p.max_contraction_velocity * p.optimal_fiber_length;
        rigid.push((p, length, velocity, rng.random_range(0.0..1.0)));
    }
    let mut elastic = Vec::new();
    for k in 0..30 {
        let p = params(&mut rng, k % 2 == 1);
        let fiber = rng.random_range(0.6..1.5);
        // A tendon between slack and 5 % strain.
        let along = p.optimal_fiber_length
            * (fiber * fiber - p.optimal_pennation_angle.sin().powi(2)).sqrt();
        let length = along + p.tendon_slack_length * rng.random_range(0.999..1.05);
        elastic.push((p, length, fiber, rng.random_range(0.05..1.0)));
    }
    let request = json!({
        "curves": curve_points,
        "activation": pairs,
        "rigid": rigid.iter().map(|(p, l, v, a)| json!({"params": params_json(p), "length": l, "velocity": v, "activation": a})).collect::<Vec<_>>(),
        "elastic": elastic.iter().map(|(p, l, f, a)| json!({"params": params_json(p), "length": l, "velocity": 0.0, "fiber": f, "activation": a})).collect::<Vec<_>>(),
    });
    let child = spawn_python(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/sympy_degroote.py"),
        &request.to_string(),
    );
    let out = python_output(child, "the SymPy script");
    let reply: Value = serde_json::from_slice(&out).expect("JSON from the SymPy script");

    let k = DeGroote2016Curves::default();
    let eval: [(&str, &dyn Fn(f64) -> f64); 7] = [
        ("tendon", &|x| k.tendon.value(x)),
        ("tendon_inverse", &|x| k.tendon.inverse(x)),
        ("passive", &|x| k.passive.value(x)),
        ("passive_inverse", &|x| k.passive.inverse(x)),
        ("active", &|x| k.active.value(x)),
        ("velocity", &|x| k.velocity.value(x)),
        ("velocity_inverse", &|x| k.velocity.inverse(x)),
    ];
    let mut count = 0;
    for (name, f) in eval {
        let xs = floats(&request["curves"][name]);
        let want = floats(&reply["curves"][name]);
        assert_eq!(xs.len(), want.len());
        for (x, w) in xs.iter().zip(want) {
            close(&format!("{name}({x})"), f(*x), w);
            count += 1;
        }
    }
    let act = DeGroote2016Activation::default();
    for ((a, e), w) in pairs.iter().zip(floats(&reply["activation"])) {
        close(&format!("ȧ(a = {a}, e = {e})"), act.rate(*a, *e), w);
        count += 1;
    }
    for ((p, l, v, a), w) in rigid.iter().zip(reply["rigid"].as_array().unwrap()) {
        let s = MusculotendonDeGroote2016::new(*p)
            .rigid_tendon(*l, *v, *a)
            .unwrap();
        close(
            &format!("rigid Fᵀ({p:?}, l {l}, v {v}, a {a})"),
            s.tendon_force,
            w["tendon_force"].as_f64().unwrap(),
        );
        count += 1;
    }
    for ((p, l, f, a), w) in elastic.iter().zip(reply["elastic"].as_array().unwrap()) {
        let r = MusculotendonDeGroote2016::new(*p)
            .elastic_tendon(*l, *f, *a)
            .unwrap();
        close(
            &format!("elastic Fᵀ({p:?}, l {l}, l̃ᴹ {f}, a {a})"),
            r.tendon_force,
            w["tendon_force"].as_f64().unwrap(),
        );
        close(
            &format!("elastic dl̃ᴹ/dt({p:?}, l {l}, l̃ᴹ {f}, a {a})"),
            r.normalized_fiber_length_rate,
            w["fiber_rate"].as_f64().unwrap(),
        );
        count += 2;
    }
    assert_eq!(count, 135 + 40 + 30 + 60);
}
