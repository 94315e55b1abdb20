use armdyn_macros::arm_dynamics;

// A URDF file whose chain has a floating joint. The test copies bad_urdf.urdf next to
// trybuild's project (see tests/ui.rs).
arm_dynamics!(pub struct Pendulum = "tests/ui/bad_urdf.urdf");

fn main() {}
