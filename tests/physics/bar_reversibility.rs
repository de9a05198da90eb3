//! Paper §5.1: run the fixed-end bar 500 steps, reverse every velocity, run 500
//! more. The leapfrog is time-symmetric, so it must retrace the run: velocity
//! back to −v₀ and energy back to E₀ within 1e-8 (round-off accumulates to about
//! 1e-14 here). The predictor–corrector is not symmetric; its accuracy is
//! checked instead as second order in time.
//!
//! The runs and their targets are `mpmsph::cases::validate` (also behind
//! `mpmsph validate`), so this test and the command check the same thing.

use super::assert_case;

#[test]
fn leapfrog_reverses_every_method_and_mode() {
    assert_case("bar-reversibility");
}

#[test]
fn predictor_corrector_is_second_order() {
    assert_case("bar-second-order");
}
