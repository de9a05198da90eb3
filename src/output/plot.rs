//! PNG line and scatter plots (plotters, with an embedded font).

use super::Error;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A line through the points.
    Line,
    /// Filled circles.
    Dots,
    /// Hollow squares.
    Squares,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// Colour index into a fixed palette.
    pub color: usize,
}

/// A 2-D line or scatter plot.
#[derive(Clone, Debug, Default)]
pub struct Plot {
    /// Caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Series, drawn in order.
    pub series: Vec<Series>,
    /// Logarithmic y axis.
    pub log_y: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 0, 0),
    RGBColor(26, 133, 55),
    RGBColor(150, 80, 180),
    RGBColor(230, 150, 0),
];

static FONT: Once = Once::new();

/// Tick label: plain decimals for ordinary ranges, scientific for tiny or huge
/// ones, with enough digits to tell neighbouring ticks apart.
fn tick(v: f64, span: f64) -> String {
    let span = span.abs().max(f64::MIN_POSITIVE);
    if v == 0.0 {
        return "0".into();
    }
    let sig = ((v.abs() / span).log10().ceil() as i32 + 1).clamp(2, 12) as usize;
    if !(1e-2..1e4).contains(&v.abs()) || sig > 6 {
        format!("{:.*e}", sig - 1, v)
    } else {
        let decimals = (-(span / 10.0).log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    }
}

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans (free licence, assets/DejaVuSans.LICENSE): embedded so plots
        // need no system font library.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        );
    });
}

impl Plot {
    /// A plot with a title and axis labels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), ..Default::default() }
    }

    /// Add a series.
    pub fn with(mut self, label: &str, points: Vec<(f64, f64)>, style: Style, color: usize) -> Self {
        self.series.push(Series { label: label.into(), points, style, color });
        self
    }

    fn range(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() && (!self.log_y || y > 0.0) {
                    xr = (xr.0.min(x), xr.1.max(x));
                    yr = (yr.0.min(y), yr.1.max(y));
                }
            }
        }
        if !xr.0.is_finite() {
            xr = (0.0, 1.0);
            yr = (if self.log_y { 1e-3 } else { 0.0 }, 1.0);
        }
        let pad = |r: (f64, f64)| {
            let w = (r.1 - r.0).abs().max(1e-12 * r.0.abs().max(1e-300));
            (r.0 - 0.05 * w, r.1 + 0.05 * w)
        };
        let yr = if self.log_y { (yr.0 / 2.0, yr.1 * 2.0) } else { pad(yr) };
        (pad(xr), yr)
    }

    /// Draw to a PNG file (written atomically).
    pub fn draw(&self, path: &Path) -> Result<(), Error> {
        register_font();
        let file = super::TempFile::new(path)?;
        let tmp = file.path();
        let err = |e: String| Error::Plot { path: path.to_path_buf(), reason: e };
        {
            let root = BitMapBackend::new(tmp, (900, 600)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
            let ((x0, x1), (y0, y1)) = self.range();
            let mut b = ChartBuilder::on(&root);
            b.caption(&self.title, ("sans-serif", 22)).margin(12).x_label_area_size(45).y_label_area_size(100);
            macro_rules! body {
                ($chart:expr) => {{
                    let mut chart = $chart;
                    chart
                        .configure_mesh()
                        .x_label_formatter(&|v| tick(*v, x1 - x0))
                        .y_label_formatter(&|v| tick(*v, y1 - y0))
                        .x_desc(self.x_label.as_str())
                        .y_desc(self.y_label.as_str())
                        .label_style(("sans-serif", 15))
                        .draw()
                        .map_err(|e| err(e.to_string()))?;
                    for s in &self.series {
                        let c = PALETTE[s.color % PALETTE.len()];
                        let pts = s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite());
                        let anno = match s.style {
                            Style::Line => chart
                                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                                .map_err(|e| err(e.to_string()))?,
                            Style::Dots => chart
                                .draw_series(pts.map(|p| Circle::new(p, 4, c.filled())))
                                .map_err(|e| err(e.to_string()))?,
                            Style::Squares => chart
                                .draw_series(pts.map(|(x, y)| {
                                    EmptyElement::at((x, y)) + Rectangle::new([(-5, -5), (5, 5)], c.stroke_width(2))
                                }))
                                .map_err(|e| err(e.to_string()))?,
                        };
                        anno.label(s.label.as_str())
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
                    }
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font(("sans-serif", 15))
                        .draw()
                        .map_err(|e| err(e.to_string()))?;
                }};
            }
            if self.log_y {
                body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| err(e.to_string()))?);
            } else {
                body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| err(e.to_string()))?);
            }
            root.present().map_err(|e| err(e.to_string()))?;
        }
        file.commit(path)
    }
}
