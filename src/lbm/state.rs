//! The lattice state of the CPU reference (f64) and the node topology shared by both paths:
//! cell types, neighbours across periodic, wall and slip faces.

use crate::config::BoundaryKind;

use super::lattice::{C, Q};

/// Cell type: gas (empty, no populations).
pub const GAS: u32 = 0;
/// Cell type: interface (partly filled, has a mass `m` and fill `m / rho`).
pub const INTERFACE: u32 = 1;
/// Cell type: liquid (full of material).
pub const LIQUID: u32 = 2;
/// Cell type: solid obstacle node (its obstacle index + 1 in bits 8..).
pub const SOLID: u32 = 3;
/// Bits of the type in a flag word.
pub const TYPE_MASK: u32 = 3;

/// Free-surface mark of an interface cell after a step: none.
pub const MARK_NONE: u32 = 0;
/// Mark: the cell fills (m > (1 + k) rho, or no gas neighbour) and becomes liquid.
pub const MARK_FILL: u32 = 1;
/// Mark: the cell empties (m < -k rho) and becomes gas.
pub const MARK_EMPTY: u32 = 2;
/// Bits of a cell's own mark in its mark word.
pub const MARK_MASK: u32 = 3;
/// Mark-word bit set by a neighbour that fills (gas becomes interface; an emptying cell
/// next to it is cancelled).
pub const NEAR_FILL: u32 = 4;
/// Mark-word bit set by a neighbour that empties (liquid may become interface).
pub const NEAR_EMPTY: u32 = 8;
/// Mark-word bit set by `stream_collide` on a liquid cell that is the core of a fragment:
/// no liquid neighbour (but itself across a periodic face one node wide), and a mean fill
/// of its interface neighbours below [`FRAGMENT_FILL`]. `surface_mark` empties the
/// interface cells around such a core.
pub const FRAGMENT_CORE: u32 = 16;

/// Mean fill of the interface neighbours (over the 18 directions that reach one) of a
/// liquid cell without liquid neighbours below which it is the core of a fragment: a speck
/// of about one cell of material that mass tracking cannot move. Its cells keep their mass
/// while gravity keeps adding speed to their populations (1.1 -> 5.7 m/s over 1.1 s on the
/// reference column).
pub const FRAGMENT_FILL: f64 = 0.25;

/// Flag word of a solid node of obstacle `k`.
pub fn solid_flag(obstacle: usize) -> u32 {
    SOLID | ((obstacle as u32 + 1) << 8)
}

/// Obstacle index of a solid flag word (None for non-solid nodes).
pub fn obstacle_of(flag: u32) -> Option<usize> {
    if flag & TYPE_MASK == SOLID && flag >> 8 > 0 {
        Some((flag >> 8) as usize - 1)
    } else {
        None
    }
}

/// Per-node scalar state written by `stream_collide` (the GPU keeps the same numbers in
/// `cell` = (mass, fill, massex, tau) and `rho_u` = (u, rho - 1)).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CellState {
    /// Fluid mass of the node [lattice]: rho for liquid, m for interface, 0 for gas. With
    /// the free surface, a liquid cell holds here between `stream_collide` and
    /// `surface_finalize` only the excess it took up from its neighbours (its mass is rho
    /// plus that): finalize hands it on as it is, where rho + excess - rho in f32 on the GPU
    /// rounded each excess to the ulp of 1 on every hop through the liquid.
    pub mass: f64,
    /// Relaxation time of the last collision.
    pub tau: f64,
    /// Density of the last collision.
    pub rho: f64,
    /// Velocity of the last collision (with the half force).
    pub u: [f64; 3],
}

/// Fill and excess mass, written by `surface_finalize`, read by the next `stream_collide`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Surface {
    /// Fill eps = m / rho (1 liquid, 0 gas).
    pub fill: f64,
    /// Excess mass handed to each receiving neighbour.
    pub massex: f64,
}

/// Where the population arriving from direction `-d` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A node of the lattice.
    Node(usize),
    /// Outside the domain through a wall or slip face: per axis, whether it left the
    /// domain there (x, y, z), and whether every face crossed is a slip face.
    Face {
        /// Axes along which the step leaves the domain.
        out: [bool; 3],
        /// Every face crossed is a slip face.
        slip: bool,
    },
}

/// Node topology: dims and face types.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Topology {
    /// Nodes along x, y, z.
    pub dims: [usize; 3],
    /// Faces -x, +x, -y, +y, -z, +z.
    pub boundaries: [BoundaryKind; 6],
}

impl Topology {
    /// Node index of (x, y, z): x + nx (y + ny z).
    #[inline]
    pub fn index(&self, p: [usize; 3]) -> usize {
        p[0] + self.dims[0] * (p[1] + self.dims[1] * p[2])
    }
    /// Coordinates of node `n` (in 32-bit arithmetic when the lattice allows: a 64-bit
    /// division takes several times as long, and every pass asks this of every node).
    #[inline]
    pub fn coords(&self, n: usize) -> [usize; 3] {
        let [nx, ny, nz] = self.dims;
        if nx * ny * nz <= u32::MAX as usize {
            let (n, nx, ny) = (n as u32, nx as u32, ny as u32);
            let row = n / nx;
            return [(n - row * nx) as usize, (row % ny) as usize, (row / ny) as usize];
        }
        [n % nx, (n / nx) % ny, n / (nx * ny)]
    }
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }
    /// Always false (a lattice has at least one node).
    pub fn is_empty(&self) -> bool {
        false
    }
    /// The neighbourhood of node `n`, for its neighbours one step away.
    #[inline]
    pub fn around(&self, n: usize) -> Around {
        let pos = self.coords(n);
        let mut strides = [1isize, self.dims[0] as isize, (self.dims[0] * self.dims[1]) as isize];
        let mut interior = true;
        for a in 0..3 {
            let periodic = self.boundaries[2 * a] == BoundaryKind::Periodic;
            if self.dims[a] == 1 && periodic {
                // a periodic axis one node wide: the neighbour along it is the node itself
                strides[a] = 0;
            } else {
                interior &= pos[a] >= 1 && pos[a] + 1 < self.dims[a];
            }
        }
        Around { n, pos, interior, strides }
    }

    /// The node at `p + d`, wrapping across periodic faces, or the face it leaves through.
    #[inline]
    pub fn step(&self, p: [usize; 3], d: [i32; 3]) -> Source {
        // a node inside, or across a periodic face one lattice length away at most
        let mut q = [0usize; 3];
        for a in 0..3 {
            let n = self.dims[a] as isize;
            let v = p[a] as isize + d[a] as isize;
            q[a] = if v >= 0 && v < n {
                v as usize
            } else if self.boundaries[2 * a + usize::from(v >= n)] == BoundaryKind::Periodic && v >= -n && v < 2 * n {
                (if v < 0 { v + n } else { v - n }) as usize
            } else {
                return self.step_across(p, d);
            };
        }
        Source::Node(self.index(q))
    }

    /// [`Topology::step`] for a step that leaves the domain through a wall or slip face.
    #[cold]
    fn step_across(&self, p: [usize; 3], d: [i32; 3]) -> Source {
        let mut q = [0usize; 3];
        let mut out = [false; 3];
        let mut any = false;
        let mut slip = true;
        for a in 0..3 {
            let n = self.dims[a] as i64;
            let mut v = p[a] as i64 + d[a] as i64;
            if v < 0 || v >= n {
                let face = self.boundaries[2 * a + usize::from(v >= n)];
                if face == BoundaryKind::Periodic {
                    v = v.rem_euclid(n);
                } else {
                    out[a] = true;
                    any = true;
                    slip &= face == BoundaryKind::Slip;
                    v = v.clamp(0, n - 1);
                }
            }
            q[a] = v as usize;
        }
        if any {
            Source::Face { out, slip }
        } else {
            Source::Node(self.index(q))
        }
    }
    /// Where the population of direction `i` arriving at `p` was streamed from: `p - c_i`.
    #[inline]
    pub fn upstream(&self, p: [usize; 3], i: usize) -> Source {
        self.step(p, [-C[i][0], -C[i][1], -C[i][2]])
    }
    /// The node `p + c_i` (downstream neighbour), if it is a node.
    #[inline]
    pub fn downstream(&self, p: [usize; 3], i: usize) -> Option<usize> {
        match self.step(p, C[i]) {
            Source::Node(n) => Some(n),
            Source::Face { .. } => None,
        }
    }
}

/// Node `n` and how to reach its neighbours one step away (`|d_a| <= 1`): by a fixed index
/// offset when it lies away from every wall and periodic seam, by [`Topology::step`]
/// otherwise (the same nodes).
#[derive(Debug, Clone, Copy)]
pub struct Around {
    /// The node.
    pub n: usize,
    /// Its coordinates.
    pub pos: [usize; 3],
    interior: bool,
    strides: [isize; 3],
}

impl Around {
    /// The source of the specular reflection of direction i at a slip face that the step
    /// `-c_i` leaves through on the axes `out` (physics.md 2.5): the node beside, `n - c_i`
    /// with the crossed components left out, and the direction whose population it gives
    /// ([`reflected`]); None where that node lies across a wall. Mirrors `slip_source` of
    /// `shaders/lbm/common.wgsl`.
    #[inline(always)]
    pub fn slip_source(&self, topo: &Topology, i: usize, out: [bool; 3]) -> Option<(usize, usize)> {
        let mut d = [-C[i][0], -C[i][1], -C[i][2]];
        for a in 0..3 {
            if out[a] {
                d[a] = 0;
            }
        }
        match self.step(topo, d) {
            Source::Node(s) => Some((s, reflected(i, out))),
            Source::Face { .. } => None,
        }
    }

    /// The node at `n + d` or the face the step leaves through.
    #[inline(always)]
    pub fn step(&self, topo: &Topology, d: [i32; 3]) -> Source {
        if self.interior {
            let s = self.strides;
            Source::Node((self.n as isize + d[0] as isize * s[0] + d[1] as isize * s[1] + d[2] as isize * s[2]) as usize)
        } else {
            topo.step(self.pos, d)
        }
    }
    /// Where the population of direction `i` arriving here was streamed from: `n - c_i`.
    #[inline(always)]
    pub fn upstream(&self, topo: &Topology, i: usize) -> Source {
        self.step(topo, [-C[i][0], -C[i][1], -C[i][2]])
    }

    /// The index offsets of the sources `n - c_i` of the 19 directions when the node lies
    /// away from every face and periodic seam (then every source is node `n + offset`),
    /// else None.
    #[inline(always)]
    pub fn upstream_offsets(&self) -> Option<[isize; Q]> {
        self.interior.then(|| self.offsets(-1))
    }

    /// The index offsets of the nodes `n + sign c_i` away from the faces.
    #[inline(always)]
    fn offsets(&self, sign: isize) -> [isize; Q] {
        let s = self.strides;
        std::array::from_fn(|i| sign * (C[i][0] as isize * s[0] + C[i][1] as isize * s[1] + C[i][2] as isize * s[2]))
    }

    /// `f(i, source)` for the 18 moving directions in order, with the source `n - c_i`
    /// ([`Around::upstream`]); away from every face the sources are index offsets taken once.
    #[inline(always)]
    pub fn each_upstream(&self, topo: &Topology, f: impl FnMut(usize, Source)) {
        self.each(topo, -1, f)
    }

    /// `f(i, neighbour)` for the 18 moving directions in order, with the neighbour `n + c_i`
    /// ([`Around::step`] by `c_i`).
    #[inline(always)]
    pub fn each_downstream(&self, topo: &Topology, f: impl FnMut(usize, Source)) {
        self.each(topo, 1, f)
    }

    #[inline(always)]
    fn each(&self, topo: &Topology, sign: i32, mut f: impl FnMut(usize, Source)) {
        if self.interior {
            // two copies of the loop: here the compiler sees that every source is a node
            for (i, o) in self.offsets(sign as isize).iter().enumerate().skip(1) {
                f(i, Source::Node((self.n as isize + o) as usize));
            }
        } else {
            // on a face or a periodic seam: each axis's step by -1 and +1 taken once
            let edge = self.edge_offsets(topo);
            for (i, c) in C.iter().enumerate().skip(1) {
                f(i, self.edge_step(topo, &edge, [sign * c[0], sign * c[1], sign * c[2]]));
            }
        }
    }

    /// Per axis, the index offset of a step by -1 and by +1 from this node (across a
    /// periodic seam, to the other side), or None where the step leaves through a wall or
    /// slip face.
    #[inline(always)]
    fn edge_offsets(&self, topo: &Topology) -> [[Option<isize>; 2]; 3] {
        std::array::from_fn(|a| {
            let (p, n, s) = (self.pos[a], topo.dims[a] as isize, self.strides[a]);
            let periodic = |face: usize| topo.boundaries[2 * a + face] == crate::config::BoundaryKind::Periodic;
            let down = if p >= 1 { Some(-s) } else { periodic(0).then_some((n - 1) * s) };
            let up = if (p as isize) + 1 < n { Some(s) } else { periodic(1).then_some(-(n - 1) * s) };
            [down, up]
        })
    }

    /// [`Topology::step`] by `d` with the offsets of [`Around::edge_offsets`].
    #[inline(always)]
    fn edge_step(&self, topo: &Topology, edge: &[[Option<isize>; 2]; 3], d: [i32; 3]) -> Source {
        let mut off = 0;
        let mut out = [false; 3];
        let mut any = false;
        let mut slip = true;
        for a in 0..3 {
            if d[a] == 0 {
                continue;
            }
            let up = usize::from(d[a] > 0);
            match edge[a][up] {
                Some(o) => off += o,
                None => {
                    out[a] = true;
                    any = true;
                    slip &= topo.boundaries[2 * a + up] == crate::config::BoundaryKind::Slip;
                }
            }
        }
        if any {
            Source::Face { out, slip }
        } else {
            Source::Node((self.n as isize + off) as usize)
        }
    }
}

/// The direction whose velocity is `c_i` with the components on the `out` axes negated
/// (specular reflection at a slip face).
pub fn reflected(i: usize, out: [bool; 3]) -> usize {
    let mut c = C[i];
    for a in 0..3 {
        if out[a] {
            c[a] = -c[a];
        }
    }
    (0..Q).find(|&k| C[k] == c).expect("D3Q19 is closed under reflection")
}

/// The lattice state of the CPU reference, f64.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// Nodes and faces.
    pub topo: Topology,
    /// Post-collision population deviations f_i - w_i, per node.
    pub f: Vec<[f64; Q]>,
    /// Cell type words.
    pub flags: Vec<u32>,
    /// Mass, tau, rho, u per node.
    pub cell: Vec<CellState>,
    /// Fill and excess mass per node.
    pub surface: Vec<Surface>,
    /// Momentum-exchange force on obstacles from the links of each node: last step (xyz)
    /// and the sum since the last reset (xyz) [lattice].
    pub force: Vec<[f64; 6]>,
}

impl Lattice {
    /// Total fluid mass [lattice]: rho of liquid cells, m of interface (and of gas cells that
    /// hold stranded mass), plus the excess mass handed on and not yet taken up.
    pub fn total_mass(&self) -> f64 {
        (0..self.flags.len()).map(|n| node_mass(&self.topo, &self.flags, &self.cell, &self.surface, n)).sum()
    }
}

/// The fluid mass a node accounts for [lattice]: rho (liquid) or m (interface, gas), plus the
/// excess it hands on that its receivers take up in the next `stream_collide`.
pub fn node_mass(topo: &Topology, flags: &[u32], cell: &[CellState], surface: &[Surface], n: usize) -> f64 {
    let ty = flags[n] & TYPE_MASK;
    if ty == SOLID {
        return 0.0;
    }
    let own = if ty == LIQUID { cell[n].rho } else { cell[n].mass };
    let ex = surface[n].massex;
    if ex == 0.0 {
        return own;
    }
    own + ex * receivers(topo, flags, n) as f64
}

/// Number of neighbours of node `n` (over the 18 moving directions, with multiplicity
/// across periodic faces) that take up the excess mass it hands on: those whose type in
/// `flags` is liquid or interface. `surface_finalize` splits the excess over them (with the
/// new types) and `stream_collide` gathers over the same 18 directions.
pub fn receivers(topo: &Topology, flags: &[u32], n: usize) -> usize {
    let mut k = 0;
    topo.around(n).each_downstream(topo, |_, s| {
        if let Source::Node(s) = s {
            k += usize::from(matches!(flags[s] & TYPE_MASK, LIQUID | INTERFACE));
        }
    });
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BoundaryKind::{Periodic, Slip, Wall};

    /// The neighbour walks of every node, on faces and periodic seams included, give the
    /// sources of [`Topology::step`]: lattices one to six nodes wide, walls, slip faces and
    /// periodic pairs on each axis.
    #[test]
    fn neighbour_walks_give_the_steps_of_the_topology() {
        let faces = [
            [Wall, Wall, Periodic, Periodic, Wall, Wall],
            [Periodic; 6],
            [Slip, Wall, Periodic, Periodic, Slip, Slip],
            [Wall, Slip, Wall, Slip, Periodic, Periodic],
            [Wall; 6],
        ];
        for dims in [[5, 1, 4], [3, 2, 3], [1, 1, 1], [4, 3, 5], [2, 1, 6], [6, 4, 1]] {
            for boundaries in faces {
                let topo = Topology { dims, boundaries };
                for n in 0..topo.len() {
                    let here = topo.around(n);
                    let mut seen = 0;
                    here.each_upstream(&topo, |i, s| {
                        assert_eq!(s, topo.step(here.pos, [-C[i][0], -C[i][1], -C[i][2]]), "{dims:?} {boundaries:?} node {n} upstream {i}");
                        seen += 1;
                    });
                    here.each_downstream(&topo, |i, s| assert_eq!(s, topo.step(here.pos, C[i]), "{dims:?} {boundaries:?} node {n} downstream {i}"));
                    assert_eq!(seen, Q - 1);
                }
            }
        }
    }
}
