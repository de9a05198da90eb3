//! Paper §6.2 at CI size: the plate with a hole at the coarse resolution (10
//! particles per radius, hole cells conforming), default coupling, no
//! artificial stress, pulled and damped to rest over 12 wave transits.
//!
//! Asserted, against Howland's finite-width solution and the band's
//! smoothness:
//! - the stress concentration factor, extrapolated to the edge from the
//!   midline particles, within 5 % of 3.14 (the target the issue sets at 20
//!   particles per radius; this checks it already holds at 10);
//! - no step in σyy across the SPH–MPM band on either side of the hole (the
//!   change between the two particles that straddle the band at most twice
//!   the mean change over the two pairs on each side).
//!
//! The runs and their targets are `mpmsph::cases::validate` (also behind
//! `mpmsph validate`), so this test and the command check the same thing.

use super::assert_case;

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn plate_with_hole_concentrates_stress_without_a_step_at_the_band() {
    assert_case("plate-hole");
}
