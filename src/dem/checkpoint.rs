//! The DEM's state in a checkpoint ([`crate::run::checkpoint`]): the grains with all six
//! Gear values of position and angular velocity (scaled to the step), the contact table
//! with its Cundall-Strack springs, and on the CPU path the pair list with its springs, the
//! positions it was built at and the grains' order (`cpu::sort_grains`), so that a resumed
//! run repeats the uninterrupted one bit for bit.

use glam::DVec3;

use super::cpu::contacts::{GrainTerms, PairConstants};
use super::cpu::neighbours::{wall_coefficients_of, PairList};
use super::cpu::sort_grains::GrainOrder;
use super::geometry::Wall;
use super::params::DemParams;
use super::state::{ContactSlot, ContactTable, Grains};
use crate::error::{Error, Result};
use crate::run::checkpoint::Sections;

fn flat(v: &[DVec3]) -> Vec<f64> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

fn vectors(v: &[f64]) -> Vec<DVec3> {
    v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect()
}

/// Store the grains' Gear values and the step they are scaled to.
pub fn save_grains(s: &mut Sections, g: &Grains) {
    s.put("dem.radius", &g.radius);
    s.put("dem.dt", &[g.dt]);
    s.put("dem.x", &g.x.iter().flat_map(|x| flat(x)).collect::<Vec<f64>>());
    s.put("dem.w", &g.w.iter().flat_map(|w| flat(w)).collect::<Vec<f64>>());
}

/// Take the grains' Gear values into `g`, which must be the same grains (same radii).
pub fn restore_grains(s: &Sections, g: &mut Grains) -> Result<()> {
    let n = g.len();
    let radius: Vec<f64> = s.get_len("dem.radius", n)?;
    if radius != g.radius {
        return Err(Error::Input("checkpoint: the grains' radii differ from this scene's: the checkpoint is of another scene".into()));
    }
    let dt: Vec<f64> = s.get_len("dem.dt", 1)?;
    let gear = |name: &str| -> Result<Vec<[DVec3; 6]>> {
        let v: Vec<f64> = s.get_len(name, 18 * n)?;
        Ok(v.chunks_exact(18).map(|c| std::array::from_fn(|k| DVec3::new(c[3 * k], c[3 * k + 1], c[3 * k + 2]))).collect())
    };
    g.x = gear("dem.x")?;
    g.w = gear("dem.w")?;
    g.dt = dt[0];
    Ok(())
}

/// Store the grains' order (`CpuDem::order`: the input's index of the grain in each slot,
/// the step of the last sort, the sorts so far) and the steps taken.
pub fn save_order(s: &mut Sections, o: &GrainOrder, steps: u64, n: usize) {
    let id: Vec<u32> = (0..n).map(|k| o.id_of(k) as u32).collect();
    s.put("dem.order.id", &id);
    s.put("dem.order.sorted_at", &[o.sorted_at.map_or(u64::MAX, |v| v)]);
    s.put("dem.order.sorts", &[o.sorts]);
    s.put("dem.steps", &[steps]);
}

/// The grains' order and the steps taken from a checkpoint of `n` grains; the order must
/// name each grain once.
pub fn restore_order(s: &Sections, n: usize) -> Result<(GrainOrder, u64)> {
    let id: Vec<u32> = s.get_len("dem.order.id", n)?;
    let mut seen = vec![false; n];
    for &i in &id {
        if i as usize >= n || std::mem::replace(&mut seen[i as usize], true) {
            return Err(Error::Input(format!("checkpoint: section dem.order.id names grain {i} twice or past the {n} grains; it must name each grain once")));
        }
    }
    let at = s.get_len::<u64>("dem.order.sorted_at", 1)?[0];
    let sorts = s.get_len::<u64>("dem.order.sorts", 1)?[0];
    let steps = s.get_len::<u64>("dem.steps", 1)?[0];
    Ok((GrainOrder { id, sorted_at: (at != u64::MAX).then_some(at), sorts }, steps))
}

/// Store a contact table (partners and springs).
pub fn save_table(s: &mut Sections, t: &ContactTable) {
    s.put("dem.table.slots", &[t.max_contacts as u64]);
    s.put("dem.table.partner", &t.slots.iter().map(|c| c.partner).collect::<Vec<u32>>());
    s.put("dem.table.spring", &flat(&t.slots.iter().map(|c| c.spring).collect::<Vec<_>>()));
}

/// A contact table from a checkpoint, which must have `len` slots.
pub fn restore_table(s: &Sections, len: usize) -> Result<ContactTable> {
    let mc: Vec<u64> = s.get_len("dem.table.slots", 1)?;
    let partner: Vec<u32> = s.get_len("dem.table.partner", len)?;
    let spring = vectors(&s.get_len::<f64>("dem.table.spring", 3 * len)?);
    Ok(ContactTable { slots: partner.into_iter().zip(spring).map(|(partner, spring)| ContactSlot { partner, spring }).collect(), max_contacts: mc[0] as usize })
}

impl PairList {
    /// Store the list, its springs of the step's start and the positions it was built at.
    pub fn save(&self, s: &mut Sections) {
        s.put("dem.pairs", &self.pairs.iter().flatten().copied().collect::<Vec<u32>>());
        s.put("dem.pairs.row_start", &self.row_start);
        s.put("dem.pairs.adj_start", &self.adj_start);
        s.put("dem.pairs.adj", &self.adj);
        s.put("dem.pairs.springs", &flat(&self.springs[0]));
        s.put("dem.pairs.built_at", &flat(&self.built_at));
        s.put("dem.pairs.builds", &[self.builds]);
    }

    /// Take the list from a checkpoint (the grid and bins are rebuilt at the next build; the
    /// pairs' constants are computed from `p` and the restored grains `g`, the near walls
    /// from `walls` and the positions the list was built at).
    pub fn restore(&mut self, s: &Sections, p: &DemParams, g: &Grains, walls: &[Wall]) -> Result<()> {
        self.pairs = s.get::<u32>("dem.pairs")?.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        self.row_start = s.get("dem.pairs.row_start")?;
        self.adj_start = s.get("dem.pairs.adj_start")?;
        self.adj = s.get("dem.pairs.adj")?;
        self.springs[0] = vectors(&s.get::<f64>("dem.pairs.springs")?);
        self.springs[1] = vec![DVec3::ZERO; self.pairs.len()];
        self.built_at = vectors(&s.get::<f64>("dem.pairs.built_at")?);
        self.builds = s.get_len::<u64>("dem.pairs.builds", 1)?[0];
        if self.springs[0].len() != self.pairs.len() || self.adj.len() != 2 * self.pairs.len() {
            return Err(Error::Input("checkpoint: the pair list's sections disagree in length".into()));
        }
        if self.pairs.iter().flatten().any(|&i| i as usize >= g.len()) {
            return Err(Error::Input(format!("checkpoint: the pair list names a grain past the {} restored", g.len())));
        }
        self.constants = self.pairs.iter().map(|&[i, j]| PairConstants::new(p, g, i as usize, j as usize)).collect();
        self.grain_terms = (0..g.len()).map(|i| GrainTerms::new(g, i)).collect();
        wall_coefficients_of(p, g, 0..g.len(), &mut self.wall_coefficients);
        if !self.built_at.is_empty() && self.built_at.len() != g.len() {
            // (an empty list was never built: the next step builds it)
            return Err(Error::Input(format!("checkpoint: the pair list was built for {} grains, {} restored", self.built_at.len(), g.len())));
        }
        self.mark_near_walls(g, walls);
        Ok(())
    }
}
