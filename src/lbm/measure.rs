//! Measurements of an LBM state (scenes.md section 5): H(t), L(t), mass, speeds, energies.

use super::cpu::macroscopic::NodeFields;
use super::state::{Topology, GAS, SOLID};

/// What is measured on the fields of one output time (SI units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LbmMeasures {
    /// H: top face of the highest cell with fill >= 0.5 [m].
    pub height: f64,
    /// L: downstream face of the furthest cell with fill >= 0.5 in the lowest fluid layer [m].
    pub front: f64,
    /// Total fluid mass [kg].
    pub mass: f64,
    /// Largest node speed [m/s].
    pub max_speed: f64,
    /// Kinetic energy sum m u^2 / 2 [J].
    pub kinetic: f64,
    /// Potential energy sum m |g| z above the floor [J].
    pub potential: f64,
    /// Non-finite values found (a diverged state).
    pub non_finite: bool,
}

/// Measure the fields. `g` is |g| [m/s^2], `dx` the spacing [m].
pub fn measure(topo: &Topology, fields: &[NodeFields], dx: f64, g: f64) -> LbmMeasures {
    let mut m = LbmMeasures::default();
    let mut lowest_layer = usize::MAX;
    for (n, f) in fields.iter().enumerate() {
        if f.cell_type == SOLID {
            continue;
        }
        m.mass += f.mass;
        if f.cell_type == GAS {
            continue;
        }
        let c = topo.coords(n);
        let v2 = f.velocity.iter().map(|v| v * v).sum::<f64>();
        if !v2.is_finite() || !f.pressure.is_finite() || !f.mass.is_finite() {
            m.non_finite = true;
        }
        m.max_speed = m.max_speed.max(v2.sqrt());
        m.kinetic += 0.5 * f.mass * v2;
        m.potential += f.mass * g * (c[2] as f64 + 0.5) * dx;
        if f.fill >= 0.5 {
            m.height = m.height.max((c[2] + 1) as f64 * dx);
            lowest_layer = lowest_layer.min(c[2]);
        }
    }
    for (n, f) in fields.iter().enumerate() {
        let c = topo.coords(n);
        if c[2] == lowest_layer && f.cell_type != SOLID && f.cell_type != GAS && f.fill >= 0.5 {
            m.front = m.front.max((c[0] + 1) as f64 * dx);
        }
    }
    m
}

/// Height of the material over each (x, y) column: the top face of the highest cell with
/// fill >= 0.5 (0 where there is none) [m], row-major in x then y (`fluid2DExpTime`).
pub fn topography(topo: &Topology, fields: &[NodeFields], dx: f64) -> Vec<f64> {
    let [nx, ny, _] = topo.dims;
    let mut h = vec![0.0; nx * ny];
    for (n, f) in fields.iter().enumerate() {
        if f.cell_type != SOLID && f.cell_type != GAS && f.fill >= 0.5 {
            let c = topo.coords(n);
            let k = c[0] + nx * c[1];
            h[k] = f64::max(h[k], (c[2] + 1) as f64 * dx);
        }
    }
    h
}

/// Slope of the free surface [deg]: least-squares fit of the topography (averaged over y)
/// between 25% and 75% of the runout `l_f` (scenes.md 5); None with fewer than 3 points.
pub fn surface_slope_deg(topo: &Topology, topo_h: &[f64], dx: f64, l_f: f64) -> Option<f64> {
    let [nx, ny, _] = topo.dims;
    let mut pts = Vec::new();
    for i in 0..nx {
        let x = (i as f64 + 0.5) * dx;
        if x >= 0.25 * l_f && x <= 0.75 * l_f {
            let h = (0..ny).map(|j| topo_h[i + nx * j]).sum::<f64>() / ny as f64;
            pts.push((x, h));
        }
    }
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx) * (p.0 - mx)));
    Some((-(sxy / sxx)).atan().to_degrees())
}
