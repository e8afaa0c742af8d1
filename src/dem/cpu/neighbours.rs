//! Pair lists with a skin for the CPU path (Verlet lists): every pair of grains that may
//! touch is listed once, from a cell binning of cells `2 r_max + skin` wide, and the list
//! serves every step until some grain has moved half the skin since it was built. The GPU
//! path keeps per-grain lists with the same skin (`list_neighbours.rs`); both find the same contacts
//! (`tests/neighbours.rs`). Each pair carries its Cundall-Strack spring, and a rebuild
//! carries the springs of the pairs that stay listed over to the new list.

use glam::DVec3;

use super::bin::bin_cells;
use super::contacts::{GrainTerms, PairConstants};
use crate::dem::contact_law::Coefficients;
use crate::dem::geometry::Wall;
use crate::dem::params::DemParams;
use crate::dem::grid::{CellBins, Grid};
use crate::dem::state::Grains;

/// Bit of an adjacency entry set when the grain is the pair's second grain.
pub const SECOND: u32 = 1 << 31;
/// Mask of the pair index in an adjacency entry.
pub const PAIR_INDEX: u32 = SECOND - 1;

/// A pair list: every pair (i, j), i < j, with `|x_j - x_i| < r_i + r_j + skin` when the
/// list was built, sorted by i; each grain's pairs in both directions (`adjacent`); the
/// pairs' springs, seen from their first grain.
#[derive(Debug, Clone)]
pub struct PairList {
    /// Skin [m].
    pub skin: f64,
    /// Grid of cells `2 r_max + skin` wide.
    pub grid: Grid,
    /// Bins over that grid.
    pub bins: CellBins,
    /// The pairs (i, j), i < j, sorted by i.
    pub pairs: Vec<[u32; 2]>,
    /// What each pair's contact law needs of its two grains, computed at the build.
    pub constants: Vec<PairConstants>,
    /// What each grain's contact sums divide by, computed at the build.
    pub grain_terms: Vec<GrainTerms>,
    /// Each grain's coefficients against fixed geometry (effective mass and radius the
    /// grain's) where the law's stiffnesses are constant (`Coefficients::constant`: the
    /// same for every overlap, to the bit); empty otherwise.
    pub wall_coefficients: Vec<Coefficients>,
    /// First pair of each i, n + 1 entries.
    pub row_start: Vec<u32>,
    /// Start of each grain's adjacency, n + 1 entries.
    pub adj_start: Vec<u32>,
    /// Pair indices of each grain, with [`SECOND`] set where it is the second grain.
    pub adj: Vec<u32>,
    /// Springs eps [m] of each pair, seen from its first grain: `[0]` of the step's start
    /// (read), `[1]` written by the contacts stage; they swap at the end of a step.
    pub springs: [Vec<DVec3>; 2],
    /// Per grain, the active walls (bit k: wall k) it was nearer than its radius plus the
    /// skin to at the build: the only walls it may touch before the next build, since a
    /// grain moves less than half the skin in between (`wall_overlap`: `xi = r - (n . x -
    /// offset)`).
    pub near_walls: Vec<u32>,
    /// Positions at the last build [m].
    pub built_at: Vec<DVec3>,
    /// Number of builds so far.
    pub builds: u64,
    /// Scratch of the build: each grain's cell coordinates, the box of cells that hold
    /// grains, the rows of a build on one thread.
    cells: Vec<[i32; 3]>,
    within: [[i32; 2]; 3],
    part: RowsPart,
    old_pairs: Vec<[u32; 2]>,
    old_row_start: Vec<u32>,
    old_springs: Vec<DVec3>,
    fill: Vec<u32>,
    /// The slot each grain held before the grains were renumbered since the last build
    /// (empty: not renumbered), for carrying the springs over.
    renumbered: Vec<u32>,
}

impl PairList {
    /// An empty list with the given skin [m] for grains of radius up to `r_max` [m] in a
    /// domain of `size` [m].
    pub fn new(skin: f64, size: [f64; 3], r_max: f64, n: usize) -> Self {
        Self {
            skin,
            grid: Grid::new(size, r_max + 0.5 * skin, n),
            bins: CellBins::default(),
            pairs: Vec::new(),
            constants: Vec::new(),
            grain_terms: Vec::new(),
            wall_coefficients: Vec::new(),
            row_start: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
            springs: [Vec::new(), Vec::new()],
            near_walls: Vec::new(),
            built_at: Vec::new(),
            builds: 0,
            cells: Vec::new(),
            within: [[0, -1]; 3],
            part: RowsPart::default(),
            old_pairs: Vec::new(),
            old_row_start: Vec::new(),
            old_springs: Vec::new(),
            fill: Vec::new(),
            renumbered: Vec::new(),
        }
    }

    /// The adjacency entries of grain i.
    #[inline]
    pub fn adjacent(&self, i: usize) -> &[u32] {
        &self.adj[self.adj_start[i] as usize..self.adj_start[i + 1] as usize]
    }

    /// Whether some grain has moved more than half the skin since the last build (or the
    /// list was never built).
    pub fn stale(&self, g: &Grains) -> bool {
        self.built_at.len() != g.len() || g.x.iter().enumerate().any(|(i, x)| self.moved(i, x[0]))
    }

    /// Whether grain i, now at `pos` [m], has moved more than half the skin since the list
    /// was built (the list must have been built for this many grains).
    #[inline]
    pub fn moved(&self, i: usize, pos: DVec3) -> bool {
        (pos - self.built_at[i]).length_squared() > 0.25 * self.skin * self.skin
    }

    /// The grains were renumbered (`sort_grains`): the grain now in slot k held slot
    /// `prev[k]`. The list is stale until the next build, which carries the springs over
    /// from the pairs as they were numbered before.
    pub fn renumber(&mut self, prev: &[u32]) {
        self.renumbered.clear();
        self.renumbered.extend_from_slice(prev);
        self.built_at.clear();
    }

    /// Mark each grain's walls within its radius plus the skin of where the list was built
    /// (`near_walls` from `built_at`).
    pub fn mark_near_walls(&mut self, g: &Grains, walls: &[Wall]) {
        assert!(walls.len() <= 32, "a pair list marks at most 32 walls ({} given)", walls.len());
        let skin = self.skin;
        self.near_walls.clear();
        self.near_walls.extend(self.built_at.iter().zip(&g.radius).map(|(&x, &r)| near_walls_of(walls, x, r, skin)));
    }

    /// Rebuild when stale; returns whether it rebuilt.
    pub fn update(&mut self, p: &DemParams, g: &Grains, walls: &[Wall]) -> bool {
        if !self.stale(g) {
            return false;
        }
        self.build(p, g, walls);
        true
    }

    /// Build the list from the current positions, carrying the springs of the step's start
    /// (`springs[0]`) of pairs that stay listed, and mark each grain's walls within its
    /// radius plus the skin (`near_walls`; at most 32 walls). No allocation once the
    /// vectors have grown. The walls must stay as they are until the next build (a change
    /// of geometry makes the list stale: `CpuDem::set_geometry`).
    ///
    /// The three parts [`Self::begin_build`], [`Self::build_rows`] over all grains and
    /// [`Self::finish_build`]; a team of threads runs the middle one on ranges of grains
    /// side by side (`team`), for the same list.
    pub fn build(&mut self, p: &DemParams, g: &Grains, walls: &[Wall]) {
        self.begin_build(g);
        let mut part = std::mem::take(&mut self.part);
        self.build_rows(p, g, walls, 0..g.len(), &mut part);
        self.finish_build(g, std::slice::from_mut(&mut part));
        self.part = part;
    }

    /// The first part of a build (one thread): keep the old list for its springs, bin the
    /// grains, find each grain's cell and the box of cells that hold grains.
    pub fn begin_build(&mut self, g: &Grains) {
        std::mem::swap(&mut self.pairs, &mut self.old_pairs);
        std::mem::swap(&mut self.row_start, &mut self.old_row_start);
        std::mem::swap(&mut self.springs[0], &mut self.old_springs);
        let grid = self.grid;
        // the grains' cells, their bins, and the box of cells that hold grains (the cells
        // around a grain outside it hold none: a column between walls closer than two cells
        // fills one layer of cells of the two)
        self.cells.clear();
        self.cells.extend(g.x.iter().map(|x| grid.coords(x[0])));
        bin_cells(&mut self.bins, &grid, &self.cells);
        let mut within = [[i32::MAX, i32::MIN]; 3];
        for c in &self.cells {
            for a in 0..3 {
                within[a] = [within[a][0].min(c[a]), within[a][1].max(c[a])];
            }
        }
        self.within = within;
    }

    /// The middle part of a build for the grains `range` (any thread, after
    /// [`Self::begin_build`]): their rows of pairs with the pairs' constants and the springs
    /// carried over, their near walls, positions and terms, into `part`.
    pub fn build_rows(&self, p: &DemParams, g: &Grains, walls: &[Wall], range: std::ops::Range<usize>, part: &mut RowsPart) {
        assert!(walls.len() <= 32, "a pair list marks at most 32 walls ({} given)", walls.len());
        let RowsPart { range: r, row_len, pairs, constants, springs, near_walls, built_at, grain_terms, wall_coefficients } = part;
        *r = range.clone();
        row_len.clear();
        pairs.clear();
        let (grid, skin, within) = (self.grid, self.skin, self.within);
        for i in range.clone() {
            let len = pairs.len();
            let xi = g.x[i][0];
            let ri = g.radius[i];
            // each candidate written, then kept or not without a branch (which grains of a
            // cell lie later and near is as good as random)
            self.bins.for_each_cell_around(&grid, self.cells[i], within, |entries, linear| {
                for &[j, c] in entries {
                    let reach = ri + g.radius[j as usize] + skin;
                    let keep = (c == linear) & (j as usize > i) & ((g.x[j as usize][0] - xi).length_squared() < reach * reach);
                    let len = pairs.len();
                    pairs.push([i as u32, j]);
                    pairs.truncate(len + keep as usize);
                }
            });
            row_len.push((pairs.len() - len) as u32);
        }
        near_walls.clear();
        near_walls.extend(range.clone().map(|i| near_walls_of(walls, g.x[i][0], g.radius[i], skin)));
        built_at.clear();
        built_at.extend(range.clone().map(|i| g.x[i][0]));
        grain_terms.clear();
        grain_terms.extend(range.clone().map(|i| GrainTerms::new(g, i)));
        wall_coefficients_of(p, g, range, wall_coefficients);
        constants.clear();
        constants.extend(pairs.iter().map(|&[i, j]| PairConstants::new(p, g, i as usize, j as usize)));
        // springs of pairs that were listed before
        springs.clear();
        let n = g.len();
        let has_old = self.old_row_start.len() == n + 1;
        let prev = if self.renumbered.len() == n { Some(&self.renumbered) } else { None };
        for &[i, j] in pairs.iter() {
            let mut eps = DVec3::ZERO;
            if has_old {
                // the pair as the old list numbered it; the spring seen from the other grain
                // is the negated one when the renumbering swapped the pair's order
                let (oi, oj) = prev.map_or((i, j), |m| (m[i as usize], m[j as usize]));
                let (lo, hi, sign) = if oi < oj { (oi, oj, 1.0) } else { (oj, oi, -1.0) };
                let (a, b) = (self.old_row_start[lo as usize] as usize, self.old_row_start[lo as usize + 1] as usize);
                if let Some(k) = self.old_pairs[a..b].iter().position(|q| q[1] == hi) {
                    eps = sign * self.old_springs.get(a + k).copied().unwrap_or(DVec3::ZERO);
                }
            }
            springs.push(eps);
        }
    }

    /// The last part of a build (one thread): the rows of `parts` (consecutive ranges that
    /// cover the grains, in order) joined into the list, the adjacency of each grain.
    pub fn finish_build(&mut self, g: &Grains, parts: &mut [RowsPart]) {
        let n = g.len();
        assert!(parts.first().is_some_and(|p| p.range.start == 0) && parts.windows(2).all(|w| w[0].range.end == w[1].range.start) && parts.last().is_some_and(|p| p.range.end == n), "the parts of a build must cover the grains in order");
        // the first part's vectors trade places with the list's (a single part copies nothing)
        let (first, rest) = parts.split_first_mut().expect("a part");
        std::mem::swap(&mut self.pairs, &mut first.pairs);
        std::mem::swap(&mut self.constants, &mut first.constants);
        std::mem::swap(&mut self.springs[0], &mut first.springs);
        std::mem::swap(&mut self.near_walls, &mut first.near_walls);
        std::mem::swap(&mut self.built_at, &mut first.built_at);
        std::mem::swap(&mut self.grain_terms, &mut first.grain_terms);
        std::mem::swap(&mut self.wall_coefficients, &mut first.wall_coefficients);
        for part in rest.iter() {
            self.pairs.extend_from_slice(&part.pairs);
            self.constants.extend_from_slice(&part.constants);
            self.springs[0].extend_from_slice(&part.springs);
            self.near_walls.extend_from_slice(&part.near_walls);
            self.built_at.extend_from_slice(&part.built_at);
            self.grain_terms.extend_from_slice(&part.grain_terms);
            self.wall_coefficients.extend_from_slice(&part.wall_coefficients);
        }
        self.row_start.clear();
        let mut start = 0u32;
        for part in std::iter::once(&*first).chain(rest.iter()) {
            for &l in &part.row_len {
                self.row_start.push(start);
                start += l;
            }
        }
        self.row_start.push(start);
        self.renumbered.clear();
        self.springs[1].clear();
        self.springs[1].resize(self.pairs.len(), DVec3::ZERO);
        // adjacency in both directions (counting sort by grain)
        self.adj_start.clear();
        self.adj_start.resize(n + 1, 0);
        for &[i, j] in &self.pairs {
            self.adj_start[i as usize + 1] += 1;
            self.adj_start[j as usize + 1] += 1;
        }
        for k in 0..n {
            self.adj_start[k + 1] += self.adj_start[k];
        }
        self.adj.clear();
        self.adj.resize(2 * self.pairs.len(), 0);
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&self.adj_start[..n]);
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            self.adj[fill[i as usize] as usize] = k as u32;
            fill[i as usize] += 1;
            self.adj[fill[j as usize] as usize] = k as u32 | SECOND;
            fill[j as usize] += 1;
        }
        self.builds += 1;
    }
}

/// Into `out`, the coefficients of the grains `range` against fixed geometry (effective
/// mass and radius the grain's: `Coefficients::at` as `contacts::fixed_contact` gives it)
/// where the law's stiffnesses are constant; nothing otherwise (`PairList::wall_coefficients`).
pub fn wall_coefficients_of(p: &DemParams, g: &Grains, range: std::ops::Range<usize>, out: &mut Vec<Coefficients>) {
    out.clear();
    if Coefficients::constant(p) {
        out.extend(range.map(|i| Coefficients::at(p, 0.0, g.mass[i], g.radius[i])));
    }
}

/// The walls (bit k: wall k) among `walls` that are active and nearer than `r + skin` [m]
/// to a grain of radius `r` at `x` [m].
#[inline]
pub fn near_walls_of(walls: &[Wall], x: DVec3, r: f64, skin: f64) -> u32 {
    walls.iter().enumerate().filter(|(_, w)| w.active && w.normal.dot(x) - w.offset < r + skin).fold(0u32, |m, (k, _)| m | 1 << k)
}

/// What [`PairList::build_rows`] finds for a range of grains: the length of each grain's
/// row, the rows' pairs with their constants and carried springs, the grains' near walls,
/// positions, terms and coefficients against walls (`PairList::built_at`, `grain_terms`,
/// `wall_coefficients`).
#[derive(Debug, Clone, Default)]
pub struct RowsPart {
    range: std::ops::Range<usize>,
    row_len: Vec<u32>,
    pairs: Vec<[u32; 2]>,
    constants: Vec<PairConstants>,
    springs: Vec<DVec3>,
    near_walls: Vec<u32>,
    built_at: Vec<DVec3>,
    grain_terms: Vec<GrainTerms>,
    wall_coefficients: Vec<Coefficients>,
}
