//! A pulse crossing the band (`mpmsph::cases::reflection`): a pulse ten
//! cells wide at half its height sends back under 1 % of its amplitude, and
//! what the band reflects shrinks with the pulse's width at least at second
//! order, in either direction, under the default coupling; a bar of one
//! scheme reflects nothing.

use mpmsph::cases::reflection::{Crossing, Pulse, run};

fn crossing(crossing: Crossing, width_cells: f64) -> f64 {
    let r = run(&Pulse { crossing, coupling: "consistent", cell: 0.01, width_cells }).unwrap();
    eprintln!(
        "{crossing:?}, {width_cells} cells at half height: reflected {:.2e}, transmitted {:.4}",
        r.reflected, r.transmitted
    );
    r.reflected
}

#[test]
fn the_band_reflects_less_the_wider_the_pulse_at_second_order() {
    // No band: the measure itself sees (almost) nothing come back.
    assert!(crossing(Crossing::Sph, 10.0) < 1e-3);
    for c in [Crossing::MpmToSph, Crossing::SphToMpm] {
        let (ten, twenty) = (crossing(c, 10.0), crossing(c, 20.0));
        assert!(ten < 0.01, "{c:?}: {ten:.2e} of the pulse reflected at 10 cells");
        assert!(twenty <= ten / 4.0, "{c:?}: reflection {ten:.2e} → {twenty:.2e} from 10 to 20 cells");
    }
}
