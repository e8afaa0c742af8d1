//! `[output]`: what the VTK frames hold and how they are written (compression, precision,
//! cropping, parallel pieces, a background writer).

#[allow(unused_imports)]
use super::*;

pub use crate::output::vtk_xml::Precision;

/// Fields a grain frame (`.vtu`) can hold, in the order written: the default set.
pub const GRAIN_FIELDS: [&str; 8] = ["id", "radius", "mass", "type", "velocity", "angular_velocity", "force", "contacts"];

/// Fields a fluid frame (`.vti`) can hold, in the order written: the default set.
pub const FLUID_FIELDS: [&str; 7] = ["cell_type", "fill", "velocity", "pressure", "density", "viscosity", "mass"];

/// Output of the frames (`grains.pvd`, `fluid.pvd`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Point arrays of the grain frames (a subset of [`GRAIN_FIELDS`]).
    pub grain_fields: Vec<String>,
    /// Cell arrays of the fluid frames (a subset of [`FLUID_FIELDS`]).
    pub fluid_fields: Vec<String>,
    /// Precision of the floating-point arrays and grain positions: "f32" or "f64".
    pub precision: Precision,
    /// zlib level of the appended binary data, 0 (none) ... 9; 1 is the fastest.
    pub compression: u32,
    /// Fluid frames: write only the bounding box of the material (interface, liquid and
    /// obstacle nodes, gas holding mass) grown by `crop_margin` nodes, instead of the box.
    pub crop: bool,
    /// Nodes added around the material's bounding box on each side when `crop` is on.
    pub crop_margin: usize,
    /// Pieces per frame: 1 writes one `.vtu` / `.vti`; more writes a `.pvtu` / `.pvti`
    /// with that many piece files (grains in index ranges, the lattice in slabs along z),
    /// which ParaView reads in parallel.
    pub pieces: usize,
    /// Write the frames on a background thread from a copy, so the solver goes on while
    /// the disk works (at most one frame waits).
    pub background: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            grain_fields: GRAIN_FIELDS.iter().map(|s| s.to_string()).collect(),
            fluid_fields: FLUID_FIELDS.iter().map(|s| s.to_string()).collect(),
            precision: Precision::F32,
            compression: 1,
            crop: true,
            crop_margin: 2,
            pieces: 1,
            background: true,
        }
    }
}

/// Largest number of pieces of one frame.
pub const MAX_PIECES: usize = 4096;

impl OutputConfig {
    /// Check the keys: known field names, each once; compression 0..=9; pieces
    /// 1..=[`MAX_PIECES`]. Errors name the key, the value and the reason.
    pub fn validate(&self) -> std::result::Result<(), String> {
        for (key, list, known) in [("output.grain_fields", &self.grain_fields, &GRAIN_FIELDS[..]), ("output.fluid_fields", &self.fluid_fields, &FLUID_FIELDS[..])] {
            for (i, f) in list.iter().enumerate() {
                if !known.contains(&f.as_str()) {
                    return Err(format!("{key}[{i}] = \"{f}\": not a field of these frames (known: {})", known.join(", ")));
                }
                if list[..i].contains(f) {
                    return Err(format!("{key}[{i}] = \"{f}\": listed twice"));
                }
            }
        }
        if self.compression > 9 {
            return Err(format!("output.compression = {}: must be a zlib level 0 (none) ... 9", self.compression));
        }
        if self.pieces == 0 || self.pieces > MAX_PIECES {
            return Err(format!("output.pieces = {}: must be 1 ... {MAX_PIECES}", self.pieces));
        }
        Ok(())
    }

    /// True when `field` is written.
    pub fn wants(list: &[String], field: &str) -> bool {
        list.iter().any(|f| f == field)
    }
}
