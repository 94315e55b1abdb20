use armdyn_macros::arm_dynamics;

arm_dynamics! {
    #[armdyn(constant)]
    pub struct Arm {
        gravty: 9.81,
        angles: 2,
        links: [
            { name: upper_arm, mass: -2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
            { name: 7, mass: 1.65, mass: 1.7, length: "0.4554", com: 0.2277, inertia: 0.075 },
            { name: hand, length: 0.19, shape: point, damping: -0.1 },
        ],
    }
}

fn main() {}
