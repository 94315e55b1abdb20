use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Arm {
        links: [
            { name: upper_arm, mass: 2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
            { name: forearm, length: 0.4554, com: 0.2277, inertia: 0.075 },
        ],
    }
}

fn main() {}
