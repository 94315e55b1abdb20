//! `[[muscles]]` in planar model files: every value read as written, defaults as published,
//! and every mistake reported at its line and column, all at once.

use armdyn_model::{
    ActivationLaw, Model, MuscleFamily, MuscleModel, MusclePathSpec, MuscleSpec, Problem,
    TendonKind,
};

const SKELETON: &str = "\
gravity = 0
[[links]]
mass = 1.82
length = 0.309
com = 0.135
inertia = 0.051
[[links]]
mass = 1.43
length = 0.333
com = 0.165
inertia = 0.057
";

fn problems(src: &str) -> Vec<(usize, usize, String, String)> {
    let err = MuscleModel::from_toml_str(src, "arm.toml").unwrap_err();
    // The skeleton-only reader reports the same problems.
    let again = Model::from_toml_str(src, "arm.toml").unwrap_err();
    assert_eq!(err, again);
    err.problems
        .iter()
        .map(|p: &Problem| (p.line, p.column, p.field.clone(), p.message.clone()))
        .collect()
}

#[test]
fn a_full_muscle_reads_as_written() {
    let src = format!(
        "{SKELETON}
[[muscles]]
name = \"biceps\"
family = \"degroote2016\"
tendon = \"elastic\"
max_isometric_force = 414
optimal_fiber_length = 0.137
tendon_slack_length = 0.204
max_contraction_velocity = 12.5
optimal_pennation_angle = 0.1
fiber_damping = 0.0
activation = \"thelen2003\"
activation_time_constant = 0.01
deactivation_time_constant = 0.04
[muscles.path.polynomial]
a0 = 0.3329
a1 = [-0.03, -0.016]
a2 = [0, -5.7e-3]
a3 = [2.5, 0.0]

[[muscles]]
name = \"triceps\"
tendon = \"elastic\"
max_isometric_force = 603.0
optimal_fiber_length = 0.127
tendon_slack_length = 0.217
activation = \"thelen2003\"
activation_time_constant = 0.01
deactivation_time_constant = 0.04
path = {{ constant = {{ length = 0.3, moment_arms = [-0.02, -0.025] }} }}
"
    );
    let m = MuscleModel::from_toml_str(&src, "arm.toml").unwrap();
    assert_eq!(m.model, Model::from_toml_str(SKELETON, "arm.toml").unwrap());
    assert_eq!(
        m.muscles[0],
        MuscleSpec {
            name: "biceps".into(),
            family: MuscleFamily::DeGroote2016,
            tendon: TendonKind::Elastic,
            max_isometric_force: 414.0,
            optimal_fiber_length: 0.137,
            tendon_slack_length: 0.204,
            max_contraction_velocity: 12.5,
            optimal_pennation_angle: 0.1,
            fiber_damping: 0.0,
            activation: ActivationLaw::Thelen2003,
            activation_time_constant: 0.01,
            deactivation_time_constant: 0.04,
            path: MusclePathSpec::Polynomial {
                a0: 0.3329,
                a1: vec![-0.03, -0.016],
                a2: vec![0.0, -5.7e-3],
                a3: vec![2.5, 0.0],
            },
        }
    );
    // Left out: family, v_max, α_opt and β take De Groote's published values.
    let t = &m.muscles[1];
    assert_eq!(t.family, MuscleFamily::DeGroote2016);
    assert_eq!(
        (
            t.max_contraction_velocity,
            t.optimal_pennation_angle,
            t.fiber_damping
        ),
        (10.0, 0.0, 0.1)
    );
    assert_eq!(
        t.path,
        MusclePathSpec::Constant {
            length: 0.3,
            moment_arms: vec![-0.02, -0.025]
        }
    );
}

#[test]
fn defaults_are_de_groote_2016s() {
    let src = format!(
        "{SKELETON}[[muscles]]
max_isometric_force = 1
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
path = {{ polynomial = {{ a0 = 0.3, a1 = [0.01, 0.02] }} }}
"
    );
    let m = MuscleModel::from_toml_str(&src, "arm.toml").unwrap();
    let s = &m.muscles[0];
    assert_eq!(s.name, "muscle1");
    assert_eq!(s.tendon, TendonKind::Rigid);
    assert_eq!(s.activation, ActivationLaw::DeGroote2016);
    assert_eq!(
        (s.activation_time_constant, s.deactivation_time_constant),
        (0.015, 0.060)
    );
    // Thelen (2003)'s deactivation is faster by default.
    let thelen = src.replace(
        "max_isometric_force = 1\n",
        "max_isometric_force = 1\nactivation = \"thelen2003\"\n",
    );
    let m = MuscleModel::from_toml_str(&thelen, "arm.toml").unwrap();
    assert_eq!(m.muscles[0].activation, ActivationLaw::Thelen2003);
    assert_eq!(m.muscles[0].deactivation_time_constant, 0.050);
    assert_eq!(
        s.path,
        MusclePathSpec::Polynomial {
            a0: 0.3,
            a1: vec![0.01, 0.02],
            a2: vec![0.0, 0.0],
            a3: vec![0.0, 0.0]
        }
    );
    // No muscles: an empty list, and the skeleton as before.
    let bare = MuscleModel::from_toml_str(SKELETON, "arm.toml").unwrap();
    assert!(bare.muscles.is_empty());
}

#[test]
fn every_mistake_is_located_all_at_once() {
    // Line numbers: the skeleton takes lines 1–11.
    let src = format!(
        "{SKELETON}[[muscles]]
name = \"biceps\"
family = \"thelen2003x\"
max_isometric_force = -414
optimal_fiber_length = 0
tendon_slack_length = 0.204
optimal_pennaton_angle = 0.1
path = {{ polynomial = {{ a0 = 0.33, a1 = [-0.03, -0.016, 0.0] }} }}

[[muscles]]
name = \"biceps\"
tendon = \"springy\"
max_isometric_force = 100
optimal_fiber_length = 0.1
tendon_slack_length = 0.2
optimal_pennation_angle = 2.0
path = {{ constant = {{ length = 0.3, moment_arms = [0.01] }} }}

[[muscles]]
name = \"triceps\"
tendon = \"elastic\"
max_isometric_force = 100
optimal_fiber_length = 0.1
activation_time_constant = 0.02
path = {{ constant = {{ moment_arms = [0.01, \"x\"] }} }}
"
    );
    let got = problems(&src);
    let want: Vec<(usize, usize, &str, &str)> = vec![
        (
            14,
            10,
            "muscles[1].family",
            "muscles[1].family must be \"degroote2016\" (De Groote et al. 2016) or \"thelen2003\" (Thelen 2003, OpenSim's Thelen2003Muscle), got \"thelen2003x\"",
        ),
        (
            15,
            23,
            "muscles[1].max_isometric_force",
            "muscles[1].max_isometric_force must be > 0 N, got -414",
        ),
        (
            16,
            24,
            "muscles[1].optimal_fiber_length",
            "muscles[1].optimal_fiber_length must be > 0 m, got 0",
        ),
        (
            18,
            1,
            "muscles[1].optimal_pennaton_angle",
            "unknown key `muscles[1].optimal_pennaton_angle`; did you mean `optimal_pennation_angle`?",
        ),
        (
            19,
            41,
            "muscles[1].path.polynomial.a1",
            "muscles[1].path.polynomial.a1 needs one value per joint (2), got 3",
        ),
        (
            22,
            8,
            "muscles[2].name",
            "duplicate muscle name `biceps` (also muscles[1])",
        ),
        (
            23,
            10,
            "muscles[2].tendon",
            "muscles[2].tendon must be \"rigid\" or \"elastic\", got \"springy\"",
        ),
        (
            27,
            27,
            "muscles[2].optimal_pennation_angle",
            "muscles[2].optimal_pennation_angle must be in [0, π/2) rad, got 2",
        ),
        (
            28,
            51,
            "muscles[2].path.constant.moment_arms",
            "muscles[2].path.constant.moment_arms needs one value per joint (2), got 1",
        ),
        (
            30,
            1,
            "muscles[3].tendon_slack_length",
            "muscles[3].tendon_slack_length is missing",
        ),
        (
            32,
            10,
            "muscles[3].tendon",
            "muscles[3].tendon = elastic differs from muscles[1]'s rigid: the muscles of a model share the tendon kind, the activation law and its time constants",
        ),
        (
            35,
            28,
            "muscles[3].activation_time_constant",
            "muscles[3].activation_time_constant = 0.02 differs from muscles[1]'s 0.015: the muscles of a model share the tendon kind, the activation law and its time constants",
        ),
        (
            36,
            21,
            "muscles[3].path.constant.length",
            "muscles[3].path.constant.length is missing",
        ),
        (
            36,
            44,
            "muscles[3].path.constant.moment_arms[2]",
            "muscles[3].path.constant.moment_arms[2]: invalid type: string \"x\", expected a number",
        ),
    ];
    let want: Vec<_> = want
        .into_iter()
        .map(|(l, c, f, m)| (l, c, f.to_string(), m.to_string()))
        .collect();
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, w);
    }
    assert_eq!(got.len(), want.len(), "{got:#?}");
}

#[test]
fn bad_shapes_of_tables_are_located() {
    let src = format!("muscles = 3\n{SKELETON}");
    assert_eq!(
        problems(&src),
        [(
            1,
            11,
            "muscles".to_string(),
            "muscles: invalid type: integer `3`, expected an array of tables `[[muscles]]`"
                .to_string()
        )]
    );
    let src = format!(
        "{SKELETON}[[muscles]]
max_isometric_force = 1
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
path = {{ constant = {{ length = 0.3, moment_arms = [0.0, 0.0] }}, polynomial = {{ a0 = 1 }} }}
[[muscles]]
max_isometric_force = 1
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
path = {{ spline = 1 }}
"
    );
    let got = problems(&src);
    assert_eq!(got.len(), 3, "{got:#?}");
    assert_eq!(
        (got[0].0, got[0].2.as_str(), got[0].3.as_str()),
        (
            16,
            "muscles[1].path",
            "muscles[1].path: give one of `constant`, `polynomial` or `points`, not several"
        )
    );
    assert_eq!((got[1].0, got[1].1), (21, 8));
    assert_eq!(
        got[1].3,
        "muscles[2].path: expected a table `{ constant = { … } }`, `{ polynomial = { … } }` or `{ points = [ … ] }`"
    );
    assert_eq!((got[2].0, got[2].1), (21, 10));
    assert_eq!(
        got[2].3,
        "unknown key `muscles[2].path.spline`; expected one of `constant`, `polynomial`, `points`"
    );
}

#[test]
fn activation_laws_are_checked_and_shared() {
    let muscle = |extra: &str| {
        format!(
            "[[muscles]]
max_isometric_force = 1
optimal_fiber_length = 0.1
tendon_slack_length = 0.1
{extra}path = {{ constant = {{ length = 0.3, moment_arms = [0.01, 0.0] }} }}
"
        )
    };
    let src = format!(
        "{SKELETON}{}{}",
        muscle("activation = \"hill\"\n"),
        muscle("activation = \"thelen2003\"\n")
    );
    assert_eq!(
        problems(&src),
        [
            (
                16,
                14,
                "muscles[1].activation".to_string(),
                "muscles[1].activation must be \"degroote2016\" or \"thelen2003\", got \"hill\""
                    .to_string()
            ),
            (
                22,
                14,
                "muscles[2].activation".to_string(),
                "muscles[2].activation = thelen2003 differs from muscles[1]'s degroote2016: the \
                 muscles of a model share the tendon kind, the activation law and its time \
                 constants"
                    .to_string()
            ),
        ]
    );
}
