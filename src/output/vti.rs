//! ParaView output of the LBM: one `.vti` (XML image data, binary arrays) per output time,
//! written with vtkio. Each lattice node is one VTK cell of size dx, so the image spans the
//! domain from the origin; fields are cell data in SI units.

use std::path::Path;

use vtkio::model::*;

use crate::error::Result;
use crate::lbm::cpu::macroscopic::NodeFields;

/// Write velocity [m/s], pressure [Pa], viscosity [Pa s], fill, cell type and mass [kg].
pub fn write_fluid_vti(path: &Path, dims: [usize; 3], dx: f64, fields: &[NodeFields]) -> Result<()> {
    let n = fields.len();
    let mut vel = Vec::with_capacity(3 * n);
    for f in fields {
        vel.extend(f.velocity.iter().map(|&v| v as f32));
    }
    let col = |g: fn(&NodeFields) -> f64| -> Vec<f32> { fields.iter().map(|f| g(f) as f32).collect() };
    let cell_type: Vec<i32> = fields.iter().map(|f| f.cell_type as i32).collect();
    let extent = Extent::Ranges([0..=dims[0] as i32, 0..=dims[1] as i32, 0..=dims[2] as i32]);
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: "granflow fluid".into(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::ImageData {
            extent: extent.clone(),
            origin: [0.0; 3],
            spacing: [dx as f32; 3],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(ImageDataPiece {
                extent,
                data: Attributes {
                    point: vec![],
                    cell: vec![
                        Attribute::vectors("velocity").with_data(vel),
                        Attribute::scalars("pressure", 1).with_data(col(|f| f.pressure)),
                        Attribute::scalars("viscosity", 1).with_data(col(|f| f.viscosity)),
                        Attribute::scalars("fill", 1).with_data(col(|f| f.fill)),
                        Attribute::scalars("cell_type", 1).with_data(cell_type),
                        Attribute::scalars("mass", 1).with_data(col(|f| f.mass)),
                    ],
                },
            }))],
        },
    };
    super::atomic::write_file(path, |w| vtk.write_xml(w).map_err(super::atomic::other))
}
