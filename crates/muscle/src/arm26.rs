//! MotorNet's `RigidTendonArm26`: a two-joint arm moving in a horizontal plane, driven by six
//! lumped muscles (Nijhof & Kouwenhoven 2000, "Simulation of multijoint arm movements", in
//! Winters & Crago (eds.), *Biomechanics and Neural Control of Posture and Movement*,
//! pp. 363–372), with its parameters as MotorNet (`motornet/effector.py`, `RigidTendonArm26`)
//! ships them and De Groote (2016) musculotendons in place of MotorNet's own Hill muscle.
//!
//! What was converted:
//!
//! * **Angles.** MotorNet measures the shoulder angle from +x; armdyn's `q₁ = 0` points the
//!   upper arm along −y, so `q₁ = θ₁ + π/2` (the elbow angle is relative in both). The paths'
//!   shoulder offset `a₃` is shifted by the same π/2: `a₃ = (π/2 + π/2, 0)`.
//! * **Moment arms.** MotorNet's are `+∂l/∂q` and it applies `τ = −Σ (∂l/∂q) F`; armdyn's are
//!   `r = −∂l/∂q` with `τ = Σ r F`: the same torque. The lengths `l(q)` are MotorNet's.
//! * **Skeleton.** Masses 1.82 / 1.43 kg, centres of mass 0.135 / 0.165 m from the proximal
//!   joint, moments of inertia 0.051 / 0.057 kg·m² about the centres of mass (MotorNet's
//!   `TwoDofArm` adds `m r²` to them, as armdyn does), lengths 0.309 / 0.333 m, no gravity (the
//!   horizontal plane), no joint damping.
//! * **Muscles.** F_max, tendon slack lengths and optimal fibre lengths as MotorNet's; the
//!   De Groote defaults for the rest (v_max = 10 l_opt/s, α_opt = 0, β = 0.1) — an assumption,
//!   since MotorNet's muscle is a different Hill model.

use std::f64::consts::FRAC_PI_2;

use armdyn_runtime::reference::{TwoLinkClosedForm, TwoLinkParams};

use crate::arm::{Activation, Muscle, MuscleDrivenArm};
use crate::musculotendon::{MusculotendonDeGroote2016, MusculotendonParams};
use crate::paths::PolynomialPath;

/// The muscles' names, in MotorNet's order.
pub const MUSCLES: [&str; 6] = [
    "pectoralis",
    "deltoid",
    "brachioradialis",
    "triceps_lateral",
    "biceps",
    "triceps_long",
];

/// MotorNet's shoulder angle (from +x) is armdyn's `q₁` minus this.
pub const SHOULDER_OFFSET: f64 = FRAC_PI_2;

/// The arm26 skeleton's parameters (see the module docs).
pub fn skeleton_params() -> TwoLinkParams<f64> {
    TwoLinkParams {
        m1: 1.82,
        m2: 1.43,
        l1: 0.309,
        l2: 0.333,
        r1: 0.135,
        r2: 0.165,
        i1: 0.051,
        i2: 0.057,
        b1: 0.0,
        b2: 0.0,
        g: 0.0,
    }
}

/// The arm26 model with De Groote (2016) rigid or elastic musculotendons and De Groote (2016)
/// activation dynamics.
pub fn arm26() -> MuscleDrivenArm<TwoLinkClosedForm<f64>, PolynomialPath<2>, 2, 6> {
    let max_isometric_force = [838.0, 1207.0, 1422.0, 1549.0, 414.0, 603.0];
    let tendon_slack_length = [0.039, 0.066, 0.172, 0.187, 0.204, 0.217];
    let optimal_fiber_length = [0.134, 0.140, 0.092, 0.093, 0.137, 0.127];
    let a0 = [0.151, 0.2322, 0.2859, 0.2355, 0.3329, 0.2989];
    // Shoulder, then elbow; MotorNet's a1 and a2 arrays are (joint, muscle).
    let a1 = [
        [-0.03, 0.03, 0.0, 0.0, -0.03, 0.03],
        [0.0, 0.0, -0.014, 0.025, -0.016, 0.03],
    ];
    let a2 = [[0.0; 6], [0.0, 0.0, -4e-3, -2.2e-3, -5.7e-3, -3.2e-3]];
    let a3 = [FRAC_PI_2 + SHOULDER_OFFSET, 0.0];
    let muscles = std::array::from_fn(|i| Muscle {
        name: MUSCLES[i].to_string(),
        model: MusculotendonDeGroote2016::new(MusculotendonParams::new(
            max_isometric_force[i],
            optimal_fiber_length[i],
            tendon_slack_length[i],
        ))
        .into(),
        path: PolynomialPath {
            a0: a0[i],
            a1: [a1[0][i], a1[1][i]],
            a2: [a2[0][i], a2[1][i]],
            a3,
        },
    });
    MuscleDrivenArm {
        skeleton: TwoLinkClosedForm::new(skeleton_params()),
        muscles,
        activation: Activation::default(),
    }
}
