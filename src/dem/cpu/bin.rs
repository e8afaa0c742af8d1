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

/// Bins per block of the three-pass prefix sum (serial per thread in `scan_blocks`).
pub const BLOCK: usize = 16;

/// `scan_blocks`: exclusive prefix sum within each block of 16 bins into `cell_start`;
/// block totals into `block_sums`.
pub fn scan_blocks(bins: &mut CellBins) {
    let n = bins.cell_count.len();
    bins.cell_start.clear();
    bins.cell_start.resize(n + 1, 0);
    bins.block_sums.clear();
    for (b, counts) in bins.cell_count.chunks(BLOCK).enumerate() {
        let mut run = 0u32;
        for (k, &c) in counts.iter().enumerate() {
            bins.cell_start[b * BLOCK + k] = run;
            run += c;
        }
        bins.block_sums.push(run);
    }
}

/// `scan_block_sums`: exclusive prefix sum of the block totals; the grand total goes to
/// `cell_start[n_cells]`.
pub fn scan_block_sums(bins: &mut CellBins) {
    let mut run = 0u32;
    for s in bins.block_sums.iter_mut() {
        let v = *s;
        *s = run;
        run += v;
    }
    let n = bins.cell_count.len();
    bins.cell_start[n] = run;
}

/// `add_block_offsets`: add each block's offset to its cells; counts reset to 0.
pub fn add_block_offsets(bins: &mut CellBins) {
    let n = bins.cell_count.len();
    for c in 0..n {
        bins.cell_start[c] += bins.block_sums[c / BLOCK];
        bins.cell_count[c] = 0;
    }
}

/// `scatter_cells`: place each grain's index, with its cell's linear index, in its bin's range.
pub fn scatter_cells(bins: &mut CellBins, grid: &Grid, grains: &Grains) {
    bins.sorted.clear();
    bins.sorted.resize(grains.len(), [0, 0]);
    for (i, x) in grains.x.iter().enumerate() {
        let cc = grid.coords(x[0]);
        let c = grid.index(cc);
        let slot = bins.cell_start[c] + bins.cell_count[c];
        bins.cell_count[c] += 1;
        bins.sorted[slot as usize] = [i as u32, grid.linear(cc)];
    }
}

/// The binning passes in order for grains whose cells' coordinates are known (`cells[i]`,
/// `Grid::coords` of grain i): the same bins as [`bin_particles`], each grain's cell found
/// once.
pub fn bin_cells(bins: &mut CellBins, grid: &Grid, cells: &[[i32; 3]]) {
    clear_cells(bins, grid);
    for &c in cells {
        bins.cell_count[grid.index(c)] += 1;
    }
    scan_blocks(bins);
    scan_block_sums(bins);
    add_block_offsets(bins);
    bins.sorted.clear();
    bins.sorted.resize(cells.len(), [0, 0]);
    for (i, &c) in cells.iter().enumerate() {
        let b = grid.index(c);
        let slot = bins.cell_start[b] + bins.cell_count[b];
        bins.cell_count[b] += 1;
        bins.sorted[slot as usize] = [i as u32, grid.linear(c)];
    }
}

/// The binning passes in order.
pub fn bin_particles(bins: &mut CellBins, grid: &Grid, grains: &Grains) {
    clear_cells(bins, grid);
    count_cells(bins, grid, grains);
    scan_blocks(bins);
    scan_block_sums(bins);
    add_block_offsets(bins);
    scatter_cells(bins, grid, grains);
}
