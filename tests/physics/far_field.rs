//! A far field that lets waves out (`mpmsph::cases::far_field`): a plane
//! pulse leaving through a viscous boundary. Matched dashpots carry the
//! traction an unbounded body beyond the face would, so the continuum
//! reflects nothing at normal incidence; dashpots r times the matched ones
//! reflect (1 − r)/(1 + r) of the pulse (the impedance mismatch of two
//! bars). The discrete boundary lumps the dashpot on the face of its last
//! particle layer, which reflects in proportion to a particle's share of
//! the pulse: at first order in cell / width.

use mpmsph::cases::bar::Method;
use mpmsph::cases::far_field::{End, Outflow, Wave, run};

fn reflected<const D: usize>(method: Method, wave: Wave, width_cells: f64, end: End) -> f64
where
    nalgebra::Const<D>: mpmsph::math::Dim<D>,
{
    let r = run::<D>(&Outflow { method, wave, cell: 0.01, width_cells, end }).unwrap();
    eprintln!("{D}-D {wave:?} {method:?}, {width_cells} cells, {end:?}: reflected {r:.4}");
    r
}

#[test]
fn a_viscous_boundary_lets_a_pulse_out_and_reflects_less_the_wider_the_pulse() {
    for method in Method::ALL {
        // A free end sends the pulse back whole (to the scheme's dispersion).
        assert!(reflected::<1>(method, Wave::P, 10.0, End::Free) > 0.95);
        let (ten, twenty) = (
            reflected::<1>(method, Wave::P, 10.0, End::Dashpots(1.0)),
            reflected::<1>(method, Wave::P, 20.0, End::Dashpots(1.0)),
        );
        assert!(ten < 0.03, "{method:?}: {ten:.3} of the pulse reflected at 10 cells");
        // First order: half as much for a pulse twice as wide, with room.
        assert!(twenty < 0.55 * ten, "{method:?}: reflection {ten:.3e} → {twenty:.3e} from 10 to 20 cells");
        // The same boundary in plane strain, for the P and the S wave.
        for wave in [Wave::P, Wave::S] {
            let r = reflected::<2>(method, wave, 10.0, End::Dashpots(1.0));
            assert!(r < 0.03, "2-D {wave:?} {method:?}: {r:.3} reflected at 10 cells");
        }
    }
}

#[test]
fn mismatched_dashpots_reflect_as_the_impedance_mismatch_says() {
    // r = 1/3 and r = 3 both reflect half the pulse (with opposite signs).
    for method in Method::ALL {
        for r in [1.0 / 3.0, 3.0] {
            let got = reflected::<1>(method, Wave::P, 20.0, End::Dashpots(r));
            let want = ((1.0 - r) / (1.0 + r)).abs();
            // The matched boundary's own reflection at 20 cells is 1.5 % at most.
            assert!((got - want).abs() < 0.02, "{method:?}, r = {r}: reflected {got:.4}, the continuum {want}");
        }
    }
}

#[test]
fn an_absorbing_layer_damps_the_pulse_but_sends_back_more_than_the_dashpots() {
    // Velocity damping takes the pulse's momentum out, and radiates part of
    // it back from wherever it acts: a wide, gentle layer still reflects
    // several percent of a pulse that carries momentum (measured 10 % at 40
    // cells, 7 % at 80 or 320), far less than the free end behind it.
    for method in [Method::Mpm, Method::Sph] {
        let layer = reflected::<1>(method, Wave::P, 10.0, End::Layer(40.0));
        let dashpots = reflected::<1>(method, Wave::P, 10.0, End::Dashpots(1.0));
        assert!(layer < 0.15, "{method:?}: a 40-cell layer sends back {layer:.3}");
        assert!(dashpots < 0.3 * layer, "{method:?}: dashpots {dashpots:.3}, layer {layer:.3}");
    }
}
