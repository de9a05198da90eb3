//! How SPH particles and material points see each other: coupling strategies.
//!
//! Every particle carries the full state; a coupling decides which operator
//! reads which particle. The solver asks the strategy two questions:
//! which particles contribute to the grid sums, and whether SPH neighbour sums
//! include material points. Each particle is then advanced by its own scheme
//! only.

use crate::particles::Scheme;

/// A coupling strategy between the SPH and MPM regions.
pub trait Coupling: Send + Sync {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Whether a particle of `scheme` contributes mass, momentum and internal
    /// force to the grid, given whether its stencil touches a node that some
    /// material point activates.
    fn scatters(&self, scheme: Scheme, touches_active_node: bool) -> bool;
    /// Whether SPH neighbour sums include material points.
    fn sph_sees_points(&self) -> bool;
}

/// The coupling of Raymond, Jones & Williams (2016), as the paper describes it.
///
/// - SPH particles inside the support of an active grid node (one touched by a
///   material point) add to that node's mass, momentum and internal force, so
///   the nodes at the edge of the MPM region are complete;
/// - material points inside an SPH particle's support are ordinary neighbours;
/// - with h equal to the cell width, both reaches are one cell: the transition
///   band is one cell wide.
///
/// Statically exact (a uniform stress gives no force, a linear velocity a
/// uniform strain rate), but one-way reads across the band are not the adjoint
/// of each other, so energy and momentum are not conserved (physics reference §5.1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Paper;

impl Coupling for Paper {
    fn name(&self) -> &'static str {
        "paper"
    }
    fn scatters(&self, scheme: Scheme, touches_active_node: bool) -> bool {
        scheme == Scheme::Mpm || touches_active_node
    }
    fn sph_sees_points(&self) -> bool {
        true
    }
}

/// No coupling: the regions ignore each other (each sees a free surface).
/// Useful only as a reference for what the coupling buys.
#[derive(Clone, Copy, Debug, Default)]
pub struct Uncoupled;

impl Coupling for Uncoupled {
    fn name(&self) -> &'static str {
        "uncoupled"
    }
    fn scatters(&self, scheme: Scheme, _: bool) -> bool {
        scheme == Scheme::Mpm
    }
    fn sph_sees_points(&self) -> bool {
        false
    }
}
