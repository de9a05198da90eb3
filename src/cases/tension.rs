//! SPH in clear tension (`scenes/hard/tension_{1,2,3}d.toml`): a bar, square
//! or cube pulled by 1 GPa on every end, edge or face, three particles per
//! cell, run with each cure of the tensile instability, measuring pairing
//! and the stress at rest. One generic run for every dimension.

use super::bar::embedded;
use crate::coupling::adjoint::Hourglass;
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::math::Dim;
use crate::particles::Scheme;
use crate::scene::{HourglassSpec, Scene, SchemeName, ShapeSpec};
use crate::shape::Gimp;
use crate::sph::ArtificialStress;
use crate::sph::neighbors::nearest_neighbour_ratio;
use nalgebra::Const;

/// The 1-D case as a scene file.
pub const SCENE_1D: &str = include_str!("../../scenes/hard/tension_1d.toml");
/// The 2-D case as a scene file.
pub const SCENE: &str = include_str!("../../scenes/hard/tension_2d.toml");
/// The 3-D case as a scene file.
pub const SCENE_3D: &str = include_str!("../../scenes/hard/tension_3d.toml");

/// What holds the particles apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cure {
    /// Nothing: the tensile instability pairs the particles.
    None,
    /// Monaghan–Gray artificial stress, f = W(r)/W(Δp) (ε 0.3, n 4).
    ArtificialStress,
    /// The same with the factor fⁿ − f₀ⁿ that vanishes at rest
    /// ([`ArtificialStress::vanish_at_rest`]).
    VanishingArtificialStress,
    /// Hourglass control ([`Hourglass::DEFAULT`], what the scene files get),
    /// no artificial stress.
    Hourglass,
}

impl Cure {
    /// Every cure, in the order of the book's table.
    pub const ALL: [Cure; 4] = [Cure::None, Cure::ArtificialStress, Cure::VanishingArtificialStress, Cure::Hourglass];

    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Cure::None => "none",
            Cure::ArtificialStress => "artificial stress",
            Cure::VanishingArtificialStress => "artificial stress, vanishing at rest",
            Cure::Hourglass => "hourglass control",
        }
    }
}

/// What a run measured.
#[derive(Clone, Copy, Debug)]
pub struct TensionResult {
    /// Smallest nearest-neighbour distance over its initial value, over the
    /// SPH particles and over the run (sampled every 200 steps and at the end).
    pub nearest_neighbour_ratio: f64,
    /// Smallest and largest normal stress (σxx, σyy, σzz) over the load, SPH
    /// particles of the interior (the SPH region less its band, one cell
    /// wide), at the end.
    pub stress_range: (f64, f64),
    /// Their mean.
    pub stress_mean: f64,
    /// The step at which an uncured body came apart after pairing (a piece
    /// left the grid or the state went non-finite); the stresses are then
    /// those of the last sample before it.
    pub broke_at: Option<u64>,
}

/// A nearest-neighbour ratio below this is pairing: the cured runs stay
/// within 10 % of the initial spacing.
pub const PAIRED: f64 = 0.9;

impl TensionResult {
    /// Largest departure of the central stress from the load.
    pub fn stress_error(&self) -> f64 {
        (self.stress_range.0 - 1.0).abs().max((self.stress_range.1 - 1.0).abs())
    }
}

/// The scene in `dimension` D with a cure, and in pure SPH (`pure_sph`) or SPH
/// inside the scene's MPM shell.
pub fn scene(dimension: usize, cure: Cure, pure_sph: bool) -> Result<Scene, Error> {
    let mut s = match dimension {
        1 => embedded(SCENE_1D, "scenes/hard/tension_1d.toml")?,
        2 => embedded(SCENE, "scenes/hard/tension_2d.toml")?,
        3 => embedded(SCENE_3D, "scenes/hard/tension_3d.toml")?,
        d => return Err(Error::invalid("dimension", format!("the tension case is 1-, 2- or 3-D, got {d}"))),
    };
    if pure_sph {
        s.default_scheme = SchemeName::Sph;
        s.regions.clear();
    }
    s.effects.artificial_stress = match cure {
        Cure::None | Cure::Hourglass => None,
        Cure::ArtificialStress => Some(ArtificialStress::default()),
        Cure::VanishingArtificialStress => Some(ArtificialStress { vanish_at_rest: true, ..Default::default() }),
    };
    // Each cure alone: the default hourglass control only in its own row.
    s.effects.hourglass = Some(match cure {
        Cure::Hourglass => HourglassSpec::Custom(Hourglass::DEFAULT),
        _ => HourglassSpec::Default(false),
    });
    Ok(s)
}

/// Run the case in `dimension` D with a cure to the scene's end time.
pub fn run(dimension: usize, cure: Cure, pure_sph: bool) -> Result<TensionResult, Error> {
    let s = scene(dimension, cure, pure_sph)?;
    // Stresses are read in the SPH interior: the coupled scene's SPH region
    // less the band, one cell wide (the same particles in pure SPH).
    let coupled = scene(dimension, cure, false)?;
    let interior = match coupled.regions.first().map(|r| &r.shape) {
        Some(ShapeSpec::Box { lo, hi }) => {
            let h = coupled.grid.cell;
            (lo.iter().map(|c| c + h).collect::<Vec<_>>(), hi.iter().map(|c| c - h).collect::<Vec<_>>())
        }
        _ => return Err(Error::invalid("regions", "the tension case needs its SPH region as a box")),
    };
    match dimension {
        1 => run_with::<1>(&s, &interior),
        2 => run_with::<2>(&s, &interior),
        _ => run_with::<3>(&s, &interior),
    }
}

fn run_with<const D: usize>(s: &Scene, (lo, hi): &(Vec<f64>, Vec<f64>)) -> Result<TensionResult, Error>
where
    Const<D>: Dim<D>,
{
    let load = s.traction[0].stress;
    let mut sim = crate::scene::simulation::<D, _, _>(s, CubicSpline, Gimp)?;
    let x0 = sim.state().x.clone();
    let sph: Vec<bool> = sim.model.particles.scheme.iter().map(|&s| s == Scheme::Sph).collect();
    let h = sim.model.grid.dx;
    // Sampled every 200 steps. An uncured body can come apart (pieces
    // pulled off the grid, or a non-finite state): once pairing has been seen
    // that is the instability's end, reported as `broke_at` with the stress
    // of the last sample; before it, it is an error.
    let every = 200;
    let total = s.run.total_steps(sim.dt());
    let mut worst = f64::INFINITY;
    let mut last = sim.state().clone();
    let mut broke_at = None;
    while sim.step < total {
        match sim.run(every.min(total - sim.step), |_| {}) {
            Ok(()) => {
                worst = worst.min(nearest_neighbour_ratio(&sim.state().x, &x0, &sph, h));
                last = sim.state().clone();
            }
            Err(_) if worst < PAIRED => {
                // The step that failed: the last one completed is sim.step.
                broke_at = Some(sim.step + 1);
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let st = &last;
    let centre: Vec<f64> = (0..st.len())
        .filter(|&p| sph[p] && (0..D).all(|d| st.x[p][d] > lo[d] && st.x[p][d] < hi[d]))
        .flat_map(|p| (0..D).map(move |d| st.stress[p][(d, d)] / load))
        .collect();
    let lo = centre.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = centre.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(TensionResult {
        nearest_neighbour_ratio: worst,
        stress_range: (lo, hi),
        stress_mean: centre.iter().sum::<f64>() / centre.len() as f64,
        broke_at,
    })
}
