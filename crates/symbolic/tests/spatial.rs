//! The canonical spatial derivation against the runtime's hand-written spatial RNEA, the
//! planar derivation, and physical laws.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::PathBuf;

use armdyn_model::urdf::{Selection, import_file};
use armdyn_model::{
    Inertia, Joint, JointType, Limits, Model, Origin, SpatialLink as ModelLink, SpatialModel,
};
use armdyn_runtime::nalgebra::{DMatrix, SVector, Vector3};
use armdyn_runtime::reference::spatial::SpatialChain;
use armdyn_symbolic::spatial::{SpatialCanonical, SpatialOptions, derive_spatial};
use armdyn_symbolic::{DeriveError, TrigPoly};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The reference chain of a model (fixed joints merged first).
fn reference<const N: usize>(model: &SpatialModel) -> SpatialChain<f64, N> {
    SpatialChain::from_model(model).unwrap_or_else(|e| panic!("{e}"))
}

/// `max |ours − theirs| / max(max |theirs|, 1e-6)`.
fn rel(ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len());
    let scale = theirs.iter().fold(1e-6_f64, |a, b| a.max(b.abs()));
    let diff = ours
        .iter()
        .zip(theirs)
        .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
    diff / scale
}

fn flat(m: &[Vec<f64>]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// Column-major entries of a nalgebra matrix, as row-major rows.
fn rows<const R: usize, const C: usize>(
    m: &armdyn_runtime::nalgebra::SMatrix<f64, R, C>,
) -> Vec<f64> {
    (0..R)
        .flat_map(|i| (0..C).map(move |j| m[(i, j)]))
        .collect()
}

const TOL: f64 = 1e-10;

/// Evaluates the canonical equations at random states against the reference: M, C, G, D,
/// τ, tip pose, J, J̇; M symmetric positive definite; G = ∂U/∂q exactly; C = Cₘ q̇.
fn check<const N: usize>(d: &SpatialCanonical, model: &SpatialModel, rng: &mut ChaCha8Rng) {
    let chain = reference::<N>(model);
    let name = &model.name;
    // Exact laws of the canonical form.
    for j in 0..N {
        for k in 0..N {
            assert_eq!(
                d.mass_matrix[j][k], d.mass_matrix[k][j],
                "{name}: M not symmetric"
            );
        }
        let du = d.symbols.coordinate_derivative(&d.potential, j).unwrap();
        assert_eq!(du, d.gravity[j], "{name}: G{} ≠ ∂U/∂q{}", j + 1, j + 1);
    }
    for _ in 0..4 {
        let q: [f64; N] = std::array::from_fn(|_| rng.random_range(-PI..PI));
        let qd: [f64; N] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let qdd: [f64; N] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let (sq, sqd, sqdd) = (SVector::from(q), SVector::from(qd), SVector::from(qdd));
        let e = d.evaluate(&q, &qd, &qdd).unwrap();
        let at = format!("{name} at q = {q:?}, q̇ = {qd:?}");
        let m = chain.mass_matrix(&sq);
        let r = rel(&flat(&e.mass_matrix), &rows(&m));
        assert!(r < TOL, "{at}: M differs by {r:e}");
        let cases: [(&str, Vec<f64>, Vec<f64>); 4] = [
            (
                "C",
                e.coriolis.clone(),
                chain.coriolis(&sq, &sqd).as_slice().to_vec(),
            ),
            (
                "G",
                e.gravity.clone(),
                chain.gravity(&sq).as_slice().to_vec(),
            ),
            (
                "D",
                e.damping.clone(),
                chain.damping(&sqd).as_slice().to_vec(),
            ),
            (
                "τ",
                e.tau.clone(),
                chain.inverse_dynamics(&sq, &sqd, &sqdd).as_slice().to_vec(),
            ),
        ];
        for (what, ours, theirs) in cases {
            let r = rel(&ours, &theirs);
            assert!(
                r < TOL,
                "{at}: {what} differs by {r:e}: {ours:?} vs {theirs:?}"
            );
        }
        let pose = chain.tip_pose(&sq);
        let r = rel(&e.tip, pose.translation.vector.as_slice());
        assert!(r < TOL, "{at}: tip position differs by {r:e}");
        let rot = flat(
            &d.matrix_value(&d.tip_rotation.clone().map(|r| r.to_vec()), &q, &qd)
                .unwrap(),
        );
        let r = rel(&rot, &rows(pose.rotation.matrix()));
        assert!(r < TOL, "{at}: tip rotation differs by {r:e}");
        let j = flat(&d.matrix_value(&d.jacobian, &q, &qd).unwrap());
        let r = rel(&j, &rows(&chain.tip_jacobian(&sq)));
        assert!(r < TOL, "{at}: J differs by {r:e}");
        let jd = flat(&d.matrix_value(&d.jacobian_dot, &q, &qd).unwrap());
        let r = rel(&jd, &rows(&chain.tip_jacobian_dot(&sq, &sqd)));
        assert!(r < TOL, "{at}: J̇ differs by {r:e}");
        // Christoffel matrix: Cₘ q̇ = C.
        let cm = d.matrix_value(&d.coriolis_matrix, &q, &qd).unwrap();
        let cq: Vec<f64> = cm
            .iter()
            .map(|row| row.iter().zip(&qd).map(|(a, b)| a * b).sum())
            .collect();
        let r = rel(&cq, &e.coriolis);
        assert!(r < TOL, "{at}: Cₘ q̇ ≠ C by {r:e}");
        let r = rel(&flat(&cm), &rows(&chain.coriolis_matrix(&sq, &sqd)));
        assert!(r < TOL, "{at}: Cₘ differs by {r:e}");
        // Ṁ − 2Cₘ is skew, with Ṁ = Σᵢ ∂M/∂qᵢ q̇ᵢ from the canonical M.
        let mdot: Vec<Vec<TrigPoly>> = d
            .mass_matrix
            .iter()
            .map(|row| {
                row.iter()
                    .map(|m| {
                        let mut out = TrigPoly::zero(N);
                        for i in 0..N {
                            let dm = d.symbols.coordinate_derivative(m, i).unwrap();
                            let rate = TrigPoly::term(
                                N,
                                armdyn_symbolic::Rational::from(1),
                                armdyn_symbolic::Trig::One,
                                armdyn_symbolic::Monomial::var(
                                    armdyn_symbolic::SymbolTable::velocity(&d.symbols, i),
                                    1,
                                ),
                            );
                            out.add_assign(&dm.mul(&rate));
                        }
                        out
                    })
                    .collect()
            })
            .collect();
        let md = d.matrix_value(&mdot, &q, &qd).unwrap();
        let scale = flat(&md).iter().fold(1e-6_f64, |a, b| a.max(b.abs()));
        for j in 0..N {
            for k in 0..N {
                let s = (md[j][k] - 2.0 * cm[j][k]) + (md[k][j] - 2.0 * cm[k][j]);
                assert!(
                    s.abs() < TOL * scale,
                    "{at}: Ṁ − 2Cₘ not skew at {j}{k}: {s:e}"
                );
            }
        }
        // Kinetic energy ½ q̇ᵀ M q̇ and potential energy.
        let t = d.value(&d.kinetic, &q, &qd, &qdd).unwrap();
        let r = rel(&[t], &[chain.kinetic_energy(&sq, &sqd)]);
        assert!(r < TOL, "{at}: T differs by {r:e}");
        // U is a difference of absolute potentials: relative to their size.
        let u = d.value(&d.potential, &q, &qd, &qdd).unwrap();
        let size = chain
            .potential_energy_absolute(&sq)
            .abs()
            .max(chain.potential_energy_absolute(&SVector::zeros()).abs());
        let r = (u - chain.potential_energy(&sq)).abs() / size.max(1e-6);
        assert!(r < TOL, "{at}: U differs by {r:e}");
        let mm = DMatrix::from_row_slice(N, N, &flat(&e.mass_matrix));
        assert!(mm.cholesky().is_some(), "{at}: M is not positive definite");
    }
}

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../model/tests/data")
        .join(file)
}

/// A short decimal in `[lo, hi)` (3 places), for geometry.
fn decimal(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo..hi) * 1000.0).round() / 1000.0
}

/// A random rigid body: three point masses and a spread, so the tensor is a real one.
fn random_link(rng: &mut ChaCha8Rng, name: String) -> ModelLink {
    let mut inertia = Inertia::ZERO;
    let mass = decimal(rng, 0.5, 3.0);
    for _ in 0..3 {
        let d: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.2..0.2));
        inertia = inertia.plus(&Inertia::steiner(mass / 3.0, d));
    }
    ModelLink {
        name,
        mass,
        com: std::array::from_fn(|_| decimal(rng, -0.3, 0.3)),
        inertia,
    }
}

/// An angle: a quarter turn half of the time, a general one otherwise.
fn random_angle(rng: &mut ChaCha8Rng, general: bool) -> f64 {
    if general {
        rng.random_range(-PI..PI)
    } else {
        f64::from(rng.random_range(-2..=2)) * FRAC_PI_2
    }
}

/// A random chain: joint kinds, axes, offsets and rpy as `spec` says per joint
/// (`general_axis`, `general_rpy`), full inertia tensors, some damping.
fn random_chain(
    rng: &mut ChaCha8Rng,
    name: &str,
    spec: &[(JointType, bool, bool)],
) -> SpatialModel {
    let joints = spec
        .iter()
        .enumerate()
        .map(|(i, &(kind, general_axis, general_rpy))| {
            let axis = if general_axis {
                let v =
                    Vector3::from(std::array::from_fn(|_| rng.random_range(-1.0..1.0))).normalize();
                [v.x, v.y, v.z]
            } else {
                let mut a = [0.0; 3];
                a[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                a
            };
            Joint {
                name: format!("j{}", i + 1),
                kind,
                origin: Origin {
                    xyz: std::array::from_fn(|_| decimal(rng, -0.4, 0.4)),
                    rpy: std::array::from_fn(|k| random_angle(rng, general_rpy && k == i % 3)),
                },
                axis,
                damping: if rng.random_bool(0.5) {
                    decimal(rng, 0.0, 0.5)
                } else {
                    0.0
                },
                limits: Limits::default(),
                link: random_link(rng, format!("l{}", i + 1)),
            }
        })
        .collect();
    SpatialModel {
        name: name.into(),
        gravity: [0.0, 0.0, -9.81],
        base: "base".into(),
        joints,
        tip: Origin {
            xyz: [0.1, -0.05, 0.2],
            rpy: [0.3, 0.0, FRAC_PI_2],
        },
    }
}

#[test]
fn random_chains_match_the_reference() {
    use JointType::{Prismatic as P, Revolute as R};
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let options = SpatialOptions::default();
    // (kind, general axis, general rpy) per joint.
    let one: [[(JointType, bool, bool); 1]; 4] = [
        [(R, true, false)],
        [(R, false, true)],
        [(P, true, true)],
        [(R, false, false)],
    ];
    for (i, spec) in one.iter().enumerate() {
        let model = random_chain(&mut rng, &format!("one{i}"), spec);
        let d = derive_spatial(&model, &options).unwrap();
        check::<1>(&d, &model, &mut rng);
    }
    let two: [[(JointType, bool, bool); 2]; 4] = [
        [(R, false, true), (R, false, true)],
        [(R, false, false), (P, false, true)],
        [(R, false, true), (P, true, false)],
        [(P, false, false), (R, false, true)],
    ];
    for (i, spec) in two.iter().enumerate() {
        let model = random_chain(&mut rng, &format!("two{i}"), spec);
        let d = derive_spatial(&model, &options).unwrap();
        check::<2>(&d, &model, &mut rng);
    }
    let three: [[(JointType, bool, bool); 3]; 3] = [
        [(R, false, false), (R, false, true), (P, false, false)],
        [(R, false, true), (P, false, false), (R, false, false)],
        [(R, false, false), (R, false, false), (R, false, true)],
    ];
    for (i, spec) in three.iter().enumerate() {
        let model = random_chain(&mut rng, &format!("three{i}"), spec);
        let d = derive_spatial(&model, &options).unwrap();
        check::<3>(&d, &model, &mut rng);
    }
}

#[test]
fn scara_matches_the_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let scara = import_file(&data("scara.urdf"), &Selection::default())
        .unwrap()
        .model;
    let d = derive_spatial(&scara, &SpatialOptions::default()).unwrap();
    assert_eq!(d.dof(), 4);
    check::<4>(&d, &scara, &mut rng);
}

#[test]
fn too_large_chains_are_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    use JointType::Revolute as R;
    // Five joints: above the default bound, refused before any work.
    let five = random_chain(&mut rng, "five", &[(R, false, false); 5]);
    let err = derive_spatial(&five, &SpatialOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            DeriveError::TooManyJoints {
                joints: 5,
                max: 4,
                ..
            }
        ),
        "{err:?}"
    );
    // General rotations everywhere: the exact coefficients outgrow 128 bits.
    let general = random_chain(&mut rng, "general", &[(R, true, true); 3]);
    let err = derive_spatial(&general, &SpatialOptions::default()).unwrap_err();
    assert!(matches!(err, DeriveError::TooLarge { .. }), "{err:?}");
    assert!(
        err.to_string().contains("too large for the canonical form")
            && err.to_string().ends_with("use the structured form"),
        "{err}"
    );
    // A small term bound stops a chain that fits otherwise.
    let small = SpatialOptions {
        max_terms: 20,
        ..SpatialOptions::default()
    };
    let easy = random_chain(&mut rng, "easy", &[(R, false, false); 3]);
    let err = derive_spatial(&easy, &small).unwrap_err();
    assert!(err.to_string().contains("more than 20 terms"), "{err}");
}

#[test]
fn invalid_chains_are_refused_with_the_problem() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut model = random_chain(&mut rng, "bad", &[(JointType::Revolute, false, false)]);
    model.joints[0].axis = [0.0, 0.0, 0.0];
    let err = derive_spatial(&model, &SpatialOptions::default()).unwrap_err();
    assert!(
        matches!(&err, DeriveError::InvalidModel { problems, .. } if problems.contains("joints[1].axis")),
        "{err}"
    );
}

fn planar_model(file: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(file);
    Model::from_file(&path).unwrap()
}

/// A spatial expression of `from_planar` in the planar symbols: `c{j}y ↦ −r_j`,
/// `I{j}zz ↦ I_j`, `p{j}y ↦ −l_{j−1}`, `pty ↦ −l_n`, `m`, `b`, `g`, `q̇`, `q̈` alike.
fn to_planar(p: &TrigPoly, d: &SpatialCanonical, planar: &armdyn_symbolic::Dynamics) -> TrigPoly {
    use armdyn_symbolic::ParameterKind as PQ;
    use armdyn_symbolic::spatial::{SpatialKind as K, SpatialQuantity as SQ};
    let ps = &planar.symbols;
    let n = ps.n();
    let mut out = TrigPoly::zero(n);
    for (t, m, c) in p.terms() {
        let mut term = TrigPoly::term(n, *c, t.clone(), armdyn_symbolic::Monomial::default());
        for &(v, e) in &m.0 {
            let (var, sign) = match d.symbols.kind(v) {
                K::Param { quantity, joint } => match (quantity, joint) {
                    (SQ::Gravity, _) => (ps.gravity(), 1),
                    (SQ::Mass, Some(j)) => (ps.param(PQ::Mass, j), 1),
                    (SQ::ComY, Some(j)) => (ps.param(PQ::Com, j), -1),
                    (SQ::Izz, Some(j)) => (ps.param(PQ::Inertia, j), 1),
                    (SQ::Damping, Some(j)) => (ps.param(PQ::Damping, j), 1),
                    (SQ::OriginY, Some(j)) => (ps.param(PQ::Length, j - 1), -1),
                    (SQ::TipY, None) => (ps.param(PQ::Length, n - 1), -1),
                    other => panic!("{other:?} has no planar counterpart"),
                },
                K::Velocity(j) => (ps.velocity(j), 1),
                K::Acceleration(j) => (ps.acceleration(j), 1),
                K::Coordinate(_) => panic!("a planar arm has no displacement"),
            };
            let factor = TrigPoly::term(
                n,
                armdyn_symbolic::Rational::from(sign),
                armdyn_symbolic::Trig::One,
                armdyn_symbolic::Monomial::var(var, 1),
            );
            for _ in 0..e {
                term = term.mul(&factor);
            }
        }
        out.add_assign(&term);
    }
    out
}

/// A planar expression with its structural zeros (parameters whose value is 0) removed.
fn without_zeros(p: &TrigPoly, planar: &armdyn_symbolic::Dynamics) -> TrigPoly {
    let s = &planar.symbols;
    p.filter(|_, m| !m.contains_any(|v| s.is_param(v) && s.values()[v as usize] == 0.0))
}

#[test]
fn planar_arms_as_spatial_chains_give_the_planar_equations() {
    let options = SpatialOptions {
        symbolic_lengths: true,
        ..SpatialOptions::default()
    };
    for file in ["one_link.toml", "two_link.toml", "three_link.toml"] {
        let model = planar_model(file);
        let planar = armdyn_symbolic::derive(&model).unwrap();
        let spatial = derive_spatial(&SpatialModel::from_planar(&model), &options).unwrap();
        let n = model.links.len();
        let same = |what: &str, ours: &TrigPoly, theirs: &TrigPoly| {
            assert_eq!(
                to_planar(ours, &spatial, &planar),
                without_zeros(theirs, &planar),
                "{file}: {what}"
            );
        };
        for j in 0..n {
            for k in 0..n {
                same(
                    &format!("M{}{}", j + 1, k + 1),
                    &spatial.mass_matrix[j][k],
                    &planar.mass_matrix[j][k],
                );
                same(
                    &format!("Cm{}{}", j + 1, k + 1),
                    &spatial.coriolis_matrix[j][k],
                    &planar.coriolis_matrix[j][k],
                );
            }
            same(
                &format!("C{}", j + 1),
                &spatial.coriolis[j],
                &planar.coriolis[j],
            );
            same(
                &format!("G{}", j + 1),
                &spatial.gravity[j],
                &planar.gravity[j],
            );
            same(
                &format!("D{}", j + 1),
                &spatial.damping[j],
                &planar.damping[j],
            );
        }
        same("T", &spatial.kinetic, &planar.kinetic);
        same("U", &spatial.potential, &planar.potential);
        same("hand x", &spatial.tip_position[0], &planar.hand.x);
        same("hand y", &spatial.tip_position[1], &planar.hand.y);
        assert!(spatial.tip_position[2].is_zero());
    }
}

#[test]
fn reports_print_small_spatial_arms_in_the_lecture_layout() {
    use armdyn_symbolic::equations::Format;
    use armdyn_symbolic::spatial::{render_spatial, summary, to_json_value};
    // The planar two-link arm as a spatial chain: the lecture's equations in spatial symbols
    // (c₂ᵧ = −r₂, p₂ᵧ = −l₁).
    let model = planar_model("two_link.toml");
    let options = SpatialOptions {
        symbolic_lengths: true,
        ..SpatialOptions::default()
    };
    let d = derive_spatial(&SpatialModel::from_planar(&model), &options).unwrap();
    let text = render_spatial(&d, Format::Unicode, false);
    for line in [
        "two_link_arm: 2 joints (revolute, revolute), gravity g·(0, -1, 0) in the base frame",
        "M₁₁ = I₁𝓏𝓏 + I₂𝓏𝓏 + c₁ᵧ²·m₁ + m₂·(c₂ᵧ² + p₂ᵧ² + 2·c₂ᵧ·p₂ᵧ·cos(q₂))",
        "M₁₂ = M₂₁ = I₂𝓏𝓏 + m₂·(c₂ᵧ² + c₂ᵧ·p₂ᵧ·cos(q₂))",
        "M₂₂ = I₂𝓏𝓏 + c₂ᵧ²·m₂",
        "C₂ = c₂ᵧ·m₂·p₂ᵧ·sin(q₂)·q̇₁²",
        "G₂ = −c₂ᵧ·g·m₂·sin(q₁ + q₂)",
        "pᵧ = p₂ᵧ·cos(q₁) + pₜᵧ·cos(q₁ + q₂)",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing `{line}` in\n{text}"
        );
    }
    let latex = render_spatial(&d, Format::Latex, false);
    assert!(
        latex.contains("M_{22} &= I_{2zz} + c_{2y}^{2} \\cdot m_{2} \\\\"),
        "{latex}"
    );
    // The SCARA's first three joints: the quill is a point on a vertical line.
    let scara = import_file(&data("scara.urdf"), &Selection::default())
        .unwrap()
        .model;
    let mut three = scara.clone();
    three.joints.truncate(3);
    let d = derive_spatial(&three, &SpatialOptions::default()).unwrap();
    let text = render_spatial(&d, Format::Unicode, false);
    for line in [
        "τ₃ = m₃·q̈₃ − g·m₃ + b₃·q̇₃",
        "M₁₃ = M₃₁ = 0",
        "U = −g·m₃·q₃",
        "D₃ = b₃·q̇₃",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing `{line}` in\n{text}"
        );
    }
    let numeric = render_spatial(&d, Format::Unicode, true);
    assert!(
        numeric.contains("with g = 9.81 m/s², m₁ = 4 kg, c₁ₓ = 0.16 m"),
        "{numeric}"
    );
    assert!(numeric.lines().any(|l| l == "G₃ = −9.81"), "{numeric}");
    assert!(numeric.contains("b₃ = 5 N·s/m"), "{numeric}");
    let sympy = render_spatial(&d, Format::Sympy, false);
    assert!(sympy.contains("\nU = -g*m3*q3\n"), "{sympy}");
    assert!(sympy.ends_with("tau = M * qdd + C + G + D\n"), "{sympy}");
    // JSON: every parameter that is a symbol, in the shared order (structural zeros absent).
    let json = to_json_value(&d);
    let symbols: Vec<&str> = json["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["symbol"].as_str().unwrap())
        .collect();
    assert_eq!(
        &symbols[..8],
        ["g", "m1", "c1x", "c1z", "I1xx", "I1yy", "I1zz", "b1"]
    );
    assert_eq!(json["parameters"][1]["joint"], 1);
    assert_eq!(json["M"][2][2], "m3");
    assert_eq!(json["J"].as_array().unwrap().len(), 6);
    assert_eq!(json["J"][2][2], "-1");
    let parsed: serde_json::Value =
        serde_json::from_str(&render_spatial(&d, Format::Json, false)).unwrap();
    assert_eq!(parsed, json);
    // Four joints: the summary with term counts.
    let d = derive_spatial(&scara, &SpatialOptions::default()).unwrap();
    let [m, c, g] = d.term_counts();
    let text = summary(&d);
    assert!(
        text.contains(&format!("terms: M {m}, C {c}, G {g}")),
        "{text}"
    );
    assert!(text.contains("--format json, latex or sympy"), "{text}");
}

/// A planar expression in absolute angles θ rewritten in the relative coordinates of
/// `from_planar`: `θᵢ = Σₖ≤ᵢ qₖ`, `θ̇ᵢ = Σₖ≤ᵢ q̇ₖ`.
fn absolute_to_relative(p: &TrigPoly, planar: &armdyn_symbolic::Dynamics) -> TrigPoly {
    use armdyn_symbolic::{Angle, Monomial, Rational, Trig};
    let s = &planar.symbols;
    let n = s.n();
    let mut out = TrigPoly::zero(n);
    for (t, m, c) in p.terms() {
        let map = |a: &Angle| Angle((0..n).map(|k| a.0[k..].iter().sum()).collect());
        let (sign, trig) = match t {
            Trig::One => (1, Trig::One),
            Trig::Cos(a) => Trig::cos(map(a)),
            Trig::Sin(a) => Trig::sin(map(a)).unwrap(),
        };
        out.add_term(*c * Rational::from(i128::from(sign)), trig, m.clone());
    }
    for i in 0..n {
        let mut rate = TrigPoly::zero(n);
        for k in 0..=i {
            rate.add_term(
                Rational::from(1),
                Trig::One,
                Monomial::var(s.velocity(k), 1),
            );
        }
        out = out.substitute(s.velocity(i), &rate);
    }
    out
}

#[test]
fn absolute_angle_arms_as_spatial_chains_have_the_planar_energies_and_forces() {
    let model = planar_model("double_pendulum.toml");
    let planar = armdyn_symbolic::derive(&model).unwrap();
    let options = SpatialOptions {
        symbolic_lengths: true,
        ..SpatialOptions::default()
    };
    let spatial = derive_spatial(&SpatialModel::from_planar(&model), &options).unwrap();
    let n = model.links.len();
    let theirs = |p: &TrigPoly| absolute_to_relative(&without_zeros(p, &planar), &planar);
    let ours = |p: &TrigPoly| to_planar(p, &spatial, &planar);
    assert_eq!(ours(&spatial.kinetic), theirs(&planar.kinetic), "T");
    assert_eq!(ours(&spatial.potential), theirs(&planar.potential), "U");
    // θ = A q with A lower triangular ones: G_q = Aᵀ G_θ and M_q = Aᵀ M_θ A.
    for k in 0..n {
        let mut g = TrigPoly::zero(n);
        for i in k..n {
            g.add_assign(&theirs(&planar.gravity[i]));
        }
        assert_eq!(ours(&spatial.gravity[k]), g, "G{}", k + 1);
        for l in 0..n {
            let mut m = TrigPoly::zero(n);
            for i in k..n {
                for j in l..n {
                    m.add_assign(&theirs(&planar.mass_matrix[i][j]));
                }
            }
            assert_eq!(ours(&spatial.mass_matrix[k][l]), m, "M{}{}", k + 1, l + 1);
        }
    }
}

#[test]
fn shipped_spatial_models_match_the_reference() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let options = SpatialOptions {
        max_joints: None,
        ..SpatialOptions::default()
    };
    let shipped = |file: &str| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../models")
            .join(file);
        SpatialModel::from_file(&path).unwrap()
    };
    for file in ["scara.toml", "human_arm.toml"] {
        let model = shipped(file);
        let d = derive_spatial(&model, &options).unwrap();
        check::<4>(&d, &model, &mut rng);
    }
    for file in ["ur5.toml", "puma560.toml"] {
        let model = shipped(file);
        // Six joints: above the default bound, derived when asked.
        let err = derive_spatial(&model, &SpatialOptions::default()).unwrap_err();
        assert!(
            matches!(err, DeriveError::TooManyJoints { joints: 6, .. }),
            "{err}"
        );
        let d = derive_spatial(&model, &options).unwrap();
        check::<6>(&d, &model, &mut rng);
    }
}

#[test]
fn options_keep_lengths_symbolic_or_every_parameter_numeric() {
    use JointType::{Prismatic as P, Revolute as R};
    use armdyn_symbolic::equations::Format;
    use armdyn_symbolic::spatial::render_spatial;
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let model = random_chain(
        &mut rng,
        "opts",
        &[(R, false, true), (P, false, false), (R, false, false)],
    );
    let lengths = SpatialOptions {
        symbolic_lengths: true,
        ..SpatialOptions::default()
    };
    let numeric = SpatialOptions {
        numeric: true,
        ..SpatialOptions::default()
    };
    for options in [SpatialOptions::default(), lengths, numeric] {
        let d = derive_spatial(&model, &options).unwrap_or_else(|e| panic!("{options:?}: {e}"));
        check::<3>(&d, &model, &mut rng);
        let names: Vec<String> = d
            .symbols
            .named_values()
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        if options.numeric {
            assert!(names.is_empty(), "{names:?}");
        } else {
            assert_eq!(names[0], "g");
            assert!(names.contains(&"I2xy".to_string()), "{names:?}");
            let has_lengths = names.iter().any(|n| n == "p2x") && names.iter().any(|n| n == "ptz");
            assert_eq!(has_lengths, options.symbolic_lengths, "{names:?}");
        }
        // Every format prints; the general angles' rationals print exactly.
        let text = render_spatial(&d, Format::Unicode, false);
        for j in 1..=3 {
            let tau = format!("τ{} = ", ['₁', '₂', '₃'][j - 1]);
            assert!(text.lines().any(|l| l.starts_with(&tau)), "{text}");
        }
        for format in [Format::Latex, Format::Sympy, Format::Json] {
            assert!(!render_spatial(&d, format, false).is_empty());
            assert!(!render_spatial(&d, format, true).is_empty());
        }
    }
}

/// Skips a check whose Python peer is missing, saying so; under `CI` (set and neither empty,
/// `false` nor `0`) a missing peer is a broken setup and fails the test instead.
fn skip_outside_ci(why: &str) {
    let ci = std::env::var("CI").unwrap_or_default();
    assert!(
        ci.is_empty() || ci == "false" || ci == "0",
        "CI={ci} but {why}: install it (python3 -m pip install sympy) so that the SymPy script \
         is checked"
    );
    println!("note: {why}: the SymPy check is skipped");
}

/// The SymPy script and the JSON expressions, run in Python when SymPy is installed, give the
/// derivation's own τ and G at a state (skipped, saying so, without Python or SymPy, except
/// under `CI`, where that fails).
#[test]
fn the_sympy_script_and_json_evaluate_to_the_same_torques() {
    use armdyn_symbolic::equations::Format;
    use armdyn_symbolic::spatial::render_spatial;
    use std::process::{Command, Stdio};
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    use JointType::{Prismatic as P, Revolute as R};
    let model = random_chain(
        &mut rng,
        "py",
        &[(R, false, true), (P, false, false), (R, false, false)],
    );
    let d = derive_spatial(&model, &SpatialOptions::default()).unwrap();
    let (q, qd, qdd) = ([0.4, -0.2, 1.1], [0.7, -1.3, 0.5], [-0.9, 0.6, 1.7]);
    let e = d.evaluate(&q, &qd, &qdd).unwrap();
    let mut script = render_spatial(&d, Format::Sympy, false);
    let json = render_spatial(&d, Format::Json, false);
    let state: Vec<String> = (0..3)
        .flat_map(|j| {
            [
                format!("q{}: {:?}", j + 1, q[j]),
                format!("qd{}: {:?}", j + 1, qd[j]),
                format!("qdd{}: {:?}", j + 1, qdd[j]),
            ]
        })
        .collect();
    script.push_str(&format!(
        "import json\n\
         from sympy import sympify\n\
         subs = dict(values)\n\
         subs.update({{{}}})\n\
         print(json.dumps([float(x) for x in tau.subs(subs)]))\n\
         j = json.loads({json:?})\n\
         names = {{str(s): s for s in subs}}\n\
         print(json.dumps([float(sympify(x, locals=names).subs(subs)) for x in j['G']]))\n",
        state.join(", ")
    ));
    let child = Command::new("python3")
        .arg("-c")
        .arg(&script)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(child) = child else {
        skip_outside_ci("python3 not found");
        return;
    };
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stderr.contains("No module named 'sympy'") {
        skip_outside_ci("python3 cannot import sympy");
        return;
    }
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let mut lines = stdout.lines();
    let tau: Vec<f64> = serde_json::from_str(lines.next().unwrap()).unwrap();
    let g: Vec<f64> = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert!(rel(&tau, &e.tau) < 1e-12, "{tau:?} vs {:?}", e.tau);
    assert!(rel(&g, &e.gravity) < 1e-12, "{g:?} vs {:?}", e.gravity);
}
