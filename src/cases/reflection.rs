//! A pulse crossing the band: a 1-D copper bar, one scheme on x < 1 m and
//! the other beyond, with a smooth right-going pulse v = V cos⁴(π(x − x₀)/W)
//! (|x − x₀| < W/2, so 0.365 W wide at half its height) and its stress
//! σ = −ρcv, which crosses from the first
//! scheme into the second. The continuum transmits it whole; what comes
//! back is the band's reflection. Splitting the state into its Riemann
//! invariants, w∓ = (v ± σ/(ρc))/2, gives the left- and the right-going
//! waves at every particle: the reflection is the largest |w₋| on the
//! incident side once the pulse has passed, over V, of what differs from a
//! bar of the incident scheme alone.

use crate::cases::bar::{DENSITY as RHO, YOUNG as E};
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::scene::{Scene, SchemeName};

/// The interface (m).
pub const INTERFACE: f64 = 1.0;

/// Which way the pulse crosses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// From MPM into SPH.
    MpmToSph,
    /// From SPH into MPM.
    SphToMpm,
    /// No crossing: MPM on both sides (the scheme's own dispersion).
    Mpm,
    /// No crossing: SPH on both sides.
    Sph,
}

/// A crossing and its discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pulse {
    /// The direction.
    pub crossing: Crossing,
    /// The coupling by its scene name.
    pub coupling: &'static str,
    /// Cell (m); two particles per cell.
    pub cell: f64,
    /// Pulse width at half its height, in cells.
    pub width_cells: f64,
}

/// What the crossing shows, in units of the incident amplitude V.
#[derive(Clone, Copy, Debug)]
pub struct Crossed {
    /// Largest left-going amplitude on the incident side after the crossing.
    pub reflected: f64,
    /// Largest right-going amplitude beyond the interface.
    pub transmitted: f64,
}

/// Wave speed (m/s).
pub fn wave_speed() -> f64 {
    (E / RHO).sqrt()
}

/// The bar's scene: [a, 1 + 2W + 0.2] m, the pulse centred W/2 + 0.1 m
/// before the interface. The left end a ≤ 0 is far enough that a wave the
/// initial state sends left, echoed by the free end, is not back where the
/// reflection is measured by the end of the run.
pub fn scene(p: &Pulse) -> Result<Scene, Error> {
    let w = support(p);
    let length = INTERFACE + 2.0 * w + 0.2;
    // On a node, so that the particles keep their places in the cells.
    let start = ((0.85 - 2.5 * w - p.cell) / p.cell).floor().min(0.0) * p.cell;
    let (default, other) = match p.crossing {
        Crossing::MpmToSph => ("mpm", "sph"),
        Crossing::SphToMpm => ("sph", "mpm"),
        Crossing::Mpm => ("mpm", "mpm"),
        Crossing::Sph => ("sph", "sph"),
    };
    let region = format!("lo = [{INTERFACE:?}], hi = [{:?}]", length + 1.0);
    let text = format!(
        r#"
name = "reflection"
dimension = 1
default_scheme = "{default}"
[grid]
cell = {cell:?}
pad_cells = 2.0
[materials.copper]
model = "linear_elastic"
young = {E:?}
density = {RHO:?}
idealisation = "bar"
[[bodies]]
material = "copper"
spacing = {spacing:?}
shape = {{ box = {{ lo = [{start:?}], hi = [{length:?}] }} }}
[[regions]]
scheme = "{other}"
shape = {{ box = {{ {region} }} }}
[numerics]
coupling = "{coupling}"
[run]
steps = 1
"#,
        cell = p.cell,
        spacing = p.cell / 2.0,
        coupling = p.coupling,
    );
    Scene::from_toml(&text, "reflection.toml")
}

/// The pulse's support W: cos⁴ is at half its height at |x − x₀| = 0.1824 W.
fn support(p: &Pulse) -> f64 {
    let half = (2f64.powf(-0.25)).acos() / std::f64::consts::PI;
    p.width_cells * p.cell / (2.0 * half)
}

/// The pulse's velocity at x, for unit amplitude.
fn shape(x: f64, centre: f64, w: f64) -> f64 {
    let s = (x - centre) / w;
    if s.abs() < 0.5 { (std::f64::consts::PI * s).cos().powi(4) } else { 0.0 }
}

/// Send the pulse across and measure what comes back.
pub fn run(p: &Pulse) -> Result<Crossed, Error> {
    run_scene(p, &scene(p)?)
}

/// [`run`] on the pulse's scene `s` as edited by the caller (its effects
/// or numerics; its geometry must stay the pulse's).
///
/// What the band sends back is measured on the difference between this
/// bar and a bar of the incident scheme alone, run from the same state:
/// the problem is linear, so on the incident side the difference is the
/// band's wave and nothing else (a scheme's own dispersion leaves a wake
/// whose left-going invariant is not zero, the same in both bars). A bar of
/// one scheme is measured as it is: what the measure sees with no band.
pub fn run_scene(p: &Pulse, s: &Scene) -> Result<Crossed, Error> {
    let (xs, mut v, mut sigma) = final_state(p, s)?;
    let incident = match p.crossing {
        Crossing::MpmToSph => Some(SchemeName::Mpm),
        Crossing::SphToMpm => Some(SchemeName::Sph),
        Crossing::Mpm | Crossing::Sph => None,
    };
    if let Some(scheme) = incident {
        let mut alone = s.clone();
        alone.default_scheme = scheme;
        alone.regions.iter_mut().for_each(|r| r.scheme = scheme);
        let (xr, vr, sr) = final_state(p, &alone)?;
        debug_assert_eq!(xs, xr);
        for k in 0..xs.len() {
            if xs[k] < INTERFACE {
                v[k] -= vr[k];
                sigma[k] -= sr[k];
            }
        }
    }
    let (c, w) = (wave_speed(), support(p));
    let z = RHO * c;
    // The invariants of the state averaged over a cell either side: a
    // material point's own velocity carries a grid-scale part the grid
    // cannot see (it strains nothing and does not travel), left behind
    // where a pulse has passed; the average removes it and changes a
    // pulse ten cells wide at half its height by a few parts in a thousand.
    let (mut reflected, mut transmitted) = (0.0f64, 0.0f64);
    let clear = 2.0 * p.cell;
    for (x, v, sigma) in cell_averages(&xs, p.cell, |j| (v[j], sigma[j])) {
        let left = 0.5 * (v + sigma / z);
        let right = 0.5 * (v - sigma / z);
        // The reflection lies within 2W of the interface; further back is
        // what the initial state sent left itself (it is not an exact
        // right-going wave of the discrete scheme).
        if x < INTERFACE - clear && x > INTERFACE - 2.0 * w - clear {
            reflected = reflected.max(left.abs());
        } else if x > INTERFACE + clear {
            transmitted = transmitted.max(right.abs());
        }
    }
    let v0 = amplitude();
    Ok(Crossed { reflected: reflected / v0, transmitted: transmitted / v0 })
}

/// The pulse's amplitude V (m/s).
fn amplitude() -> f64 {
    1e-4 * wave_speed()
}

/// Each particle's reference position, velocity and stress along the bar.
type Bar = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The bar of scene `s` once the pulse has crossed.
fn final_state(p: &Pulse, s: &Scene) -> Result<Bar, Error> {
    let mut sim = crate::scene::simulation::<1, _, _>(s, CubicSpline, s.numerics.shape_function)?;
    let (c, w) = (wave_speed(), support(p));
    let (v0, z) = (amplitude(), RHO * c);
    let centre = INTERFACE - 0.5 * w - 0.1;
    {
        let st = sim.state_mut();
        for k in 0..st.len() {
            let v = v0 * shape(st.x[k][0], centre, w);
            st.v[k][0] = v;
            st.stress[k][(0, 0)] = -z * v;
        }
    }
    // The pulse's front reaches the interface after 0.1/c; it is through
    // it, and its reflection a width clear of it, after (0.1 + 2W)/c.
    let end = (0.1 + 2.0 * w) / c;
    while sim.time < end {
        if sim.time + sim.dt() < end {
            sim.advance()?
        } else {
            sim.advance_to(end)?
        };
    }
    let st = sim.state();
    let xs = sim.model.reference.iter().map(|x| x[0]).collect();
    Ok((xs, st.v.iter().map(|v| v[0]).collect(), st.stress.iter().map(|s| s[(0, 0)]).collect()))
}

/// Each particle's reference position `xs[p]` (in increasing order) with
/// the velocity and stress components `value(p)` averaged over the
/// particles within a cell either side.
pub(crate) fn cell_averages(xs: &[f64], cell: f64, value: impl Fn(usize) -> (f64, f64)) -> Vec<(f64, f64, f64)> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    let (mut lo, mut hi) = (0, 0);
    let mut out = Vec::with_capacity(xs.len());
    for &k in &order {
        let x = xs[k];
        while xs[order[lo]] < x - cell {
            lo += 1;
        }
        while hi < order.len() && xs[order[hi]] <= x + cell {
            hi += 1;
        }
        let n = (hi - lo) as f64;
        let v = order[lo..hi].iter().map(|&j| value(j).0).sum::<f64>() / n;
        let sigma = order[lo..hi].iter().map(|&j| value(j).1).sum::<f64>() / n;
        out.push((x, v, sigma));
    }
    out
}
