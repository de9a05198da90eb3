//! A 1-D copper bar with J2 plasticity (yield 0.6 MPa, hardening E/10)
//! under 1 MPa compression, damped to rest (`scenes/bar_plastic.toml`): the
//! bar is statically determinate, so the stress at rest is the load and the
//! strain is the closed-form elastic–plastic one, eight times the elastic
//! strain. Targets and their reasons are in `mpmsph::cases::validate`.

use super::assert_case;

#[test]
fn the_plastic_bar_settles_at_the_closed_form_strain_for_every_method() {
    assert_case("bar-plastic");
}
