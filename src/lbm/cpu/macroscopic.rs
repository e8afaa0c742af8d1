//! CPU twin of `shaders/lbm/macroscopic.wgsl`: the output fields in SI units.

use rayon::prelude::*;

use crate::lbm::params::LbmParams;
use crate::lbm::state::{node_mass, CellState, Surface, Topology, GAS, SOLID, TYPE_MASK};

/// Fields of one node for output, SI units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NodeFields {
    /// Velocity [m/s].
    pub velocity: [f64; 3],
    /// Pressure above the gas pressure, (rho - 1) / 3 [Pa].
    pub pressure: f64,
    /// Density rho [kg/m^3] (0 in gas and solid nodes).
    pub density: f64,
    /// Dynamic viscosity of the last collision, rho (tau - 1/2) / 3 [Pa s].
    pub viscosity: f64,
    /// Fill (1 liquid, 0 gas).
    pub fill: f64,
    /// Cell type (0 gas, 1 interface, 2 liquid, 3 solid).
    pub cell_type: u32,
    /// Fluid mass of the node, with the excess it hands on [kg] ([`node_mass`]).
    pub mass: f64,
}

/// Convert the node state to SI output fields (zero in gas and solid nodes).
pub fn macroscopic(p: &LbmParams, topo: &Topology, flags: &[u32], cell: &[CellState], surface: &[Surface]) -> Vec<NodeFields> {
    let u = &p.units;
    (0..flags.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|n| {
            let ty = flags[n] & TYPE_MASK;
            if ty == GAS || ty == SOLID {
                let mass = if ty == GAS { u.mass_to_si(node_mass(topo, flags, cell, surface, n)) } else { 0.0 };
                return NodeFields { cell_type: ty, mass, ..Default::default() };
            }
            let c = &cell[n];
            NodeFields {
                velocity: c.u.map(|v| u.velocity_to_si(v)),
                pressure: u.stress_to_si((c.rho - 1.0) / 3.0),
                density: u.density_to_si(c.rho),
                viscosity: u.viscosity_to_si(c.rho * (c.tau - 0.5) / 3.0),
                fill: surface[n].fill,
                cell_type: ty,
                mass: u.mass_to_si(node_mass(topo, flags, cell, surface, n)),
            }
        })
        .collect()
}
