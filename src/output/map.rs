//! A picture of the particles: each drawn at its position, coloured by a
//! scalar (von Mises stress, say), SPH particles as discs and material points
//! as squares so the split between the schemes is visible.

use super::plot::register_font;
use crate::error::Error;
use crate::kernel::Kernel;
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::sim::Simulation;
use plotters::prelude::*;
use std::path::Path;

/// Draw the von Mises stress of a 2-D simulation's particles, titled
/// "von Mises, `what`"; returns `Ok(false)` (and draws nothing) in 1-D and 3-D.
pub fn draw_von_mises<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    path: &Path,
    what: &str,
    sim: &Simulation<D, K, S>,
) -> Result<bool, Error> {
    if D != 2 {
        return Ok(false);
    }
    let st = sim.state();
    let vm = sim.model.von_mises(st);
    let pts: Vec<(f64, f64, f64, bool)> =
        (0..st.len()).map(|p| (st.x[p][0], st.x[p][1], vm[p], sim.model.particles.scheme[p] == Scheme::Sph)).collect();
    draw_particles(path, &format!("von Mises, {what} (discs SPH, squares MPM)"), "von Mises [Pa]", &pts)?;
    Ok(true)
}

/// A colour map from blue (low) through green to red (high), in the spirit of
/// "turbo": readable in print and by most colour-blind readers.
pub fn colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, (48, 18, 59)),
        (0.25, (40, 150, 240)),
        (0.5, (60, 220, 120)),
        (0.75, (250, 190, 40)),
        (1.0, (180, 20, 10)),
    ];
    for w in stops.windows(2) {
        let (t0, c0) = w[0];
        let (t1, c1) = w[1];
        if t <= t1 {
            let s = (t - t0) / (t1 - t0);
            let mix = |a: u8, b: u8| (a as f64 + s * (b as f64 - a as f64)).round() as u8;
            return RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    RGBColor(180, 20, 10)
}

/// Draw particles `(x, y, value, is_sph)` coloured by `value` with a colour bar.
pub fn draw_particles(path: &Path, title: &str, label: &str, pts: &[(f64, f64, f64, bool)]) -> Result<(), Error> {
    register_font();
    let file = super::TempFile::new(path)?;
    let tmp = file.path();
    let err = |e: String| Error::Plot { path: path.to_path_buf(), reason: e };
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let (mut v0, mut v1) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y, v, _) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
        if v.is_finite() {
            v0 = v0.min(v);
            v1 = v1.max(v);
        }
    }
    if !(x1 > x0 && y1 > y0) || pts.is_empty() {
        return Err(err("nothing to draw".into()));
    }
    if !(v1 > v0) {
        v1 = v0 + 1.0;
    }
    let span = (x1 - x0).max(y1 - y0);
    {
        let root = BitMapBackend::new(tmp, (920, 780)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (main, bar) = root.split_horizontally(760);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0 - 0.02 * span..x0 + 1.02 * span, y0 - 0.02 * span..y0 + 1.02 * span)
            .map_err(|e| err(e.to_string()))?;
        chart.configure_mesh().disable_mesh().x_desc("x [m]").y_desc("y [m]").draw().map_err(|e| err(e.to_string()))?;
        // Marker size from the plotted density of particles.
        let px = (680.0 / (pts.len() as f64).sqrt()).clamp(1.0, 12.0);
        let r = (0.5 * px).round().max(1.0) as i32;
        let fill = |v: f64| colour((v - v0) / (v1 - v0)).filled();
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| !p.3)
                    .map(|&(x, y, v, _)| EmptyElement::at((x, y)) + Rectangle::new([(-r, -r), (r, r)], fill(v))),
            )
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(pts.iter().filter(|p| p.3).map(|&(x, y, v, _)| Circle::new((x, y), r, fill(v))))
            .map_err(|e| err(e.to_string()))?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(45)
            .y_label_area_size(0)
            .right_y_label_area_size(95)
            .build_cartesian_2d(0.0..1.0, v0..v1)
            .map_err(|e| err(e.to_string()))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(label)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .y_label_formatter(&|v| format!("{v:.3e}"))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let n = 100;
        cb.draw_series((0..n).map(|k| {
            let a = v0 + (v1 - v0) * k as f64 / n as f64;
            let b = v0 + (v1 - v0) * (k + 1) as f64 / n as f64;
            Rectangle::new([(0.0, a), (0.4, b)], colour(k as f64 / n as f64).filled())
        }))
        .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    file.commit(path)
}
