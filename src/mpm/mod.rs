//! Explicit MPM rates (paper eqs 3.2–3.10), written as a semi-discrete ODE.
//!
//! Particle-to-grid sums mass Mᵢ = Σ m_p S_ip, momentum pᵢ = Σ m_p v_p S_ip and
//! force fᵢ = −Σ V_p σ_p ∇S_ip + fᵢᵉˣᵗ; nodes with Mᵢ above a small cut-off get
//! aᵢ = fᵢ/Mᵢ and vᵢ = pᵢ/Mᵢ; velocity boundary conditions overwrite nodal
//! components. Grid-to-particle then gives each material point
//! - dv_p/dt = Σ S_ip aᵢ (the FLIP form of eq. 3.8),
//! - L_p = Σ vᵢ ⊗ ∇S_ip (eq. 3.10),
//! - dx_p/dt = Σ S_ip vᵢ: **points move with the grid velocity**, not their own.
//!   A point's own velocity keeps components the grid cannot see (FLIP); moved
//!   by them, points wander a fraction of a cell over long runs and strains
//!   derived from displacements go wrong (physics reference §5.1). The grid
//!   velocity is the one the strain rate was computed from, so position and
//!   strain stay consistent.
//!
//! The nodal solve between P2G and G2P is a rule ([`NodalVelocities`], in
//! [`nodal`]): the mass-weighted mean or the least-squares fit. This module is
//! the pass around it: stencils, binning, P2G, G2P and forces routed through
//! the grid with the rule's adjoint.
//!
//! Writing MPM as rates lets every integrator (predictor–corrector, leapfrog)
//! advance MPM, SPH and coupled runs with one time discretisation. Sums over
//! particles are formed in one fixed order (see [`scatter`]), so they
//! do not depend on threads.

pub mod affine;
pub mod bulk_viscosity;
pub mod least_squares;
pub mod nodal;
pub mod scatter;

pub use affine::VelocityTransfer;
pub use bulk_viscosity::BulkViscosity;
pub use least_squares::LeastSquares;
pub use nodal::{MassWeighted, NodalRule, NodalVelocities, Transfer};

use crate::bc::Ramp;
use crate::grid::Grid;
use crate::math::{Matrix, Vector};
use crate::shape::{ShapeFn, Stencil, node_range};
use rayon::prelude::*;
use scatter::Bins;

/// A prescribed component of nodal velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeVelocity {
    /// Node indices.
    pub nodes: Vec<usize>,
    /// Velocity component that is prescribed.
    pub axis: usize,
    /// Prescribed value (m/s) at full ramp.
    pub value: f64,
    /// Time factor of the value ([`Ramp::over`]`(0.0)` for a constant).
    pub ramp: Ramp,
}

impl NodeVelocity {
    /// A constant prescribed component.
    pub fn constant(nodes: Vec<usize>, axis: usize, value: f64) -> Self {
        Self { nodes, axis, value, ramp: Ramp::over(0.0) }
    }
}

/// Nodal fields, reset at every rate evaluation.
#[derive(Clone, Debug, Default)]
pub struct GridState<const D: usize> {
    /// Nodal mass.
    pub mass: Vec<f64>,
    /// Nodal momentum.
    pub momentum: Vec<Vector<D>>,
    /// Nodal force.
    pub force: Vec<Vector<D>>,
    /// Nodal velocity (after boundary conditions).
    pub velocity: Vec<Vector<D>>,
    /// Nodal acceleration (after boundary conditions).
    pub accel: Vec<Vector<D>>,
    /// Nodes touched by a material point.
    pub active: Vec<bool>,
    /// The particles binned for the parallel sums (see [`scatter`]).
    bins: Bins<D>,
    sum_patches: Vec<Vec<NodeSums<D>>>,
    weight_patches: Vec<Vec<f64>>,
    weights: Vec<f64>,
    vector_patches: Vec<Vec<Vector<D>>>,
}

/// What P2G adds into a node: mass, momentum, force.
#[derive(Clone, Copy, Debug)]
struct NodeSums<const D: usize> {
    mass: f64,
    momentum: Vector<D>,
    force: Vector<D>,
}

impl<const D: usize> Default for NodeSums<D> {
    fn default() -> Self {
        Self { mass: 0.0, momentum: Vector::zeros(), force: Vector::zeros() }
    }
}

impl<const D: usize> std::ops::AddAssign for NodeSums<D> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.mass += o.mass;
        self.momentum += o.momentum;
        self.force += o.force;
    }
}

impl<const D: usize> GridState<D> {
    /// Zero the sums (mass, momentum, force) and the active marks for `n`
    /// nodes. The velocities and accelerations are only sized: the nodal
    /// rule's [`NodalVelocities::solve`] writes every node's.
    pub fn reset(&mut self, n: usize) {
        self.mass.clear();
        self.mass.resize(n, 0.0);
        self.momentum.clear();
        self.momentum.resize(n, Vector::zeros());
        self.force.clear();
        self.force.resize(n, Vector::zeros());
        self.velocity.resize(n, Vector::zeros());
        self.accel.resize(n, Vector::zeros());
        self.active.clear();
        self.active.resize(n, false);
    }

    /// The particles as binned by [`GridState::bin`].
    pub fn bins(&self) -> &Bins<D> {
        &self.bins
    }

    /// Bin the particles at `x` for the sums of this evaluation, in id
    /// order (`by_id` as [`crate::particles::Particles::by_id`] gives it;
    /// call after [`GridState::reset`], before [`mark_active`], [`p2g`] and
    /// [`route`]).
    pub fn bin(&mut self, grid: &Grid<D>, x: &[Vector<D>], by_id: Option<&[u32]>) {
        self.bins.build(grid, x, by_id);
    }
}

/// Compute stencils of the flagged particles (in parallel). Returns the first
/// flagged particle in `must_be_complete` whose support leaves the grid.
pub fn stencils<const D: usize, S: ShapeFn<D>>(
    shape: &S,
    grid: &Grid<D>,
    x: &[Vector<D>],
    half_size: &[Vector<D>],
    wanted: &[bool],
    must_be_complete: &[bool],
    out: &mut [Stencil<D>],
) -> Option<usize> {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAR_MIN_LEN)
        .map(|(p, st)| {
            if !wanted[p] {
                st.clear();
                return None;
            }
            let complete = shape.stencil(grid, &x[p], &half_size[p], st);
            (!complete && must_be_complete[p]).then_some(p)
        })
        .reduce(|| None, |a, b| a.min(b).or(a).or(b))
}

/// Stencils of the `candidates` whose support may reach an active node; the
/// other candidates get empty stencils and non-candidates are left as they
/// are. A box test on node indices comes first, so a candidate far from every
/// active node costs a few integer operations instead of its weights. The
/// box holds every node of the stencil, so a candidate that does touch an
/// active node with non-zero weight always gets its stencil
/// ([`touches_active`] then decides).
pub fn stencils_near_active<const D: usize, S: ShapeFn<D>>(
    shape: &S,
    grid: &Grid<D>,
    state: &GridState<D>,
    x: &[Vector<D>],
    half_size: &[Vector<D>],
    candidates: &[bool],
    out: &mut [Stencil<D>],
) {
    let active = &state.active;
    out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, st)| {
        if !candidates[p] {
            return;
        }
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for d in 0..D {
            let (a, b) = node_range(grid, d, x[p][d], shape.radius(grid.dx, half_size[p][d]));
            lo[d] = a.clamp(0, grid.dims[d] as i64) as usize;
            hi[d] = b.clamp(0, grid.dims[d] as i64) as usize;
        }
        if box_has_active(grid, active, lo, hi) {
            shape.stencil(grid, &x[p], &half_size[p], st);
        } else {
            st.clear();
        }
    });
}

/// True if a node of the box `lo..hi` (per axis, end exclusive) is active.
fn box_has_active<const D: usize>(grid: &Grid<D>, active: &[bool], lo: [usize; D], hi: [usize; D]) -> bool {
    if (0..D).any(|d| lo[d] >= hi[d]) {
        return false;
    }
    let mut m = lo;
    loop {
        if active[grid.index(m)] {
            return true;
        }
        // Odometer over the box, the first axis fastest.
        let mut d = 0;
        loop {
            m[d] += 1;
            if m[d] < hi[d] {
                break;
            }
            m[d] = lo[d];
            d += 1;
            if d == D {
                return false;
            }
        }
    }
}

/// Mark the nodes the given particles touch with a non-zero weight.
pub fn mark_active<const D: usize>(grid: &mut GridState<D>, stencils: &[Stencil<D>], who: &[bool]) {
    let GridState { bins, weight_patches, weights, active, .. } = grid;
    weights.clear();
    weights.resize(active.len(), 0.0);
    // Weights are never negative: a node is touched iff its weight sum is positive.
    bins.scatter(0.0, stencils, weight_patches, weights, |p| who[p].then_some(()), |_, w, _| w);
    active.par_iter_mut().zip(&*weights).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &w)| *a |= w > 0.0);
}

/// True if a stencil touches an active node with non-zero weight.
pub fn touches_active<const D: usize>(grid: &GridState<D>, st: &Stencil<D>) -> bool {
    let mut touches = false;
    st.for_each(|n, w, _| touches |= w > 0.0 && grid.active[n]);
    touches
}

/// [`touches_active`] for a particle that did (`marked`) or did not take
/// part in [`mark_active`]: one that did touches an active node iff its
/// stencil has a positive weight ([`Stencil::has_weight`], no node read).
pub fn touches_active_as<const D: usize>(grid: &GridState<D>, st: &Stencil<D>, marked: bool) -> bool {
    if marked { st.has_weight() } else { touches_active(grid, st) }
}

/// Inputs of particle-to-grid.
pub struct P2gInput<'a, const D: usize> {
    /// Velocities.
    pub v: &'a [Vector<D>],
    /// Current volumes.
    pub volume: &'a [f64],
    /// Stresses.
    pub stress: &'a [Matrix<D>],
    /// Masses.
    pub mass: &'a [f64],
    /// Which particles scatter.
    pub scatter: &'a [bool],
    /// Stencils.
    pub stencils: &'a [Stencil<D>],
    /// Uniform body acceleration (gravity), if any.
    pub body_accel: Option<Vector<D>>,
    /// Share of each particle's stress and body force carried by the grid
    /// (1 − α in a blended coupling); `None` means all of it.
    pub grid_share: Option<&'a [f64]>,
    /// The affine part of the momentum (APIC, see [`affine`]); `None` for
    /// FLIP.
    pub affine: Option<affine::AffineInput<'a, D>>,
}

/// Particle-to-grid (eqs 3.2–3.5, internal and body forces), added to the
/// nodal sums (in parallel, in an order independent of threads).
pub fn p2g<const D: usize>(grid: &mut GridState<D>, inp: &P2gInput<'_, D>) {
    let sums = |p: usize| {
        if !inp.scatter[p] {
            return None;
        }
        let m = inp.mass[p];
        let share = inp.grid_share.map_or(1.0, |s| s[p]);
        let body = inp.body_accel.map_or(Vector::zeros(), |b| b * (m * share));
        Some((m, inp.v[p] * m, inp.stress[p] * (inp.volume[p] * share), body))
    };
    match inp.affine {
        None => p2g_with(grid, inp, sums, |&(m, mv, vs, body), w, g, _| NodeSums {
            mass: m * w,
            momentum: mv * w,
            force: body * w - vs * g,
        }),
        Some(af) => p2g_with(
            grid,
            inp,
            |p| sums(p).map(|s| (s, af.moments[p] * (s.0 * af.inv_inertia), af.x[p])),
            // mₚ (vₚ + Cₚ (xᵢ − xₚ)) with Cₚ = Bₚ Dₚ⁻¹.
            |&((m, mv, vs, body), mc, xp), w, g, k| NodeSums {
                mass: m * w,
                momentum: (mv + mc * (af.grid.node_at(k) - xp)) * w,
                force: body * w - vs * g,
            },
        ),
    }
}

/// [`p2g`] with its per-particle data and per-node sums.
fn p2g_with<const D: usize, Q>(
    grid: &mut GridState<D>,
    inp: &P2gInput<'_, D>,
    particle: impl Fn(usize) -> Option<Q> + Sync,
    node: impl Fn(&Q, f64, &Vector<D>, [usize; D]) -> NodeSums<D> + Sync,
) {
    let GridState { bins, sum_patches, mass, momentum, force, .. } = grid;
    bins.scatter_with(
        NodeSums::default(),
        inp.stencils,
        sum_patches,
        particle,
        node,
        // Straight into the nodal arrays: no array of sums in between.
        |g, row| {
            let n = row.len();
            let (m, p, f) = (&mut mass[g..g + n], &mut momentum[g..g + n], &mut force[g..g + n]);
            for (k, s) in row.iter().enumerate() {
                m[k] += s.mass;
                p[k] += s.momentum;
                f[k] += s.force;
            }
        },
    );
}

/// Outputs of grid-to-particle (written only for receiving particles).
pub struct G2pOutput<'a, const D: usize> {
    /// dv/dt.
    pub accel: &'a mut [Vector<D>],
    /// dx/dt (grid velocity at the point).
    pub dx: &'a mut [Vector<D>],
    /// Velocity gradient L.
    pub vel_grad: &'a mut [Matrix<D>],
}

/// Grid-to-particle (eqs 3.8–3.10) for the receiving particles, after
/// `rule` solved the nodes: each one's acceleration Σᵢ (the rule's weight)
/// aᵢ, grid velocity Σᵢ S_ip vᵢ and velocity gradient Σᵢ vᵢ ⊗ ∇S_ip.
pub fn g2p<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &R,
    grid: &GridState<D>,
    tr: &Transfer<'_, D>,
    receive: &[bool],
    out: G2pOutput<'_, D>,
) {
    out.accel
        .par_iter_mut()
        .zip(out.dx.par_iter_mut().zip(out.vel_grad.par_iter_mut()))
        .enumerate()
        .with_min_len(crate::PAR_MIN_LEN)
        .for_each(|(p, (a, (u, l)))| {
            if !receive[p] {
                return;
            }
            let mut acc = Vector::<D>::zeros();
            let mut vel = Vector::<D>::zeros();
            let mut grad = Matrix::<D>::zeros();
            tr.stencils[p].for_each_at(|n, w, g, k| {
                acc += grid.accel[n] * rule.weight(tr, p, n, w, k);
                vel += grid.velocity[n] * w;
                grad += grid.velocity[n] * g.transpose();
            });
            *a = acc;
            *u = vel;
            *l = grad;
        });
}

/// The work buffers of [`route`]: nodal forces and accelerations.
#[derive(Clone, Debug, Default)]
pub struct RouteWork<const D: usize> {
    node_force: Vec<Vector<D>>,
    node_accel: Vec<Vector<D>>,
}

/// The grid velocity Σᵢ Sᵢₚ vᵢ at every particle `tr` scatters (into
/// `out`; other entries are left alone), of the nodal velocities `rule`
/// forms from the particle velocities `v`: nodal momentum Σₚ mₚ Sᵢₚ vₚ over
/// the masses P2G left in `grid`, then the rule's solve with its
/// conditions. Leaves `grid`'s momentum and velocities those of `v`.
pub fn read_through_grid<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &mut R,
    grid: &mut GridState<D>,
    tr: &Transfer<'_, D>,
    v: &[Vector<D>],
    mass: &[f64],
    out: &mut [Vector<D>],
) {
    let scatter = tr.scatter;
    grid.momentum.iter_mut().for_each(|m| *m = Vector::zeros());
    let GridState { bins, vector_patches, momentum, .. } = grid;
    bins.scatter(
        Vector::zeros(),
        tr.stencils,
        vector_patches,
        momentum,
        |p| scatter[p].then(|| v[p] * mass[p]),
        |mv, w, _| mv * w,
    );
    rule.solve(grid, tr, v, mass, None);
    let velocity = &grid.velocity;
    out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, u)| {
        if scatter[p] {
            let mut vel = Vector::<D>::zeros();
            tr.stencils[p].for_each(|n, w, _| vel += velocity[n] * w);
            *u = vel;
        }
    });
}

/// Forces `force[p]` on the particles `tr` scatters, passed through the grid
/// as the FLIP transfer passes the internal force: nodal fᵢ = Σₚ Sᵢₚ forceₚ,
/// the node's acceleration by `rule` (the same cut-off and velocity
/// conditions as its solve), and every scattering particle receives Σᵢ (the
/// rule's weight) aᵢ in `accel` (overwritten). This is the adjoint of reading
/// a particle's grid velocity under `rule`. Sums run in the fixed order of
/// [`scatter`], so they do not depend on threads.
pub fn route<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &R,
    grid: &mut GridState<D>,
    tr: &Transfer<'_, D>,
    force: &[Vector<D>],
    work: &mut RouteWork<D>,
    accel: &mut [Vector<D>],
) {
    let scatter = tr.scatter;
    routed_accelerations(rule, grid, tr, work, |p| scatter[p].then(|| force[p]), |f, w, _| f * w);
    let a: &[Vector<D>] = &work.node_accel;
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, acc)| {
        *acc = if scatter[p] { gather(rule, tr, p, a) } else { Vector::zeros() };
    });
}

/// The kick of nodal velocities that material points take whole (the
/// affine transfer): forces `force[p]` on the particles `tr` scatters reach
/// the nodes as in [`route`], and every node's velocity takes
/// vᵢ += Δt (aᵢ + fᵢ/Mᵢ), with aᵢ the acceleration `rule`'s solve left in
/// `grid` (a prescribed component moves at its rate, its routed part is zero).
pub fn kick_nodes<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &R,
    grid: &mut GridState<D>,
    tr: &Transfer<'_, D>,
    force: &[Vector<D>],
    work: &mut RouteWork<D>,
    dt: f64,
) {
    let scatter = tr.scatter;
    routed_accelerations(rule, grid, tr, work, |p| scatter[p].then(|| force[p]), |f, w, _| f * w);
    let (accel, routed) = (&grid.accel, &work.node_accel);
    grid.velocity.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(n, v)| {
        *v += (accel[n] + routed[n]) * dt;
    });
}

/// A pressure qₚ on each particle `tr` scatters, given as `pressure_volume`
/// Vₚ qₚ, passed through the grid as the internal force passes the stress
/// −qₚ I: nodal fᵢ = Σₚ Vₚ qₚ ∇Sᵢₚ, the node's acceleration by `rule` (as
/// in [`route`]), and Σᵢ (the rule's weight) aᵢ added to `accel` of the
/// particles in `receive`. For the mass-weighted rule this is P2G with σₚ −
/// qₚ I in place of σₚ.
pub fn route_pressure<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &R,
    grid: &mut GridState<D>,
    tr: &Transfer<'_, D>,
    pressure_volume: &[f64],
    receive: &[bool],
    work: &mut RouteWork<D>,
    accel: &mut [Vector<D>],
) {
    let scatter = tr.scatter;
    let pv = pressure_volume;
    routed_accelerations(rule, grid, tr, work, |p| (scatter[p] && pv[p] != 0.0).then(|| pv[p]), |q, _, g| g * *q);
    let a: &[Vector<D>] = &work.node_accel;
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, acc)| {
        if receive[p] {
            *acc += gather(rule, tr, p, a);
        }
    });
}

/// The nodal forces Σₚ `node`(`particle`(p), Sᵢₚ, ∇Sᵢₚ) into `work`, in the
/// fixed order of [`scatter`], and their nodal accelerations under `rule`.
fn routed_accelerations<const D: usize, R: NodalVelocities<D> + ?Sized, Q>(
    rule: &R,
    grid: &mut GridState<D>,
    tr: &Transfer<'_, D>,
    work: &mut RouteWork<D>,
    particle: impl Fn(usize) -> Option<Q> + Sync,
    node: impl Fn(&Q, f64, &Vector<D>) -> Vector<D> + Sync,
) {
    work.node_force.clear();
    work.node_force.resize(grid.mass.len(), Vector::zeros());
    let GridState { bins, vector_patches, .. } = grid;
    bins.scatter(Vector::zeros(), tr.stencils, vector_patches, &mut work.node_force, particle, node);
    work.node_accel.resize(grid.mass.len(), Vector::zeros());
    nodal::accelerations(&grid.mass, &grid.active, &work.node_force, tr, rule.per_mass(), &mut work.node_accel);
}

/// Σᵢ (the rule's weight) aᵢ over the stencil of particle `p`.
#[inline]
fn gather<const D: usize, R: NodalVelocities<D> + ?Sized>(
    rule: &R,
    tr: &Transfer<'_, D>,
    p: usize,
    a: &[Vector<D>],
) -> Vector<D> {
    let mut acc = Vector::zeros();
    tr.stencils[p].for_each_at(|n, w, _, k| acc += a[n] * rule.weight(tr, p, n, w, k));
    acc
}

#[cfg(test)]
mod tests {
    //! The transfers on their own: P2G conserves mass and momentum and its
    //! internal forces sum to zero, and P2G and G2P are each other's adjoint,
    //! so the stress power −Σₚ Vₚ σₚ : Lₚ equals the work of the nodal forces.

    use super::*;
    use crate::shape::{Gimp, Linear};

    /// A reproducible value in [−1, 1) from an index and a salt.
    fn noise(i: usize, salt: usize) -> f64 {
        let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (salt as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z ^= z >> 31;
        z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 29;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn check<const D: usize, S: ShapeFn<D>>(shape: S) {
        let dx = 0.1;
        let grid = Grid::<D>::covering(Vector::repeat(0.0), Vector::repeat(1.0), dx).unwrap();
        // A jittered lattice of spacing dx/2 well inside the grid.
        let per_axis = 8usize;
        let n = per_axis.pow(D as u32);
        let x: Vec<Vector<D>> = (0..n)
            .map(|p| {
                let mut k = p;
                Vector::from_fn(|d, _| {
                    let i = k % per_axis;
                    k /= per_axis;
                    0.3 + (i as f64 + 0.5 + 0.3 * noise(p, d)) * 0.05
                })
            })
            .collect();
        let half = vec![Vector::<D>::repeat(0.025); n];
        let all = vec![true; n];
        let mut st = vec![Stencil::default(); n];
        assert_eq!(stencils(&shape, &grid, &x, &half, &all, &all, &mut st), None, "support inside the grid");
        let mass: Vec<f64> = (0..n).map(|p| 1.0 + 0.5 * noise(p, 7)).collect();
        let volume: Vec<f64> = (0..n).map(|p| 1e-3 * (1.0 + 0.2 * noise(p, 8))).collect();
        let v: Vec<Vector<D>> = (0..n).map(|p| Vector::from_fn(|d, _| noise(p, 10 + d))).collect();
        let stress: Vec<Matrix<D>> = (0..n)
            .map(|p| {
                let a = Matrix::<D>::from_fn(|r, c| noise(p, 20 + r * D + c));
                (a + a.transpose()) * 1e6
            })
            .collect();
        let mut gs = GridState::<D>::default();
        gs.reset(grid.num_nodes());
        gs.bin(&grid, &x, None);
        let inp = P2gInput {
            v: &v,
            volume: &volume,
            stress: &stress,
            mass: &mass,
            scatter: &all,
            stencils: &st,
            body_accel: None,
            grid_share: None,
            affine: None,
        };
        p2g(&mut gs, &inp);
        let total_mass: f64 = mass.iter().sum();
        let grid_mass: f64 = gs.mass.iter().sum();
        assert!((grid_mass / total_mass - 1.0).abs() < 1e-13, "{}: mass {grid_mass} vs {total_mass}", shape.name());
        let p_particles: Vector<D> = v.iter().zip(&mass).map(|(v, m)| v * *m).sum();
        let p_grid: Vector<D> = gs.momentum.iter().sum();
        assert!((p_grid - p_particles).norm() < 1e-12 * total_mass, "{}: momentum", shape.name());
        let f_scale: f64 = stress.iter().zip(&volume).map(|(s, v)| s.norm() * v / dx).sum();
        let f_grid: Vector<D> = gs.force.iter().sum();
        assert!(f_grid.norm() < 1e-13 * f_scale, "{}: internal forces sum to {}", shape.name(), f_grid.norm());
        // Any nodal velocity field: the work of the nodal forces is the
        // stress power of the gradients G2P reads from it, and the nodal
        // momentum's pairing with it is the particles' with G2P's velocities.
        for (i, u) in gs.velocity.iter_mut().enumerate() {
            *u = Vector::from_fn(|d, _| noise(i, 40 + d));
        }
        let (mut acc, mut vel, mut l) = (vec![Vector::zeros(); n], vec![Vector::zeros(); n], vec![Matrix::zeros(); n]);
        let tr = Transfer { grid: &grid, x: &x, stencils: &st, scatter: &all, mass_cutoff: 0.0, bcs: &[], t: 0.0 };
        g2p(&MassWeighted, &gs, &tr, &all, G2pOutput { accel: &mut acc, dx: &mut vel, vel_grad: &mut l });
        let work: f64 = gs.force.iter().zip(&gs.velocity).map(|(f, u)| f.dot(u)).sum();
        let power: f64 = -(0..n).map(|p| volume[p] * stress[p].dot(&l[p])).sum::<f64>();
        let scale: f64 = (0..n).map(|p| volume[p] * stress[p].norm() * l[p].norm()).sum();
        assert!((work - power).abs() < 1e-12 * scale, "{}: work {work} vs stress power {power}", shape.name());
        let pair_grid: f64 = gs.momentum.iter().zip(&gs.velocity).map(|(m, u)| m.dot(u)).sum();
        let pair_particles: f64 = (0..n).map(|p| mass[p] * v[p].dot(&vel[p])).sum();
        assert!((pair_grid - pair_particles).abs() < 1e-12 * total_mass, "{}: transfer adjoint", shape.name());
    }

    #[test]
    fn p2g_conserves_and_is_the_adjoint_of_g2p_in_every_dimension() {
        check::<1, _>(Gimp);
        check::<2, _>(Gimp);
        check::<3, _>(Gimp);
        check::<1, _>(Linear);
        check::<2, _>(Linear);
        check::<3, _>(Linear);
    }
}
