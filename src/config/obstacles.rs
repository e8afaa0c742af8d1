//! `[[obstacles]]`: boxes and sphere files in the flow path.

#[allow(unused_imports)]
use super::*;

/// An obstacle: a rigid body that grains hit; the force on it is written as a series.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum ObstacleConfig {
    /// Axis-aligned box from `min` to `max` [m].
    Box {
        /// Name used in the output columns.
        name: String,
        /// Lower corner [m].
        min: [f64; 3],
        /// Upper corner [m].
        max: [f64; 3],
        /// Grain-obstacle friction (defaults to `friction_wall`).
        #[serde(default)]
        friction: Option<f64>,
    },
    /// `objectFile`: fixed spheres, one `x y z r` per line [m].
    Spheres {
        /// Name used in the output columns.
        name: String,
        /// Path of the sphere file (relative to the config file).
        file: PathBuf,
        /// Grain-obstacle friction (defaults to `friction_wall`).
        #[serde(default)]
        friction: Option<f64>,
    },
}

impl ObstacleConfig {
    /// The obstacle's name.
    pub fn name(&self) -> &str {
        match self {
            ObstacleConfig::Box { name, .. } | ObstacleConfig::Spheres { name, .. } => name,
        }
    }
}
