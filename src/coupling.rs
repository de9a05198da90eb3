//! How SPH particles and material points see each other: coupling strategies.
//!
//! Every particle carries the full state; a coupling decides which operator
//! reads which particle. Two families exist:
//!
//! - **one-way** couplings (the paper's): each particle is advanced by its own
//!   scheme, reading the other scheme's particles; the solver asks which
//!   particles contribute to the grid sums and whether SPH sums include
//!   material points;
//! - **adjoint** couplings ([`AdjointForm`]): one strain-rate operator B for all
//!   particles, ε̇ = B v, each particle's row a blend α·(SPH row) + (1 − α)·(MPM
//!   row), and forces that are its exact adjoint, F = −Bᵀ(Vσ). Then the stress
//!   power equals the work of the forces and pair forces balance, so energy and
//!   momentum are conserved; the remaining question is static consistency,
//!   which [`Consistent`] settles with a band correction.

use crate::particles::Scheme;

/// A coupling strategy between the SPH and MPM regions.
pub trait Coupling: Send + Sync {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// One-way couplings: whether a particle of `scheme` contributes mass,
    /// momentum and internal force to the grid, given whether its stencil
    /// touches a node that some material point activates. The default is the
    /// paper's rule. (Adjoint couplings have their own fixed rule: every
    /// particle touching an active node scatters and receives.)
    fn scatters(&self, scheme: Scheme, touches_active_node: bool) -> bool {
        scheme == Scheme::Mpm || touches_active_node
    }
    /// One-way couplings: whether SPH neighbour sums include material points
    /// (default: yes, the paper's rule).
    fn sph_sees_points(&self) -> bool {
        true
    }
    /// `Some` for an adjoint coupling: how its operator is built.
    fn adjoint(&self) -> Option<AdjointForm> {
        None
    }
}

/// How an adjoint coupling builds its strain-rate operator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdjointForm {
    /// Width of the linear SPH→MPM blend of α, in cells, centred on the
    /// interface; 0 for a sharp switch.
    pub blend_cells: f64,
    /// Use the kernel-gradient-corrected SPH gradient (Randles–Libersky):
    /// Lₐ = [Σ V (v_b − vₐ) ⊗ ∇W] Mₐ⁻¹ with Mₐ = Σ V (x_b − xₐ) ⊗ ∇W, exact for
    /// linear fields in every dimension and at free surfaces.
    pub corrected_gradient: bool,
    /// Add the band correction: a fixed sparse operator δB, computed from the
    /// initial configuration, that makes the coupled operator reproduce linear
    /// fields and obey the discrete divergence theorem Σₚ Vₚ Bₚq = 0 at every
    /// interior particle of the band.
    pub band_correction: bool,
    /// SPH rows see every neighbour at the velocity it moves with, dx/dt =
    /// α v + (1 − α) v̂ with v̂ = Σᵢ Sᵢ vᵢ the grid velocity at the point, instead
    /// of its own velocity. A material point's own velocity carries components
    /// the grid cannot see (MPM's null space: they strain nothing and move
    /// nothing); read by SPH rows they give those components a stiffness only
    /// the band has, a soft mode that lets the band drift under a stress
    /// gradient. Seen through the grid, the null space stays null; the forces,
    /// the adjoint, reach material points through the grid.
    pub grid_kinematics: bool,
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

/// The one-cell linear blend (physics reference §5.1): α = 1 in SPH, 0 in MPM,
/// linear across one cell centred on the interface; SPH rows use the adjoint
/// weights m_b/ρₐ; forces are the exact adjoint. Conserves energy and momentum,
/// but leaves ghost forces in the band (a uniform stress is not in equilibrium
/// there).
#[derive(Clone, Copy, Debug, Default)]
pub struct Blended;

impl Coupling for Blended {
    fn name(&self) -> &'static str {
        "blended"
    }
    fn adjoint(&self) -> Option<AdjointForm> {
        Some(AdjointForm {
            blend_cells: 1.0,
            corrected_gradient: false,
            band_correction: false,
            grid_kinematics: false,
        })
    }
}

/// Conservative and consistent: the sharp adjoint coupling (each particle's
/// row from its own scheme, forces the exact adjoint) with corrected SPH
/// gradients, grid kinematics and the band correction, so that it conserves
/// energy and momentum *and* passes the patch test (linear velocity → uniform strain rate, uniform
/// stress → no force on any interior particle).
#[derive(Clone, Copy, Debug, Default)]
pub struct Consistent;

impl Coupling for Consistent {
    fn name(&self) -> &'static str {
        "consistent"
    }
    fn adjoint(&self) -> Option<AdjointForm> {
        Some(AdjointForm { blend_cells: 0.0, corrected_gradient: true, band_correction: true, grid_kinematics: true })
    }
}

/// A coupling by name: `paper`, `blended`, `consistent`, `uncoupled`.
pub fn by_name(name: &str) -> Option<Box<dyn Coupling>> {
    match name {
        "paper" => Some(Box::new(Paper)),
        "blended" => Some(Box::new(Blended)),
        "consistent" => Some(Box::new(Consistent)),
        "uncoupled" => Some(Box::new(Uncoupled)),
        _ => None,
    }
}
