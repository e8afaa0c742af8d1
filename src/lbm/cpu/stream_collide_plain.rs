//! CPU twin of the generated `stream_collide_plain` kernel ([`crate::lbm::gpu::plain`]): the
//! step of a lattice full of fluid with a constant relaxation time and none of the other
//! parts of the model (physics.md 2.2: BGK, Guo's forcing when a body force is on; faces
//! periodic or walls with half-way bounce-back).
//!
//! One copy of the populations, structure of arrays (`f[i * stride + n]`, the arrays of the
//! directions padded apart, [`padded_stride`]), streamed in place
//! by the AA pattern (Bailey et al. 2009):
//! - even step: node n reads `f_i` from its own slot i and writes the collided `f_i*` to its
//!   own slot opp(i);
//! - odd step: node n reads `f_i` from slot opp(i) of node `n - c_i` and writes `f_i*` to
//!   slot i of node `n + c_i`; a link that leaves through a wall reads (writes) the node's
//!   own slot i (opp(i)) instead, which is half-way bounce-back.
//!
//! Every slot is read and written by one node only in a step, so nodes run in any order
//! and in parallel on a single copy. Rows along x are processed in blocks of [`LANES`]
//! nodes: gathered into a local block, collided lane by lane (vectorised), scattered.

use rayon::prelude::*;

use crate::config::BoundaryKind;
use crate::lbm::lattice::{add_times, cu_of, each_pair, opp, C, CF, Q, W};
use crate::lbm::state::{CellState, Lattice, Surface, Topology};

/// Nodes of a row collided together: one 64-byte cache line of each direction's array.
/// Measured on the 2-core Zen 3 build machine (`bench` of the 128^3 box, two threads,
/// interleaved, six runs each): 8 nodes 91.9 MLUPS median (87.3-95.7), 16 nodes 82.3
/// (80.1-84.2), 4 nodes 68.8, 32 nodes slower than 16; the box runs as fast at 32^3, which
/// fits the level-3 cache, so the kernel is bound by its work per block, not by memory.
pub const LANES: usize = 8;

/// The parameters of the plain step (lattice units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlainParams {
    /// The constant relaxation time tau.
    pub tau: f64,
    /// Body acceleration g; the force density is rho g (physics.md 2.2).
    pub gravity: [f64; 3],
}

impl PlainParams {
    /// Whether a body force acts (selects the forced variant).
    pub fn forced(&self) -> bool {
        self.gravity != [0.0; 3]
    }
}

/// The one-copy population store of the plain step, f64.
#[derive(Debug, Clone)]
pub struct PlainLattice {
    /// Nodes and faces (no slip faces: those take the general kernel).
    pub topo: Topology,
    /// Population deviations f_i - w_i, `f[i * stride + n]`, in the order of the AA pattern
    /// after [`PlainLattice::steps`] steps ([`PlainLattice::post_collision_slot`]).
    pub f: Vec<f64>,
    /// Slots from one direction's array to the next (at least the node count).
    pub stride: usize,
    /// Steps done; its parity says where each population lies.
    pub steps: u64,
}

/// The distance between the arrays of two directions for a lattice of `nodes` nodes: the
/// node count rounded up to 4 KiB and one cache line more. With exactly `nodes` (a power of
/// two in the usual boxes) all 19 arrays begin at the same offset within a page: a block
/// of a row maps its directions onto the same sets of the level-1 and level-2 caches, and
/// its loads wait on stores to other directions with the same low 12 address bits.
pub fn padded_stride(nodes: usize) -> usize {
    let page = 4096 / std::mem::size_of::<f64>();
    let line = 64 / std::mem::size_of::<f64>();
    nodes.div_ceil(page) * page + line
}

/// An index shifted by `d` along an axis of `n` nodes whose faces are periodic or not
/// (`periodic` = [low face, high face]): wrapped across a periodic face, None across a wall.
#[inline(always)]
fn shifted(v: usize, d: i32, n: usize, periodic: [bool; 2]) -> Option<usize> {
    let s = v as i64 + d as i64;
    if s >= 0 && s < n as i64 {
        Some(s as usize)
    } else if periodic[usize::from(s >= n as i64)] {
        Some(s.rem_euclid(n as i64) as usize)
    } else {
        None
    }
}

/// Per axis, whether its low and high faces are periodic.
fn periodic_faces(topo: &Topology) -> [[bool; 2]; 3] {
    std::array::from_fn(|a| [0, 1].map(|s| topo.boundaries[2 * a + s] == BoundaryKind::Periodic))
}

impl PlainLattice {
    /// Load the post-collision populations of a general lattice (`Lattice::f`) as the state
    /// before an even step.
    pub fn from_post_collision(topo: Topology, post: &[[f64; Q]]) -> Self {
        let stride = padded_stride(topo.len());
        let mut s = Self { topo, f: vec![0.0; Q * stride], stride, steps: 0 };
        for (n, fp) in post.iter().enumerate() {
            for (i, &v) in fp.iter().enumerate() {
                let k = s.post_collision_slot(n, i);
                s.f[k] = v;
            }
        }
        s
    }

    /// The slot that holds the post-collision population `f_i*` of node `n` of the last
    /// step: after an even step its own slot opp(i); after an odd step (and before the
    /// first step) slot i of `n + c_i`, or its own slot opp(i) where `n + c_i` lies across
    /// a wall.
    pub fn post_collision_slot(&self, n: usize, i: usize) -> usize {
        let stride = self.stride;
        let o = opp(i);
        if i == 0 {
            return n;
        }
        if self.steps % 2 == 1 {
            return o * stride + n;
        }
        match self.topo.downstream(self.topo.coords(n), i) {
            Some(m) => i * stride + m,
            None => o * stride + n,
        }
    }

    /// The slots of direction `i`, one per node.
    pub fn direction(&self, i: usize) -> &[f64] {
        &self.f[i * self.stride..i * self.stride + self.topo.len()]
    }

    /// The post-collision populations of every node (the layout of `Lattice::f`).
    pub fn post_collision(&self) -> Vec<[f64; Q]> {
        (0..self.topo.len()).into_par_iter().map(|n| std::array::from_fn(|i| self.f[self.post_collision_slot(n, i)])).collect()
    }

    /// The whole state in the layout of the general pass: the post-collision populations,
    /// the state of each node's last collision (rho = 1 + sum f_i*, rho u = sum f_i* c_i - F/2,
    /// since Guo's scheme leaves rho u + F/2 in the collided populations, F = rho g;
    /// mass = rho, tau constant), the given types and fills, no link forces.
    pub fn to_lattice(&self, p: &PlainParams, flags: &[u32], surface: &[Surface]) -> Lattice {
        let f = self.post_collision();
        let cell = f
            .iter()
            .map(|fp| {
                let rho = 1.0 + fp.iter().sum::<f64>();
                let mut j = [0.0; 3];
                for i in 0..Q {
                    for a in 0..3 {
                        j[a] += fp[i] * C[i][a] as f64;
                    }
                }
                let u = std::array::from_fn(|a| (j[a] - 0.5 * rho * p.gravity[a]) / rho);
                CellState { mass: rho, tau: p.tau, rho, u }
            })
            .collect();
        let n = self.topo.len();
        Lattice { topo: self.topo, f, flags: flags.to_vec(), cell, surface: surface.to_vec(), force: vec![[0.0; 6]; n] }
    }
}

/// One plain step of every node (the AA pattern's even or odd step by the parity of
/// `lat.steps`), in parallel over rows.
pub fn stream_collide_plain(p: &PlainParams, lat: &mut PlainLattice) {
    let even = lat.steps.is_multiple_of(2);
    let forced = p.forced();
    let kernel: RowFn = match (even, forced) {
        (true, false) => rows::<true, false>,
        (true, true) => rows::<true, true>,
        (false, false) => rows::<false, false>,
        (false, true) => rows::<false, true>,
    };
    let topo = lat.topo;
    let store = Store(lat.f.as_mut_ptr(), lat.stride);
    let rows_total = topo.dims[1] * topo.dims[2];
    let chunk = (4096 / topo.dims[0]).max(1);
    (0..rows_total.div_ceil(chunk)).into_par_iter().for_each(|c| kernel(p, &topo, store, c * chunk..((c + 1) * chunk).min(rows_total)));
    lat.steps += 1;
}

/// Bytes of populations a sweep of [`stream_collide_plain_twice`] keeps in flight per
/// thread: about three planes of a strip of rows, sized for a 2 MiB level-2 cache.
pub const SWEEP_BYTES: usize = 1 << 20;

/// How [`stream_collide_plain_twice`] cuts the lattice: slabs of planes along z (one per
/// thread) and strips of rows along y within a slab.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sweep {
    /// Slabs of planes along z, swept in parallel.
    pub slabs: usize,
    /// Rows along y per strip.
    pub strip_rows: usize,
}

impl Sweep {
    /// One slab per thread of the pool; strips of about [`SWEEP_BYTES`] over three planes.
    pub fn for_lattice(topo: &Topology) -> Self {
        let row_bytes = topo.dims[0] * Q * std::mem::size_of::<f64>();
        Self { slabs: rayon::current_num_threads().max(1), strip_rows: (SWEEP_BYTES / (3 * row_bytes)).max(2) }
    }
}

/// Two plain steps, an even one and the odd one after it, in one sweep over the lattice
/// (temporal blocking): the odd step of a row runs as soon as the even step has been done
/// on the rows around it (its 27-node neighbourhood), while they are still in the cache, so
/// that the populations cross the memory bus once for two steps instead of twice. The
/// result is that of two calls of [`stream_collide_plain`] to the bit: every node runs the
/// same arithmetic on the same inputs; only the order of the nodes changes, which the AA
/// pattern leaves free within a step.
///
/// Order: the planes along z are split into one slab per thread. Before the sweeps, the
/// first and last plane of each slab (which the neighbour slabs' odd steps read) and, where
/// y is periodic, the last row of every plane take their even step. Each slab is then swept
/// in strips of rows along y ([`SWEEP_BYTES`]); in a strip, plane by plane, the even step of
/// the strip's rows at z and then the odd step at z - 1 of the rows shifted one back (the
/// last row of a strip waits for the next strip's first). Falls back to two single steps
/// after an odd step or when a slab would be under 3 planes.
pub fn stream_collide_plain_twice(p: &PlainParams, lat: &mut PlainLattice, sweep: Sweep) {
    let topo = lat.topo;
    let [_, ny, nz] = topo.dims;
    let slabs = sweep.slabs.max(1);
    if !lat.steps.is_multiple_of(2) || nz < 3 * slabs || ny < 2 {
        stream_collide_plain(p, lat);
        stream_collide_plain(p, lat);
        return;
    }
    let (even, odd): (RowFn, RowFn) = if p.forced() {
        (rows::<true, true>, rows::<false, true>)
    } else {
        (rows::<true, false>, rows::<false, false>)
    };
    let store = Store(lat.f.as_mut_ptr(), lat.stride);
    // rows y0..y1 of plane z
    let run = |k: RowFn, z: usize, y0: usize, y1: usize| k(p, &topo, store, y0 + ny * z..y1 + ny * z);
    let pf = periodic_faces(&topo);
    let wrap = pf[1][0] || pf[1][1];
    // rows whose even step the sweep makes (the last one is done before it where y wraps)
    let even_end = if wrap { ny - 1 } else { ny };
    let strip = sweep.strip_rows.clamp(1, ny);
    let bounds: Vec<(usize, usize)> = (0..slabs).map(|s| (s * nz / slabs, (s + 1) * nz / slabs)).collect();
    bounds.par_iter().for_each(|&(a, b)| {
        run(even, a, 0, ny);
        run(even, b - 1, 0, ny);
        if wrap {
            for z in a + 1..b - 1 {
                run(even, z, ny - 1, ny);
            }
        }
    });
    bounds.par_iter().for_each(|&(a, b)| {
        let mut y0 = 0;
        while y0 < ny {
            let y1 = (y0 + strip).min(ny);
            let (o0, o1) = (y0.saturating_sub(1), if y1 == ny { ny } else { y1 - 1 });
            for z in a + 1..b - 1 {
                run(even, z, y0, y1.min(even_end));
                run(odd, z - 1, o0, o1);
            }
            run(odd, b - 2, o0, o1);
            run(odd, b - 1, o0, o1);
            y0 = y1;
        }
    });
    lat.steps += 2;
}

/// The population store shared by the threads of a step: its pointer and the stride of the
/// directions.
/// SAFETY of the shared writes: in either step of the AA pattern each slot is read and then
/// written by exactly one node, and every node belongs to exactly one row.
#[derive(Clone, Copy)]
struct Store(*mut f64, usize);
unsafe impl Send for Store {}
unsafe impl Sync for Store {}

/// A kernel over a range of rows (index y + ny z).
type RowFn = fn(&PlainParams, &Topology, Store, std::ops::Range<usize>);

/// A range of rows, dispatched to the widest vector unit the processor has (the arithmetic
/// is the same; only the vector width changes).
fn rows<const EVEN: bool, const FORCED: bool>(p: &PlainParams, topo: &Topology, s: Store, r: std::ops::Range<usize>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the feature was detected at run time.
            return unsafe { rows_avx512::<EVEN, FORCED>(p, topo, s, r) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { rows_avx2::<EVEN, FORCED>(p, topo, s, r) };
        }
    }
    rows_of::<EVEN, FORCED>(p, topo, s, r)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn rows_avx512<const EVEN: bool, const FORCED: bool>(p: &PlainParams, topo: &Topology, s: Store, r: std::ops::Range<usize>) {
    rows_of::<EVEN, FORCED>(p, topo, s, r)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rows_avx2<const EVEN: bool, const FORCED: bool>(p: &PlainParams, topo: &Topology, s: Store, r: std::ops::Range<usize>) {
    rows_of::<EVEN, FORCED>(p, topo, s, r)
}

/// The rows of a range, with one pair of block buffers.
#[inline(always)]
fn rows_of<const EVEN: bool, const FORCED: bool>(p: &PlainParams, topo: &Topology, s: Store, r: std::ops::Range<usize>) {
    let mut fin = [[0.0f64; LANES]; Q];
    let mut fout = [[0.0f64; LANES]; Q];
    for row_index in r {
        row::<EVEN, FORCED>(p, topo, s, row_index, &mut fin, &mut fout);
    }
}

/// Where a link of a row goes: the row it reaches and its x shift, or a wall (the node's
/// own slot, bounce-back).
#[derive(Clone, Copy)]
enum Link {
    Row(usize, i32),
    Wall,
}

#[inline(always)]
fn link(topo: &Topology, pf: &[[bool; 2]; 3], y: usize, z: usize, d: [i32; 3]) -> Link {
    let [_, ny, nz] = topo.dims;
    let ys = shifted(y, d[1], ny, pf[1]);
    let zs = shifted(z, d[2], nz, pf[2]);
    match (ys, zs) {
        (Some(ys), Some(zs)) => Link::Row(ys + ny * zs, d[0]),
        _ => Link::Wall,
    }
}

#[inline(always)]
fn row<const EVEN: bool, const FORCED: bool>(p: &PlainParams, topo: &Topology, s: Store, r: usize, fin: &mut [[f64; LANES]; Q], fout: &mut [[f64; LANES]; Q]) {
    let nx = topo.dims[0];
    let ny = topo.dims[1];
    let (y, z) = (r % ny, r / ny);
    let pf = periodic_faces(topo);
    let x_periodic = pf[0];
    let stride = s.1;
    let base = r * nx;
    // the links of the row: upstream (read) and downstream (write) of every direction (the
    // even step stays on the node)
    let (mut up, mut down) = ([Link::Wall; Q], [Link::Wall; Q]);
    if !EVEN {
        for i in 1..Q {
            up[i] = link(topo, &pf, y, z, [-C[i][0], -C[i][1], -C[i][2]]);
            down[i] = link(topo, &pf, y, z, C[i]);
        }
    }
    let f = s.0;
    let mut x0 = 0;
    while x0 < nx {
        let len = LANES.min(nx - x0);
        // gather
        for i in 0..Q {
            let dst = &mut fin[i];
            if EVEN || i == 0 {
                // SAFETY: slot i of this row's nodes x0..x0+len (one node's slots, see Store)
                unsafe { read(f, i * stride + base + x0, dst, len) };
                if EVEN {
                    prefetch(f, i * stride + base + x0 + PREFETCH_AHEAD, i * stride + topo.len());
                }
                continue;
            }
            match up[i] {
                Link::Wall => unsafe { read(f, i * stride + base + x0, dst, len) },
                Link::Row(sr, dx) => {
                    let o = opp(i);
                    let start = x0 as i64 + dx as i64;
                    if start >= 0 && start + len as i64 <= nx as i64 {
                        unsafe { read(f, o * stride + sr * nx + start as usize, dst, len) };
                    } else {
                        // a block at the end of the row: the lanes whose source lies in the
                        // row read it as one run, the one that crosses the face wraps or
                        // bounces back
                        let (lo, hi) = in_row(start, len, nx);
                        let src = o * stride + sr * nx;
                        for l in lo..hi {
                            dst[l] = unsafe { *f.add(src + (start + l as i64) as usize) };
                        }
                        for l in (0..lo).chain(hi..len) {
                            let k = match shifted(x0 + l, dx, nx, x_periodic) {
                                Some(xs) => src + xs,
                                None => i * stride + base + x0 + l,
                            };
                            dst[l] = unsafe { *f.add(k) };
                        }
                    }
                }
            }
        }
        collide::<FORCED>(p, fin, fout);
        // scatter
        for i in 0..Q {
            let src = &fout[i];
            let o = opp(i);
            if EVEN || i == 0 {
                unsafe { write(f, o * stride + base + x0, src, len) };
                continue;
            }
            match down[i] {
                Link::Wall => unsafe { write(f, o * stride + base + x0, src, len) },
                Link::Row(dr, dx) => {
                    let start = x0 as i64 + dx as i64;
                    if start >= 0 && start + len as i64 <= nx as i64 {
                        unsafe { write(f, i * stride + dr * nx + start as usize, src, len) };
                    } else {
                        let (lo, hi) = in_row(start, len, nx);
                        let dst = i * stride + dr * nx;
                        for l in lo..hi {
                            unsafe { *f.add(dst + (start + l as i64) as usize) = src[l] };
                        }
                        for l in (0..lo).chain(hi..len) {
                            let k = match shifted(x0 + l, dx, nx, x_periodic) {
                                Some(xd) => dst + xd,
                                None => o * stride + base + x0 + l,
                            };
                            unsafe { *f.add(k) = src[l] };
                        }
                    }
                }
            }
        }
        x0 += len;
    }
}

/// Slots ahead of the block being read that the even step asks the cache for (its reads are
/// the sweep's only ones from memory: 19 streams that cross a 4 KiB page every few rows,
/// where the hardware prefetcher starts again). One block ahead is about 100 ns of work on
/// one thread, about the memory's latency; two blocks ahead of blocks of 8 nodes were no
/// faster (89.8 against 91.9 MLUPS, 128^3, two threads), and four blocks of 16 nodes ahead
/// (152 lines, more than a core's level-1 miss buffers hold) 10% slower than one
/// (docs/validation.md, "LBM: throughput").
const PREFETCH_AHEAD: usize = LANES;

/// Prefetch the two cache lines of the block at slot `k` into level 1, if below `end`.
#[inline(always)]
fn prefetch(f: *const f64, k: usize, end: usize) {
    #[cfg(target_arch = "x86_64")]
    if k + LANES <= end {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch does not access memory; both addresses lie in the store
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(f.add(k) as *const i8);
            _mm_prefetch::<_MM_HINT_T0>(f.add(k + LANES - 1) as *const i8);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (f, k, end);
}

/// The lanes `lo..hi` of a block of `len` nodes shifted to `start` that stay inside a row of
/// `nx` nodes.
#[inline(always)]
fn in_row(start: i64, len: usize, nx: usize) -> (usize, usize) {
    let lo = (-start).clamp(0, len as i64) as usize;
    let hi = (nx as i64 - start).clamp(lo as i64, len as i64) as usize;
    (lo, hi)
}

/// Load the `len` values of a block from slot offset `k`: a whole block as one fixed-size
/// move, a shorter one (the end of a row) value by value.
/// SAFETY: the range lies in the store and belongs to the calling row's nodes (Store).
#[inline(always)]
unsafe fn read(f: *const f64, k: usize, dst: &mut [f64; LANES], len: usize) {
    if len == LANES {
        *dst = std::ptr::read_unaligned(f.add(k) as *const [f64; LANES]);
    } else {
        for (l, v) in dst.iter_mut().enumerate().take(len) {
            *v = *f.add(k + l);
        }
    }
}

/// Store the `len` values of a block at slot offset `k` (SAFETY as [`read`]).
#[inline(always)]
unsafe fn write(f: *mut f64, k: usize, src: &[f64; LANES], len: usize) {
    if len == LANES {
        std::ptr::write_unaligned(f.add(k) as *mut [f64; LANES], *src);
    } else {
        for (l, v) in src.iter().enumerate().take(len) {
            *f.add(k + l) = *v;
        }
    }
}

/// BGK with Guo's forcing on a block of nodes (physics.md 2.2), lane by lane, each pair of
/// opposite directions together:
/// rho = 1 + sum fd_i, u = (sum fd_i c_i + F/2) / rho, F = rho g,
/// f_i* = (1 - 1/tau) fd_i + feq_i / tau + S_i, with
/// feq_i = w_i [(rho - 1) + rho (3 c.u + 9/2 (c.u)^2 - 3/2 u.u)] (deviation) and
/// S_i = w_i (1 - 1/(2 tau)) [3 (c_i - u) . F + 9 (c_i . u)(c_i . F)]; a pair shares the
/// parts even in c_i and has opposite odd parts.
#[inline(always)]
fn collide<const FORCED: bool>(p: &PlainParams, fin: &[[f64; LANES]; Q], fout: &mut [[f64; LANES]; Q]) {
    // rho - 1, summed from the deviations directly (as the f32 kernel must)
    let mut drho = [0.0f64; LANES];
    let mut j = [[0.0f64; LANES]; 3];
    for l in 0..LANES {
        drho[l] += fin[0][l];
    }
    each_pair!(I, O, {
        for l in 0..LANES {
            let (a, b) = (fin[I][l], fin[O][l]);
            drho[l] += a + b;
            let d = a - b;
            for k in 0..3 {
                j[k][l] = add_times(j[k][l], CF[I][k], d);
            }
        }
    });
    let g = p.gravity;
    let omega = 1.0 / p.tau;
    let keep = 1.0 - omega;
    let guo = 1.0 - 0.5 / p.tau;
    for l in 0..LANES {
        let r = 1.0 + drho[l];
        let inv = 1.0 / r;
        let mut u = [j[0][l] * inv, j[1][l] * inv, j[2][l] * inv];
        if FORCED {
            for k in 0..3 {
                u[k] += 0.5 * g[k];
            }
        }
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        let base = drho[l] - 1.5 * r * usq;
        let force = [r * g[0], r * g[1], r * g[2]];
        let uf = u[0] * force[0] + u[1] * force[1] + u[2] * force[2];
        let mut rest = keep * fin[0][l] + omega * W[0] * base;
        if FORCED {
            rest += W[0] * guo * (-3.0 * uf);
        }
        fout[0][l] = rest;
        each_pair!(I, O, {
            let w = W[I];
            let cu = cu_of(I, u);
            let even = w * (base + 4.5 * r * cu * cu);
            let odd = 3.0 * w * r * cu;
            let (mut si, mut so) = (keep * fin[I][l] + omega * (even + odd), keep * fin[O][l] + omega * (even - odd));
            if FORCED {
                let cf = cu_of(I, force);
                let s_even = w * guo * (9.0 * cu * cf - 3.0 * uf);
                let s_odd = 3.0 * w * guo * cf;
                si += s_even + s_odd;
                so += s_even - s_odd;
            }
            fout[I][l] = si;
            fout[O][l] = so;
        });
    }
}
