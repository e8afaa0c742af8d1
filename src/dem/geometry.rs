//! Walls (planes, including the removable gate) and obstacles (boxes, fixed spheres),
//! physics.md 1.8.

use glam::DVec3;

/// Most walls a scene may have.
pub const MAX_WALLS: usize = 8;
/// Most obstacles (bodies whose force is reported) a scene may have.
pub const MAX_OBSTACLES: usize = 4;
/// Partner ids of walls in the contact table: `WALL_ID + wall index`.
pub const WALL_ID: u32 = 0xFFFF_0000;
/// Partner ids of obstacle boxes: `BOX_ID + box index`.
pub const BOX_ID: u32 = 0xFFFF_0100;
/// Partner ids of obstacle spheres: `SPHERE_ID + sphere index`.
pub const SPHERE_ID: u32 = 0x8000_0000;

/// A plane wall `n . x = offset`; grains live on the side `n . x > offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Unit normal pointing into the domain.
    pub normal: DVec3,
    /// Offset [m].
    pub offset: f64,
    /// Grain-wall friction mu_w.
    pub friction: f64,
    /// Inactive walls (an opened gate) take no part.
    pub active: bool,
}

/// An axis-aligned box obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// Lower corner [m].
    pub min: DVec3,
    /// Upper corner [m].
    pub max: DVec3,
    /// Friction against grains.
    pub friction: f64,
    /// Index of the obstacle body (force series).
    pub obstacle: usize,
}

/// A fixed sphere, part of an obstacle body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleSphere {
    /// Centre [m].
    pub centre: DVec3,
    /// Radius [m].
    pub radius: f64,
    /// Friction against grains.
    pub friction: f64,
    /// Index of the obstacle body (force series).
    pub obstacle: usize,
}

/// All fixed geometry of a scene.
#[derive(Debug, Clone, Default)]
pub struct Geometry {
    /// Plane walls (domain faces and the gate).
    pub walls: Vec<Wall>,
    /// Index of the gate in `walls`, if any.
    pub gate: Option<usize>,
    /// Box obstacles.
    pub boxes: Vec<BoxObstacle>,
    /// Sphere obstacles.
    pub spheres: Vec<ObstacleSphere>,
    /// Names of the obstacle bodies.
    pub obstacle_names: Vec<String>,
}

impl Geometry {
    /// The walls of the domain box `[0, size]` that are switched on (-x, +x, -y, +y, -z, +z).
    pub fn domain_box(size: [f64; 3], on: [bool; 6], friction: f64) -> Self {
        let mut g = Geometry::default();
        for (face, &enabled) in on.iter().enumerate() {
            if !enabled {
                continue;
            }
            let axis = face / 2;
            let mut n = DVec3::ZERO;
            let (sign, offset) = if face % 2 == 0 { (1.0, 0.0) } else { (-1.0, -size[axis]) };
            n[axis] = sign;
            g.walls.push(Wall { normal: n, offset, friction, active: true });
        }
        g
    }

    /// Add the gate: a wall at x = `x` with grains on its -x side.
    pub fn add_gate(&mut self, x: f64, friction: f64) {
        self.gate = Some(self.walls.len());
        self.walls.push(Wall { normal: DVec3::new(-1.0, 0.0, 0.0), offset: -x, friction, active: true });
    }

    /// Remove (deactivate) the gate, as at t = 0 of the column scene.
    pub fn open_gate(&mut self) {
        if let Some(g) = self.gate {
            self.walls[g].active = false;
        }
    }

    /// Number of obstacle bodies.
    pub fn n_obstacles(&self) -> usize {
        self.obstacle_names.len()
    }
}

/// Closest-point contact of a sphere (centre `x`, radius `r`) with a box:
/// returns (overlap xi, unit normal from the grain towards the box) when touching.
/// A centre inside the box is pushed out through the nearest face.
pub fn box_contact(b_min: DVec3, b_max: DVec3, x: DVec3, r: f64) -> Option<(f64, DVec3)> {
    let q = x.clamp(b_min, b_max);
    let d = q - x;
    let dist = d.length();
    if dist > 0.0 {
        if dist < r {
            return Some((r - dist, d / dist));
        }
        return None;
    }
    // centre inside: the face of least penetration
    let mut best = f64::INFINITY;
    let mut n = DVec3::ZERO;
    for a in 0..3 {
        let lo = x[a] - b_min[a];
        let hi = b_max[a] - x[a];
        if lo < best {
            best = lo;
            n = DVec3::ZERO;
            n[a] = 1.0;
        }
        if hi < best {
            best = hi;
            n = DVec3::ZERO;
            n[a] = -1.0;
        }
    }
    Some((r + best, n))
}
