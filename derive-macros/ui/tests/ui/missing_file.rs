use armdyn_macros::arm_dynamics;

arm_dynamics!(pub struct Arm = "models/no_such_arm.toml");

fn main() {}
