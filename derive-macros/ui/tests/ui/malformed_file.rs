use armdyn_macros::arm_dynamics;

// The test copies malformed.toml next to trybuild's project (see tests/ui.rs), since relative
// paths start at the compiled crate's CARGO_MANIFEST_DIR.
arm_dynamics!(pub struct Arm = "tests/ui/malformed.toml");

fn main() {}
