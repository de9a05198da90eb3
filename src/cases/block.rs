//! A D-dimensional copper block on a regular lattice, SPH on one side of a
//! plane and MPM on the other: the fixture of the patch test, the rigid
//! translation test and the step benches, in every dimension.

use crate::cases::bar::{DENSITY, Method, YOUNG};
use crate::error::Error;
use crate::grid::Grid;
use crate::integrate::IntegratorKind;
use crate::kernel::CubicSpline;
use crate::material::LinearElastic;
use crate::math::Vector;
use crate::particles::{Scheme, lattice};
use crate::shape::ShapeFn;
use crate::sim::{Simulation, SimulationBuilder};

/// Poisson's ratio of copper.
pub const POISSON: f64 = 0.3;

/// Copper in the idealisation natural to the dimension: a bar in 1-D, plane
/// strain in 2-D, a solid in 3-D.
pub fn copper<const D: usize>() -> LinearElastic {
    let m = match D {
        1 => LinearElastic::bar(YOUNG),
        2 => LinearElastic::plane_strain(YOUNG, POISSON),
        _ => LinearElastic::solid(YOUNG, POISSON),
    };
    m.expect("copper constants are valid")
}

/// Geometry of a block.
#[derive(Clone, Copy, Debug)]
pub struct BlockSpec {
    /// Edge length of the cubic block (m).
    pub size: f64,
    /// Cell width = SPH support (m).
    pub cell: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Plane x₀ = interface: SPH below, MPM above (for [`Method::Coupled`]).
    pub interface: f64,
    /// Grid padding around the block, in cells.
    pub padding: f64,
}

impl BlockSpec {
    /// A block of `cells` cells per edge, two particles per cell and axis, the
    /// interface in the middle, one cell of padding.
    pub fn cells(cells: usize) -> Self {
        let cell = 0.1;
        let size = cells as f64 * cell;
        Self { size, cell, spacing: 0.5 * cell, interface: 0.5 * size, padding: 1.0 }
    }
}

/// A builder holding the block, before boundary conditions and effects.
pub fn builder<const D: usize, S: ShapeFn<D>>(
    spec: &BlockSpec,
    method: Method,
    shape: S,
) -> Result<SimulationBuilder<D, CubicSpline, S>, Error> {
    let interface = spec.interface;
    let b = builder_with(spec, shape, move |x: &Vector<D>| match method {
        Method::Sph => Scheme::Sph,
        Method::Mpm => Scheme::Mpm,
        Method::Coupled if x[0] < interface => Scheme::Sph,
        Method::Coupled => Scheme::Mpm,
    })?;
    Ok(b.coupling_pass(crate::cases::bar::standard_coupling(method)))
}

/// A builder holding the block with schemes assigned by `scheme_at`.
pub fn builder_with<const D: usize, S: ShapeFn<D>>(
    spec: &BlockSpec,
    shape: S,
    scheme_at: impl Fn(&Vector<D>) -> Scheme,
) -> Result<SimulationBuilder<D, CubicSpline, S>, Error> {
    let pad = spec.padding * spec.cell;
    let grid = Grid::covering(Vector::repeat(-pad), Vector::repeat(spec.size + pad), spec.cell)?;
    let mut b = SimulationBuilder::new(grid, CubicSpline, shape);
    let pts = lattice(Vector::repeat(0.0), Vector::repeat(spec.size), spec.spacing);
    b.body(&pts, spec.spacing, DENSITY, copper::<D>(), scheme_at)?;
    Ok(b)
}

/// A free block with the given integrator at Courant number 0.1.
pub fn free<const D: usize, S: ShapeFn<D>>(
    spec: &BlockSpec,
    method: Method,
    shape: S,
    integrator: IntegratorKind,
) -> Result<Simulation<D, CubicSpline, S>, Error>
where
    nalgebra::Const<D>: crate::math::Dim<D>,
{
    builder(spec, method, shape)?.build(integrator, 0.1)
}
