use armdyn_macros::arm_dynamics;

// A spatial chain ([[joints]]) with mistakes, and a chain selection that only a URDF file
// takes: every problem is reported. The test copies bad_spatial.toml next to trybuild's
// project (see tests/ui.rs).
arm_dynamics!(#[armdyn(tip = "tool")] pub struct Arm = "tests/ui/bad_spatial.toml");

fn main() {}
