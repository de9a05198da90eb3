//! SPH in clear tension (`scenes/hard/tension_2d.toml`): a square pulled by
//! 1 GPa on every edge, three particles per cell, run with each cure of the
//! tensile instability, measuring pairing and the stress at rest.

use super::bar::embedded;
use crate::adjoint::Hourglass;
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::neighbors::nearest_neighbour_ratio;
use crate::particles::Scheme;
use crate::scene::{Scene, SchemeName};
use crate::shape::Gimp;
use crate::sph::ArtificialStress;

/// The case as a scene file.
pub const SCENE: &str = include_str!("../../scenes/hard/tension_2d.toml");

/// What holds the particles apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cure {
    /// Nothing: the tensile instability pairs the particles.
    None,
    /// Monaghan–Gray artificial stress, f = W(r)/W(Δp) (ε 0.3, n 4).
    ArtificialStress,
    /// The same with the factor fⁿ − f₀ⁿ that vanishes at rest
    /// ([`ArtificialStress::vanish_at_rest`]); the scene's own choice.
    VanishingArtificialStress,
    /// Hourglass control (coefficient 0.1, stiffness 0.1), no artificial stress.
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
    /// Smallest and largest σxx, σyy over the load, SPH particles of the
    /// central 0.4 × 0.4 m, at the end.
    pub stress_range: (f64, f64),
    /// Their mean.
    pub stress_mean: f64,
}

impl TensionResult {
    /// Largest departure of the central stress from the load.
    pub fn stress_error(&self) -> f64 {
        (self.stress_range.0 - 1.0).abs().max((self.stress_range.1 - 1.0).abs())
    }
}

/// The scene with a cure, and in pure SPH (`pure_sph`) or SPH inside the
/// scene's MPM shell.
pub fn scene(cure: Cure, pure_sph: bool) -> Result<Scene, Error> {
    let mut s = embedded(SCENE, "scenes/hard/tension_2d.toml")?;
    if pure_sph {
        s.default_scheme = SchemeName::Sph;
        s.regions.clear();
    }
    s.effects.artificial_stress = match cure {
        Cure::None | Cure::Hourglass => None,
        Cure::ArtificialStress => Some(ArtificialStress::default()),
        Cure::VanishingArtificialStress => Some(ArtificialStress { vanish_at_rest: true, ..Default::default() }),
    };
    if cure == Cure::Hourglass {
        s.effects.hourglass = Some(Hourglass { coefficient: 0.1, stiffness: 0.1 });
    }
    Ok(s)
}

/// Run the case with a cure to the scene's end time.
pub fn run(cure: Cure, pure_sph: bool) -> Result<TensionResult, Error> {
    let s = scene(cure, pure_sph)?;
    let load = s.traction[0].stress;
    let mut sim = crate::scene::simulation::<2, _, _>(&s, CubicSpline, Gimp)?;
    let x0 = sim.state().x.clone();
    let sph: Vec<bool> = sim.model.particles.scheme.iter().map(|&s| s == Scheme::Sph).collect();
    let h = sim.model.grid.dx;
    let mut worst = f64::INFINITY;
    sim.run(s.run.total_steps(sim.dt()), |s| {
        if s.step % 200 == 0 {
            worst = worst.min(nearest_neighbour_ratio(&s.state().x, &x0, &sph, h));
        }
    })?;
    let st = sim.state();
    worst = worst.min(nearest_neighbour_ratio(&st.x, &x0, &sph, h));
    let centre: Vec<f64> = (0..st.len())
        .filter(|&p| sph[p] && (st.x[p][0] - 0.5).abs() < 0.2 && (st.x[p][1] - 0.5).abs() < 0.2)
        .flat_map(|p| [st.stress[p][(0, 0)] / load, st.stress[p][(1, 1)] / load])
        .collect();
    let lo = centre.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = centre.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(TensionResult {
        nearest_neighbour_ratio: worst,
        stress_range: (lo, hi),
        stress_mean: centre.iter().sum::<f64>() / centre.len() as f64,
    })
}
