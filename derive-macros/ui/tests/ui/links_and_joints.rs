use armdyn_macros::arm_dynamics;

// A model is planar (`links`) or a spatial chain (`joints`), not both.
arm_dynamics! {
    pub struct Arm {
        links: [{ mass: 1.0, length: 0.5, shape: rod }],
        joints: [{ type: revolute, axis: [0, 0, 1], link: { mass: 1.0, shape: point } }],
    }
}

fn main() {}
