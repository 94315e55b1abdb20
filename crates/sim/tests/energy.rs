//! The energy-drift judgement of free runs ([`EnergyBalance`]): an accurate run is never
//! flagged and an inaccurate one is, whatever the zero of the potential energy.
//!
//! Oracle: the conservation of `E = T + U` without torques and damping, and the rows' own
//! energies (the largest kinetic energy and the range of `U`, computed here from the rows).

use armdyn_runtime::ZeroTorque;
use armdyn_runtime::nalgebra::Vector2;
use armdyn_runtime::reference::TwoLinkClosedForm;
use armdyn_sim::energy::{DRIFT_TOLERANCE, EnergyBalance};
use armdyn_sim::{Method, Sample, SimOptions, simulate};

/// The free two-link arm released from rest at `q0` for 10 s, rows every `dt`.
fn free_run(q0: [f64; 2], method: Method, dt: f64) -> Vec<Sample<2>> {
    let arm = TwoLinkClosedForm::<f64>::default();
    let options = SimOptions::new(method, 10.0, dt);
    simulate(
        &arm,
        &ZeroTorque,
        &Vector2::from(q0),
        &Vector2::zeros(),
        &options,
    )
    .unwrap()
    .samples
}

/// The rows with the zero of `U` moved by `shift` (`U → U − shift`, `E → E − shift`).
fn shifted(rows: &[Sample<2>], shift: f64) -> Vec<Sample<2>> {
    rows.iter()
        .map(|s| Sample {
            potential: s.potential - shift,
            total: s.total - shift,
            ..*s
        })
        .collect()
}

/// `max T` and `max U − min U` of the rows, and `max |E − E(0)|`.
fn measured(rows: &[Sample<2>]) -> (f64, f64, f64) {
    let t = rows.iter().map(|s| s.kinetic).fold(0.0, f64::max);
    let (lo, hi) = rows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), s| {
        (lo.min(s.potential), hi.max(s.potential))
    });
    let e0 = rows[0].total;
    let drift = rows
        .iter()
        .map(|s| (s.total - e0).abs())
        .fold(0.0, f64::max);
    (t, hi - lo, drift)
}

#[test]
fn an_accurate_free_run_is_not_flagged_and_an_inaccurate_one_is() {
    let accurate = free_run([1.0, 0.5], Method::dopri5(1e-9, 1e-9), 0.01);
    let inaccurate = free_run([1.0, 0.5], Method::Rk4 { dt: 0.1 }, 0.1);
    for (rows, flagged) in [(&accurate, false), (&inaccurate, true)] {
        let (t_max, u_range, drift) = measured(rows);
        let balance = EnergyBalance::of(rows.iter());
        assert_eq!(balance.rows(), rows.len() as u64);
        assert_eq!(balance.drift(), drift);
        assert_eq!(balance.moving(), t_max.max(u_range));
        assert!(t_max > 1.0, "the arm falls: T up to {t_max} J");
        println!(
            "drift {drift:.3e} J of {:.3} J that moves, flagged: {:?}",
            balance.moving(),
            balance.inaccurate()
        );
        assert_eq!(balance.inaccurate().is_some(), flagged, "drift {drift:e}");
        if flagged {
            assert!(drift > DRIFT_TOLERANCE * balance.moving());
        } else {
            assert!(drift < 1e-6 * balance.moving());
        }
        // The zero of U is a convention: moving it, even to E(0) = 0 (released from rest
        // where U = 0, as the UR5 at q = 0), changes nothing.
        for shift in [rows[0].total, -1e3, 1e3] {
            let moved = EnergyBalance::of(shifted(rows, shift).iter());
            assert_eq!(moved.inaccurate().is_some(), flagged, "shift {shift}");
            assert!((moved.drift() - drift).abs() <= 1e-9 * drift.max(1.0));
        }
        assert_eq!(
            EnergyBalance::of(shifted(rows, rows[0].total).iter()).initial(),
            Some(0.0)
        );
    }
}

#[test]
fn an_arm_at_rest_is_not_flagged() {
    // Hanging at rest, the stable equilibrium: nothing moves, and the drift is rounding at
    // most; so too with a zero of U far away (U = 10⁶ J at rest).
    let rows = free_run([0.0, 0.0], Method::dopri5(1e-9, 1e-9), 0.1);
    for shift in [0.0, -1e6] {
        let balance = EnergyBalance::of(shifted(&rows, shift).iter());
        assert!(balance.moving() <= 1e-12, "{}", balance.moving());
        assert_eq!(balance.inaccurate(), None, "shift {shift}: {balance:?}");
    }
    // Without rows: nothing to judge.
    let empty = EnergyBalance::default();
    assert_eq!(
        (empty.initial(), empty.drift(), empty.moving()),
        (None, 0.0, 0.0)
    );
    assert_eq!(empty.inaccurate(), None);
}
