//! Active tiles of a free-surface lattice: the lattice in tiles of [`TILE`]^3 nodes (fewer
//! along a thinner axis); a step visits only the tiles that hold liquid or interface cells
//! and the tiles beside them (a tile is at least one node thick, so the one-node halo that
//! the surface passes reach, where gas becomes interface, lies inside). The list follows
//! the surface: after each step it is rebuilt from the active tiles alone. Nodes outside
//! it are gas far from the material, where every pass does nothing, so a step over the
//! list gives the dense step's result bit for bit.

use std::marker::PhantomData;

use super::state::{Topology, INTERFACE, LIQUID, TYPE_MASK};

/// Edge of a tile [nodes].
pub const TILE: usize = 4;

/// Nodes per chunk of [`for_each_node`]'s loop.
pub const NODE_CHUNK: usize = 256;

/// The active part of a lattice.
#[derive(Debug, Clone)]
pub struct Tiles {
    topo: Topology,
    /// Nodes per tile along x, y, z.
    pub size: [usize; 3],
    /// Tiles along x, y, z.
    pub grid: [usize; 3],
    /// Every node active (no free surface, or a dense step asked for).
    dense: bool,
    /// Active tiles, ascending.
    active: Vec<u32>,
    /// Their nodes, tile by tile.
    nodes: Vec<u32>,
    /// Where each active tile's nodes start in `nodes` (and the end, last).
    starts: Vec<u32>,
    /// Per tile, whether it holds material (set for the active tiles).
    holds: Vec<bool>,
    /// Scratch: the next active tiles.
    next: Vec<u32>,
}

impl Tiles {
    /// Tiles of `topo`; with `dense` every node stays active.
    pub fn new(topo: Topology, flags: &[u32], dense: bool) -> Self {
        let (size, grid) = Self::geometry(topo.dims);
        let count = grid.iter().product();
        let mut t = Self { topo, size, grid, dense, active: Vec::new(), nodes: Vec::new(), starts: Vec::new(), holds: vec![false; count], next: Vec::new() };
        // everything active, then (with a free surface) narrowed to the material
        t.active = (0..count as u32).collect();
        t.list_nodes();
        if dense {
            t.nodes = (0..topo.len() as u32).collect();
        } else {
            t.rebuild(flags);
        }
        t
    }

    /// Nodes per tile along x, y, z (a tile of [`TILE`]^3, fewer along an axis with fewer
    /// nodes) and tiles along x, y, z of a lattice of `dims` nodes.
    pub fn geometry(dims: [usize; 3]) -> ([usize; 3], [usize; 3]) {
        let size = dims.map(|d| d.min(TILE));
        (size, std::array::from_fn(|a| dims[a].div_ceil(size[a])))
    }

    /// The active tiles, ascending (tile x + gx (y + gy z)).
    pub fn active(&self) -> &[u32] {
        &self.active
    }

    /// The active nodes.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes
    }

    /// Number of active tiles and of all tiles.
    pub fn counts(&self) -> (usize, usize) {
        (self.active.len(), self.holds.len())
    }

    /// Of the active tiles, those that hold liquid or interface cells in `flags` and those
    /// that hold interface cells, ascending: the CPU twin of the two shorter lists that the
    /// GPU's `surface_finalize` builds for the next step (`shaders/lbm/tiles.wgsl`; the
    /// passes that work on liquid and interface cells only, or on interface cells only,
    /// visit those).
    pub fn material_and_surface(&self, flags: &[u32]) -> (Vec<u32>, Vec<u32>) {
        let (mut material, mut surface) = (Vec::new(), Vec::new());
        for &t in &self.active {
            let (mut m, mut s) = (false, false);
            self.each_node_of(t as usize, |n| {
                let ty = flags[n] & TYPE_MASK;
                m |= matches!(ty, LIQUID | INTERFACE);
                s |= ty == INTERFACE;
            });
            if m {
                material.push(t);
            }
            if s {
                surface.push(t);
            }
        }
        (material, surface)
    }

    /// Call `f` with each node of tile `t` (x fastest, as the GPU's `visited_node` takes them).
    fn each_node_of(&self, t: usize, mut f: impl FnMut(usize)) {
        let [gx, gy, _] = self.grid;
        let [nx, ny, nz] = self.topo.dims;
        let c = [t % gx, (t / gx) % gy, t / (gx * gy)];
        let lo: [usize; 3] = std::array::from_fn(|a| c[a] * self.size[a]);
        for z in lo[2]..(lo[2] + self.size[2]).min(nz) {
            for y in lo[1]..(lo[1] + self.size[1]).min(ny) {
                for x in lo[0]..(lo[0] + self.size[0]).min(nx) {
                    f(self.topo.index([x, y, z]));
                }
            }
        }
    }

    /// The nodes of the active tiles, tile by tile, and where each tile starts.
    fn list_nodes(&mut self) {
        let mut nodes = std::mem::take(&mut self.nodes);
        nodes.clear();
        self.starts.clear();
        for &t in &self.active {
            self.starts.push(nodes.len() as u32);
            self.each_node_of(t as usize, |n| nodes.push(n as u32));
        }
        self.starts.push(nodes.len() as u32);
        self.nodes = nodes;
    }

    /// Rebuild the list after a step from the types in `flags`, looking only at the active
    /// tiles (material cannot have reached any other): the CPU twin of the active list that
    /// the GPU's `surface_finalize` builds for the next step (`shaders/lbm/tiles.wgsl`).
    pub fn rebuild(&mut self, flags: &[u32]) {
        if self.dense {
            return;
        }
        let topo = self.topo;
        for (k, &t) in self.active.iter().enumerate() {
            let (lo, hi) = (self.starts[k] as usize, self.starts[k + 1] as usize);
            self.holds[t as usize] = self.nodes[lo..hi].iter().any(|&n| matches!(flags[n as usize] & TYPE_MASK, LIQUID | INTERFACE));
        }
        // the tiles that hold material and their 26 neighbours (wrapped across periodic faces)
        let [gx, gy, _] = self.grid;
        let mut next = std::mem::take(&mut self.next);
        next.clear();
        let periodic: [bool; 3] = std::array::from_fn(|a| topo.boundaries[2 * a] == crate::config::BoundaryKind::Periodic);
        for &t in &self.active {
            if !self.holds[t as usize] {
                continue;
            }
            let t = t as usize;
            let c = [t % gx, (t / gx) % gy, t / (gx * gy)];
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let d = [dx, dy, dz];
                        let mut q = [0usize; 3];
                        let mut inside = true;
                        for a in 0..3 {
                            let g = self.grid[a] as i64;
                            let mut v = c[a] as i64 + d[a];
                            if v < 0 || v >= g {
                                if periodic[a] {
                                    v = v.rem_euclid(g);
                                } else {
                                    inside = false;
                                }
                            }
                            q[a] = v.clamp(0, g - 1) as usize;
                        }
                        if inside {
                            next.push((q[0] + gx * (q[1] + gy * q[2])) as u32);
                        }
                    }
                }
            }
        }
        next.sort_unstable();
        next.dedup();
        std::mem::swap(&mut self.active, &mut next);
        self.next = next;
        self.list_nodes();
    }
}

/// Run `f(n)` for every node of `nodes`, in chunks of [`NODE_CHUNK`] on the calling thread
/// and the spinning helpers ([`crate::parallel::for_each_chunk`]: a step's passes follow
/// one another without waking a pool).
pub fn for_each_node(nodes: &[u32], f: impl Fn(usize) + Sync + Send) {
    crate::parallel::for_each_chunk(nodes.len(), NODE_CHUNK, &|r| nodes[r].iter().for_each(|&n| f(n as usize)));
}

/// Run `f(group)` for consecutive groups of `group` nodes of `nodes` (the last may be
/// shorter), chunked as [`for_each_node`] (a chunk holds whole groups when `group` divides
/// [`NODE_CHUNK`]).
pub fn for_each_group(nodes: &[u32], group: usize, f: impl Fn(&[u32]) + Sync + Send) {
    crate::parallel::for_each_chunk(nodes.len(), NODE_CHUNK, &|r| nodes[r].chunks(group).for_each(&f));
}

/// A slice that a pass writes at the nodes of a list, from several threads: each node is
/// in the list once, so no element is reached twice.
pub struct NodeSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _life: PhantomData<&'a mut [T]>,
}

unsafe impl<T: Send> Send for NodeSlice<'_, T> {}
unsafe impl<T: Send> Sync for NodeSlice<'_, T> {}

impl<'a, T> NodeSlice<'a, T> {
    /// Borrow `s` for the pass.
    pub fn new(s: &'a mut [T]) -> Self {
        Self { ptr: s.as_mut_ptr(), len: s.len(), _life: PhantomData }
    }
    /// The element of node `n`.
    ///
    /// # Safety
    /// No other reference to element `n` may be alive: callers visit each node of a list of
    /// distinct nodes once.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn at(&self, n: usize) -> &mut T {
        assert!(n < self.len);
        &mut *self.ptr.add(n)
    }
}
