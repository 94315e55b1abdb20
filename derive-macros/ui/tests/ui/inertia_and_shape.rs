use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Arm {
        links: [
            { mass: 1.0, length: 0.5, inertia: 0.02, shape: cylinder { radius: 0.04 } },
        ],
    }
}

fn main() {}
