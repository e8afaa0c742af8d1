//! Uniform grid for contact detection (cell binning, sorted by cell).

use glam::DVec3;

/// A uniform grid over the domain; cells are at least one largest grain diameter wide, so
/// contacts are found in the 27 cells around a grain. Grains outside are clamped to the
/// border cells (they still interact, only less efficiently).
///
/// Cells are binned into `n_bins` bins (a power of two) by a spatial hash.
/// A sparse scene (a column in a large box) then sorts over about 2 bins per grain instead of
/// every cell of the domain; grains of other cells that share a bin are skipped by comparing
/// their cell coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Lower corner [m].
    pub origin: DVec3,
    /// Edge of a cell [m].
    pub cell_size: f64,
    /// Cells along x, y, z.
    pub dims: [u32; 3],
    /// Number of bins (power of two).
    pub n_bins: u32,
}

impl Grid {
    /// Grid over the box `[0, size]` for `n_grains` grains of radius up to `r_max` [m].
    pub fn new(size: [f64; 3], r_max: f64, n_grains: usize) -> Self {
        let cell_size = 2.0 * r_max * 1.001;
        let dims = [0, 1, 2].map(|a| ((size[a] / cell_size).ceil() as u32).max(1));
        let total = dims.iter().fold(1u64, |t, &d| t.saturating_mul(d as u64));
        let n_bins = total.checked_next_power_of_two().unwrap_or(1 << 63).min((2 * n_grains as u64).next_power_of_two().max(256)) as u32;
        Self { origin: DVec3::ZERO, cell_size, dims, n_bins }
    }

    /// Number of bins of the counting sort.
    pub fn n_cells(&self) -> usize {
        self.n_bins as usize
    }

    /// Integer cell coordinates of a position (clamped to the grid): `floor((p - origin) /
    /// cell_size)`. Truncation gives the same clamped value (they differ only below 0, which
    /// clamps to 0 either way, and NaN gives 0 in both) without a call to `floor`.
    #[inline]
    pub fn coords(&self, p: DVec3) -> [i32; 3] {
        let q = (p - self.origin) / self.cell_size;
        [0, 1, 2].map(|a| (q[a] as i64).clamp(0, self.dims[a] as i64 - 1) as i32)
    }

    /// Bin of cell coordinates: the linear cell index where all cells have a bin of their
    /// own, else the spatial hash `(73856093 x ^ 19349663 y ^ 83492791 z) mod n_bins`.
    pub fn index(&self, c: [i32; 3]) -> usize {
        if self.direct() {
            self.linear(c) as usize
        } else {
            self.hash(c)
        }
    }

    /// Whether every cell has a bin of its own (the bin is the linear cell index).
    #[inline]
    pub fn direct(&self) -> bool {
        let total = (self.dims[0] as u64).saturating_mul(self.dims[1] as u64).saturating_mul(self.dims[2] as u64);
        total <= self.n_bins as u64
    }

    /// The spatial hash `(73856093 x ^ 19349663 y ^ 83492791 z) mod n_bins` of cell
    /// coordinates (the bin where cells share bins).
    #[inline]
    pub fn hash(&self, c: [i32; 3]) -> usize {
        let h = (c[0] as u32).wrapping_mul(73856093) ^ (c[1] as u32).wrapping_mul(19349663) ^ (c[2] as u32).wrapping_mul(83492791);
        (h & (self.n_bins - 1)) as usize
    }

    /// Linear index of cell coordinates (unique per cell).
    pub fn linear(&self, c: [i32; 3]) -> u32 {
        c[0] as u32 + self.dims[0] * (c[1] as u32 + self.dims[1] * c[2] as u32)
    }

    /// Bin of a position.
    pub fn cell_of(&self, p: DVec3) -> usize {
        self.index(self.coords(p))
    }
}

/// Cell bins: grains sorted by cell (`sorted[cell_start[c]..cell_start[c + 1]]`).
#[derive(Debug, Clone, Default)]
pub struct CellBins {
    /// Grains per cell (a cursor during scatter; zero after).
    pub cell_count: Vec<u32>,
    /// Start of each cell in `sorted`, n_cells + 1 entries.
    pub cell_start: Vec<u32>,
    /// (grain index, linear index of its cell), sorted by bin.
    pub sorted: Vec<[u32; 2]>,
    /// Per-block totals, then offsets, of the three-pass prefix sum.
    pub block_sums: Vec<u32>,
}

impl CellBins {
    /// Call `f(j)` for every grain j in the 27 cells around position `p` (grains of other
    /// cells sharing a bin are skipped by their stored linear cell index).
    pub fn for_each_near(&self, grid: &Grid, p: DVec3, mut f: impl FnMut(usize)) {
        let all = [0, 1, 2].map(|a| [0, grid.dims[a] as i32 - 1]);
        self.for_each_cell_around(grid, grid.coords(p), all, |entries, linear| {
            for &[j, c] in entries {
                if c == linear {
                    f(j as usize);
                }
            }
        });
    }

    /// Call `f(entries, linear)` for each of the 27 cells around the cell of coordinates
    /// `c` that lie in the box of cells `within` (`[lowest, highest]` along each axis, inside
    /// the grid), by z, then y, then x: the entries `(grain, linear cell index)` of the
    /// cell's bin and the cell's own linear index (entries of other cells sharing the bin
    /// have another one). A box holding every grain's cell skips only cells without grains
    /// of their own.
    #[inline]
    pub fn for_each_cell_around(&self, grid: &Grid, c: [i32; 3], within: [[i32; 2]; 3], mut f: impl FnMut(&[[u32; 2]], u32)) {
        let lo = |a: usize| (c[a] - 1).max(within[a][0]);
        let hi = |a: usize| (c[a] + 1).min(within[a][1]);
        let direct = grid.direct();
        for z in lo(2)..=hi(2) {
            for y in lo(1)..=hi(1) {
                for x in lo(0)..=hi(0) {
                    let linear = grid.linear([x, y, z]);
                    let bin = if direct { linear as usize } else { grid.hash([x, y, z]) };
                    let (a, b) = (self.cell_start[bin] as usize, self.cell_start[bin + 1] as usize);
                    f(&self.sorted[a..b], linear);
                }
            }
        }
    }
}
