//! Compile-fail tests of `arm_dynamics!`: see `tests/ui.rs`. This library is empty.
