//! CPU twin of `shaders/dem/bin.wgsl`: counting sort of grains by cell.

use crate::dem::grid::{CellBins, Grid};
use crate::dem::state::Grains;

/// `clear_cells`: zero the per-cell counters.
pub fn clear_cells(bins: &mut CellBins, grid: &Grid) {
    bins.cell_count.clear();
    bins.cell_count.resize(grid.n_cells(), 0);
}

/// `count_cells`: count the grains of each cell.
pub fn count_cells(bins: &mut CellBins, grid: &Grid, grains: &Grains) {
    for x in &grains.x {
        bins.cell_count[grid.cell_of(x[0])] += 1;
    }
}

/// `scan_cells`: exclusive prefix sum of the counts into `cell_start`; counts reset to 0.
pub fn scan_cells(bins: &mut CellBins) {
    let n = bins.cell_count.len();
    bins.cell_start.clear();
    bins.cell_start.resize(n + 1, 0);
    let mut run = 0u32;
    for c in 0..n {
        bins.cell_start[c] = run;
        run += bins.cell_count[c];
        bins.cell_count[c] = 0;
    }
    bins.cell_start[n] = run;
}

/// `scatter_cells`: place each grain's index in its cell's range.
pub fn scatter_cells(bins: &mut CellBins, grid: &Grid, grains: &Grains) {
    bins.sorted.clear();
    bins.sorted.resize(grains.len(), 0);
    for (i, x) in grains.x.iter().enumerate() {
        let c = grid.cell_of(x[0]);
        let slot = bins.cell_start[c] + bins.cell_count[c];
        bins.cell_count[c] += 1;
        bins.sorted[slot as usize] = i as u32;
    }
}

/// The four binning passes in order.
pub fn bin_particles(bins: &mut CellBins, grid: &Grid, grains: &Grains) {
    clear_cells(bins, grid);
    count_cells(bins, grid, grains);
    scan_cells(bins);
    scatter_cells(bins, grid, grains);
}
