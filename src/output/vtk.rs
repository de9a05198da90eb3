//! VTK files for ParaView: the particles (legacy unstructured grid of vertices
//! with their fields) and the background grid (structured points with nodal
//! mass), through the `vtkio` crate, written atomically.

use super::write_atomic;
use crate::error::Error;
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::sim::Simulation;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, Extent, ImageDataPiece, Piece, UnstructuredGridPiece,
    Version, VertexNumbers, Vtk,
};

fn pad3<const D: usize>(x: &Vector<D>) -> [f64; 3] {
    let mut p = [0.0; 3];
    for d in 0..D.min(3) {
        p[d] = x[d];
    }
    p
}

fn legacy(vtk: Vtk, path: &Path) -> Result<(), Error> {
    let mut text = String::new();
    vtk.write_legacy_ascii(&mut text)
        .map_err(|e| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(format!("{e:?}")) })?;
    write_atomic(path, text.as_bytes())
}

/// Write the particles with position, velocity, stress and strain tensors,
/// von Mises stress, density and scheme (0 = SPH, 1 = MPM).
pub fn write_particles<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    path: &Path,
    sim: &Simulation<D, K, S>,
) -> Result<(), Error> {
    let st = sim.state();
    let n = st.len();
    let points: Vec<f64> = st.x.iter().flat_map(pad3).collect();
    let tensor = |m: &crate::math::Matrix<D>| {
        let mut t = [0.0; 9];
        for i in 0..D {
            for j in 0..D {
                t[3 * i + j] = m[(i, j)];
            }
        }
        t
    };
    let vm = sim.model.von_mises(st);
    let scheme: Vec<f64> =
        sim.model.particles.scheme.iter().map(|s| if *s == Scheme::Sph { 0.0 } else { 1.0 }).collect();
    let data = Attributes {
        point: vec![
            Attribute::vectors("velocity").with_data(st.v.iter().flat_map(pad3).collect::<Vec<f64>>()),
            Attribute::tensors("stress").with_data(st.stress.iter().flat_map(tensor).collect::<Vec<f64>>()),
            Attribute::tensors("strain").with_data(st.strain.iter().flat_map(tensor).collect::<Vec<f64>>()),
            Attribute::scalars("von_mises", 1).with_data(vm),
            Attribute::scalars("density", 1).with_data(st.density.clone()),
            Attribute::scalars("scheme", 1).with_data(scheme),
        ],
        cell: vec![],
    };
    let vertices: Vec<u32> = (0..n as u32).flat_map(|i| [1, i]).collect();
    let piece = UnstructuredGridPiece {
        points: points.into(),
        cells: Cells {
            cell_verts: VertexNumbers::Legacy { num_cells: n as u32, vertices },
            types: vec![CellType::Vertex; n],
        },
        data,
    };
    let vtk = Vtk {
        version: Version { major: 4, minor: 2 },
        title: format!("mpmsph particles, t = {:.6e} s", sim.time),
        byte_order: ByteOrder::BigEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    legacy(vtk, path)
}

/// Write the background grid as structured points with the nodal mass of the
/// last rate evaluation.
pub fn write_grid<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    path: &Path,
    sim: &Simulation<D, K, S>,
) -> Result<(), Error> {
    let g = &sim.model.grid;
    let mut dims = [1u32; 3];
    for d in 0..D.min(3) {
        dims[d] = g.dims[d] as u32;
    }
    let mass = sim.model.grid_state().mass.clone();
    let mass = if mass.len() == g.num_nodes() { mass } else { vec![0.0; g.num_nodes()] };
    let o = pad3(&g.origin);
    let piece = ImageDataPiece {
        extent: Extent::Dims(dims),
        data: Attributes { point: vec![Attribute::scalars("nodal_mass", 1).with_data(mass)], cell: vec![] },
    };
    let vtk = Vtk {
        version: Version { major: 4, minor: 2 },
        title: "mpmsph grid".into(),
        byte_order: ByteOrder::BigEndian,
        data: DataSet::ImageData {
            extent: Extent::Dims(dims),
            origin: [o[0] as f32, o[1] as f32, o[2] as f32],
            spacing: [g.dx as f32; 3],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(piece))],
        },
        file_path: None,
    };
    legacy(vtk, path)
}
