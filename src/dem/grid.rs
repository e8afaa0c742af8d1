//! Uniform grid for contact detection (cell binning, sorted by cell).

use glam::DVec3;

/// A uniform grid over the domain; cells are at least one largest grain diameter wide, so
/// contacts are found in the 27 cells around a grain. Grains outside are clamped to the
/// border cells (they still interact, only less efficiently).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Lower corner [m].
    pub origin: DVec3,
    /// Edge of a cell [m].
    pub cell_size: f64,
    /// Cells along x, y, z.
    pub dims: [u32; 3],
}

impl Grid {
    /// Grid over the box `[0, size]` for grains up to `r_max` [m].
    pub fn new(size: [f64; 3], r_max: f64) -> Self {
        let cell_size = 2.0 * r_max * 1.001;
        let dims = [0, 1, 2].map(|a| ((size[a] / cell_size).ceil() as u32).max(1));
        Self { origin: DVec3::ZERO, cell_size, dims }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        (self.dims[0] * self.dims[1] * self.dims[2]) as usize
    }

    /// Integer cell coordinates of a position (clamped to the grid).
    pub fn coords(&self, p: DVec3) -> [i32; 3] {
        let q = (p - self.origin) / self.cell_size;
        [0, 1, 2].map(|a| (q[a].floor() as i64).clamp(0, self.dims[a] as i64 - 1) as i32)
    }

    /// Linear index of cell coordinates.
    pub fn index(&self, c: [i32; 3]) -> usize {
        (c[0] as u32 + self.dims[0] * (c[1] as u32 + self.dims[1] * c[2] as u32)) as usize
    }

    /// Cell index of a position.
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
    /// Grain indices sorted by cell.
    pub sorted: Vec<u32>,
    /// Per-block totals, then offsets, of the three-pass prefix sum.
    pub block_sums: Vec<u32>,
}

impl CellBins {
    /// Call `f(j)` for every grain j in the 27 cells around position `p`.
    pub fn for_each_near(&self, grid: &Grid, p: DVec3, mut f: impl FnMut(usize)) {
        let c = grid.coords(p);
        for dz in -1..=1 {
            let z = c[2] + dz;
            if z < 0 || z >= grid.dims[2] as i32 {
                continue;
            }
            for dy in -1..=1 {
                let y = c[1] + dy;
                if y < 0 || y >= grid.dims[1] as i32 {
                    continue;
                }
                for dx in -1..=1 {
                    let x = c[0] + dx;
                    if x < 0 || x >= grid.dims[0] as i32 {
                        continue;
                    }
                    let cell = grid.index([x, y, z]);
                    for s in self.cell_start[cell]..self.cell_start[cell + 1] {
                        f(self.sorted[s as usize] as usize);
                    }
                }
            }
        }
    }
}
