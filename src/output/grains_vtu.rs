//! Grain frames for ParaView: one `.vtu` of points per output time (or a `.pvtu` with
//! `output.pieces` piece files, grains in index ranges), appended binary data compressed
//! with zlib ([`super::vtk_xml`]), fields chosen by `output.grain_fields`.

use std::path::Path;

use super::frames::{write_pieces, Frame};
use super::vtk_xml::{write_points_vtu, write_pvtu, Array, Compression, FieldData, Values};
use crate::config::OutputConfig;
use crate::dem::state::{GrainForces, Grains};

/// Units of the grain arrays (field data `units` of every grain file).
pub const UNITS: [&str; 8] = [
    "id: index of the grain in the run (stable over the run)",
    "radius: m",
    "mass: kg",
    "type: material of the grain (0: the one material of [dem])",
    "velocity: m/s",
    "angular_velocity: rad/s",
    "force: N (of the last force evaluation: contacts, walls, obstacles; without gravity)",
    "contacts: number of grain and wall contacts",
];

/// The arrays of the chosen fields for grains `range`.
fn arrays(g: &Grains, f: &GrainForces, o: &OutputConfig, range: std::ops::Range<usize>) -> (Values, Vec<Array>) {
    let p = o.precision;
    let vec3 = |get: &dyn Fn(usize) -> [f64; 3]| p.values(range.clone().flat_map(get).collect());
    let points = vec3(&|i| g.pos(i).to_array());
    let mut out = Vec::new();
    for name in &o.grain_fields {
        let a = match name.as_str() {
            "id" => Array::new("id", 1, Values::I64(range.clone().map(|i| i as i64).collect())),
            "radius" => Array::new("radius", 1, p.values(g.radius[range.clone()].to_vec())),
            "mass" => Array::new("mass", 1, p.values(g.mass[range.clone()].to_vec())),
            "type" => Array::new("type", 1, Values::U8(vec![0; range.len()])),
            "velocity" => Array::new("velocity", 3, vec3(&|i| g.vel(i).to_array())),
            "angular_velocity" => Array::new("angular_velocity", 3, vec3(&|i| g.omega(i).to_array())),
            "force" => Array::new("force", 3, vec3(&|i| f.force.get(i).copied().unwrap_or_default().to_array())),
            "contacts" => Array::new("contacts", 1, Values::I32(range.clone().map(|i| f.contacts.get(i).copied().unwrap_or(0) as i32).collect())),
            _ => continue,
        };
        out.push(a);
    }
    (points, out)
}

/// The field data of a grain file: time [s], step, units.
fn field_data(t: f64, step: u64) -> FieldData {
    FieldData::default().numbers("TimeValue", &[t]).numbers("step", &[step as f64]).strings("units", &UNITS)
}

/// The frame of the grains at `step`, time `t` [s]: a copy of the chosen fields, to be
/// written as `vtk/grains_STEP.vtu`, or `vtk/grains_STEP.pvtu` with its pieces in
/// `vtk/grains_STEP/` when `output.pieces` > 1.
pub fn grain_frame(step: u64, t: f64, g: &Grains, f: &GrainForces, o: &OutputConfig) -> Frame {
    let n = g.len();
    let stem = format!("grains_{step:010}");
    let field = field_data(t, step);
    let z = Compression(o.compression);
    let pieces = o.pieces.clamp(1, n.max(1));
    if pieces == 1 {
        let (points, arrays) = arrays(g, f, o, 0..n);
        let name = format!("vtk/{stem}.vtu");
        let file = name.clone();
        return Frame { t, name, write: Box::new(move |out: &Path| write_points_vtu(&out.join(file), &points, &field, &arrays, z)) };
    }
    let per = n.div_ceil(pieces);
    let parts: Vec<(Values, Vec<Array>)> = (0..pieces).map(|k| arrays(g, f, o, (k * per).min(n)..((k + 1) * per).min(n))).collect();
    let name = format!("vtk/{stem}.pvtu");
    let file = name.clone();
    Frame {
        t,
        name,
        write: Box::new(move |out: &Path| {
            let (sources, bytes) = write_pieces(out, &stem, "vtu", parts.len(), |k, path| write_points_vtu(path, &parts[k].0, &field, &parts[k].1, z))?;
            Ok(bytes + write_pvtu(&out.join(file), &parts[0].0, &field, &parts[0].1, &sources)?)
        }),
    }
}
