//! Paper §5.2: the free bar under 1 MPa compression at both ends, damped to
//! rest. Static strain −σ/E = −7.8125e-6 exactly; target: every interior
//! particle within 0.1 % (ten times better than the paper's 1.04 %), for SPH,
//! MPM and the coupled bar with the paper's and the default coupling.
//!
//! The runs and their targets are `mpmsph::cases::validate` (also behind
//! `mpmsph validate`), so this test and the command check the same thing.

use super::assert_case;

#[test]
fn traction_and_layer_loading_give_the_analytic_strain_for_every_method() {
    assert_case("bar-compression");
}
