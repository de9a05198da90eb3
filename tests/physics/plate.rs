//! Paper §6.2 at CI size: the plate with a hole at the coarse resolution (10
//! particles per radius), default coupling, no artificial stress.
//!
//! Asserted: no step in σyy across the SPH–MPM band on either side of the hole
//! (the change between the two particles that straddle the band at most twice
//! the mean change over the two pairs on either side). The stress
//! concentration target (within 5 % of Howland's 3.14) is set at the default
//! resolution, which is too slow for CI; the example reports it, and this test
//! prints the coarse value.

use mpmsph::cases::plate_hole::{self, PlateSpec, Resolution};
use mpmsph::prelude::*;

#[test]
fn plate_with_hole_has_no_step_across_the_band() {
    let spec = PlateSpec::paper(Resolution::Coarse);
    let mut sim =
        plate_hole::build(&spec, Box::new(Consistent), None, IntegratorKind::PredictorCorrector, 0.2).unwrap();
    let r = plate_hole::run(&mut sim, &spec, 30.0).unwrap();
    eprintln!(
        "coarse plate: SCF {:.3}, nearest {:.3}, band jump {:.3}, Kirsch r≥1.5a {:.3}",
        r.scf, r.scf_nearest_particle, r.band_jump_ratio, r.kirsch_midline_error_rel
    );
    assert!(r.band_jump_ratio <= 2.0, "band jump ratio {:.3}", r.band_jump_ratio);
}
