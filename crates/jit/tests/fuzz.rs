//! Random chains loaded, compiled on first use and evaluated against the reference chain: the
//! bounded, seeded form of the cargo-fuzz target `fuzz/fuzz_targets/compiled_arm.rs` (the
//! contract is `support/fuzz_chain.rs`'s).

#[path = "support/fuzz_chain.rs"]
mod fuzz_chain;

use fuzz_chain::{Outcome, check};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Up to three joints, one function each (what a few hundred cases afford in a test).
    #[test]
    fn random_chains_load_compile_and_match_the_reference(
        data in proptest::collection::vec(any::<u8>(), 0..400)
    ) {
        if let Err(e) = check(&data, 3, false) {
            return Err(TestCaseError::fail(e));
        }
    }
}

#[test]
fn most_random_chains_get_past_the_loader_and_some_do_not() {
    // Not a vacuous contract: the drawn files are mostly valid, and the invalid ones are
    // refused rather than compiled.
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut checked, mut refused) = (0, 0);
    for _ in 0..30 {
        let data: Vec<u8> = (0..300).map(|_| rng.random()).collect();
        match check(&data, 3, true) {
            Ok(Outcome::Checked) => checked += 1,
            Ok(Outcome::Refused) => refused += 1,
            Err(e) => panic!("{e}"),
        }
    }
    assert!(checked >= 15, "{checked} checked, {refused} refused");
    assert!(refused >= 2, "{checked} checked, {refused} refused");
}
