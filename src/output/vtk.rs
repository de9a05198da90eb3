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

/// Save in the format the extension names: XML (`.vtu`, `.vti`, which a
/// `.pvd` time series can list) or legacy ASCII (anything else).
fn save(vtk: Vtk, path: &Path) -> Result<(), Error> {
    let err = |e: vtkio::Error| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(format!("{e:?}")) };
    let xml = matches!(path.extension().and_then(|e| e.to_str()), Some("vtu" | "vti"));
    let bytes = if xml {
        // XML files carry the XML format's version, not the legacy one.
        let vtk = Vtk { version: Version { major: 1, minor: 0 }, ..vtk };
        let mut buf = Vec::new();
        vtk.write_xml(&mut buf).map_err(err)?;
        buf
    } else {
        let mut text = String::new();
        vtk.write_legacy_ascii(&mut text).map_err(err)?;
        text.into_bytes()
    };
    write_atomic(path, &bytes)
}

/// Write a ParaView collection (`.pvd`) listing `frames` as (time, file
/// name relative to the collection), so ParaView opens them as one time series.
pub fn write_collection(path: &Path, frames: &[(f64, String)]) -> Result<(), Error> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in frames {
        s += &format!("    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{file}\"/>\n");
    }
    s += "  </Collection>\n</VTKFile>\n";
    write_atomic(path, s.as_bytes())
}

/// Write the particles with position, velocity, stress and strain tensors,
/// von Mises stress, density and scheme (0 = SPH, 1 = MPM); XML if the path
/// ends in `.vtu`, legacy ASCII otherwise.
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
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    save(vtk, path)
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
    let mass = match sim.model.grid_state() {
        Some(gs) if gs.mass.len() == g.num_nodes() => gs.mass.clone(),
        _ => vec![0.0; g.num_nodes()],
    };
    let o = pad3(&g.origin);
    let piece = ImageDataPiece {
        extent: Extent::Dims(dims),
        data: Attributes { point: vec![Attribute::scalars("nodal_mass", 1).with_data(mass)], cell: vec![] },
    };
    let vtk = Vtk {
        version: Version { major: 4, minor: 2 },
        title: "mpmsph grid".into(),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::ImageData {
            extent: Extent::Dims(dims),
            origin: [o[0] as f32, o[1] as f32, o[2] as f32],
            spacing: [g.dx as f32; 3],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(piece))],
        },
        file_path: None,
    };
    save(vtk, path)
}
