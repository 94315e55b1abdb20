//! Generated arms on SIMD lanes: `SimdDynamics` on `WideF64x4` (four arms with their own
//! parameters and states per call) equals the scalar `ArmDynamics` of each arm, lane by lane,
//! for every generated arm; and `armdyn_sim::lanes::simulate_lanes` equals scalar RK4 runs, with
//! a failing lane that changes nothing in the others.

use armdyn_generated::chains::*;
use armdyn_generated::{
    DoublePendulum, DoublePendulumParams, OneLinkArm, OneLinkArmParams, ThreeLinkArm,
    ThreeLinkArmParams, TwoLinkArm, TwoLinkArmParams, Uno1989, Uno1989Params,
};
use armdyn_runtime::lanes::{lane_of, mask_lanes, pack};
use armdyn_runtime::nalgebra::{SMatrix, SVector, SimdValue};
use armdyn_runtime::{ArmDynamics, IntoLanes, SimdDynamics, ZeroTorque};
use armdyn_sim::lanes::{LaneOptions, LaneRun, simulate_lanes};
use armdyn_sim::{Method, SimOptions, simulate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1.0)
}

fn max_rel<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    let scale = a.amax().max(b.amax()).max(1.0);
    (a - b).amax() / scale
}

/// Four arms with each parameter scaled by a factor in [0.8, 1.2], four random states.
macro_rules! lanes_equal_scalar {
    ($($test:ident: $arm:ident<$n:literal> $params:ident),* $(,)?) => {$(
        #[test]
        fn $test() {
            let mut rng = ChaCha8Rng::seed_from_u64(0x1a7e5 + $n);
            for _ in 0..20 {
                let arms: [$arm; 4] = core::array::from_fn(|_| {
                    let mut values = $arm::default().params.to_array();
                    for v in &mut values {
                        *v *= rng.random_range(0.8..1.2);
                    }
                    $arm::new($params::from_array(values))
                });
                let mut state = || SVector::<f64, $n>::from_fn(|_, _| rng.random_range(-2.0..2.0));
                let q: [SVector<f64, $n>; 4] = core::array::from_fn(|_| state());
                let qd: [SVector<f64, $n>; 4] = core::array::from_fn(|_| state());
                let tau: [SVector<f64, $n>; 4] = core::array::from_fn(|_| state());
                let lanes = <$arm as IntoLanes>::into_lanes(arms.each_ref());
                let (lq, lqd, ltau) = (pack(q.each_ref()), pack(qd.each_ref()), pack(tau.each_ref()));
                let m = lanes.simd_mass_matrix(&lq);
                let bias = lanes.simd_bias_forces(&lq, &lqd);
                let kinetic = lanes.simd_kinetic_energy(&lq, &lqd);
                let potential = lanes.simd_potential_energy(&lq);
                let (qdd, ok) = lanes.simd_forward_dynamics(&lq, &lqd, &ltau);
                assert_eq!(mask_lanes(ok), [true; 4]);
                for k in 0..4 {
                    let a = &arms[k];
                    let lane_m = m.map(|x| x.extract(k));
                    assert!(max_rel(&lane_m, &a.mass_matrix(&q[k])) <= 1e-13, "M, lane {k}");
                    assert!(
                        max_rel(&lane_of(&bias, k), &a.bias_forces(&q[k], &qd[k])) <= 1e-13,
                        "bias forces, lane {k}"
                    );
                    assert!(rel(kinetic.extract(k), a.kinetic_energy(&q[k], &qd[k])) <= 1e-13);
                    assert!(rel(potential.extract(k), a.potential_energy(&q[k])) <= 1e-13);
                    let scalar = a.forward_dynamics(&q[k], &qd[k], &tau[k]);
                    assert!(max_rel(&lane_of(&qdd, k), &scalar) <= 1e-9, "FD, lane {k}");
                }
            }
        }
    )*};
}

lanes_equal_scalar! {
    one_link: OneLinkArm<1> OneLinkArmParams,
    two_link: TwoLinkArm<2> TwoLinkArmParams,
    three_link: ThreeLinkArm<3> ThreeLinkArmParams,
    double_pendulum: DoublePendulum<2> DoublePendulumParams,
    uno_1989: Uno1989<2> Uno1989Params,
    chain2: Chain2<2> Chain2Params,
    chain3: Chain3<3> Chain3Params,
    chain4: Chain4<4> Chain4Params,
    chain5: Chain5<5> Chain5Params,
    chain6: Chain6<6> Chain6Params,
    chain7: Chain7<7> Chain7Params,
    chain8: Chain8<8> Chain8Params,
    chain9: Chain9<9> Chain9Params,
    chain10: Chain10<10> Chain10Params,
}

#[test]
fn lane_runs_equal_scalar_rk4_runs_and_a_failing_lane_stays_alone() {
    let arm = TwoLinkArm::default();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let dt = 1e-3;
    let steps = 1000;
    let mut runs: Vec<LaneRun<TwoLinkArm, 2>> = (0..7)
        .map(|_| LaneRun {
            arm,
            q0: SVector::from_fn(|_, _| rng.random_range(-1.0..1.0)),
            qd0: SVector::from_fn(|_, _| rng.random_range(-1.0..1.0)),
            tau: SVector::zeros(),
        })
        .collect();
    // Run 5 starts from a state that is not finite: it fails at once, alone.
    runs[5].qd0[1] = f64::NAN;
    let options = LaneOptions {
        dt,
        steps,
        energy_every: 10,
        threads: Some(2),
    };
    let out = simulate_lanes(&runs, &options).unwrap();
    assert_eq!(out.len(), 7);
    for (i, (run, lane)) in runs.iter().zip(&out).enumerate() {
        if i == 5 {
            assert_eq!(lane.failed_at, Some(0.0));
            continue;
        }
        assert_eq!(lane.failed_at, None, "run {i}");
        let scalar = simulate(
            &arm,
            &ZeroTorque,
            &run.q0,
            &run.qd0,
            &SimOptions::new(Method::Rk4 { dt }, steps as f64 * dt, 0.5),
        )
        .unwrap();
        let last = scalar.samples.last().unwrap();
        assert!((last.t - 1.0).abs() < 1e-12);
        // The same RK4 steps; only sin/cos (wide's against libm) differ in the last bits.
        assert!(
            (last.q - lane.q).amax() < 1e-10,
            "run {i}: {} vs {}",
            last.q,
            lane.q
        );
        assert!((last.qd - lane.qd).amax() < 1e-10, "run {i}");
        // Free motion: RK4 at 1 ms keeps the energy to well below a microjoule over 1 s.
        assert!(
            lane.energy_drift < 1e-6,
            "run {i}: drift {}",
            lane.energy_drift
        );
        assert!(lane.energy_drift > 0.0, "run {i}: drift is measured");
    }
    // The lane results do not depend on the grouping: run 4 alone gives the same end state.
    let alone = simulate_lanes(&runs[4..5], &options).unwrap();
    assert_eq!(alone[0], out[4]);
    assert!(simulate_lanes(&runs, &LaneOptions { dt: 0.0, ..options }).is_err());
}
