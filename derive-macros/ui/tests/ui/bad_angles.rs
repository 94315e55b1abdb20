use armdyn_macros::arm_dynamics;

arm_dynamics! {
    pub struct Sideways {
        angles: sideways,
        links: [{ mass: 1.0, length: 0.5, shape: rod }],
    }
}

arm_dynamics! {
    pub struct Quoted {
        angles: "absolute",
        links: [{ mass: 1.0, length: 0.5, shape: rod }],
    }
}

fn main() {}
