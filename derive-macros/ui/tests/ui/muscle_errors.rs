use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Arm {
        gravity: 0.0,
        links: [
            { name: upper_arm, mass: 1.8, length: 0.3, com: 0.15, inertia: 0.05 },
            { name: forearm, mass: 1.4, length: 0.33, com: 0.16, inertia: 0.06 },
        ],
        muscles: [
            {
                name: biceps,
                max_isometric_force: -400.0,
                optimal_fiber_length: 0.0,
                tendon_slack_length: 0.2,
                tendon: springy,
                path: constant { length: 0.3, moment_arms: [0.02] },
            },
            {
                name: triceps,
                max_isometric_force: 600.0,
                optimal_fiber_lenght: 0.1,
                tendon_slack_length: "0.2",
                path: points [ { link: hand, at: [0.0, 0.1] }, { link: forearm, at: [0.02, 0.0] } ],
            },
            { name: brachialis, max_isometric_force: 300.0, optimal_fiber_length: 0.1, tendon_slack_length: 0.1, path: spiral { turns: 2 } },
        ],
    }
}

fn main() {}
