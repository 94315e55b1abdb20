//! Batch runs on SIMD lanes: four runs of one arm structure advanced together, one per lane of
//! [`WideF64x4`], by classical RK4 at a fixed step.
//!
//! The right-hand side `ẋ = (q̇, M(q)⁻¹ (τ − C − G − D))` is the arm's
//! [`SimdDynamics`] — for generated arms the same straight-line expressions as their scalar
//! `ArmDynamics` — evaluated once for four states, and the lane-wise Cholesky solve of
//! [`simd_forward_dynamics`](SimdDynamics::simd_forward_dynamics). This pays where many runs
//! share an arm type, a step and a duration (parameter studies with fixed-step RK4, as in the
//! throughput comparison with MuJoCo); adaptive methods choose different steps per run and
//! stay scalar ([`simulate_batch`](crate::simulate_batch)).
//!
//! Lanes are independent: a run that blows up (a state or acceleration that is not finite, a
//! mass matrix that is not positive definite) is stopped at its last finite state and reported
//! with the time of the failing step, and the other lanes go on unchanged.

use armdyn_runtime::lanes::{WideBoolF64x4, WideF64x4, finite, lane_of, mask_lanes, pack};
use armdyn_runtime::nalgebra::{SVector, SimdValue};
use armdyn_runtime::{IntoLanes, SimdDynamics};
use rayon::prelude::*;

use crate::batch::{BatchError, on_threads};
use crate::energy::EnergyBalance;

/// One run of a lane batch: initial state and a constant joint torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneRun<A, const N: usize> {
    /// The arm (its parameters).
    pub arm: A,
    /// Initial joint angles.
    pub q0: SVector<f64, N>,
    /// Initial joint rates.
    pub qd0: SVector<f64, N>,
    /// The joint torque, constant over the run.
    pub tau: SVector<f64, N>,
}

/// The fixed-step RK4 settings shared by every run of a lane batch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneOptions {
    /// The step `h`, s.
    pub dt: f64,
    /// The number of steps; the runs end at `steps · dt`.
    pub steps: usize,
    /// The energy `T + U` is checked every this many steps (and at the end) for the drift.
    pub energy_every: usize,
    /// Threads, as in [`BatchOptions::threads`](crate::BatchOptions).
    pub threads: Option<usize>,
}

/// The end of one run of a lane batch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneOutcome<const N: usize> {
    /// The joint angles at the end (or at the last finite state of a failed run).
    pub q: SVector<f64, N>,
    /// The joint rates there.
    pub qd: SVector<f64, N>,
    /// The energy balance over the initial state and the checked steps, `E = T + U`:
    /// [`EnergyBalance::drift`] is `max |E(t) − E(0)|`, and for a free run (no torque, no
    /// damping) [`EnergyBalance::inaccurate`] judges it against the energy that moves, as
    /// for scalar runs (with a constant torque the energy is not conserved and the drift is
    /// the work done, bounded by nothing).
    pub energy: EnergyBalance,
    /// The time at the start of the step that failed, if the run failed.
    pub failed_at: Option<f64>,
}

type Lane<const N: usize> = SVector<WideF64x4, N>;

/// Runs `runs` in groups of four on lanes (a last group of fewer runs is padded with copies of
/// its first run, whose results are dropped), the groups in parallel. Returns one outcome per
/// run, in run order.
///
/// # Errors
///
/// [`BatchError`] when `options.threads` is 0 or the pool cannot be started, or when `dt` is
/// not positive and finite ([`BatchError::InvalidStep`]).
pub fn simulate_lanes<A, const N: usize>(
    runs: &[LaneRun<A, N>],
    options: &LaneOptions,
) -> Result<Vec<LaneOutcome<N>>, BatchError>
where
    A: IntoLanes + Sync,
    A::Lanes: SimdDynamics<WideF64x4, N>,
{
    if !(options.dt.is_finite() && options.dt > 0.0) {
        return Err(BatchError::InvalidStep(options.dt));
    }
    let groups = || {
        runs.par_chunks(4)
            .flat_map_iter(|group| {
                let four: [&LaneRun<A, N>; 4] =
                    core::array::from_fn(|i| group.get(i).unwrap_or(&group[0]));
                let out = run_four(four, options);
                out.into_iter().take(group.len())
            })
            .collect::<Vec<_>>()
    };
    on_threads(options.threads, groups)
}

/// Four runs on the lanes of one arm.
fn run_four<A, const N: usize>(
    runs: [&LaneRun<A, N>; 4],
    options: &LaneOptions,
) -> [LaneOutcome<N>; 4]
where
    A: IntoLanes,
    A::Lanes: SimdDynamics<WideF64x4, N>,
{
    let arm = A::into_lanes(runs.map(|r| &r.arm));
    let mut q = pack(runs.map(|r| &r.q0));
    let mut qd = pack(runs.map(|r| &r.qd0));
    let tau = pack(runs.map(|r| &r.tau));
    let energies = |q: &Lane<N>, qd: &Lane<N>| {
        let (t, u) = (arm.simd_kinetic_energy(q, qd), arm.simd_potential_energy(q));
        (t, u, t + u)
    };
    let mut balances = [EnergyBalance::default(); 4];
    // Each lane's balance takes the energies of the steps it completed.
    let mut take = |(t, u, e): (WideF64x4, WideF64x4, WideF64x4), ok: WideBoolF64x4| {
        for (k, lane_ok) in mask_lanes(ok).into_iter().enumerate() {
            if lane_ok {
                balances[k].add_energies(t.extract(k), u.extract(k), e.extract(k));
            }
        }
    };
    let first = energies(&q, &qd);
    // Lanes still running; a failed lane keeps its last finite state. A lane whose initial
    // state or energy is not finite fails at t = 0.
    let mut alive = finite(first.2);
    for i in 0..N {
        alive = alive & finite(q[i]) & finite(qd[i]) & finite(tau[i]);
    }
    let mut failed_at: [Option<f64>; 4] = mask_lanes(alive).map(|ok| (!ok).then_some(0.0));
    take(first, alive);
    let h = WideF64x4::splat(options.dt);
    let half = WideF64x4::splat(0.5 * options.dt);
    let sixth = WideF64x4::splat(options.dt / 6.0);
    let two = WideF64x4::splat(2.0);
    let accel = |q: &Lane<N>, qd: &Lane<N>| arm.simd_forward_dynamics(q, qd, &tau);
    for step in 0..options.steps {
        let (a1, ok1) = accel(&q, &qd);
        let (q2, v2) = (q + qd * half, qd + a1 * half);
        let (a2, ok2) = accel(&q2, &v2);
        let (q3, v3) = (q + v2 * half, qd + a2 * half);
        let (a3, ok3) = accel(&q3, &v3);
        let (q4, v4) = (q + v3 * h, qd + a3 * h);
        let (a4, ok4) = accel(&q4, &v4);
        let q_new = q + (qd + v2 * two + v3 * two + v4) * sixth;
        let qd_new = qd + (a1 + a2 * two + a3 * two + a4) * sixth;
        let mut ok = alive & ok1 & ok2 & ok3 & ok4;
        for i in 0..N {
            ok = ok & finite(q_new[i]) & finite(qd_new[i]);
        }
        let check = (step + 1) % options.energy_every.max(1) == 0 || step + 1 == options.steps;
        if check {
            let e = energies(&q_new, &qd_new);
            ok = ok & finite(e.2);
            take(e, ok);
        }
        let newly_failed = mask_lanes(alive & !ok);
        for (lane, failed) in newly_failed.into_iter().enumerate() {
            if failed {
                failed_at[lane] = Some(step as f64 * options.dt);
            }
        }
        q = q_new.zip_map(&q, |new, old| new.select(ok, old));
        qd = qd_new.zip_map(&qd, |new, old| new.select(ok, old));
        alive = ok;
        if !mask_lanes(alive).contains(&true) {
            break;
        }
    }
    core::array::from_fn(|k| LaneOutcome {
        q: lane_of(&q, k),
        qd: lane_of(&qd, k),
        energy: balances[k],
        failed_at: failed_at[k],
    })
}
