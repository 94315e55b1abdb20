//! The printed muscle paths against the numeric ones: the SymPy script's `l(q)` and moment
//! arms, evaluated by SymPy at random states, equal `armdyn_muscle`'s `GeometricPath` and
//! `PolynomialPath` there; the JSON output lists them.

use std::io::Write;

use armdyn_model::{MuscleModel, MusclePathSpec};
use armdyn_muscle::{GeometricPath, MusclePath, PolynomialPath};
use armdyn_runtime::nalgebra::Vector2;
use armdyn_symbolic::equations::Format;
use armdyn_symbolic::muscles::{muscle_equations, render_with_muscles};
use armdyn_test_support::{python_output, python_peer_or_skip, spawn_python};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MODEL: &str = r#"
name = "geo"
gravity = 9.81
angles = "absolute"
[[links]]
name = "upper_arm"
mass = 2.0
length = 0.309
com = 0.15
inertia = 0.02
[[links]]
name = "forearm"
mass = 1.5
length = 0.333
com = 0.15
inertia = 0.015

[[muscles]]
name = "brachialis"
max_isometric_force = 500
optimal_fiber_length = 0.1
tendon_slack_length = 0.05
path = { points = [ { link = "upper_arm", at = [0.2, 0.004] }, { link = "forearm", at = [0.05, -0.003] } ] }

[[muscles]]
name = "biceps"
max_isometric_force = 500
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
path = { points = [ { link = "ground", at = [0.013, 0.02] }, { link = "upper_arm", at = [0.28, 0.0217] }, { link = "forearm", at = [0.04, 0.01] } ] }

[[muscles]]
name = "triceps"
max_isometric_force = 500
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
path = { polynomial = { a0 = 0.3, a1 = [0.0, 0.02], a2 = [0.0, -0.004], a3 = [0.0, 1.5] } }
"#;

/// `(l, r₁, r₂)` of each muscle at `q`, from the numeric paths.
fn numeric(m: &MuscleModel, q: Vector2<f64>) -> Vec<[f64; 3]> {
    m.muscles
        .iter()
        .map(|s| match &s.path {
            MusclePathSpec::Points(points) => {
                let p = GeometricPath::<2>::on_model(&m.model, points.clone()).unwrap();
                let (l, r) = p.try_length_and_moment_arms(&q).unwrap();
                [l, r[0], r[1]]
            }
            MusclePathSpec::Polynomial { a0, a1, a2, a3 } => {
                let p = PolynomialPath {
                    a0: *a0,
                    a1: [a1[0], a1[1]],
                    a2: [a2[0], a2[1]],
                    a3: [a3[0], a3[1]],
                };
                let r = p.moment_arms(&q);
                [p.length(&q), r[0], r[1]]
            }
            MusclePathSpec::Constant { .. } | MusclePathSpec::SpatialPoints(_) => {
                unreachable!("none in the model")
            }
        })
        .collect()
}

#[test]
fn the_sympy_script_s_muscle_paths_are_the_numeric_ones() {
    let m = MuscleModel::from_toml_str(MODEL, "geo.toml").unwrap();
    let d = armdyn_symbolic::derive(&m.model).unwrap();
    let eqs = muscle_equations(&m.model, &d.symbols, &m.muscles).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let states: Vec<Vector2<f64>> = (0..40)
        .map(|_| Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)))
        .collect();
    let want: Vec<Vec<[f64; 3]>> = states.iter().map(|q| numeric(&m, *q)).collect();

    // The canonical forms, evaluated in Rust.
    for (q, w) in states.iter().zip(&want) {
        for (e, w) in eqs.iter().zip(w) {
            let l = e.length(&d.symbols, q.as_slice());
            let r = e.moment_arms(&d.symbols, q.as_slice());
            assert!((l - w[0]).abs() < 1e-13, "{}: l {l} vs {}", e.name, w[0]);
            for j in 0..2 {
                assert!(
                    (r[j] - w[j + 1]).abs() < 1e-13,
                    "{}: r {r:?} vs {w:?}",
                    e.name
                );
            }
        }
    }

    // The JSON lists every muscle with one moment arm per joint and τ_muscles.
    let json: serde_json::Value =
        serde_json::from_str(&render_with_muscles(&d, &eqs, Format::Json, false)).unwrap();
    let names: Vec<&str> = json["muscles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["brachialis", "biceps", "triceps"]);
    assert!(
        json["muscles"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| m["r"].as_array().unwrap().len() == 2)
    );
    assert_eq!(
        json["tau_muscles"][1],
        "r_brachialis_2*F_brachialis + r_biceps_2*F_biceps + r_triceps_2*F_triceps"
    );

    if !python_peer_or_skip(
        "sympy",
        "sympy",
        "the printed muscle paths are checked by SymPy",
    ) {
        return;
    }
    for numeric_values in [false, true] {
        let mut script = render_with_muscles(&d, &eqs, Format::Sympy, numeric_values);
        let subs = if numeric_values { "{}" } else { "values" };
        script.push_str(&format!(
            "\nimport sys\nfor line in sys.stdin:\n    a, b = map(float, line.split())\n    \
             at = {{q1: a, q2: b}}\n    out = []\n    for name in ['brachialis', 'biceps', 'triceps']:\n        \
             g = globals()\n        for e in [g['l_' + name], g['r_' + name + '_1'], g['r_' + name + '_2']]:\n            \
             out.append(repr(float(sympy_expr(e).subs({subs}).subs(at).evalf(30))))\n    print(' '.join(out))\n"
        ));
        script = script.replace(
            "\nimport sys\n",
            "\nimport sys\nfrom sympy import sympify as sympy_expr\n",
        );
        let path = std::env::temp_dir().join(format!(
            "armdyn-muscle-paths-{}-{numeric_values}.py",
            std::process::id()
        ));
        std::fs::File::create(&path)
            .unwrap()
            .write_all(script.as_bytes())
            .unwrap();
        let input: String = states
            .iter()
            .map(|q| format!("{:?} {:?}\n", q[0], q[1]))
            .collect();
        let out = python_output(
            spawn_python(path.to_str().unwrap(), &input),
            "the SymPy script of the muscle paths",
        );
        let _ = std::fs::remove_file(&path);
        let text = String::from_utf8(out).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows.len(), states.len());
        for ((row, w), q) in rows.iter().zip(&want).zip(&states) {
            let got: Vec<f64> = row.split(' ').map(|x| x.parse().unwrap()).collect();
            let flat: Vec<f64> = w.iter().flatten().copied().collect();
            for (k, (g, x)) in got.iter().zip(&flat).enumerate() {
                // --numeric prints 12 significant digits.
                let tol = if numeric_values { 1e-10 } else { 1e-13 };
                assert!(
                    (g - x).abs() <= tol,
                    "numeric={numeric_values} at {q:?}, value {k}: SymPy {g} vs {x}"
                );
            }
        }
    }
}
