//! The LBM's state in a checkpoint ([`crate::run::checkpoint`]): post-collision
//! populations, cell types, mass, tau, density and velocity, fill and excess mass, and the
//! obstacle link forces summed since the last sample. A backend rebuilt from it continues
//! the run bit for bit on the CPU path (f32 values round-trip exactly on the GPU path).

use super::lattice::Q;
use super::state::{CellState, Lattice, Surface, Topology};
use crate::error::{Error, Result};
use crate::run::checkpoint::Sections;

/// Store the whole lattice state.
pub fn save_lattice(s: &mut Sections, l: &Lattice) {
    s.put("lbm.dims", &l.topo.dims.map(|d| d as u64));
    s.put("lbm.f", &l.f.iter().flatten().copied().collect::<Vec<f64>>());
    s.put("lbm.flags", &l.flags);
    s.put("lbm.cell", &l.cell.iter().flat_map(|c| [c.mass, c.tau, c.rho, c.u[0], c.u[1], c.u[2]]).collect::<Vec<f64>>());
    s.put("lbm.surface", &l.surface.iter().flat_map(|c| [c.fill, c.massex]).collect::<Vec<f64>>());
    s.put("lbm.force", &l.force.iter().flatten().copied().collect::<Vec<f64>>());
}

/// The lattice state of a checkpoint, which must be of a lattice of `topo`'s size.
pub fn restore_lattice(s: &Sections, topo: Topology) -> Result<Lattice> {
    let dims: Vec<u64> = s.get_len("lbm.dims", 3)?;
    if dims != topo.dims.map(|d| d as u64) {
        return Err(Error::Input(format!("checkpoint: lattice {dims:?}, this scene's is {:?}: the checkpoint is of another scene", topo.dims)));
    }
    let n = topo.len();
    let f: Vec<f64> = s.get_len("lbm.f", Q * n)?;
    let cell: Vec<f64> = s.get_len("lbm.cell", 6 * n)?;
    let surface: Vec<f64> = s.get_len("lbm.surface", 2 * n)?;
    let force: Vec<f64> = s.get_len("lbm.force", 6 * n)?;
    Ok(Lattice {
        topo,
        f: f.chunks_exact(Q).map(|c| c.try_into().unwrap()).collect(),
        flags: s.get_len("lbm.flags", n)?,
        cell: cell.chunks_exact(6).map(|c| CellState { mass: c[0], tau: c[1], rho: c[2], u: [c[3], c[4], c[5]] }).collect(),
        surface: surface.chunks_exact(2).map(|c| Surface { fill: c[0], massex: c[1] }).collect(),
        force: force.chunks_exact(6).map(|c| c.try_into().unwrap()).collect(),
    })
}
