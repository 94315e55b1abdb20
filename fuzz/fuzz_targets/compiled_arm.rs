//! The run-time compiler's contract on random chains drawn from the fuzzer's bytes (up to
//! seven joints, every function checked): the model file is refused with located problems or
//! it compiles, and the compiled functions return finite values equal to the reference chain's
//! (`crates/jit/tests/support/fuzz_chain.rs`, which the bounded test `crates/jit/tests/fuzz.rs`
//! shares).

#![no_main]

#[path = "../../crates/jit/tests/support/fuzz_chain.rs"]
mod fuzz_chain;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = fuzz_chain::check(data, 7, true) {
        panic!("{e}");
    }
});
