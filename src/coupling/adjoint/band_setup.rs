//! Setting up the band correction: the explicit entries of the nominal
//! coupled operator and the column sums it must reach, handed to
//! [`super::band::solve`].

use super::band::{self, BandCorrection, BandInput, Kinematics, NominalRow};
use super::{AdjointForm, AdjointWorkspace, Fields, core};
use crate::coupling::{Context, GridPass, Shares};
use crate::error::Error;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm;
use crate::mpm::{NodalRule, VelocityTransfer};
use crate::particles::Particles;
use crate::shape::{ShapeFn, Stencil};
use crate::sim::StageClock;
use crate::sph::neighbors::NeighborList;
use crate::state::State;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Solve for the band correction in the configuration of `state`, from
/// the explicit entries of the nominal operator: SPH rows
/// gₚq = α Mₚ⁻ᵀ ∇ₚWₚq m_q/ρₚ (and −Σ on the diagonal) applied to the
/// velocity each neighbour is read at (with grid kinematics, a material
/// point's grid velocity, itself a nodal average of particle velocities),
/// grid rows gₚq = (1 − α) Σᵢ ∇Sᵢₚ m_q Sᵢq / Mᵢ over free nodes.
pub(super) fn solve<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    form: AdjointForm,
    clock: &mut StageClock,
) -> Result<BandCorrection<D>, Error> {
    let n = state.len();
    let zeros_v = vec![Vector::<D>::zeros(); n];
    let zeros_s = vec![Matrix::<D>::zeros(); n];
    let mut vel_grad = vec![Matrix::<D>::zeros(); n];
    let f = Fields { x: &state.x, v: &zeros_v, rho: &state.density, stress: &zeros_s, affine: &zeros_s, t: 0.0 };
    core(ws, cx, &f, form, &mut vel_grad, clock)?;
    let ws = &*ws;
    let (gp, sh) = (&ws.base.grid, &ws.base.shares);
    let nn = cx.grid.num_nodes();
    let mut bc_node = vec![false; nn];
    for bc in cx.node_bcs {
        for &i in &bc.nodes {
            bc_node[i] = true;
        }
    }
    let (start, list) = node_lists(gp, cx.particles, nn);
    let h = cx.h();
    let mass = &cx.particles.mass;
    // A free node's velocity as weights on particle velocities,
    // vᵢ = Σ_r Kᵢr v_r: the particles (r, Sᵢr) of a node whose velocity is
    // not prescribed or zero (as in the nodal solve), and `pre` Kᵢr, with
    // Kᵢr = m_r Sᵢr / Mᵢ for the mean, m_r Sᵢr (αᵢ + βᵢ·(x_r − xᵢ)) for the
    // least-squares fit.
    let node_list = |i: usize| -> Option<&[(u32, f64)]> {
        let mi = gp.grid.mass[i];
        (!bc_node[i] && mi > 0.0 && gp.grid.active[i]).then(|| &list[start[i]..start[i + 1]])
    };
    // A held node's particles: what its velocity would be, were it free.
    let held_list = |i: usize| -> Option<&[(u32, f64)]> {
        (bc_node[i] && gp.grid.mass[i] > 0.0 && gp.grid.active[i]).then(|| &list[start[i]..start[i + 1]])
    };
    let grid = cx.grid;
    // Kᵢr is m_r times the rule's adjoint weight (the same weights the
    // routing uses), over Mᵢ for the mean.
    let rule = gp.nodal.get(cx.nodal_velocity);
    let tr = cx.transfer(&state.x, &gp.stencils, &gp.scatter, 0.0);
    let node_weight = |i: usize, r: u32, s: f64, pre: f64| -> f64 {
        let r = r as usize;
        let per_mass = if rule.per_mass() { 1.0 / gp.grid.mass[i] } else { 1.0 };
        pre * mass[r] * rule.weight(&tr, r, i, s, grid.multi(i)) * per_mass
    };
    // Under the affine transfer a node reads a linear field at its own
    // position: the moments carry the difference from its particles' mean,
    // a part of the patch test's field that no force reaches.
    let affine = cx.transfer == VelocityTransfer::Apic;
    // Node i's velocity as (free entries, prescribed part), `pre` times it.
    let node = |i: usize, pre: f64, free: &mut dyn FnMut(u32, f64), fixed: &mut (f64, Vector<D>)| {
        if let Some(avg) = node_list(i) {
            let mut mean = Vector::<D>::zeros();
            for &(r, sr) in avg {
                let k = node_weight(i, r, sr, pre);
                mean += state.x[r as usize] * k;
                free(r, k);
            }
            if affine {
                fixed.1 += grid.node_position(i) * pre - mean;
            }
        } else if affine && held_list(i).is_some() {
            fixed.0 += pre;
            fixed.1 += grid.node_position(i) * pre;
        } else if let Some(avg) = held_list(i) {
            for &(r, sr) in avg {
                let k = node_weight(i, r, sr, pre);
                fixed.0 += k;
                fixed.1 += state.x[r as usize] * k;
            }
        }
    };
    // The velocity SPH rows (and the correction) read for particle q, as
    // weights on the particle velocities: its own, or with grid kinematics
    // α_q of it and (1 − α_q) of its grid velocity Σᵢ Sᵢq Σ_r m_r Sᵢr v_r / Mᵢ.
    // A held point with an SPH row sits where it is, as SPH's held particles do.
    let kin_row = |q: usize| -> Kinematics<D> {
        let aq = sh.alpha[q];
        if !(form.grid_kinematics && gp.scatter[q] && aq < 1.0) {
            return Kinematics::own(q);
        }
        if sh.row[q] > aq {
            return Kinematics { free: Vec::new(), prescribed: (1.0, state.x[q]) };
        }
        let mut k: BTreeMap<u32, f64> = BTreeMap::new();
        let mut prescribed = (0.0, Vector::<D>::zeros());
        if aq > 0.0 {
            k.insert(q as u32, aq);
        }
        for (i, wq, _) in gp.stencils[q].iter() {
            node(i, (1.0 - aq) * wq, &mut |r, w| *k.entry(r).or_insert(0.0) += w, &mut prescribed);
        }
        Kinematics { free: k.into_iter().collect(), prescribed }
    };
    // With sharpened kinematics SPH rows read W′ = 2W − W² (see
    // AdjointForm::sharpened_kinematics) and the correction reads W:
    // W v = F v + c gives W′ v = (2F − F²) v + c − F c, each point's row
    // twice less the rows of the particles it reads, by their weights.
    let sharpened = form.grid_kinematics && form.sharpened_kinematics && cx.transfer == VelocityTransfer::Flip;
    // F's rows, formed once for every particle an SPH row reads and, when
    // sharpened, for every particle those read.
    let mut read = vec![false; if form.grid_kinematics { n } else { 0 }];
    for p in (0..read.len()).filter(|&p| sh.row[p] > 0.0) {
        read[p] = true;
        for &b in ws.neighbors.of(p) {
            read[b as usize] = true;
        }
    }
    let mut once: Vec<Option<Kinematics<D>>> =
        read.par_iter().enumerate().map(|(q, &r)| r.then(|| kin_row(q))).collect();
    if sharpened {
        let mut inner = vec![false; n];
        for k in once.iter().flatten() {
            k.free.iter().for_each(|&(r, _)| inner[r as usize] = true);
        }
        let more: Vec<Option<Kinematics<D>>> = inner
            .par_iter()
            .zip(&once)
            .enumerate()
            .map(|(q, (&i, o))| (i && o.is_none()).then(|| kin_row(q)))
            .collect();
        once.iter_mut().zip(more).filter(|(_, m)| m.is_some()).for_each(|(o, m)| *o = m);
    }
    // Each read particle is seen at its sharpened row where it has one.
    if sharpened {
        let sharp = sharpened_rows(&once, &read, cx.particles.ids());
        once.iter_mut().zip(sharp).filter(|(_, s)| s.is_some()).for_each(|(o, s)| *o = s);
    }
    let kin = once;
    let rows = |p: usize| -> NominalRow<D> {
        let mut row: BTreeMap<u32, Vector<D>> = BTreeMap::new();
        let (mut trans, mut moment) = (Vector::<D>::zeros(), Matrix::<D>::zeros());
        let a = sh.row[p];
        let mut seen = |q: usize, g: Vector<D>, row: &mut BTreeMap<u32, Vector<D>>| {
            let formed;
            let k = match kin.get(q) {
                Some(Some(k)) => k,
                _ => {
                    formed = kin_row(q);
                    &formed
                }
            };
            for &(r, w) in &k.free {
                *row.entry(r).or_insert_with(Vector::zeros) += g * w;
            }
            trans += g * k.prescribed.0;
            moment += k.prescribed.1 * g.transpose();
        };
        if a > 0.0 {
            let mt = ws.m_inv[p].transpose();
            let mut diagonal = Vector::<D>::zeros();
            for &b in ws.neighbors.of(p) {
                let bu = b as usize;
                let g = mt * cx.kernel.grad_w(&(state.x[p] - state.x[bu]), h) * (a * mass[bu] / state.density[p]);
                seen(bu, g, &mut row);
                diagonal -= g;
            }
            seen(p, diagonal, &mut row);
        }
        if a < 1.0 {
            for (i, _, gip) in gp.stencils[p].iter() {
                let mut fixed = (0.0, Vector::<D>::zeros());
                node(i, 1.0 - a, &mut |q, w| *row.entry(q).or_insert_with(Vector::zeros) += gip * w, &mut fixed);
                trans += gip * fixed.0;
                moment += fixed.1 * gip.transpose();
            }
        }
        NominalRow { entries: row.into_iter().collect(), prescribed: (trans, moment) }
    };
    let lp = cx.particles.half_size.iter().map(|l| l.amax()).fold(0.0, f64::max);
    let volume: Vec<f64> = (0..n).map(|p| mass[p] / state.density[p]).collect();
    let column_target = column_targets(cx, gp, sh, state, form, &bc_node, &volume);
    let exact_rows: Vec<bool> = sh.row.iter().map(|&a| a > 0.0).collect();
    let inp = BandInput {
        by_id: cx.particles.by_id(),
        column_target: &column_target,
        exact_rows: &exact_rows,
        x: &state.x,
        volume: &volume,
        scheme: &cx.particles.scheme,
        reach: 2.0 * (h + lp),
        spacing: cx.spacing,
        kinematics: if form.grid_kinematics { Some(&kin_row) } else { None },
    };
    Ok(band::solve(&inp, rows))
}

/// The sharpened rows 2F − F² of the particles `read` marks, from F's rows
/// (`once`, formed for them and every particle they read): None where F
/// reads a particle at its own velocity only. Each row's outer sum runs in
/// id order, so its bits do not depend on storage order; the accumulator is
/// dense, one per task, and every entry adds its terms in that order.
fn sharpened_rows<const D: usize>(
    once: &[Option<Kinematics<D>>],
    read: &[bool],
    ids: &[u64],
) -> Vec<Option<Kinematics<D>>> {
    let n = once.len();
    read.par_iter()
        .enumerate()
        .map_init(
            || (vec![0.0f64; n], vec![false; n], Vec::<u32>::new()),
            |(acc, seen, touched), (q, &r)| {
                let first = once[q].as_ref().filter(|_| r)?;
                if first.free.iter().all(|&(r, _)| r as usize == q) {
                    return None;
                }
                let mut add = |r: u32, w: f64| {
                    if !std::mem::replace(&mut seen[r as usize], true) {
                        touched.push(r);
                    }
                    acc[r as usize] += w;
                };
                let mut outer = first.free.clone();
                outer.sort_unstable_by_key(|&(r, _)| ids[r as usize]);
                let mut prescribed = first.prescribed;
                for &(r, w) in &outer {
                    add(r, 2.0 * w);
                    let inner = once[r as usize].as_ref().expect("formed for every particle a read row reads");
                    for &(r2, w2) in &inner.free {
                        add(r2, -(w * w2));
                    }
                    prescribed.0 -= w * inner.prescribed.0;
                    prescribed.1 -= inner.prescribed.1 * w;
                }
                touched.sort_unstable();
                let free = touched
                    .drain(..)
                    .map(|r| {
                        seen[r as usize] = false;
                        (r, std::mem::take(&mut acc[r as usize]))
                    })
                    .collect();
                Some(Kinematics { free, prescribed })
            },
        )
        .collect()
}

/// Node → (particle, weight) lists of the scattering particles, compressed:
/// node i's are `list[start[i]..start[i + 1]]`, in id order.
fn node_lists<const D: usize>(gp: &GridPass<D>, particles: &Particles<D>, nn: usize) -> (Vec<usize>, Vec<(u32, f64)>) {
    let mut start = vec![0usize; nn + 1];
    for q in 0..particles.len() {
        if gp.scatter[q] {
            for (i, _, _) in gp.stencils[q].iter() {
                start[i + 1] += 1;
            }
        }
    }
    for i in 0..nn {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut list = vec![(0u32, 0.0f64); start[nn]];
    for q in particles.in_id_order() {
        if gp.scatter[q] {
            for (i, w, _) in gp.stencils[q].iter() {
                list[fill[i]] = (q as u32, w);
                fill[i] += 1;
            }
        }
    }
    (start, list)
}

/// The column sums Σₚ Vₚ gₚq the corrected operator must reach: SPH columns
/// those of pure SPH on all particles (rows with the same gradient
/// correction), MPM columns those of pure MPM: zero inside either, each
/// scheme's own boundary term at a surface.
fn column_targets<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    gp: &GridPass<D>,
    sh: &Shares,
    state: &State<D>,
    form: AdjointForm,
    bc_node: &[bool],
    volume: &[f64],
) -> Vec<Vector<D>> {
    let sph_target = sph_column_targets(cx, gp, state, form, volume);
    let (grid, mass, nodal_velocity) = (cx.grid, &cx.particles.mass, cx.nodal_velocity);
    let n = state.len();
    let nn = grid.num_nodes();
    // Pure MPM on all particles: Σᵢ bᵢ m_q Sᵢq / Mᵢ with bᵢ = Σₚ Vₚ ∇Sᵢₚ
    // (zero at interior nodes, the boundary term outside). The evaluations
    // skip the stencils that add nothing to the coupled sums; pure MPM on
    // all particles needs them all.
    let mut full_stencils = vec![Stencil::default(); n];
    mpm::stencils(cx.shape, grid, &state.x, &cx.particles.half_size, &gp.all, &sh.grid_row, &mut full_stencils);
    let mut full_mass = vec![0.0; nn];
    let mut b = vec![Vector::<D>::zeros(); nn];
    // First and second moments about the node, for the least-squares rule.
    let mut first = vec![Vector::<D>::zeros(); nn];
    let mut second = vec![Matrix::<D>::zeros(); nn];
    for p in cx.particles.in_id_order() {
        for (i, w, g) in full_stencils[p].iter() {
            full_mass[i] += mass[p] * w;
            b[i] += g * volume[p];
            if nodal_velocity == NodalRule::LeastSquares {
                let wdx = (state.x[p] - grid.node_position(i)) * (mass[p] * w);
                first[i] += wdx;
                second[i] += wdx * (state.x[p] - grid.node_position(i)).transpose();
            }
        }
    }
    // Kᵢq / m_q of pure MPM on all particles under the scene's rule.
    let penalty = crate::mpm::least_squares::slope_penalty(grid);
    let full_coef: Vec<(f64, Vector<D>)> = (0..nn)
        .map(|i| match nodal_velocity {
            NodalRule::LeastSquares if full_mass[i] > 0.0 => {
                crate::mpm::least_squares::coefficients(full_mass[i], &first[i], &second[i], penalty)
            }
            _ => (0.0, Vector::zeros()),
        })
        .collect();
    (0..n)
        .map(|q| {
            if sh.alpha[q] > 0.0 {
                return sph_target[q];
            }
            let mut t = Vector::<D>::zeros();
            // Over the nodes the coupled grid rows read (free ones): a
            // prescribed node's boundary term is not in any row, and asking
            // for it makes a fixed-end bar's constraints inconsistent.
            for (i, w, _) in gp.stencils[q].iter() {
                if full_mass[i] > 0.0 && !bc_node[i] {
                    t += match nodal_velocity {
                        NodalRule::MassWeighted => b[i] * (mass[q] * w / full_mass[i]),
                        NodalRule::LeastSquares => {
                            let (alpha, beta) = full_coef[i];
                            b[i] * (mass[q] * w * (alpha + beta.dot(&(state.x[q] - grid.node_position(i)))))
                        }
                    };
                }
            }
            t
        })
        .collect()
}

/// The column sums of pure SPH on all particles (every pair listed).
fn sph_column_targets<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    gp: &GridPass<D>,
    state: &State<D>,
    form: AdjointForm,
    volume: &[f64],
) -> Vec<Vector<D>> {
    let (n, h, mass) = (state.len(), cx.h(), &cx.particles.mass);
    let mut all_pairs = NeighborList::default();
    all_pairs.build(&state.x, &gp.all, &gp.all, h, cx.particles.permuted_ids());
    let mut sph_target = vec![Vector::<D>::zeros(); n];
    for p in cx.particles.in_id_order() {
        let mut moment = Matrix::<D>::zeros();
        let grads: Vec<(usize, Vector<D>)> = all_pairs
            .of(p)
            .iter()
            .map(|&q| {
                let q = q as usize;
                (q, cx.kernel.grad_w(&(state.x[p] - state.x[q]), h) * (mass[q] / state.density[p]))
            })
            .collect();
        for (q, g) in &grads {
            moment += (state.x[*q] - state.x[p]) * g.transpose();
        }
        let mt = if form.corrected_gradient {
            moment.try_inverse().map(|m| m.transpose()).unwrap_or_else(Matrix::identity)
        } else {
            Matrix::identity()
        };
        for (q, g) in &grads {
            let g = mt * g * volume[p];
            sph_target[*q] += g;
            sph_target[p] -= g;
        }
    }
    sph_target
}
