use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Arm {
        links: [
            { mass: 1.0, length: 0.5, shape: cube },
            { mass: 1.0, length: 0.5, shape: cylinder },
            { mass: 1.0, length: 0.5, shape: cylinder { radius: -0.04 } },
            { mass: 1.0, length: 0.5, shape: "rod" },
        ],
    }
}

fn main() {}
