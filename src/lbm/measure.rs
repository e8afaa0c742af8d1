//! Measurements of an LBM state (scenes.md section 5): H(t), L(t), mass, speeds, energies.

use super::cpu::macroscopic::NodeFields;
use super::state::{Topology, GAS, INTERFACE, LIQUID, SOLID};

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
    /// H of the main deposit: the cells with fill >= 0.5 connected (through the 18
    /// neighbours) to the deposit's cell at the back wall on the floor [m].
    pub height_main: f64,
    /// L of the main deposit (its furthest cell in the lowest layer) [m].
    pub front_main: f64,
    /// Mass of the material outside the main deposit [kg] (jets, droplets, stranded mass).
    pub detached_mass: f64,
}

/// True for an interface or liquid node.
pub fn is_fluid(f: &NodeFields) -> bool {
    f.cell_type == INTERFACE || f.cell_type == LIQUID
}

/// Shares of the fluid (interface and liquid) nodes whose relaxation time sits at the
/// clamp: (at tau_min, at tau_max), physics.md 2.3. The clamp hides what the rheology asked
/// for there: a share at tau_max is material stiffer than the lattice can hold (a Bingham
/// plug, a frictional body at rest), at tau_min material more fluid than BGK can run.
/// tau is recovered from each node's viscosity and density, eta = rho (tau - 1/2) / 3;
/// a node counts as pinned within 1e-4 of (tau_bound - 1/2).
pub fn pinned_shares(fields: &[NodeFields], units: &crate::units::Units, tau_min: f64, tau_max: f64) -> (f64, f64) {
    let (mut n, mut lo, mut hi) = (0usize, 0usize, 0usize);
    for f in fields {
        if is_fluid(f) && f.density > 0.0 {
            n += 1;
            let excess = 3.0 * units.kinematic_viscosity_to_lattice(f.viscosity / f.density);
            if excess <= (tau_min - 0.5) * (1.0 + 1e-4) {
                lo += 1;
            } else if excess >= (tau_max - 0.5) * (1.0 - 1e-4) {
                hi += 1;
            }
        }
    }
    if n == 0 {
        return (0.0, 0.0);
    }
    (lo as f64 / n as f64, hi as f64 / n as f64)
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
    main_deposit(topo, fields, dx, lowest_layer, &mut m);
    m
}

/// Flood-fill the cells with fill >= 0.5 from the one nearest the back wall in the lowest
/// layer; measure H and L of that connected deposit and the mass outside it.
fn main_deposit(topo: &Topology, fields: &[NodeFields], dx: f64, lowest_layer: usize, m: &mut LbmMeasures) {
    let full = |n: usize| fields[n].cell_type != SOLID && fields[n].cell_type != GAS && fields[n].fill >= 0.5;
    let seed = (0..fields.len()).filter(|&n| full(n) && topo.coords(n)[2] == lowest_layer).min_by_key(|&n| topo.coords(n)[0]);
    let Some(seed) = seed else {
        m.detached_mass = m.mass;
        return;
    };
    let mut in_main = vec![false; fields.len()];
    let mut stack = vec![seed];
    in_main[seed] = true;
    while let Some(n) = stack.pop() {
        let pos = topo.coords(n);
        for i in 1..19 {
            if let super::state::Source::Node(s) = topo.step(pos, super::lattice::C[i]) {
                if !in_main[s] && full(s) {
                    in_main[s] = true;
                    stack.push(s);
                }
            }
        }
    }
    // the partly filled surface cells next to the deposit belong to it
    let mut main_mass = 0.0;
    for (n, f) in fields.iter().enumerate() {
        let pos = topo.coords(n);
        let attached = in_main[n]
            || (f.cell_type != SOLID
                && f.cell_type != GAS
                && (1..19).any(|i| matches!(topo.step(pos, super::lattice::C[i]), super::state::Source::Node(s) if in_main[s])));
        if attached {
            main_mass += f.mass;
        }
        if in_main[n] {
            m.height_main = m.height_main.max((pos[2] + 1) as f64 * dx);
            if pos[2] == lowest_layer {
                m.front_main = m.front_main.max((pos[0] + 1) as f64 * dx);
            }
        }
    }
    m.detached_mass = (m.mass - main_mass).max(0.0);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BoundaryKind;

    #[test]
    fn pinned_shares_count_the_fluid_nodes_at_each_clamp() {
        let u = crate::units::Units { dx: 1.6e-3, dt: 2e-6, rho: 1713.0 };
        // a node of lattice density rho and relaxation time tau, as macroscopic writes it
        let node = |ty: u32, rho: f64, tau: f64| NodeFields {
            cell_type: ty,
            density: u.density_to_si(rho),
            viscosity: u.viscosity_to_si(rho * (tau - 0.5) / 3.0),
            ..Default::default()
        };
        let (tmin, tmax) = (0.500001, 1.8);
        let f = vec![
            node(2, 1.0001, tmin),
            node(2, 0.9999, tmax),
            node(1, 1.0, tmax),
            node(2, 1.0, 0.9),
            node(0, 0.0, 0.5), // gas: not counted
            node(3, 0.0, 0.5), // solid: not counted
        ];
        let (lo, hi) = pinned_shares(&f, &u, tmin, tmax);
        assert_eq!((lo, hi), (0.25, 0.5));
        assert_eq!(pinned_shares(&f[4..], &u, tmin, tmax), (0.0, 0.0));
    }

    #[test]
    fn main_deposit_excludes_a_detached_blob() {
        let topo = Topology { dims: [10, 1, 4], boundaries: [BoundaryKind::Wall, BoundaryKind::Wall, BoundaryKind::Periodic, BoundaryKind::Periodic, BoundaryKind::Wall, BoundaryKind::Wall] };
        let mut f = vec![NodeFields::default(); topo.len()];
        let mut set = |x: usize, z: usize| {
            let n = topo.index([x, 0, z]);
            f[n] = NodeFields { fill: 1.0, cell_type: 2, mass: 1.0, ..Default::default() };
        };
        // a deposit 3 cells long, 3 high at the back; a blob of 2 cells at x = 7, 8
        for (x, h) in [(0, 3), (1, 2), (2, 1)] {
            for z in 0..h {
                set(x, z);
            }
        }
        set(7, 0);
        set(8, 0);
        let m = measure(&topo, &f, 0.01, 9.81);
        assert!((m.front - 0.09).abs() < 1e-12 && (m.front_main - 0.03).abs() < 1e-12, "{m:?}");
        assert!((m.height_main - 0.03).abs() < 1e-12);
        assert!((m.detached_mass - 2.0).abs() < 1e-12);
    }
}
