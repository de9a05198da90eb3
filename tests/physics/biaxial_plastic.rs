//! The paper's biaxial square past yield in plane strain
//! (`scenes/biaxial_plastic_2d.toml`), with J2 and with Drucker–Prager:
//! the in-plane stress is the load, and the out-of-plane stress and the
//! in-plane strain are the closed-form ones of the plastic flow out of the
//! plane (an elastic law would be 37 % off in σ_zz). Targets and reasons are
//! in `mpmsph::cases::validate`.

use super::assert_case;

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn the_plastic_square_settles_at_the_closed_form_out_of_plane_stress_for_both_laws() {
    assert_case("biaxial-plastic-2d");
}
