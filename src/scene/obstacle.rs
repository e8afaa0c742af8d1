//! Obstacles from the config: boxes, or fixed spheres read from a file (`objectFile`).

use glam::DVec3;

use crate::config::{LoadedConfig, ObstacleConfig};
use crate::dem::geometry::{BoxObstacle, Geometry, ObstacleSphere};
use crate::error::{Error, Result};

/// Add the obstacles of the config to the geometry.
pub fn add_obstacles(l: &LoadedConfig, geom: &mut Geometry) -> Result<()> {
    let mu_w = l.config.dem.friction_wall;
    for (k, o) in l.config.obstacles.iter().enumerate() {
        geom.obstacle_names.push(o.name().to_string());
        match o {
            ObstacleConfig::Box { min, max, friction, .. } => {
                if geom.boxes.len() >= crate::dem::gpu::layout::MAX_BOXES {
                    return Err(Error::Config(format!("obstacles[{k}]: at most {} boxes", crate::dem::gpu::layout::MAX_BOXES)));
                }
                geom.boxes.push(BoxObstacle { min: DVec3::from(*min), max: DVec3::from(*max), friction: friction.unwrap_or(mu_w), obstacle: k });
            }
            ObstacleConfig::Spheres { file, friction, .. } => {
                let path = l.resolve(file);
                for s in read_spheres(&path)? {
                    geom.spheres.push(ObstacleSphere { centre: s.0, radius: s.1, friction: friction.unwrap_or(mu_w), obstacle: k });
                }
            }
        }
    }
    Ok(())
}

/// Read fixed spheres, one `x y z r` per line [m] (`#` starts a comment).
pub fn read_spheres(path: &std::path::Path) -> Result<Vec<(DVec3, f64)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(format!("obstacle file {}", path.display()), e))?;
    let mut v = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::Input(format!("{}:{}: {e}", path.display(), ln + 1)))?;
        if f.len() != 4 || !(f[3] > 0.0) {
            return Err(Error::Input(format!("{}:{}: expected `x y z r` with r > 0", path.display(), ln + 1)));
        }
        if let Some(x) = f.iter().find(|x| !x.is_finite()) {
            return Err(Error::Input(format!("{}:{}: {x} is not a finite number", path.display(), ln + 1)));
        }
        v.push((DVec3::new(f[0], f[1], f[2]), f[3]));
    }
    if v.is_empty() {
        return Err(Error::Input(format!("{}: no spheres in the obstacle file", path.display())));
    }
    Ok(v)
}
