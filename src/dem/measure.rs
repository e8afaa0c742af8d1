//! Measurements of scenes.md section 5: H(t), L(t) of the main deposit, isolated grains,
//! energies, slope of the free surface.

use glam::DVec3;

use crate::dem::state::Grains;

/// Measurements of one state.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Measures {
    /// Maximum height of the material: max over grains of z + r [m].
    pub height: f64,
    /// Front of the main deposit: max x + r over its grains [m].
    pub front: f64,
    /// Grains not connected to the main deposit.
    pub isolated: usize,
    /// Grains outside the domain box.
    pub outside: usize,
    /// Translational kinetic energy [J].
    pub kinetic_translational: f64,
    /// Rotational kinetic energy [J].
    pub kinetic_rotational: f64,
    /// Potential energy -sum m g.x (zero at the origin, i.e. the floor) [J].
    pub potential: f64,
    /// Largest grain speed [m/s].
    pub max_speed: f64,
}

impl Measures {
    /// Kinetic energy, translational + rotational [J].
    pub fn kinetic(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational
    }
    /// Total mechanical energy [J].
    pub fn total(&self) -> f64 {
        self.kinetic() + self.potential
    }
}

/// Union-find with path halving.
struct Dsu(Vec<usize>);

impl Dsu {
    fn find(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra] = rb;
        }
    }
}

/// Membership of the main deposit: grains connected to the largest cluster by chains of
/// grains whose surfaces are closer than `gap` [m] (0.1 d in scenes.md).
pub fn main_deposit(g: &Grains, gap: f64) -> Vec<bool> {
    let n = g.len();
    if n == 0 {
        return Vec::new();
    }
    let (_, r_max) = g.radius_range();
    let cell = 2.0 * r_max + gap;
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut map: std::collections::HashMap<(i64, i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for i in 0..n {
        map.entry(key(g.pos(i))).or_default().push(i);
    }
    let mut dsu = Dsu((0..n).collect());
    for i in 0..n {
        let (cx, cy, cz) = key(g.pos(i));
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = map.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &j in v {
                            if j > i && (g.pos(j) - g.pos(i)).length() - g.radius[i] - g.radius[j] < gap {
                                dsu.union(i, j);
                            }
                        }
                    }
                }
            }
        }
    }
    let mut size = vec![0usize; n];
    for i in 0..n {
        let r = dsu.find(i);
        size[r] += 1;
    }
    let biggest = (0..n).max_by_key(|&i| size[i]).unwrap();
    (0..n).map(|i| dsu.find(i) == biggest).collect()
}

/// Measure a state; `gap` is the connection distance of the deposit [m].
pub fn measure(g: &Grains, gravity: DVec3, gap: f64, size: [f64; 3]) -> Measures {
    let deposit = main_deposit(g, gap);
    let mut m = Measures::default();
    for i in 0..g.len() {
        let p = g.pos(i);
        let r = g.radius[i];
        let v = g.vel(i);
        let w = g.omega(i);
        m.height = m.height.max(p.z + r);
        if deposit[i] {
            m.front = m.front.max(p.x + r);
        } else {
            m.isolated += 1;
        }
        if (0..3).any(|a| p[a] < 0.0 || p[a] > size[a]) {
            m.outside += 1;
        }
        m.kinetic_translational += 0.5 * g.mass[i] * v.length_squared();
        m.kinetic_rotational += 0.5 * g.inertia[i] * w.length_squared();
        m.potential -= g.mass[i] * gravity.dot(p);
        m.max_speed = m.max_speed.max(v.length());
    }
    m
}

/// Slope angle beta [deg] of the free surface of the main deposit, fitted (least squares)
/// to the top of the deposit in bins of one diameter between 25% and 75% of the runout.
pub fn surface_slope_deg(g: &Grains, front: f64, gap: f64) -> Option<f64> {
    let deposit = main_deposit(g, gap);
    let (_, r_max) = g.radius_range();
    let bin = 2.0 * r_max;
    let nb = (front / bin).ceil() as usize + 1;
    let mut top = vec![f64::NAN; nb];
    for i in 0..g.len() {
        if !deposit[i] {
            continue;
        }
        let p = g.pos(i);
        let b = ((p.x / bin).floor().max(0.0) as usize).min(nb - 1);
        let z = p.z + g.radius[i];
        if top[b].is_nan() || z > top[b] {
            top[b] = z;
        }
    }
    let pts: Vec<(f64, f64)> = top
        .iter()
        .enumerate()
        .map(|(b, &z)| ((b as f64 + 0.5) * bin, z))
        .filter(|(x, z)| !z.is_nan() && *x >= 0.25 * front && *x <= 0.75 * front)
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sz) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, mz) = (sx / n, sz / n);
    let (sxz, sxx) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + (p.0 - mx) * (p.1 - mz), a.1 + (p.0 - mx).powi(2)));
    Some((-(sxz / sxx)).atan().to_degrees())
}
