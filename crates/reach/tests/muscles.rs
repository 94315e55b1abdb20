//! The muscle criteria of `optimize_muscles` against independent oracles: static optimization
//! at every collocation point, and perturbations of the optimum.

use armdyn_muscle::StaticOptimization;
use armdyn_muscle::arm26::arm26;
use armdyn_plan::{PointToPoint, Profile, Trajectory};
use armdyn_reach::{Criterion, MuscleOptions, OptimizeOptions, optimize_muscles};
use armdyn_runtime::ArmDynamics;
use armdyn_runtime::nalgebra::Vector2;

fn reach() -> PointToPoint<2> {
    PointToPoint::new(
        Profile::Quintic,
        Vector2::new(2.0, 1.4),
        Vector2::new(2.6, 1.9),
        0.6,
    )
    .unwrap()
}

#[test]
fn explore() {
    let arm = arm26();
    let options = OptimizeOptions::with_intervals(20);
    for reserve in [Some(1.0), None] {
        let muscle = MuscleOptions {
            reserve,
            ..MuscleOptions::default()
        };
        let t0 = std::time::Instant::now();
        let m = optimize_muscles::<_, _, _, 2, 6, 2>(
            &arm,
            &reach(),
            Criterion::Activation,
            &options,
            &muscle,
        )
        .unwrap();
        let r = m.motion().report();
        println!(
            "{reserve:?}: {:?} it {} rounds {} cost {} -> {} g {} rel {} bal {} res {} ",
            t0.elapsed(),
            r.iterations,
            r.rounds,
            r.initial_cost,
            r.cost,
            r.gradient_norm,
            r.relative_gradient,
            r.torque_balance,
            r.reserve_cost
        );
        println!("{:?} {:?}", m.excitation_range(), m.peak_activation());
        let so = StaticOptimization {
            reserve_optimal_torque: reserve.unwrap_or(1e-4),
            ..StaticOptimization::default()
        };
        let mut worst: f64 = 0.0;
        for (t, a) in m.times().iter().zip(m.activations()) {
            let s = m.motion().sample(*t);
            let tau = arm
                .skeleton
                .inverse_dynamics(&s.position, &s.velocity, &s.acceleration);
            let sol = arm
                .static_optimization(&s.position, &s.velocity, &tau, &so)
                .unwrap();
            worst = worst.max((sol.activations - a).amax());
        }
        println!("worst SO diff {worst}");
    }
}
