use armdyn_macros::arm_dynamics;

// An inline spatial chain with a mistake in every joint: all of them are reported, each at
// its token, with the rules and wording of the spatial model files.
arm_dynamics! {
    pub struct Wrist {
        gravity: [0, 0, -9.81],
        joints: [
            { name: yaw, type: revolute, axis: [0, 0, 1], colour: red,
              link: { mass: 1.0, com: [0, 0, 0.05], inertia: { ixx: 0.01, iyy: 0.01, izz: 0.01 } } },
            { name: pitch, type: revolute, type: continuous, axis: [0, 0, 0],
              link: { mass: -1.0, shape: point } },
            { name: roll, type: screw, axis: [1, 0, 0], link: { mass: 1.0, shape: point } },
            { name: slide, type: prismatic, axis: [1, 0, 0], damping: fast,
              link: { mass: 0.5, inertia: { ixx: 0.01, iyy: 0.01, izz: 0.01, ixy: 0.02 } } },
        ],
    }
}

fn main() {}
