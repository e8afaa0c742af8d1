//! CPU twin of `shaders/dem/contacts.wgsl`: contact forces by per-grain gather, with the
//! rolling moment of each contact (physics.md 1.5) when `rolling_coefficient > 0`.
//!
//! Each pair is evaluated from both sides (equal and opposite by construction), so no
//! grain writes another's force: the shape the GPU needs without float atomics. The
//! candidates of grain i are its neighbour list (`list_neighbours.rs`, what the GPU pass
//! reads) or, as an independent check, the walk over the 27 cells around it ([`CellWalk`]).

use glam::DVec3;
use rayon::prelude::*;

use crate::dem::contact_law::{cundall_strack, normal_force_and_damping, rolling_moment, viscous_friction, Coefficients};
use crate::dem::geometry::{box_contact, Geometry, Wall, BOX_ID, MAX_OBSTACLES, SPHERE_ID, WALL_ID};
use crate::dem::grid::{CellBins, Grid};
use super::list_neighbours::NeighbourLists;
use crate::dem::params::DemParams;
use super::on_pool;
use crate::dem::state::{ContactSlot, ContactTable, GrainForces, Grains, EMPTY};

/// One contact of grain i (grain 1) with a partner (grain 2), seen from grain i.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Partner id (grain index or a geometry id).
    pub partner: u32,
    /// Unit normal from grain i towards the partner.
    pub n: DVec3,
    /// Overlap xi [m].
    pub xi: f64,
    /// Spring and dashpot coefficients at this overlap.
    pub coef: Coefficients,
    /// Rolling lever A_r [m].
    pub a_r: f64,
    /// Velocity of the partner's surface at the contact point [m/s].
    pub u_partner: DVec3,
    /// Partner's angular velocity [rad/s] (zero for fixed geometry).
    pub w_partner: DVec3,
    /// 1 / J of the partner (zero for fixed geometry).
    pub inv_j_partner: f64,
    /// Static friction coefficient of the pair.
    pub mu: f64,
    /// Obstacle body index, if the partner belongs to one.
    pub obstacle: Option<usize>,
}

/// What a grain pair (i, j) keeps while it is listed: its reach and the terms of
/// physics.md 1.2 that depend on the two grains only.
///
/// `repr(C)`: the pair lanes read its fields three at a time (`contact_lanes`).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
pub struct PairConstants {
    /// `r_i + r_j` [m].
    pub reach: f64,
    /// Effective mass `m~ = m_i m_j / (m_i + m_j)` [kg].
    pub m_eff: f64,
    /// Effective radius `r~ = r_i r_j / (r_i + r_j)` [m].
    pub r_eff: f64,
    /// `1 / J_i` [1/(kg m^2)].
    pub inv_j_i: f64,
    /// `1 / J_j` [1/(kg m^2)].
    pub inv_j_j: f64,
    /// The law's coefficients when they do not depend on the overlap
    /// ([`Coefficients::constant`]; unused otherwise).
    pub coef: Coefficients,
}

impl PairConstants {
    /// The constants of the pair (i, j).
    #[inline]
    pub fn new(p: &DemParams, g: &Grains, i: usize, j: usize) -> Self {
        let (ri, rj) = (g.radius[i], g.radius[j]);
        let reach = ri + rj;
        let (mi, mj) = (g.mass[i], g.mass[j]);
        let m_eff = mi * mj / (mi + mj);
        let r_eff = ri * rj / reach;
        let coef = if Coefficients::constant(p) { Coefficients::at(p, 0.0, m_eff, r_eff) } else { Coefficients::default() };
        Self { reach, m_eff, r_eff, inv_j_i: 1.0 / g.inertia[i], inv_j_j: 1.0 / g.inertia[j], coef }
    }
}

/// The contact of grain i (grain 1) with grain j (grain 2), if they overlap.
#[inline]
pub fn grain_contact(p: &DemParams, g: &Grains, i: usize, j: usize) -> Option<Contact> {
    let reach = g.radius[i] + g.radius[j];
    let (d, dist2) = separation(g, i, j);
    if dist2 >= reach * reach || dist2 <= 0.0 {
        return None;
    }
    Some(pair_contact(p, g, j, d, dist2, &PairConstants::new(p, g, i, j)))
}

/// `x_j - x_i` [m] and its square length [m^2].
#[inline]
pub fn separation(g: &Grains, i: usize, j: usize) -> (DVec3, f64) {
    let d = g.x[j][0] - g.x[i][0];
    (d, d.length_squared())
}

/// The contact of grain i with the overlapping grain j, `d = x_j - x_i` with `|d|^2 = dist2`, from
/// the pair's constants.
#[inline]
pub fn pair_contact(p: &DemParams, g: &Grains, j: usize, d: DVec3, dist2: f64, k: &PairConstants) -> Contact {
    let dist = dist2.sqrt();
    let xi = k.reach - dist;
    let n = d * (1.0 / dist);
    let rj = g.radius[j];
    let w_j = g.w[j][0];
    let coef = if Coefficients::constant(p) { k.coef } else { Coefficients::at(p, xi, k.m_eff, k.r_eff) };
    Contact {
        partner: j as u32,
        n,
        xi,
        coef,
        a_r: k.r_eff,
        u_partner: g.x[j][1] * p.inv_dt + w_j.cross(-rj * n),
        w_partner: w_j,
        inv_j_partner: k.inv_j_j,
        mu: p.mu_p,
        obstacle: None,
    }
}

/// Where the grain contacts of a grain are looked for: the grains that may touch it.
pub trait Candidates: Sync {
    /// Call `f(j)` for every candidate partner j of grain i (j != i), in a fixed order.
    fn for_each_candidate(&self, g: &Grains, i: usize, f: impl FnMut(usize));
    /// Grains within reach of grain i that the candidates leave out (a full list).
    fn unlisted(&self, _i: usize) -> u32 {
        0
    }
}

/// The grains of the 27 cells around a grain, from cell bins (cells at least one largest
/// diameter wide).
#[derive(Clone, Copy)]
pub struct CellWalk<'a> {
    /// The binning grid.
    pub grid: &'a Grid,
    /// Its bins (the output of `bin`).
    pub bins: &'a CellBins,
}

impl Candidates for CellWalk<'_> {
    #[inline]
    fn for_each_candidate(&self, g: &Grains, i: usize, mut f: impl FnMut(usize)) {
        self.bins.for_each_near(self.grid, g.x[i][0], |j| {
            if j != i {
                f(j)
            }
        });
    }
}

impl Candidates for NeighbourLists {
    #[inline]
    fn for_each_candidate(&self, _g: &Grains, i: usize, mut f: impl FnMut(usize)) {
        for &j in self.of(i) {
            f(j as usize);
        }
    }
    #[inline]
    fn unlisted(&self, i: usize) -> u32 {
        NeighbourLists::unlisted(self, i)
    }
}

/// Enumerate the contacts of grain i: its candidate grains, then walls, obstacle spheres
/// and boxes, in that order (the GPU kernels use the same order).
#[inline]
pub fn for_each_contact(p: &DemParams, geom: &Geometry, near: &impl Candidates, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    for_each_grain_contact(p, near, g, i, &mut f);
    for_each_fixed_contact(p, geom, g, i, f);
}

/// The contacts of grain i with its candidate grains.
#[inline]
pub fn for_each_grain_contact(p: &DemParams, near: &impl Candidates, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    near.for_each_candidate(g, i, |j| {
        if let Some(c) = grain_contact(p, g, i, j) {
            f(&c);
        }
    });
}

/// The contacts of grain i with walls, obstacle spheres and boxes, in that order.
#[inline]
pub fn for_each_fixed_contact(p: &DemParams, geom: &Geometry, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    for (k, w) in geom.walls.iter().enumerate() {
        if let Some(xi) = wall_overlap(w, g.x[i][0], g.radius[i]) {
            f(&fixed_contact(p, g, i, WALL_ID + k as u32, -w.normal, xi, g.radius[i], w.friction, None));
        }
    }
    for_each_obstacle_contact(p, geom, g, i, f);
}

/// The contacts of grain i with obstacle spheres and boxes, in that order.
#[inline]
pub fn for_each_obstacle_contact(p: &DemParams, geom: &Geometry, g: &Grains, i: usize, mut f: impl FnMut(&Contact)) {
    let xi_pos = g.x[i][0];
    let ri = g.radius[i];
    for (k, s) in geom.spheres.iter().enumerate() {
        let d = s.centre - xi_pos;
        let dist = d.length();
        let xi = ri + s.radius - dist;
        if xi > 0.0 && dist > 0.0 {
            let r_eff = ri * s.radius / (ri + s.radius);
            f(&fixed_contact(p, g, i, SPHERE_ID + k as u32, d / dist, xi, r_eff, s.friction, Some(s.obstacle)));
        }
    }
    for (k, b) in geom.boxes.iter().enumerate() {
        if let Some((xi, n)) = box_contact(b.min, b.max, xi_pos, ri) {
            f(&fixed_contact(p, g, i, BOX_ID + k as u32, n, xi, ri, b.friction, Some(b.obstacle)));
        }
    }
}

/// The overlap xi [m] of a grain at `pos` [m] of radius `r` [m] with an active wall, if
/// they touch: `xi = r - (n . x - offset)`.
#[inline]
pub fn wall_overlap(w: &Wall, pos: DVec3, r: f64) -> Option<f64> {
    let xi = r - (w.normal.dot(pos) - w.offset);
    (w.active && xi > 0.0).then_some(xi)
}

/// The contact of grain i with fixed geometry (a wall or an obstacle): normal `n` towards
/// it, overlap xi [m], effective radius [m] (the grain's for walls and boxes), friction
/// coefficient and obstacle body. The effective mass is the grain's.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn fixed_contact(p: &DemParams, g: &Grains, i: usize, partner: u32, n: DVec3, xi: f64, r_eff: f64, mu: f64, obstacle: Option<usize>) -> Contact {
    Contact {
        partner,
        n,
        xi,
        coef: Coefficients::at(p, xi, g.mass[i], r_eff),
        a_r: g.radius[i],
        u_partner: DVec3::ZERO,
        w_partner: DVec3::ZERO,
        inv_j_partner: 0.0,
        mu,
        obstacle,
    }
}

/// What one contact does to grain i (grain 1), physics.md 1.1-1.4.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// Force on grain 1 [N].
    pub force: DVec3,
    /// Moment on grain 1 [N m].
    pub moment: DVec3,
    /// Normal force magnitude F_n [N].
    pub f_n: f64,
    /// New tangential spring eps [m].
    pub spring: DVec3,
    /// Normal dashpot coefficient [kg/s] (zero while the clamp holds F_n at zero).
    pub c_n: f64,
    /// Tangential dashpot coefficient [kg/s] (secant while sliding).
    pub c_t: f64,
}

/// Force on grain i from one contact, with the spring read for it (`eps_old`).
#[inline(always)]
pub fn contact_force(p: &DemParams, g: &Grains, i: usize, c: &Contact, eps_old: DVec3) -> ContactForce {
    let ri = g.radius[i];
    let u_i = g.x[i][1] * p.inv_dt + g.w[i][0].cross(ri * c.n);
    let u_rel = c.u_partner - u_i;
    let un = u_rel.dot(c.n);
    let (f_n, c_n) = normal_force_and_damping(c.xi, -un, &c.coef);
    let u_t = u_rel - c.n * un;
    let (f_t, spring, c_t) = if p.static_friction {
        cundall_strack(p, eps_old, c.n, u_t, f_n, c.mu, &c.coef)
    } else {
        let (f, c_t) = viscous_friction(u_t, f_n, c.mu * p.dynamic_ratio, &c.coef);
        (f, DVec3::ZERO, c_t)
    };
    ContactForce {
        force: -c.n * f_n + f_t,
        moment: (ri * c.n).cross(f_t),
        f_n,
        spring,
        c_n,
        c_t,
    }
}

/// Result of the `contacts` pass for one grain.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct GrainSum {
    pub(crate) force: DVec3,
    pub(crate) torque: DVec3,
    pub(crate) damping: [f64; 2],
    pub(crate) count: u32,
    pub(crate) overflow: u32,
}

/// What the sums of grain i divide by (its damping rates, physics.md 1.6): `1/m`, `1/J`,
/// `r^2/J`.
#[derive(Debug, Clone, Copy, Default)]
pub struct GrainTerms {
    /// `1 / m` [1/kg].
    pub inv_m: f64,
    /// `1 / J` [1/(kg m^2)].
    pub inv_j: f64,
    /// `r^2 / J` [1/kg].
    pub r2_over_j: f64,
}

impl GrainTerms {
    /// The terms of grain i.
    #[inline]
    pub fn new(g: &Grains, i: usize) -> Self {
        let inv_j = 1.0 / g.inertia[i];
        Self { inv_m: 1.0 / g.mass[i], inv_j, r2_over_j: g.radius[i] * g.radius[i] * inv_j }
    }
}

impl GrainSum {
    /// Add one contact of the grain: its force and moment, its damping rates
    /// (`max(c_n, c_t) / m`, `c_t r^2 / J`) and, with rolling on, the rolling moment and
    /// `c_r / J`.
    #[inline(always)]
    pub(crate) fn add(&mut self, cf: &ContactForce, rolling: Option<(DVec3, f64)>, t: &GrainTerms) {
        self.force += cf.force;
        self.torque += cf.moment;
        self.damping[0] += cf.c_n.max(cf.c_t) * t.inv_m;
        self.damping[1] += cf.c_t * t.r2_over_j;
        if let Some((m, c_r)) = rolling {
            self.torque += m;
            self.damping[1] += c_r * t.inv_j;
        }
        self.count += 1;
    }
}

/// Writes a grain's springs into its slots of the output contact table, in contact order;
/// contacts past the last slot are counted as overflow.
pub(crate) struct SlotWriter<'a> {
    slots: &'a mut [ContactSlot],
    stored: usize,
}

impl<'a> SlotWriter<'a> {
    #[inline]
    pub(crate) fn new(slots: &'a mut [ContactSlot]) -> Self {
        Self { slots, stored: 0 }
    }

    /// A writer that goes on after the first `stored` slots of `slots`.
    #[inline]
    pub(crate) fn resume(slots: &'a mut [ContactSlot], stored: usize) -> Self {
        Self { slots, stored }
    }

    /// The slots written so far.
    #[inline]
    pub(crate) fn stored(&self) -> usize {
        self.stored
    }

    /// Store the spring of the contact with `partner`, or count it in `overflow`.
    #[inline]
    pub(crate) fn push(&mut self, partner: u32, spring: DVec3, overflow: &mut u32) {
        if let Some(slot) = self.slots.get_mut(self.stored) {
            *slot = ContactSlot { partner, spring };
            self.stored += 1;
        } else {
            *overflow += 1;
        }
    }

    /// End the list with an empty slot where there is room (`ContactTable::active`).
    #[inline]
    pub(crate) fn finish(self) {
        if let Some(slot) = self.slots.get_mut(self.stored) {
            *slot = ContactSlot { partner: EMPTY, spring: DVec3::ZERO };
        }
    }
}

/// `contacts`: for every grain, gather the forces and moments of all its contacts (and their
/// rolling moments when c > 0) and the damping rates; with static friction on, read the
/// springs from `table_in` and write `table_out`.
/// The candidates are the neighbour lists (as on the GPU) or a [`CellWalk`]; grains
/// within reach that a full list left out count as overflow.
pub fn contacts(
    p: &DemParams,
    geom: &Geometry,
    near: &impl Candidates,
    g: &Grains,
    table_in: &ContactTable,
    table_out: &mut ContactTable,
    out: &mut GrainForces,
) {
    gather_with(p, geom, near, g, table_in, table_out, out)
}

/// The sum of grain i's contacts: its candidate grains, then walls and obstacles
/// ([`for_each_contact`]), with the candidates a full list left out as overflow; with static friction on
/// their springs are read from `table_in` and written to `slots` (grain i's slots of the
/// output table), which end with an empty slot where there is room. The forces of grain i
/// on the obstacles go to `obstacle` (its `MAX_OBSTACLES` entries of
/// `GrainForces::obstacle_force`, or empty in a scene without obstacles).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gather_grain(
    p: &DemParams,
    geom: &Geometry,
    near: &impl Candidates,
    g: &Grains,
    table_in: &ContactTable,
    i: usize,
    slots: &mut [ContactSlot],
    obstacle: &mut [DVec3],
) -> GrainSum {
    let mut s = GrainSum::default();
    obstacle.fill(DVec3::ZERO);
    let terms = GrainTerms::new(g, i);
    let mut writer = SlotWriter::new(slots);
    for_each_contact(p, geom, near, g, i, |c| add_contact(p, g, table_in, i, c, &terms, &mut s, obstacle, &mut writer));
    s.overflow += near.unlisted(i);
    writer.finish();
    s
}

/// Add contact `c` of grain i to its sum `s`: its spring read from `table_in` and written
/// by `writer` (static friction on), its force on the obstacle body (`obstacle`, empty
/// without obstacles) and its rolling moment (rolling on).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_contact(p: &DemParams, g: &Grains, table_in: &ContactTable, i: usize, c: &Contact, terms: &GrainTerms, s: &mut GrainSum, obstacle: &mut [DVec3], writer: &mut SlotWriter) {
    let eps_old = if p.static_friction { table_in.spring(i, c.partner) } else { DVec3::ZERO };
    let cf = contact_force(p, g, i, c, eps_old);
    let rolling = p.rolling_on().then(|| rolling_moment(p, g.w[i][0] - c.w_partner, cf.f_n, c.a_r, terms.inv_j, c.inv_j_partner));
    s.add(&cf, rolling, terms);
    if let Some(o) = c.obstacle.and_then(|k| obstacle.get_mut(k)) {
        *o -= cf.force;
    }
    if p.static_friction {
        writer.push(c.partner, cf.spring, &mut s.overflow);
    }
}

/// The per-grain gather of `contacts` ([`gather_grain`] for every grain). Writes `out`
/// and, with static friction on, `table_out`, without allocating.
#[allow(clippy::too_many_arguments)]
fn gather_with(p: &DemParams, geom: &Geometry, near: &impl Candidates, g: &Grains, table_in: &ContactTable, table_out: &mut ContactTable, out: &mut GrainForces) {
    // without obstacles their forces stay zero and are not written
    let obstacles = geom.n_obstacles() > 0;
    let write = |(i, ((((force, torque), damping), (count, overflow)), obstacle)): (usize, ((((&mut DVec3, &mut DVec3), &mut [f64; 2]), (&mut u32, &mut u32)), &mut [DVec3])), slots: &mut [ContactSlot]| {
        let s = gather_grain(p, geom, near, g, table_in, i, slots, if obstacles { obstacle } else { &mut [] });
        *force = s.force;
        *torque = s.torque;
        *damping = s.damping;
        *count = s.count;
        *overflow = s.overflow;
    };
    let parallel = on_pool(g.len());
    let GrainForces { force, torque, damping, contacts: count, overflow, obstacle_force } = out;
    let mc = table_out.max_contacts;
    if parallel {
        let outs = force.par_iter_mut().zip(torque.par_iter_mut()).zip(damping.par_iter_mut()).zip(count.par_iter_mut().zip(overflow.par_iter_mut())).zip(obstacle_force.par_chunks_mut(MAX_OBSTACLES));
        if p.static_friction {
            outs.enumerate().zip(table_out.slots.par_chunks_mut(mc)).with_min_len(32).for_each(|(o, sl)| write(o, sl));
        } else {
            outs.enumerate().with_min_len(32).for_each(|o| write(o, &mut []));
        }
    } else {
        let outs = force.iter_mut().zip(torque.iter_mut()).zip(damping.iter_mut()).zip(count.iter_mut().zip(overflow.iter_mut())).zip(obstacle_force.chunks_mut(MAX_OBSTACLES));
        if p.static_friction {
            outs.enumerate().zip(table_out.slots.chunks_mut(mc)).for_each(|(o, sl)| write(o, sl));
        } else {
            outs.enumerate().for_each(|o| write(o, &mut []));
        }
    }
}
