use armdyn_macros::arm_dynamics;

// A spatial model file with [[muscles]] mistakes: each is reported with its file, line and
// column, at the path's string. The test copies spatial_muscle_file.toml next to trybuild's
// project (see tests/ui.rs).
arm_dynamics!(pub struct Arm = "tests/ui/spatial_muscle_file.toml");

fn main() {}
