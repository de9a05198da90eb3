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

/// Write the particles in ascending global id with their id, position,
/// velocity, stress and strain tensors, von Mises stress, density, mass,
/// volume and scheme (0 = SPH, 1 = MPM); XML if the path ends in `.vtu`,
/// legacy ASCII otherwise.
pub fn write_particles<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    path: &Path,
    sim: &Simulation<D, K, S>,
) -> Result<(), Error> {
    let st = sim.state();
    let n = st.len();
    let particles = &sim.model.particles;
    // In id order, so a frame does not depend on how storage is arranged.
    let order: Vec<usize> = particles.in_id_order().collect();
    let each = |f: &dyn Fn(usize) -> f64| order.iter().map(|&p| f(p)).collect::<Vec<f64>>();
    let points: Vec<f64> = order.iter().flat_map(|&p| pad3(&st.x[p])).collect();
    let tensor = |m: &crate::math::Matrix<D>, zz: f64| {
        let mut t = [0.0; 9];
        for i in 0..D {
            for j in 0..D {
                t[3 * i + j] = m[(i, j)];
            }
        }
        if D == 2 {
            t[8] = zz;
        }
        t
    };
    // In 2-D the stress carries each material's out-of-plane σ_zz (plane
    // strain's ν(σxx + σyy)), the one von Mises is taken with.
    let szz = sim.model.out_of_plane_stress(st);
    let vm = sim.model.von_mises(st);
    let data = Attributes {
        point: vec![
            Attribute::scalars("id", 1).with_data(order.iter().map(|&p| particles.ids()[p]).collect::<Vec<u64>>()),
            Attribute::vectors("velocity").with_data(order.iter().flat_map(|&p| pad3(&st.v[p])).collect::<Vec<f64>>()),
            Attribute::tensors("stress")
                .with_data(order.iter().flat_map(|&p| tensor(&st.stress[p], szz[p])).collect::<Vec<f64>>()),
            Attribute::tensors("strain")
                .with_data(order.iter().flat_map(|&p| tensor(&st.strain[p], 0.0)).collect::<Vec<f64>>()),
            Attribute::scalars("von_mises", 1).with_data(each(&|p| vm[p])),
            Attribute::scalars("density", 1).with_data(each(&|p| st.density[p])),
            Attribute::scalars("mass", 1).with_data(each(&|p| particles.mass[p])),
            Attribute::scalars("volume", 1).with_data(each(&|p| particles.mass[p] / st.density[p])),
            Attribute::scalars("scheme", 1)
                .with_data(each(&|p| if particles.scheme[p] == Scheme::Sph { 0.0 } else { 1.0 })),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prelude::*;
    use vtkio::model::{DataSet, IOBuffer, Piece};

    /// The point arrays of a written frame, by name.
    fn arrays(path: &Path) -> Vec<(String, Vec<f64>)> {
        let vtk = Vtk::import(path).unwrap();
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else { panic!("an unstructured grid") };
        let Piece::Inline(piece) = &pieces[0] else { panic!("an inline piece") };
        piece
            .data
            .point
            .iter()
            .filter_map(|a| match a {
                Attribute::DataArray(d) => match &d.data {
                    IOBuffer::F64(v) => Some((d.name.clone(), v.clone())),
                    _ => None,
                },
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_plane_strain_frame_carries_mass_volume_and_the_out_of_plane_stress() {
        let grid = Grid::<2>::covering(Vector::repeat(-0.2), Vector::repeat(1.2), 0.2).unwrap();
        let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
        let pts = lattice(Vector::repeat(0.0), Vector::repeat(1.0), 0.1);
        let nu = 0.3;
        b.body(&pts, 0.1, 2700.0, LinearElastic::plane_strain(7e10, nu).unwrap(), |_| Scheme::Mpm).unwrap();
        let mut sim = b.build(IntegratorKind::PredictorCorrector, 0.2).unwrap();
        for s in sim.state_mut().stress.iter_mut() {
            *s = Matrix::<2>::new(-3e6, 1e6, 1e6, -5e6);
        }
        let dir = std::env::temp_dir().join(format!("mpmsph-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("frame.vtu");
        write_particles(&path, &sim).unwrap();
        let a = arrays(&path);
        std::fs::remove_dir_all(&dir).ok();
        let get = |name: &str| a.iter().find(|(n, _)| n == name).map(|(_, v)| v.clone()).expect(name);
        let (mass, volume, stress) = (get("mass"), get("volume"), get("stress"));
        assert_eq!(mass.len(), 100);
        for p in 0..100 {
            assert!((mass[p] - 2700.0 * 0.01).abs() < 1e-12 * mass[p], "mass {}", mass[p]);
            assert!((volume[p] - 0.01).abs() < 1e-15, "volume {}", volume[p]);
            // Plane strain: σzz = ν (σxx + σyy).
            assert!((stress[9 * p + 8] - nu * (-8e6)).abs() < 1e-6, "σzz {}", stress[9 * p + 8]);
            assert_eq!(stress[9 * p + 1], 1e6);
        }
    }
}
