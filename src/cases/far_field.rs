//! A far field that lets waves out: a smooth plane pulse runs down a copper
//! bar (1-D) or a strip of copper in plane strain (2-D) and leaves through
//! its far end, a viscous boundary ([`crate::bc::ViscousBoundary`]). The
//! pulse is v = V cos⁴(π(x − x₀)/W) along x (a P wave) or along y (an S
//! wave), with the stress of a right-going wave (σₓₓ = −ρc_p v, or
//! σₓᵧ = −ρc_s v); in 2-D the other velocity component is held at zero on
//! every particle, so the wave is exactly plane. The continuum with matched
//! dashpots reflects nothing at normal incidence; a free end reflects the
//! whole pulse. What comes back is measured as in
//! [`crate::cases::reflection`]: the left-going Riemann invariant
//! w₋ = (v + σ/(ρc))/2 behind the boundary once the pulse has reached it,
//! over V.
//!
//! Behind an absorbing layer ([`crate::effect::AbsorbingLayer`]) the end
//! is free, and what comes back is measured before the layer.
//!
//! Coupled, the pulse starts in SPH and crosses into MPM, which carries the
//! boundary: MPM as the far field of an SPH region. Only the part beyond
//! the band is measured, so the band's own reflection is not counted.

use crate::cases::bar::{DENSITY as RHO, Method, YOUNG as E};
use crate::cases::coordinates;
use crate::cases::reflection::cell_averages;
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::math::Dim;
use crate::scene::Scene;
use nalgebra::Const;

/// Poisson's ratio of the strip (2-D).
pub const POISSON: f64 = 0.3;

/// The wave's polarisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wave {
    /// Dilatational: velocity along the direction of travel.
    P,
    /// Shear: velocity across it (2-D and 3-D).
    S,
}

/// A pulse leaving through the far end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outflow {
    /// Discretisation: SPH, MPM, or SPH before the band and MPM beyond it.
    pub method: Method,
    /// Polarisation.
    pub wave: Wave,
    /// Cell (m); two particles per cell.
    pub cell: f64,
    /// Pulse width at half its height, in cells.
    pub width_cells: f64,
    /// The far end.
    pub end: End,
}

/// The far end of the bar or strip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    /// Free: the whole pulse comes back.
    Free,
    /// A viscous boundary whose dashpots are this multiple of the matched
    /// ones: 1 absorbs (the scene's `viscous_boundary`); a multiple r
    /// reflects (1 − r)/(1 + r) of the pulse in the continuum.
    Dashpots(f64),
    /// A free end behind an absorbing layer (`effects.absorbing_layer`, its
    /// default strength) this many cells wide, which lengthens the body.
    Layer(f64),
}

impl End {
    /// The length the end adds to the body (m).
    fn layer(&self, cell: f64) -> f64 {
        if let End::Layer(cells) = self { cells * cell } else { 0.0 }
    }
}

/// Lamé constants of the strip in plane strain (or of the 3-D solid).
fn lame() -> (f64, f64) {
    let lambda = E * POISSON / ((1.0 + POISSON) * (1.0 - 2.0 * POISSON));
    (lambda, E / (2.0 * (1.0 + POISSON)))
}

/// Speed of the wave in D dimensions (m/s): the bar's √(E/ρ) in 1-D.
pub fn wave_speed(d: usize, wave: Wave) -> f64 {
    let (lambda, mu) = lame();
    match (d, wave) {
        (1, _) => (E / RHO).sqrt(),
        (_, Wave::P) => ((lambda + 2.0 * mu) / RHO).sqrt(),
        (_, Wave::S) => (mu / RHO).sqrt(),
    }
}

/// The pulse's support W (cos⁴ is at half its height at |x − x₀| = 0.1824 W).
fn support(o: &Outflow) -> f64 {
    let half = (2f64.powf(-0.25)).acos() / std::f64::consts::PI;
    o.width_cells * o.cell / (2.0 * half)
}

/// Where things are along x: the pulse's centre, the band (coupled), the
/// far end, the last two on node lines (the body starts on one).
fn layout(o: &Outflow) -> (f64, f64, f64) {
    let (w, margin) = (support(o), 4.0 * o.cell);
    let on_node = |x: f64| (x / o.cell).ceil() * o.cell;
    let centre = margin + 0.5 * w;
    let band = on_node(margin + w + margin);
    (centre, band, on_node(band + 2.0 * w + margin))
}

/// The scene: the bar or strip (4 cells deep in 2-D), its far end absorbing
/// or free.
pub fn scene<const D: usize>(o: &Outflow) -> Result<Scene, Error> {
    if o.wave == Wave::S && D == 1 {
        return Err(Error::invalid("wave", "a bar carries no shear wave"));
    }
    let (_, band, end) = layout(o);
    let (depth, layer) = (4.0 * o.cell, o.end.layer(o.cell));
    let end = end + layer;
    let (default, far) = match o.method {
        Method::Sph => ("sph", "sph"),
        Method::Mpm => ("mpm", "mpm"),
        Method::Coupled => ("sph", "mpm"),
    };
    let material = if D == 1 { "idealisation = \"bar\"".to_string() } else { format!("poisson = {POISSON:?}") };
    let held: Vec<usize> = match o.wave {
        Wave::P => (1..D).collect(),
        Wave::S => (0..D).filter(|&a| a != 1).collect(),
    };
    let hold = if held.is_empty() {
        String::new()
    } else {
        format!(
            "[[particle_velocity]]\nwhere = {{ box = {{ lo = {}, hi = {} }} }}\nvelocity = {}\naxes = {held:?}\n",
            coordinates(D, -1.0, -1.0),
            coordinates(D, end + 1.0, depth + 1.0),
            coordinates(D, 0.0, 0.0)
        )
    };
    let boundary = if matches!(o.end, End::Dashpots(_)) {
        format!(
            "[[viscous_boundary]]\nwhere = {{ layers = {{ axis = 0, side = \"max\", count = 1 }} }}\nnormal = {}\n",
            coordinates(D, 1.0, 0.0)
        )
    } else if layer > 0.0 {
        format!("[[effects.absorbing_layer]]\naxis = 0\nside = \"max\"\nwidth = {layer:?}\n")
    } else {
        String::new()
    };
    let text = format!(
        r#"
name = "far_field"
dimension = {D}
default_scheme = "{default}"
[grid]
cell = {cell:?}
pad_cells = 2.0
[materials.copper]
model = "linear_elastic"
young = {E:?}
density = {RHO:?}
{material}
[[bodies]]
material = "copper"
spacing = {spacing:?}
shape = {{ box = {{ lo = {lo}, hi = {hi} }} }}
[[regions]]
scheme = "{far}"
shape = {{ box = {{ lo = {rlo}, hi = {rhi} }} }}
{hold}
{boundary}
[run]
steps = 1
"#,
        cell = o.cell,
        spacing = o.cell / 2.0,
        lo = coordinates(D, 0.0, 0.0),
        hi = coordinates(D, end, depth),
        rlo = coordinates(D, band, -1.0),
        rhi = coordinates(D, end + 1.0, depth + 1.0),
    );
    Scene::from_toml(&text, "far_field.toml")
}

/// Send the pulse out through the far end and measure what comes back, in
/// units of its amplitude.
pub fn run<const D: usize>(o: &Outflow) -> Result<f64, Error>
where
    Const<D>: Dim<D>,
{
    let s = scene::<D>(o)?;
    let mut sim = crate::scene::simulation::<D, _, _>(&s, CubicSpline, s.numerics.shape_function)?;
    if let End::Dashpots(r) = o.end {
        for z in &mut sim.model.bcs.viscous[0].impedance {
            *z = (z.0 * r, z.1 * r);
        }
    }
    let (c, w) = (wave_speed(D, o.wave), support(o));
    let (centre, band, end) = layout(o);
    let (k, z) = (if o.wave == Wave::P { 0 } else { 1 }, RHO * c);
    let (lambda, mu) = lame();
    let v0 = 1e-4 * c;
    {
        let st = sim.state_mut();
        for p in 0..st.len() {
            let x = (st.x[p][0] - centre) / w;
            let v = if x.abs() < 0.5 { v0 * (std::f64::consts::PI * x).cos().powi(4) } else { 0.0 };
            st.v[p][k] = v;
            match o.wave {
                Wave::P => {
                    st.stress[p][(0, 0)] = -z * v;
                    for a in 1..D {
                        st.stress[p][(a, a)] = -z * v * lambda / (lambda + 2.0 * mu);
                    }
                }
                Wave::S => {
                    st.stress[p][(0, 1)] = -z * v;
                    st.stress[p][(1, 0)] = -z * v;
                }
            }
        }
    }
    // The pulse's tail passes the far end after (end − centre + W/2)/c; two
    // cells later its reflection, if any, is whole and still clear of the band.
    // Behind a layer, the end's echo has the layer to cross twice more.
    let layer = o.end.layer(o.cell);
    let t_end = (end + 2.0 * layer - centre + 0.5 * w + 2.0 * o.cell) / c;
    while sim.time < t_end {
        if sim.time + sim.dt() < t_end {
            sim.advance()?
        } else {
            sim.advance_to(t_end)?
        };
    }
    let st = sim.state();
    let x0 = &sim.model.reference;
    // The invariant averaged over a cell either side (see the reflection case).
    let xs: Vec<f64> = x0.iter().map(|x| x[0]).collect();
    let mut reflected = 0.0f64;
    for (x, v, sigma) in cell_averages(&xs, o.cell, |j| (st.v[j][k], st.stress[j][(0, k)])) {
        if x >= band + 2.0 * o.cell && x <= end {
            reflected = reflected.max((0.5 * (v + sigma / z)).abs());
        }
    }
    Ok(reflected / v0)
}
