use armdyn_macros::arm_dynamics;

// An inline spatial chain with muscles and a mistake in each muscle: all of
// them are reported, each at its token, with the rules of a spatial model file's
// [[muscles]] (points with three coordinates in the chain's links, one value per movable
// joint).
arm_dynamics! {
    pub struct Elbow {
        gravity: [0, 0, -9.81],
        joints: [
            { name: shoulder, type: revolute, axis: [0, -1, 0],
              link: { name: upper_arm, mass: 2.0, com: [0, 0, -0.15], inertia: { ixx: 0.01, iyy: 0.01, izz: 0.002 } } },
            { name: elbow, type: revolute, axis: [0, -1, 0], origin: { xyz: [0, 0, -0.3] },
              link: { name: forearm, mass: 1.2, com: [0, 0, -0.12], inertia: { ixx: 0.006, iyy: 0.006, izz: 0.001 } } },
        ],
        muscles: [
            {
                name: biceps,
                max_isometric_force: 600.0,
                optimal_fiber_length: 0.12,
                tendon_slack_length: 0.2,
                path: points [ { link: ground, at: [0.02, 0.0, 0.0] }, { link: forearm, at: [0.02, 0.0] } ],
            },
            {
                name: triceps,
                max_isometric_force: 0.0,
                optimal_fiber_length: 0.1,
                tendon_slack_length: 0.15,
                path: points [ { link: scapula, at: [-0.02, 0.0, 0.0] }, { link: forearm, at: [-0.02, 0.0, 0.02] } ],
            },
            {
                name: brachialis,
                max_isometric_force: 300.0,
                optimal_fiber_length: 0.1,
                tendon_slack_length: 0.1,
                path: constant { length: 0.25, moment_arms: [0.0, 0.02, 0.01] },
            },
        ],
    }
}

fn main() {}
