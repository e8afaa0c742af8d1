//! CPU twin of `shaders/dem/list_neighbours.wgsl`: per-grain neighbour lists with a skin
//! (Verlet lists), the candidates of the GPU's `contacts` pass.
//!
//! For every grain i, the grains j != i of the 27 cells around it (cells at least
//! `2 r_max + skin` wide, [`list_grid`]) with `|x_j - x_i| < r_i + r_j + skin`, in the
//! order of the cell walk. The lists serve every evaluation until some grain has moved
//! more than half the skin since they were built ([`NeighbourLists::stale`]): two grains
//! then have closed their gap by at most the skin, so no contact is missed. The GPU
//! checks this in the passes that move grains and rebuilds (bin, then these lists) only
//! when it is crossed. Unlike the CPU step's pair list (`neighbours.rs`, each pair once),
//! each pair is listed from both sides: the GPU gathers without float atomics.

use glam::DVec3;

use crate::dem::grid::{CellBins, Grid};
use crate::dem::state::Grains;

/// Skin of the neighbour lists [m] for grains of radius up to `r_max` [m]: a tenth of the
/// largest diameter, as the CPU's pair list (`step::NEIGHBOUR_SKIN`).
pub fn skin(r_max: f64) -> f64 {
    crate::dem::step::NEIGHBOUR_SKIN * 2.0 * r_max
}

/// Entries per grain's list: twice the contact table's slots (a grain lists the grains
/// within its reach plus the skin, more than it touches).
pub fn max_neighbours(max_contacts: usize) -> usize {
    2 * max_contacts
}

/// The binning grid the lists are built from: cells `2 r_max + skin` wide over a domain of
/// `size` [m].
pub fn list_grid(size: [f64; 3], r_max: f64, skin: f64, n_grains: usize) -> Grid {
    Grid::new(size, r_max + 0.5 * skin, n_grains)
}

/// The neighbour lists of every grain (the GPU's `neighbours` and `built_at` buffers).
#[derive(Debug, Clone, Default)]
pub struct NeighbourLists {
    /// Skin [m].
    pub skin: f64,
    /// Entries per grain.
    pub max: usize,
    /// Grains found within reach plus skin, per grain (may exceed `max`: those past it
    /// are not listed and count as overflow in `contacts`).
    pub count: Vec<u32>,
    /// The listed grains of grain i at `i * max ..`, `min(count, max)` of them.
    pub entries: Vec<u32>,
    /// Positions at the last build [m].
    pub built_at: Vec<DVec3>,
}

impl NeighbourLists {
    /// Empty lists for `n` grains.
    pub fn new(n: usize, max: usize, skin: f64) -> Self {
        Self { skin, max, count: vec![0; n], entries: vec![0; n * max], built_at: vec![DVec3::ZERO; n] }
    }

    /// The listed grains of grain i.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        let k = (self.count[i] as usize).min(self.max);
        &self.entries[i * self.max..i * self.max + k]
    }

    /// Grains within reach that did not fit grain i's list.
    #[inline]
    pub fn unlisted(&self, i: usize) -> u32 {
        self.count[i].saturating_sub(self.max as u32)
    }

    /// Whether some grain has moved more than half the skin since the build (the check of
    /// `skin.wgsl`).
    pub fn stale(&self, g: &Grains) -> bool {
        self.built_at.len() != g.len() || (0..g.len()).any(|i| (g.x[i][0] - self.built_at[i]).length_squared() > 0.25 * self.skin * self.skin)
    }
}

/// `list_neighbours`: rebuild the lists of every grain from the cell bins of `grid` (the
/// output of `bin`), and record the positions they were built at.
pub fn list_neighbours(grid: &Grid, bins: &CellBins, g: &Grains, lists: &mut NeighbourLists) {
    let n = g.len();
    let max = lists.max;
    lists.count.resize(n, 0);
    lists.entries.resize(n * max, 0);
    lists.built_at.resize(n, DVec3::ZERO);
    for i in 0..n {
        let xi = g.x[i][0];
        let ri = g.radius[i];
        let mut k = 0usize;
        let row = &mut lists.entries[i * max..(i + 1) * max];
        bins.for_each_near(grid, xi, |j| {
            if j != i {
                let reach = ri + g.radius[j] + lists.skin;
                if (g.x[j][0] - xi).length_squared() < reach * reach {
                    if k < max {
                        row[k] = j as u32;
                    }
                    k += 1;
                }
            }
        });
        lists.count[i] = k as u32;
        lists.built_at[i] = xi;
    }
}
