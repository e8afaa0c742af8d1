//! LBM scene builder: the lattice, the solid obstacle nodes and a block of fluid at rest
//! with hydrostatic density (scenes.md sections 2-4).

use crate::config::{LoadedConfig, ObstacleConfig};
use crate::error::{Error, Result};
use crate::lbm::lattice::{feq_dev, Q};
use crate::lbm::params::LbmParams;
use crate::lbm::state::{solid_flag, CellState, Lattice, Source, Surface, Topology, GAS, INTERFACE, LIQUID, SOLID, TYPE_MASK};

/// Fraction of the cell [lo, lo + 1) (lattice units) inside [a, b].
fn overlap(lo: f64, a: f64, b: f64) -> f64 {
    ((lo + 1.0).min(b) - lo.max(a)).clamp(0.0, 1.0)
}

/// Mark the nodes of each obstacle solid (a node is solid when its centre lies inside).
pub fn obstacle_nodes(l: &LoadedConfig, p: &LbmParams, topo: &Topology, flags: &mut [u32]) -> Result<Vec<String>> {
    let dx = p.units.dx;
    let mut names = Vec::new();
    for (k, o) in l.config.obstacles.iter().enumerate() {
        names.push(o.name().to_string());
        let inside: Box<dyn Fn([f64; 3]) -> bool> = match o {
            ObstacleConfig::Box { min, max, .. } => {
                // a box that reaches a face of the domain reaches the face of the lattice
                // (the lattice rounds the domain to whole spacings)
                let size = l.config.domain.size;
                let lo: [f64; 3] = std::array::from_fn(|a| if min[a] <= 0.0 { f64::NEG_INFINITY } else { min[a] });
                let hi: [f64; 3] = std::array::from_fn(|a| if max[a] >= size[a] - 1e-12 { f64::INFINITY } else { max[a] });
                Box::new(move |x: [f64; 3]| (0..3).all(|a| x[a] >= lo[a] && x[a] < hi[a]))
            }
            ObstacleConfig::Spheres { file, .. } => {
                let spheres = crate::scene::obstacle::read_spheres(&l.resolve(file))?;
                Box::new(move |x: [f64; 3]| {
                    spheres.iter().any(|s| (glam::DVec3::from(x) - s.0).length_squared() < s.1 * s.1)
                })
            }
        };
        let mut count = 0;
        for n in 0..topo.len() {
            let c = topo.coords(n);
            let x = [(c[0] as f64 + 0.5) * dx, (c[1] as f64 + 0.5) * dx, (c[2] as f64 + 0.5) * dx];
            if inside(x) {
                flags[n] = solid_flag(k);
                count += 1;
            }
        }
        if count == 0 {
            return Err(Error::Config(format!(
                "obstacles[{k}] ({}) covers no lattice node centre at unit_length = {dx} m: make it at least one spacing thick",
                o.name()
            )));
        }
    }
    Ok(names)
}

/// The initial lattice of a fluid-block scene: liquid inside the block, interface cells
/// (fill = the part of the cell inside the block) on its surface, gas elsewhere; with
/// `solvers.free_surface` off every non-solid node is liquid. Density is hydrostatic below
/// the top of the fluid, rho = 1 + 3 |g_z| (h - z), so the pressure-dependent rheologies
/// start from the overburden; the velocity is `lbm.initial_velocity`.
pub fn build(l: &LoadedConfig, p: &LbmParams) -> Result<(Lattice, Vec<String>)> {
    let topo = Topology { dims: p.dims, boundaries: p.boundaries };
    let n = topo.len();
    let mut flags = vec![GAS; n];
    let names = obstacle_nodes(l, p, &topo, &mut flags)?;
    let s = &l.config.scene;
    let dx = p.units.dx;
    let (lo, hi) = if p.free_surface {
        // a block that reaches a face of the domain reaches the face of the lattice (the
        // lattice rounds the domain to whole spacings)
        let size = l.config.domain.size;
        let lo: [f64; 3] = std::array::from_fn(|a| if s.block_min[a] <= 0.0 { 0.0 } else { s.block_min[a] / dx });
        let hi: [f64; 3] = std::array::from_fn(|a| if s.block_max[a] >= size[a] - 1e-12 { p.dims[a] as f64 } else { s.block_max[a] / dx });
        (lo, hi)
    } else {
        ([0.0; 3], p.dims.map(|d| d as f64))
    };
    let mut fill = vec![0.0; n];
    for (i, fl) in flags.iter_mut().enumerate() {
        if *fl & TYPE_MASK == SOLID {
            continue;
        }
        let c = topo.coords(i);
        let phi: f64 = (0..3).map(|a| overlap(c[a] as f64, lo[a], hi[a])).product();
        fill[i] = phi;
        *fl = if !p.free_surface || phi >= 1.0 - 1e-9 {
            LIQUID
        } else if phi > 1e-9 {
            INTERFACE
        } else {
            GAS
        };
    }
    if p.free_surface {
        // liquid must not touch gas: the outer layer of full cells becomes interface
        let snapshot = flags.clone();
        for i in 0..n {
            if snapshot[i] & TYPE_MASK == LIQUID {
                let pos = topo.coords(i);
                let touches_gas = (1..Q).any(|d| matches!(topo.step(pos, crate::lbm::lattice::C[d]), Source::Node(s) if snapshot[s] & TYPE_MASK == GAS));
                if touches_gas {
                    flags[i] = INTERFACE;
                }
            }
        }
    }
    let gz = -p.gravity[2];
    let top = hi[2];
    let u0 = p.initial_velocity;
    let mut f = vec![[0.0; Q]; n];
    let mut cell = vec![CellState::default(); n];
    let mut surface = vec![Surface::default(); n];
    for i in 0..n {
        let ty = flags[i] & TYPE_MASK;
        if ty == GAS || ty == SOLID {
            continue;
        }
        let z = topo.coords(i)[2] as f64 + 0.5;
        let rho = 1.0 + 3.0 * gz * (top - z).max(0.0);
        let tau = if p.rheology.is_constant() { p.rheology.newtonian_tau() } else { p.rheology.relaxation_time(rho, crate::lbm::rheology::lattice_pressure(rho), 0.0, 0.0) };
        for (k, fk) in f[i].iter_mut().enumerate() {
            *fk = feq_dev(k, rho, u0);
        }
        let eps = if ty == LIQUID { 1.0 } else { fill[i] };
        cell[i] = CellState { mass: eps * rho, tau, rho, u: u0 };
        surface[i] = Surface { fill: eps, massex: 0.0 };
    }
    let force = vec![[0.0; 6]; n];
    Ok((Lattice { topo, f, flags, cell, surface, force }, names))
}
