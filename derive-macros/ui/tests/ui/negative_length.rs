use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Arm {
        links: [
            { mass: 2.1, length: -0.3384, com: 0.1692, inertia: 0.025 },
        ],
    }
}

fn main() {}
