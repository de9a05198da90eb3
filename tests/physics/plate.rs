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

use mpmsph::cases::plate_hole::{self, PlateSpec, Resolution, SCF_HOWLAND};
use mpmsph::prelude::*;

#[test]
fn plate_with_hole_concentrates_stress_without_a_step_at_the_band() {
    let spec = PlateSpec::paper(Resolution::Coarse);
    let mut sim =
        plate_hole::build(&spec, Box::new(Consistent), None, IntegratorKind::PredictorCorrector, 0.2).unwrap();
    let r = plate_hole::run(&mut sim, &spec, 12.0).unwrap();
    eprintln!(
        "coarse plate: SCF {:.3}, nearest {:.3}, band jump {:.3}, Kirsch r≥1.5a {:.3}",
        r.scf, r.scf_nearest_particle, r.band_jump_ratio, r.kirsch_midline_error_rel
    );
    assert!((r.scf / SCF_HOWLAND - 1.0).abs() <= 0.05, "SCF {:.3} vs {SCF_HOWLAND}", r.scf);
    assert!(r.band_jump_ratio <= 2.0, "band jump ratio {:.3}", r.band_jump_ratio);
}
