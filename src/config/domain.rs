//! `[domain]`: the box and its DEM walls.

#[allow(unused_imports)]
use super::*;

/// Domain box from the origin to `size` [m]; x = flow direction, y = across, z = up.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainConfig {
    /// `lbSizeX/Y/Z`: extent of the domain [m].
    pub size: [f64; 3],
    /// Which of the faces -x, +x, -y, +y, -z, +z are solid walls for the DEM
    /// (the top face is usually open).
    #[serde(default = "default_walls")]
    pub walls: [bool; 6],
}

fn default_walls() -> [bool; 6] {
    [true, true, true, true, true, false]
}
