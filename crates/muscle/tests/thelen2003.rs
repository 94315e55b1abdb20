//! The Thelen (2003) musculotendon against OpenSim 4.6's `Thelen2003Muscle` itself: reference
//! forces at 180 states of three muscles, written by `tests/data/thelen2003_opensim.py` (which
//! runs OpenSim; see its docstring) and committed as `tests/data/thelen2003_opensim.csv`.

use armdyn_muscle::{MuscleError, MusculotendonParams, MusculotendonThelen2003};

struct Row {
    muscle: MusculotendonThelen2003,
    lmt: f64,
    vmt: f64,
    a: f64,
    lm_norm: f64,
    tendon_force: f64,
    fiber_velocity: f64,
    rigid_active: f64,
    rigid_passive: f64,
}

fn rows() -> Vec<Row> {
    let text = include_str!("data/thelen2003_opensim.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 14);
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            let mut p = MusculotendonParams::new(v[1], v[2], v[3]);
            p.optimal_pennation_angle = v[4];
            p.max_contraction_velocity = v[5];
            Row {
                muscle: MusculotendonThelen2003::new(p),
                lmt: v[6],
                vmt: v[7],
                a: v[8],
                lm_norm: v[9],
                tendon_force: v[10],
                fiber_velocity: v[11],
                rigid_active: v[12],
                rigid_passive: v[13],
            }
        })
        .collect()
}

/// Elastic tendon (OpenSim's formulation): the tendon force and the fibre-length rate at the
/// state `(lᴹᵀ, lᴹ, a)` agree with OpenSim's to rounding. OpenSim's state is `lᴹ` in metres,
/// armdyn's `l̃ᴹ`: its rate is OpenSim's fibre velocity over `lᴹ_opt`.
#[test]
fn elastic_tendon_equals_opensim() {
    let rows = rows();
    assert_eq!(rows.len(), 180);
    let mut moving = 0;
    for (i, r) in rows.iter().enumerate() {
        let s = r.muscle.elastic_tendon(r.lmt, r.lm_norm, r.a).unwrap();
        let f = r.tendon_force;
        assert!(
            (s.tendon_force - f).abs() <= 1e-11 * (1.0 + f.abs()),
            "row {i}: tendon force {} vs OpenSim {f}",
            s.tendon_force
        );
        let want = r.fiber_velocity / r.muscle.params.optimal_fiber_length;
        assert!(
            (s.normalized_fiber_length_rate - want).abs() <= 1e-10 * (1.0 + want.abs()),
            "row {i}: rate {} vs OpenSim {want}",
            s.normalized_fiber_length_rate
        );
        moving += usize::from(want.abs() > 1e-3);
    }
    assert!(moving > 150, "{moving}");
}

/// Rigid tendon: the active part equals OpenSim's `calcInextensibleTendonActiveFiberForce` and
/// the passive part its passive fibre force along the tendon. OpenSim inverts the
/// force–velocity law by Newton's method to `|Δṽ| < 10⁻⁶`; armdyn inverts it exactly, so they
/// agree to that tolerance, not to rounding.
#[test]
fn rigid_tendon_equals_opensim() {
    let mut compared = 0;
    for (i, r) in rows().iter().enumerate() {
        match r.muscle.rigid_tendon(r.lmt, r.vmt, r.a) {
            Ok(s) => {
                let want = r.rigid_active + r.rigid_passive;
                assert!(
                    (s.tendon_force - want).abs() <= 1e-6 * (1.0 + want.abs()),
                    "row {i}: {} vs OpenSim {want}",
                    s.tendon_force
                );
                compared += 1;
            }
            // Only where OpenSim has no fibre along the path (no active force either).
            Err(MuscleError::ShorterThanTendon { .. }) => {
                assert_eq!(r.rigid_active, 0.0, "row {i}");
            }
            Err(e) => panic!("row {i}: {e}"),
        }
    }
    assert!(compared > 150, "{compared}");
}

/// The force–velocity law does its job: a fully active fibre at optimal length shortening at
/// `v_max` pulls with (nearly) nothing, isometric with `F_max`, lengthening with up to
/// `F_len F_max`.
#[test]
fn rigid_tendon_force_velocity_limits() {
    let m = MusculotendonThelen2003::new(MusculotendonParams::new(1000.0, 0.1, 0.2));
    let f = |v: f64| m.rigid_tendon(0.3, v, 1.0).unwrap().tendon_force;
    assert!((f(0.0) - 1000.0).abs() < 1e-9);
    assert_eq!(f(-1.0), 0.0);
    assert!(f(-0.5) > 0.0 && f(-0.5) < 1000.0);
    let fast = f(5.0);
    assert!(fast > 1.3 * 1000.0, "{fast}");
}
