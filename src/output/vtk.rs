//! ParaView output: one `.vtu` (XML unstructured grid of vertices) per output time, written
//! with vtkio, and a `.pvd` collection listing the files with their times.

use std::path::{Path, PathBuf};

use vtkio::model::*;

use crate::dem::state::{GrainForces, Grains};
use crate::error::Result;

/// Write the grains as a `.vtu`: points with radius [m], velocity [m/s], angular velocity
/// [rad/s], force [N] and contact count.
pub fn write_grains_vtu(path: &Path, g: &Grains, f: &GrainForces) -> Result<()> {
    let n = g.len();
    let mut pts = Vec::with_capacity(3 * n);
    let mut vel = Vec::with_capacity(3 * n);
    let mut omega = Vec::with_capacity(3 * n);
    let mut force = Vec::with_capacity(3 * n);
    for i in 0..n {
        pts.extend_from_slice(&g.pos(i).to_array());
        vel.extend_from_slice(&g.vel(i).to_array());
        omega.extend_from_slice(&g.omega(i).to_array());
        force.extend_from_slice(&f.force.get(i).copied().unwrap_or_default().to_array());
    }
    let contacts: Vec<i32> = (0..n).map(|i| f.contacts.get(i).copied().unwrap_or(0) as i32).collect();
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: "granflow grains".into(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F64(pts),
            cells: Cells {
                cell_verts: VertexNumbers::XML { connectivity: (0..n as u64).collect(), offsets: (1..=n as u64).collect() },
                types: vec![CellType::Vertex; n],
            },
            data: Attributes {
                point: vec![
                    Attribute::scalars("radius", 1).with_data(g.radius.clone()),
                    Attribute::vectors("velocity").with_data(vel),
                    Attribute::vectors("angular_velocity").with_data(omega),
                    Attribute::vectors("force").with_data(force),
                    Attribute::scalars("contacts", 1).with_data(contacts),
                ],
                cell: vec![],
            },
        }),
    };
    super::atomic::write_file(path, |w| vtk.write_xml(w).map_err(super::atomic::other))
}

/// A `.pvd` collection, rewritten (atomically) after every added file.
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdCollection {
    /// A collection written at `path`.
    pub fn new(path: PathBuf) -> Self {
        Self { path, entries: Vec::new() }
    }

    /// A collection with the entries of an earlier part of the run (resume).
    pub fn with_entries(path: PathBuf, entries: Vec<(f64, String)>) -> Self {
        Self { path, entries }
    }

    /// The (time [s], file) entries so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Add a data file (relative to the collection) at time `t` [s] and rewrite the
    /// collection. A file already listed is listed once, with its latest time.
    pub fn add(&mut self, t: f64, file: &str) -> Result<()> {
        self.entries.retain(|(_, f)| f != file);
        self.entries.push((t, file.to_string()));
        self.write()
    }

    /// Write the collection as it stands.
    pub fn write(&self) -> Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.entries {
            s.push_str(&format!("    <DataSet timestep=\"{t:.6}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        super::atomic::write_bytes(&self.path, s.as_bytes())
    }
}
