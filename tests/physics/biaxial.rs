//! Paper §6.1 on the same code path in 2-D and 3-D: a copper plate (plane
//! strain) and a cube, MPM shell and SPH core, under equal compression of
//! 1 MPa on every face. Analytic state σ = −1 MPa·I, ε = −4.0625e-6 (plane
//! strain) or −3.125e-6 (3-D). Targets (issue): every centre-line particle's
//! normal stress and strain within 0.5 %, shear below 0.5 % of 1 MPa, asserted
//! for the default (`consistent`) coupling. The paper coupling's figures are
//! reported by `examples/biaxial_compression.rs` (it misses 0.5 % here).
//!
//! The runs and their targets are `mpmsph::cases::validate` (also behind
//! `mpmsph validate`), so this test and the command check the same thing.

use super::assert_case;

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn plate_under_biaxial_traction_reaches_the_analytic_state() {
    assert_case("biaxial-2d");
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn cube_under_triaxial_traction_reaches_the_analytic_state() {
    assert_case("biaxial-3d");
}
