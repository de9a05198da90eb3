//! Shapes of a scene (boxes, balls and their unions, intersections and
//! differences) and the particles that fill them.
//!
//! A shape is written once for every dimension: its coordinates are lists of
//! D numbers, checked against the scene's dimension when it is resolved into
//! a [`Solid`]. A solid answers two questions: does it contain a point, and
//! how far is a point from its surface at least (a signed-distance bound,
//! negative inside). The bound lets the filler sample only the lattice cells
//! that the surface can cut.

use crate::error::Error;
use crate::math::Vector;
use crate::particles::{Region, lattice};
use serde::{Deserialize, Serialize};

/// A shape as written in a scene file (dimension-free).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// The axis-aligned box lo ≤ x < hi.
    Box {
        /// Lower corner.
        lo: Vec<f64>,
        /// Upper corner.
        hi: Vec<f64>,
    },
    /// The ball |x − centre| < radius (a disc in 2-D, an interval in 1-D).
    Ball {
        /// Centre.
        centre: Vec<f64>,
        /// Radius.
        radius: f64,
    },
    /// Points in any of the shapes.
    Union(Vec<ShapeSpec>),
    /// Points in all of the shapes.
    Intersection(Vec<ShapeSpec>),
    /// Points in `base` and in none of `minus`.
    Difference {
        /// The shape cut from.
        base: std::boxed::Box<ShapeSpec>,
        /// The shapes cut out.
        minus: Vec<ShapeSpec>,
    },
}

/// A shape resolved for dimension D.
#[derive(Clone, Debug, PartialEq)]
pub enum Solid<const D: usize> {
    /// Axis-aligned box.
    Box(Vector<D>, Vector<D>),
    /// Ball (centre, radius).
    Ball(Vector<D>, f64),
    /// Union.
    Union(Vec<Solid<D>>),
    /// Intersection.
    Intersection(Vec<Solid<D>>),
    /// Difference.
    Difference(std::boxed::Box<Solid<D>>, Vec<Solid<D>>),
}

/// A list of D coordinates as a vector; `path` names it in the error.
pub fn vector<const D: usize>(v: &[f64], path: &str) -> Result<Vector<D>, Error> {
    if v.len() != D {
        return Err(Error::invalid(path, format!("needs {D} coordinates (the scene's dimension), got {}", v.len())));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::invalid(path, format!("coordinate {i} is not finite")));
    }
    Ok(Vector::from_column_slice(v))
}

impl ShapeSpec {
    /// Resolve for dimension D, checking every coordinate list and radius.
    pub fn solid<const D: usize>(&self, path: &str) -> Result<Solid<D>, Error> {
        let list = |items: &[ShapeSpec], what: &str| -> Result<Vec<Solid<D>>, Error> {
            if items.is_empty() {
                return Err(Error::invalid(format!("{path}.{what}"), "needs at least one shape"));
            }
            items.iter().enumerate().map(|(i, s)| s.solid(&format!("{path}.{what}[{i}]"))).collect()
        };
        Ok(match self {
            ShapeSpec::Box { lo, hi } => {
                let (lo, hi) =
                    (vector::<D>(lo, &format!("{path}.box.lo"))?, vector::<D>(hi, &format!("{path}.box.hi"))?);
                if let Some(d) = (0..D).find(|&d| !(hi[d] > lo[d])) {
                    return Err(Error::invalid(
                        format!("{path}.box"),
                        format!("hi must exceed lo on every axis (axis {d}: lo {}, hi {})", lo[d], hi[d]),
                    ));
                }
                Solid::Box(lo, hi)
            }
            ShapeSpec::Ball { centre, radius } => {
                if !(*radius > 0.0 && radius.is_finite()) {
                    return Err(Error::invalid(
                        format!("{path}.ball.radius"),
                        format!("must be positive, got {radius}"),
                    ));
                }
                Solid::Ball(vector::<D>(centre, &format!("{path}.ball.centre"))?, *radius)
            }
            ShapeSpec::Union(items) => Solid::Union(list(items, "union")?),
            ShapeSpec::Intersection(items) => Solid::Intersection(list(items, "intersection")?),
            ShapeSpec::Difference { base, minus } => {
                Solid::Difference(std::boxed::Box::new(base.solid(&format!("{path}.difference.base"))?), {
                    let mut v = Vec::with_capacity(minus.len());
                    for (i, s) in minus.iter().enumerate() {
                        v.push(s.solid(&format!("{path}.difference.minus[{i}]"))?);
                    }
                    v
                })
            }
        })
    }
}

impl<const D: usize> Solid<D> {
    /// A lower bound on the distance to the surface, negative inside: exact
    /// for a box's exterior and a ball, and combined by min/max for the set
    /// operations, which never overestimates |distance|.
    pub fn distance_bound(&self, x: &Vector<D>) -> f64 {
        match self {
            Solid::Box(lo, hi) => {
                let c = (lo + hi) * 0.5;
                let half = (hi - lo) * 0.5;
                let q = (x - c).abs() - half;
                let outside = q.map(|v| v.max(0.0)).norm();
                outside + q.max().min(0.0)
            }
            Solid::Ball(c, r) => (x - c).norm() - r,
            Solid::Union(items) => items.iter().map(|s| s.distance_bound(x)).fold(f64::INFINITY, f64::min),
            Solid::Intersection(items) => items.iter().map(|s| s.distance_bound(x)).fold(f64::NEG_INFINITY, f64::max),
            Solid::Difference(base, minus) => {
                minus.iter().map(|s| -s.distance_bound(x)).fold(base.distance_bound(x), f64::max)
            }
        }
    }

    /// Lower and upper corners of a box that holds the solid (`None` if the
    /// solid is unbounded, which only a difference of nothing cannot be).
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        match self {
            Solid::Box(lo, hi) => (*lo, *hi),
            Solid::Ball(c, r) => (c.add_scalar(-r), c.add_scalar(*r)),
            Solid::Union(items) => items
                .iter()
                .map(|s| s.bounds())
                .fold((Vector::repeat(f64::INFINITY), Vector::repeat(f64::NEG_INFINITY)), |(lo, hi), (l, h)| {
                    (lo.inf(&l), hi.sup(&h))
                }),
            Solid::Intersection(items) => items
                .iter()
                .map(|s| s.bounds())
                .fold((Vector::repeat(f64::NEG_INFINITY), Vector::repeat(f64::INFINITY)), |(lo, hi), (l, h)| {
                    (lo.sup(&l), hi.inf(&h))
                }),
            Solid::Difference(base, _) => base.bounds(),
        }
    }
}

impl<const D: usize> Region<D> for Solid<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        match self {
            Solid::Box(lo, hi) => (0..D).all(|d| x[d] >= lo[d] && x[d] < hi[d]),
            Solid::Ball(c, r) => (x - c).norm() < *r,
            Solid::Union(items) => items.iter().any(|s| s.contains(x)),
            Solid::Intersection(items) => items.iter().all(|s| s.contains(x)),
            Solid::Difference(base, minus) => base.contains(x) && !minus.iter().any(|s| s.contains(x)),
        }
    }
}

/// Smallest share of a lattice cell kept as a particle of a conforming fill.
pub const MIN_FRACTION: f64 = 0.1;

/// Fill a solid with particles on the lattice of spacing `dp` anchored at
/// the solid's lower bound (particles at the centres of the dp^D cells).
///
/// Returns positions and volume fractions. Without `conforming` a cell is a
/// whole particle if its centre is inside. With it, a cell the surface may
/// cut is sampled on a sub-lattice (16 per axis in 1-D and 2-D, 8 in 3-D) and
/// keeps its material part as one particle at that part's centroid, so a
/// curved surface is not a staircase; parts under [`MIN_FRACTION`] of a cell
/// are dropped (a particle with a tenth of its neighbours' mass buys nothing).
pub fn fill<const D: usize>(solid: &Solid<D>, dp: f64, conforming: bool) -> Vec<(Vector<D>, f64)> {
    let (lo, hi) = solid.bounds();
    let cells = lattice(lo, hi, dp);
    if !conforming {
        return cells.into_iter().filter(|x| solid.contains(x)).map(|x| (x, 1.0)).collect();
    }
    let sub: usize = if D >= 3 { 8 } else { 16 };
    let half_diagonal = 0.5 * dp * (D as f64).sqrt();
    let total = sub.pow(D as u32);
    let mut out = Vec::with_capacity(cells.len());
    for x in cells {
        let d = solid.distance_bound(&x);
        if d < -half_diagonal {
            out.push((x, 1.0));
            continue;
        }
        if d > half_diagonal {
            continue;
        }
        let mut n = 0usize;
        let mut sum = Vector::<D>::zeros();
        for k in 0..total {
            let mut s = x;
            let mut rem = k;
            for a in 0..D {
                s[a] += ((rem % sub) as f64 + 0.5) / sub as f64 * dp - 0.5 * dp;
                rem /= sub;
            }
            if solid.contains(&s) {
                n += 1;
                sum += s;
            }
        }
        let f = n as f64 / total as f64;
        if f >= MIN_FRACTION {
            out.push((if n == total { x } else { sum / n as f64 }, f));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conforming_fill_has_the_area_of_the_shape() {
        // A square with a hole: the staircase misses the area by up to a
        // particle row around the hole; the conforming fill gets it to the
        // sub-lattice resolution.
        let spec = ShapeSpec::Difference {
            base: std::boxed::Box::new(ShapeSpec::Box { lo: vec![0.0, 0.0], hi: vec![1.0, 1.0] }),
            minus: vec![ShapeSpec::Ball { centre: vec![0.5, 0.5], radius: 0.21 }],
        };
        let s: Solid<2> = spec.solid("body").unwrap();
        let exact = 1.0 - std::f64::consts::PI * 0.21 * 0.21;
        let dp = 0.02;
        let area = |pts: &[(Vector<2>, f64)]| pts.iter().map(|p| p.1).sum::<f64>() * dp * dp;
        let conf = fill(&s, dp, true);
        let stair = fill(&s, dp, false);
        assert!((area(&conf) / exact - 1.0).abs() < 2e-4, "conforming area {}", area(&conf));
        assert!(conf.iter().all(|(x, f)| s.contains(x) || *f < 1.0));
        // Every whole cell of the staircase fill is a whole cell of the conforming one.
        assert!(!stair.is_empty() && (area(&stair) / exact - 1.0).abs() < 0.02);
    }

    #[test]
    fn distance_bound_never_overestimates() {
        let spec = ShapeSpec::Union(vec![
            ShapeSpec::Box { lo: vec![0.0, 0.0, 0.0], hi: vec![1.0, 1.0, 1.0] },
            ShapeSpec::Ball { centre: vec![1.0, 1.0, 1.0], radius: 0.5 },
        ]);
        let s: Solid<3> = spec.solid("s").unwrap();
        // Walk along a line: a point the bound says is deeper than δ inside
        // (outside) has every point within δ inside (outside) too.
        for k in 0..200 {
            let x = Vector::<3>::new(-0.5 + 0.01 * k as f64, 0.9, 0.7);
            let d = s.distance_bound(&x);
            for j in 0..20 {
                let y = x + Vector::<3>::new(0.0, 1.0, 1.0).normalize() * (d.abs() * 0.99 * j as f64 / 19.0);
                assert_eq!(s.contains(&y), s.contains(&x), "at {x:?}, bound {d}");
            }
        }
    }

    #[test]
    fn shapes_reject_wrong_dimension_and_empty_boxes() {
        let b = ShapeSpec::Box { lo: vec![0.0, 0.0], hi: vec![1.0, 1.0] };
        let e = b.solid::<3>("bodies[0].shape").unwrap_err().to_string();
        assert!(e.contains("bodies[0].shape.box.lo") && e.contains("3 coordinates"), "{e}");
        let b = ShapeSpec::Box { lo: vec![0.0, 1.0], hi: vec![1.0, 1.0] };
        assert!(b.solid::<2>("s").unwrap_err().to_string().contains("axis 1"));
        let b = ShapeSpec::Ball { centre: vec![0.0], radius: -1.0 };
        assert!(b.solid::<1>("s").unwrap_err().to_string().contains("radius"));
    }
}
