//! Shocks: two halves of a copper bar driven into each other at ±V. The
//! exact solution (physics reference §13.4) has a front leaving the plane of
//! impact at the wave speed c each way and, behind it, the bar at rest under
//! σ = −ρ c V. Without a dissipation of its own a grid scheme rings behind the
//! front; the bulk viscosity of material points must leave the plateau flat
//! to 2 % and the front within 2 cells of c t, at every resolution, for MPM
//! and for a bar half SPH (with its artificial viscosity) and half MPM; and
//! in plane strain, for a strip held laterally.

use super::assert_case;
use mpmsph::cases::shock::{Bar, Numerics, Riemann, riemann, riemann_2d, scene};
use mpmsph::prelude::*;

fn run(cell: f64, coupled: bool, bulk_viscosity: bool, numerics: Numerics) -> Riemann {
    let r = riemann(&Bar { cell, coupled, bulk_viscosity, numerics }).unwrap();
    let label = format!("{} {numerics:?}", if coupled { "coupled" } else { "MPM" });
    eprintln!(
        "riemann {label} cell {cell} bulk viscosity {bulk_viscosity}: plateau stress {:.2e}, velocity {:.2e}, front {:.2} cells",
        r.stress, r.velocity, r.front_cells
    );
    r
}

#[test]
fn a_riemann_plateau_is_flat_and_its_front_in_place_with_the_bulk_viscosity() {
    assert_case("shock-1d");
    // From 30 cells of travel on (the front at 0.3 m, cells of 1 cm and less).
    for cell in [0.01, 0.0025] {
        for coupled in [false, true] {
            let r = run(cell, coupled, true, Numerics::Gimp);
            assert!(r.stress < 0.02, "cell {cell}, coupled {coupled}: plateau stress off by {:.3}", r.stress);
            assert!(r.front_cells < 2.0, "cell {cell}, coupled {coupled}: front {:.2} cells off", r.front_cells);
            // A pure MPM bar keeps, at the two points beside the plane of
            // impact, the part of the initial jump of velocity that its
            // grid cannot see (FLIP's null space): no force ever acts on
            // it, and it moves nothing (points move with the grid).
            if coupled {
                assert!(r.velocity < 0.02, "cell {cell}: plateau velocity {:.3} V", r.velocity);
            }
        }
    }
    // Without it MPM rings behind the front far beyond the bound.
    let r = run(0.01, false, false, Numerics::Gimp);
    assert!(r.stress > 0.1, "MPM without the bulk viscosity rings only {:.3}", r.stress);
}

#[test]
fn a_bad_bulk_viscosity_is_refused_naming_its_field() {
    let bar = Bar { cell: 0.02, coupled: false, bulk_viscosity: true, numerics: Numerics::Gimp };
    let mut s = scene(&bar).unwrap();
    s.effects.bulk_viscosity = Some(mpmsph::mpm::BulkViscosity { linear: -1.0, quadratic: 1.5 });
    let e = mpmsph::scene::simulation::<1, _, _>(&s, CubicSpline, Gimp).err().expect("refused").to_string();
    assert!(e.contains("effects.bulk_viscosity.linear"), "{e}");
    s.effects.bulk_viscosity = Some(mpmsph::mpm::BulkViscosity { linear: 0.0, quadratic: 0.0 });
    let e = mpmsph::scene::simulation::<1, _, _>(&s, CubicSpline, Gimp).err().expect("refused").to_string();
    assert!(e.contains("effects.bulk_viscosity"), "{e}");
    // Named, it is listed among the active effects.
    let runner = scene(&bar).unwrap().build().unwrap();
    assert!(runner.active_effects().iter().any(|e| e.starts_with("bulk viscosity")), "{:?}", runner.active_effects());
}

#[test]
fn a_riemann_plateau_in_plane_strain_is_flat_with_the_bulk_viscosity() {
    for numerics in [Numerics::Gimp, Numerics::GimpSymplecticEuler, Numerics::Apic] {
        let r = riemann_2d(true, numerics).unwrap();
        eprintln!(
            "riemann 2-D MPM {numerics:?} cell 0.01: plateau stress {:.2e}, velocity {:.2e}",
            r.stress, r.velocity
        );
        assert!(r.stress < 0.02, "2-D {numerics:?}: plateau stress off by {:.3}", r.stress);
        // Held laterally by its points (by its nodes under APIC), the strip
        // must not strain across under the kick-first step either.
        if numerics == Numerics::Apic {
            assert!(r.velocity < 0.02, "2-D {numerics:?}: plateau velocity {:.3} V", r.velocity);
        }
    }
    let without = riemann_2d(false, Numerics::Gimp).unwrap().stress;
    eprintln!("riemann 2-D MPM cell 0.01: plateau stress {without:.2e} without");
    assert!(without > 0.1, "2-D MPM without the bulk viscosity rings only {without:.3}");
}

/// The affine transfer leaves no velocity behind the fronts (FLIP keeps
/// the part of the initial jump its grid cannot see at the two points
/// beside the plane of impact), and its plateau is flat at every resolution.
#[test]
fn the_affine_transfer_leaves_a_riemann_plateau_at_rest() {
    for cell in [0.01, 0.005, 0.0025] {
        let r = run(cell, false, true, Numerics::Apic);
        assert!(r.stress < 0.02, "cell {cell}: plateau stress off by {:.3}", r.stress);
        assert!(r.velocity < 0.02, "cell {cell}: plateau velocity {:.3} V", r.velocity);
        assert!(r.front_cells < 2.0, "cell {cell}: front {:.2} cells off", r.front_cells);
    }
}
