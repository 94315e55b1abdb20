use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Empty {
        gravity: 9.81,
        links: [],
    }
}

arm_dynamics! {
    pub struct Forgotten {
        gravity: 9.81,
    }
}

fn main() {}
