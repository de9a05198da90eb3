//! Paper §6.2: a copper plate 0.1 m × 0.1 m with a central hole of radius
//! 0.01 m (d/W = 0.2), plane stress, SPH in the central square
//! [0.02, 0.08]² around the hole and MPM outside, pulled apart by its top and
//! bottom two particle layers.
//!
//! The layers move at ±1 mm/s in a smooth pulse (ramped from rest, held,
//! ramped back to rest) and are then held, while mass-proportional damping
//! brings the plate to rest: a displacement-controlled quasi-static test, whose
//! linear-elastic answer scales with the displacement, so ratios are exact.
//!
//! Reference: Howland's stress concentration σyy(edge)/S = 3.14 at d/W = 0.2
//! (S the gross far-field stress), and the Kirsch profile along the midline
//! σyy/S = 1 + a²/(2r²) + 3a⁴/(2r⁴) for the infinite plate.

//! The scene is `scenes/plate_hole.toml` (20 particles per radius); every
//! resolution is that scene refined, so the example, the tests, `mpmsph
//! validate` and the default scene of `mpmsph` all run the same definition.

use crate::error::Error;
use crate::kernel::{CubicSpline, Kernel};
use crate::math::Vector;
use crate::particles::Scheme;
use crate::scene::{Scene, ShapeSpec};
use crate::shape::{Gimp, ShapeFn};
use crate::sim::Simulation;
use crate::state::State;

/// Howland's stress concentration factor at d/W = 0.2.
#[allow(clippy::approx_constant)] // Howland's tabulated value, which happens to be close to π.
pub const SCF_HOWLAND: f64 = 3.14;

/// The plate's scene at 20 particles per radius.
pub const SCENE: &str = crate::scene::PLATE_HOLE;

/// Kirsch's σyy/S on the midline at distance r from the centre.
pub fn kirsch(a: f64, r: f64) -> f64 {
    let q = (a / r).powi(2);
    1.0 + 0.5 * q + 1.5 * q * q
}

/// Resolutions by particles per hole radius.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Resolution {
    /// 5 particles per radius (the default scene of `mpmsph`: seconds).
    Demo,
    /// 10 particles per radius.
    Coarse,
    /// 20 particles per radius (the default).
    Default,
    /// 40 particles per radius.
    Fine,
}

impl Resolution {
    /// Particles along the hole radius.
    pub fn per_radius(self) -> usize {
        match self {
            Resolution::Demo => 5,
            Resolution::Coarse => 10,
            Resolution::Default => 20,
            Resolution::Fine => 40,
        }
    }
    /// Parse `demo`, `coarse`, `default` or `fine`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "demo" => Some(Resolution::Demo),
            "coarse" => Some(Resolution::Coarse),
            "default" => Some(Resolution::Default),
            "fine" => Some(Resolution::Fine),
            _ => None,
        }
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Resolution::Demo => "demo",
            Resolution::Coarse => "coarse",
            Resolution::Default => "default",
            Resolution::Fine => "fine",
        }
    }
}

/// The plate's scene at a resolution.
pub fn scene(res: Resolution) -> Scene {
    let base = Scene::from_toml(SCENE, "scenes/plate_hole.toml").expect("the plate scene is valid");
    let mut s = base.refined(res.per_radius() as f64 / 20.0);
    if res != Resolution::Default {
        s.name = format!("{}-{}", s.name, res.name());
    }
    s
}

/// The geometry a measurement needs, read from a plate scene.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PlateSpec {
    /// Plate width = height (m).
    pub width: f64,
    /// Hole radius (m).
    pub radius: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Cell width = SPH support (m).
    pub cell: f64,
}

impl PlateSpec {
    /// The plate of a scene shaped like `scenes/plate_hole.toml` (a box minus
    /// a ball).
    pub fn of(scene: &Scene) -> Result<Self, Error> {
        let body = &scene.bodies[0];
        let bad = || Error::invalid("bodies[0].shape", "the plate case needs a box minus one ball");
        let ShapeSpec::Difference { base, minus } = &body.shape else { return Err(bad()) };
        let (ShapeSpec::Box { lo, hi }, [ShapeSpec::Ball { radius, .. }]) = (base.as_ref(), minus.as_slice()) else {
            return Err(bad());
        };
        Ok(Self { width: hi[0] - lo[0], radius: *radius, spacing: body.spacing, cell: scene.grid.cell })
    }
    /// Centre of the hole.
    pub fn centre(&self) -> Vector<2> {
        Vector::repeat(0.5 * self.width)
    }
}

/// Build a plate scene (cubic spline, GIMP, as the scene names).
pub fn build(scene: &Scene) -> Result<Simulation<2, CubicSpline, Gimp>, Error> {
    crate::scene::simulation::<2, _, _>(scene, CubicSpline, Gimp)
}

/// Figures of a plate run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PlateResult {
    /// Gross far-field stress S: mean σyy over the particle row nearest
    /// y = W/4, a full section between the grips and the hole (Pa).
    pub nominal_stress: f64,
    /// σyy at the hole edge on the midline, extrapolated, over S.
    pub scf: f64,
    /// Howland's value.
    pub scf_reference: f64,
    /// |scf / 3.14 − 1|.
    pub scf_error_rel: f64,
    /// σyy/S of the midline particle nearest the edge (half a spacing in).
    pub scf_nearest_particle: f64,
    /// Larger of the two band-crossing ratios.
    pub band_jump_ratio: f64,
    /// Largest |σ/S − Kirsch| / Kirsch on the midline for r ≥ 1.5 a.
    pub kirsch_midline_error_rel: f64,
    /// Smallest ratio of an SPH particle's nearest-neighbour distance to its
    /// initial one (1 = no pairing).
    pub min_neighbor_distance_rel: f64,
    /// Midline profile: (x, σyy/S, Kirsch).
    #[serde(skip)]
    pub midline: Vec<(f64, f64, f64)>,
}

/// Midline values: σyy averaged over the two particle rows straddling y = W/2,
/// sorted by x, with the scheme of the pair.
pub fn midline(st: &State<2>, scheme: &[Scheme], spec: &PlateSpec) -> Vec<(f64, f64, Scheme)> {
    let yc = 0.5 * spec.width;
    let mut rows: Vec<(i64, f64, Scheme)> = Vec::new();
    for p in 0..st.len() {
        // Rows straddle the midline by half a spacing (reference positions).
        let y0 = st.x[p][1];
        if (y0 - yc).abs() < 0.75 * spec.spacing {
            let key = (st.x[p][0] / spec.spacing).floor() as i64;
            rows.push((key, st.stress[p][(1, 1)], scheme[p]));
        }
    }
    rows.sort_by_key(|r| r.0);
    let mut out: Vec<(f64, f64, Scheme)> = Vec::new();
    let mut k = 0;
    while k < rows.len() {
        let key = rows[k].0;
        let mut sum = 0.0;
        let mut cnt = 0.0;
        let scheme = rows[k].2;
        while k < rows.len() && rows[k].0 == key {
            sum += rows[k].1;
            cnt += 1.0;
            k += 1;
        }
        out.push(((key as f64 + 0.5) * spec.spacing, sum / cnt, scheme));
    }
    out
}

/// Measure a finished run.
pub fn measure<K: Kernel<2>, S: ShapeFn<2>>(sim: &Simulation<2, K, S>, spec: &PlateSpec) -> PlateResult {
    measure_state(sim.state(), &sim.model.particles.scheme, &sim.model.reference, spec)
}

/// [`measure`] from a plate's state, its particles' schemes and their
/// initial positions.
pub fn measure_state(st: &State<2>, scheme: &[Scheme], reference: &[Vector<2>], spec: &PlateSpec) -> PlateResult {
    let a = spec.radius;
    let xc = spec.centre()[0];
    // Nominal stress from a section: by equilibrium its mean σyy is P/W for any
    // full horizontal section, independent of how the grips transmit the load.
    let ys = 0.25 * spec.width;
    let row: Vec<f64> = (0..st.len())
        .filter(|&p| (st.x[p][1] - ys).abs() < 0.5 * spec.spacing + 1e-12)
        .map(|p| st.stress[p][(1, 1)])
        .collect();
    let s = row.iter().sum::<f64>() / row.len().max(1) as f64;
    let line = midline(st, scheme, spec);
    let prof: Vec<(f64, f64, f64)> = line
        .iter()
        .filter(|(x, _, _)| (x - xc).abs() > a)
        .map(|&(x, sy, _)| (x, sy / s, kirsch(a, (x - xc).abs())))
        .collect();
    // Edge value: least squares of σ/S = c₀ + c₁(a/r)² + c₂(a/r)⁴ (the Kirsch
    // form) over both sides' points with a + Δp < r ≤ 1.6a (wider where that
    // holds too few radii), evaluated at r = a.
    // The particle nearest the edge is left out of the fit: it sits on the
    // hole's free surface, where the particle discretisations are one-sided
    // (half a kernel, partly filled nodes) and its stress is biased low.
    let near: Vec<(f64, f64)> = prof.iter().map(|&(x, v, _)| ((x - xc).abs(), v)).collect();
    // Three coefficients need at least four distinct radii; at coarse
    // resolutions (5 particles per radius) 1.6a holds only two, so the range
    // grows by a spacing at a time until it has four.
    let distinct = |hi: f64| {
        let mut rs: Vec<f64> = near.iter().map(|&(r, _)| r).filter(|&r| r > a + spec.spacing && r <= hi).collect();
        rs.sort_by(f64::total_cmp);
        rs.dedup_by(|x, y| (*x - *y).abs() < 1e-3 * spec.spacing);
        rs.len()
    };
    let mut hi = 1.6 * a;
    while distinct(hi) < 4 && hi < 3.0 * a {
        hi += spec.spacing;
    }
    let pts: Vec<(f64, f64)> = near.iter().copied().filter(|(r, _)| *r > a + spec.spacing && *r <= hi).collect();
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for &(r, v) in &pts {
        let q = (a / r).powi(2);
        let phi = nalgebra::Vector3::new(1.0, q, q * q);
        ata += phi * phi.transpose();
        atb += phi * v;
    }
    let c = ata.try_inverse().map(|m| m * atb).unwrap_or_else(nalgebra::Vector3::zeros);
    let scf = c.sum();
    let nearest = near.iter().fold((f64::INFINITY, 0.0), |b, &(r, v)| if r < b.0 { (r, v) } else { b }).1;
    let kirsch_err = prof
        .iter()
        .filter(|(x, _, _)| (x - xc).abs() >= 1.5 * a)
        .map(|(_, v, k)| ((v - k) / k).abs())
        .fold(0.0, f64::max);
    // Band crossings: |Δσ| between the two particles on either side of a
    // scheme change, over the mean |Δσ| of the two particle pairs on each
    // side. Two pairs, because with two material points per cell MPM's
    // stress steps cell by cell: one pair alone may lie inside a cell, where
    // the change is almost nil, and would turn any slope into a "jump".
    let mut jump: f64 = 0.0;
    for k in 2..line.len().saturating_sub(3) {
        if line[k].2 != line[k + 1].2 {
            let d = |i: usize| (line[i + 1].1 - line[i].1).abs();
            let mean = 0.25 * (d(k - 2) + d(k - 1) + d(k + 1) + d(k + 2));
            jump = jump.max(d(k) / mean.max(f64::MIN_POSITIVE));
        }
    }
    // Pairing (the tensile instability): the smallest ratio, over SPH
    // particles, of the nearest-neighbour distance now to the one in the
    // initial configuration. (The cut cells at the hole start closer than a
    // spacing, so the spacing itself is not the reference.)
    let q: Vec<bool> = (0..st.len()).map(|p| scheme[p] == Scheme::Sph).collect();
    let dmin = crate::sph::neighbors::nearest_neighbour_ratio(&st.x, reference, &q, spec.cell);
    PlateResult {
        nominal_stress: s,
        scf,
        scf_reference: SCF_HOWLAND,
        scf_error_rel: (scf / SCF_HOWLAND - 1.0).abs(),
        scf_nearest_particle: nearest,
        band_jump_ratio: jump,
        kirsch_midline_error_rel: kirsch_err,
        min_neighbor_distance_rel: dmin,
        midline: prof,
    }
}

/// Run for the scene's run time and measure.
pub fn run(sim: &mut Simulation<2, CubicSpline, Gimp>, scene: &Scene) -> Result<PlateResult, Error> {
    let spec = PlateSpec::of(scene)?;
    sim.run(scene.run.total_steps(sim.dt()), |_| {})?;
    Ok(measure(sim, &spec))
}
