//! Fluid frames for ParaView: one `.vti` (image data) per output time, or a `.pvti` with
//! `output.pieces` slabs along z; appended binary data compressed with zlib
//! ([`super::vtk_xml`]); the lattice cropped to the material (`output.crop`); fields chosen
//! by `output.fluid_fields`. Each lattice node is one VTK cell of size dx, so the image
//! spans the domain from the origin and a cropped frame keeps its place (its extent starts
//! where the crop box does).

use std::path::Path;

use super::frames::{write_pieces, Frame};
use super::vtk_xml::{write_pvti, write_vti, Array, Compression, Extent, FieldData, Image, Values};
use crate::config::OutputConfig;
use crate::lbm::cpu::macroscopic::NodeFields;
use crate::lbm::state::GAS;

/// Meaning of the `cell_type` codes (field data `cell_type_legend` of every fluid file).
pub const CELL_TYPE_LEGEND: [&str; 4] = ["0 gas (no material)", "1 interface (partly filled, fill = m / rho)", "2 liquid (full)", "3 solid (obstacle node)"];

/// Units of the fluid arrays (field data `units` of every fluid file).
pub const UNITS: [&str; 7] = [
    "cell_type: code, see cell_type_legend",
    "fill: volume fraction of material, 0 ... 1",
    "velocity: m/s",
    "pressure: Pa, above the gas pressure: (rho - rho_0) c_s^2 in SI; the hydrostatic part plus the acoustic waves of the weakly compressible LBM",
    "density: kg/m^3 (0 in gas and solid nodes)",
    "viscosity: Pa s, apparent dynamic viscosity of the last collision (rheology)",
    "mass: kg, material mass of the node (with the excess it hands on)",
];

/// The node box `[lo, hi)` of the material (interface, liquid, solid, gas with mass)
/// grown by `margin`, within `dims`; the whole lattice when there is none.
pub fn material_box(dims: [usize; 3], fields: &[NodeFields], margin: usize) -> [[usize; 2]; 3] {
    let mut lo = dims;
    let mut hi = [0usize; 3];
    let (nx, ny) = (dims[0], dims[1]);
    for (n, f) in fields.iter().enumerate() {
        if f.cell_type != GAS || f.mass > 0.0 {
            let p = [n % nx, (n / nx) % ny, n / (nx * ny)];
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a] + 1);
            }
        }
    }
    if (0..3).any(|a| lo[a] >= hi[a]) {
        return [[0, dims[0]], [0, dims[1]], [0, dims[2]]];
    }
    [0, 1, 2].map(|a| [lo[a].saturating_sub(margin), (hi[a] + margin).min(dims[a])])
}

/// The chosen arrays of the node box `b`.
fn arrays(dims: [usize; 3], fields: &[NodeFields], b: &[[usize; 2]; 3], o: &OutputConfig) -> Vec<Array> {
    let (nx, ny) = (dims[0], dims[1]);
    let nodes: Vec<&NodeFields> = (b[2][0]..b[2][1])
        .flat_map(|z| (b[1][0]..b[1][1]).flat_map(move |y| (b[0][0]..b[0][1]).map(move |x| x + nx * (y + ny * z))))
        .map(|n| &fields[n])
        .collect();
    let p = o.precision;
    let col = |g: fn(&NodeFields) -> f64| p.values(nodes.iter().map(|f| g(f)).collect());
    let mut out = Vec::new();
    for name in &o.fluid_fields {
        let a = match name.as_str() {
            "cell_type" => Array::new("cell_type", 1, Values::U8(nodes.iter().map(|f| f.cell_type as u8).collect())),
            "fill" => Array::new("fill", 1, col(|f| f.fill)),
            "velocity" => Array::new("velocity", 3, p.values(nodes.iter().flat_map(|f| f.velocity).collect())),
            "pressure" => Array::new("pressure", 1, col(|f| f.pressure)),
            "density" => Array::new("density", 1, col(|f| f.density)),
            "viscosity" => Array::new("viscosity", 1, col(|f| f.viscosity)),
            "mass" => Array::new("mass", 1, col(|f| f.mass)),
            _ => continue,
        };
        out.push(a);
    }
    out
}

/// The frame of the lattice at `step`, time `t` [s]: a copy of the chosen fields of the
/// crop box, to be written as `vtk/fluid_STEP.vti`, or `vtk/fluid_STEP.pvti` with its slabs
/// in `vtk/fluid_STEP/` when `output.pieces` > 1. `dims` are the lattice's nodes, `dx` its
/// spacing [m].
pub fn fluid_frame(step: u64, t: f64, dims: [usize; 3], dx: f64, fields: &[NodeFields], o: &OutputConfig) -> Frame {
    let b = if o.crop { material_box(dims, fields, o.crop_margin) } else { [[0, dims[0]], [0, dims[1]], [0, dims[2]]] };
    let image = Image { whole: b, origin: [0.0; 3], spacing: dx };
    let field = FieldData::default()
        .numbers("TimeValue", &[t])
        .numbers("step", &[step as f64])
        .numbers("lattice_nodes", &dims.map(|d| d as f64))
        .strings("units", &UNITS)
        .strings("cell_type_legend", &CELL_TYPE_LEGEND);
    let z = Compression(o.compression);
    let stem = format!("fluid_{step:010}");
    let nz = b[2][1] - b[2][0];
    let pieces = o.pieces.clamp(1, nz.max(1));
    if pieces == 1 {
        let a = arrays(dims, fields, &b, o);
        let name = format!("vtk/{stem}.vti");
        let file = name.clone();
        return Frame { t, name, write: Box::new(move |out: &Path| write_vti(&out.join(file), &image, &image.whole, &field, &a, z)) };
    }
    let slabs: Vec<[[usize; 2]; 3]> = (0..pieces)
        .map(|k| {
            let (z0, z1) = (b[2][0] + k * nz / pieces, b[2][0] + (k + 1) * nz / pieces);
            [b[0], b[1], [z0, z1]]
        })
        .collect();
    let parts: Vec<([[usize; 2]; 3], Vec<Array>)> = slabs.iter().map(|s| (*s, arrays(dims, fields, s, o))).collect();
    let name = format!("vtk/{stem}.pvti");
    let file = name.clone();
    Frame {
        t,
        name,
        write: Box::new(move |out: &Path| {
            let (names, bytes) = write_pieces(out, &stem, "vti", parts.len(), |k, path| {
                let img = Image { whole: parts[k].0, ..image };
                write_vti(path, &img, &img.whole, &field, &parts[k].1, z)
            })?;
            let sources: Vec<(Extent, String)> = parts.iter().zip(names).map(|(p, n)| (p.0, n)).collect();
            Ok(bytes + write_pvti(&out.join(file), &image, &image.whole, &field, &parts[0].1, &sources)?)
        }),
    }
}
