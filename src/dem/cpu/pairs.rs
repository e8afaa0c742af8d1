//! The CPU solver's `contacts` stage with every grain pair evaluated once
//! (`pair_forces`), then gathered per grain with the walls and obstacles
//! (`contacts_from_pairs`): the same contact laws as the per-grain gather of
//! [`super::contacts::contacts`], the twin of `contacts.wgsl`, at half the pair
//! evaluations, and deterministic (each pair writes its own record; each grain sums its
//! pairs in a fixed order). Both agree to round-off (`tests/neighbours.rs`).
//!
//! The touching pairs and the wall contacts go through `contact_lanes` four at a time (the
//! same bits as `pair_force` and `contact_force`); `gather_range` sums a range of grains,
//! the whole column on one thread or each team thread's own grains.

use glam::DVec3;
use rayon::prelude::*;

use super::contact_lanes::{lanes_apply, wall_forces_each, WallTouch, LANES};
use super::contacts::{add_contact, contact_force, for_each_obstacle_contact, pair_contact, separation, wall_overlap, GrainSum, GrainTerms, PairConstants, SlotWriter};
use super::neighbours::{PairList, PAIR_INDEX, SECOND};
use super::on_pool;
use crate::dem::contact_law::{rolling_moment, Coefficients};
use crate::dem::geometry::{Geometry, MAX_OBSTACLES, WALL_ID};
use crate::dem::params::DemParams;
use crate::dem::state::{slots_in_use, ContactSlot, ContactTable, GrainForces, Grains};

/// What one pair (i, j) does, seen from its first grain i (physics.md 1.4, 1.5).
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce {
    /// Force on grain i [N] (grain j receives its negative).
    pub force: DVec3,
    /// `n x F_t` [N]: the moments are `r_i n x F_t` and `r_j n x F_t` (same sign).
    pub moment_arm: DVec3,
    /// Rolling moment on grain i [N m] (grain j receives its negative).
    pub rolling: DVec3,
    /// `max(c_n, c_t)` [kg/s]: the translational damping coefficient.
    pub c_v: f64,
    /// Tangential dashpot coefficient c_t [kg/s] (rotation: `c_t r^2 / J`).
    pub c_t: f64,
    /// Secant coefficient of the rolling moment [N m s].
    pub c_r: f64,
}

/// Evaluate every listed pair once into `results`, reading the springs `list.springs[0]`
/// and writing `list.springs[1]` ([`pair_force`] of each, `LANES` at a time by
/// [`lanes_apply`]).
pub fn pair_forces(p: &DemParams, g: &Grains, list: &mut PairList, results: &mut PairResults) {
    results.resize(list.pairs.len());
    let PairList { springs: [old, new], pairs, constants, .. } = list;
    let PairResults { force, touching: flags, touching_pairs } = results;
    if on_pool(g.len()) {
        const CHUNK: usize = 64 * LANES;
        force.par_chunks_mut(CHUNK).zip(flags.par_chunks_mut(CHUNK)).zip(new.par_chunks_mut(CHUNK)).enumerate().for_each_init(Vec::new, |touching, (c, ((r, f), e))| {
            let k = c * CHUNK..c * CHUNK + r.len();
            lanes_apply(p, g, &pairs[k.clone()], &constants[k.clone()], &old[k], r, f, e, touching)
        });
    } else {
        lanes_apply(p, g, pairs, constants, old, force, flags, new, touching_pairs);
    }
}

/// The results of the pair evaluations of one `contacts` stage: whether each listed pair
/// touches, and what it does where it does (`force[k]` of a pair that does not touch is
/// stale).
#[derive(Debug, Clone, Default)]
pub struct PairResults {
    /// What each touching pair does.
    pub force: Vec<PairForce>,
    /// Whether each pair touches.
    pub touching: Vec<bool>,
    /// Scratch of the serial evaluation: the indices of the touching pairs
    /// (`contact_lanes::lanes_apply`), kept so that a step allocates nothing.
    touching_pairs: Vec<u32>,
}

impl PairResults {
    /// Room for `n` pairs.
    pub fn resize(&mut self, n: usize) {
        self.force.resize(n, PairForce::default());
        self.touching.resize(n, false);
    }
}

/// The result and the new spring of one pair (i, j), i < j, with its constants and its
/// spring `eps_old`, if the grains overlap.
#[inline]
pub fn pair_force(p: &DemParams, g: &Grains, pair: [u32; 2], k: &PairConstants, eps_old: DVec3) -> Option<(PairForce, DVec3)> {
    let (i, j) = (pair[0] as usize, pair[1] as usize);
    let (d, dist2) = separation(g, i, j);
    if dist2 >= k.reach * k.reach || dist2 <= 0.0 {
        return None;
    }
    let c = pair_contact(p, g, j, d, dist2, k);
    let cf = contact_force(p, g, i, &c, eps_old);
    let f_t = cf.force + c.n * cf.f_n;
    let (rolling, c_r) = if p.rolling_on() { rolling_moment(p, g.w[i][0] - c.w_partner, cf.f_n, c.a_r, k.inv_j_i, c.inv_j_partner) } else { (DVec3::ZERO, 0.0) };
    Some((PairForce { force: cf.force, moment_arm: c.n.cross(f_t), rolling, c_v: cf.c_n.max(cf.c_t), c_t: cf.c_t, c_r }, cf.spring))
}

/// Gather per grain the pair results and the contacts with walls and obstacles (whose
/// springs are read from `table_in` and written to `table_out`) into `out`
/// ([`gather_range`] over all grains, with `scratch` kept between steps).
#[allow(clippy::too_many_arguments)]
pub fn contacts_from_pairs(
    p: &DemParams,
    geom: &Geometry,
    g: &Grains,
    list: &PairList,
    results: &PairResults,
    table_in: &ContactTable,
    table_out: &mut ContactTable,
    out: &mut GrainForces,
    scratch: &mut GatherScratch,
) {
    let (results, touching) = (&results.force[..], &results.touching[..]);
    let mc = if p.static_friction { table_out.max_contacts } else { 0 };
    let obstacles = geom.n_obstacles() > 0;
    let GrainForces { force, torque, damping, contacts: count, overflow, obstacle_force } = out;
    let obstacle: &mut [DVec3] = if obstacles { obstacle_force } else { &mut [] };
    let slots: &mut [ContactSlot] = if mc > 0 { &mut table_out.slots } else { &mut [] };
    let all = GatherOut { force, torque, damping, count, overflow, obstacle, slots };
    if on_pool(g.len()) {
        // ranges of 64 grains on the pool (each with its own scratch)
        let mut parts = Vec::new();
        let (mut rest, mut first) = (all, 0);
        while !rest.force.is_empty() {
            let k = 64.min(rest.force.len());
            let (part, tail) = rest.split(k);
            parts.push((first, part));
            first += 64;
            rest = tail;
        }
        parts.into_par_iter().for_each_init(GatherScratch::default, |scratch, (first, out)| gather_range(p, geom, g, list, results, touching, table_in, first, out, scratch));
    } else {
        gather_range(p, geom, g, list, results, touching, table_in, 0, all, scratch);
    }
}

/// What the gather writes for the grains `first..first + force.len()`: their entries of the
/// `GrainForces` vectors, their `MAX_OBSTACLES` obstacle forces each (empty in a scene
/// without obstacles) and their slots of the output contact table (empty with static
/// friction off).
pub struct GatherOut<'a> {
    /// Contact forces [N].
    pub force: &'a mut [DVec3],
    /// Contact and rolling moments [N m].
    pub torque: &'a mut [DVec3],
    /// Damping rates [1/s].
    pub damping: &'a mut [[f64; 2]],
    /// Contact counts.
    pub count: &'a mut [u32],
    /// Contacts past the table's slots.
    pub overflow: &'a mut [u32],
    /// Forces on the obstacles [N].
    pub obstacle: &'a mut [DVec3],
    /// Contact-table slots.
    pub slots: &'a mut [ContactSlot],
}

impl<'a> GatherOut<'a> {
    /// The first `k` grains' outputs and the rest's.
    pub fn split(self, k: usize) -> (Self, Self) {
        let n = self.force.len();
        let (om, sm) = (self.obstacle.len() / n.max(1), self.slots.len() / n.max(1));
        let (f0, f1) = self.force.split_at_mut(k);
        let (t0, t1) = self.torque.split_at_mut(k);
        let (d0, d1) = self.damping.split_at_mut(k);
        let (c0, c1) = self.count.split_at_mut(k);
        let (v0, v1) = self.overflow.split_at_mut(k);
        let (o0, o1) = self.obstacle.split_at_mut(k * om);
        let (s0, s1) = self.slots.split_at_mut(k * sm);
        (
            Self { force: f0, torque: t0, damping: d0, count: c0, overflow: v0, obstacle: o0, slots: s0 },
            Self { force: f1, torque: t1, damping: d1, count: c1, overflow: v1, obstacle: o1, slots: s1 },
        )
    }
}

impl GatherOut<'_> {
    /// The sums written for the range's grain `o`.
    #[inline(always)]
    fn sum(&self, o: usize) -> GrainSum {
        GrainSum { force: self.force[o], torque: self.torque[o], damping: self.damping[o], count: self.count[o], overflow: self.overflow[o] }
    }

    /// Write the sums of the range's grain `o`.
    #[inline(always)]
    fn put(&mut self, o: usize, s: &GrainSum) {
        self.force[o] = s.force;
        self.torque[o] = s.torque;
        self.damping[o] = s.damping;
        self.count[o] = s.count;
        self.overflow[o] = s.overflow;
    }
}

/// Scratch of [`gather_range`], kept between steps so that a step allocates nothing.
#[derive(Debug, Default)]
pub struct GatherScratch {
    touches: Vec<WallTouch>,
}

/// The gather of a range of grains: for each, its listed pairs ([`add_pairs`]), then its
/// walls (those the list marked near, `PairList::near_walls`), then its obstacle spheres
/// and boxes, summed in that order (the order of `contacts::gather_grain`, so the sums are
/// the same to the bit). The pairs' sums are written first; the wall contacts of the whole
/// range are then evaluated together ([`wall_forces_each`], four at a time) and each added
/// to its grain's sums as it comes (a grain's wall contacts are consecutive, in the order of
/// its walls); the obstacles last, grain by grain.
#[allow(clippy::too_many_arguments)]
pub fn gather_range(p: &DemParams, geom: &Geometry, g: &Grains, list: &PairList, results: &[PairForce], touching: &[bool], table_in: &ContactTable, first: usize, mut out: GatherOut, scratch: &mut GatherScratch) {
    let n = out.force.len();
    let touches = &mut scratch.touches;
    touches.clear();
    let mc = out.slots.len() / n.max(1);
    for o in 0..n {
        let i = first + o;
        let mut s = GrainSum::default();
        add_pairs(g, list, results, touching, i, &mut s);
        out.put(o, &s);
        // an empty list of springs (the walls and obstacles add theirs)
        SlotWriter::new(&mut out.slots[o * mc..(o + 1) * mc]).finish();
        // the walls in order, only those near at the list's build (`PairList::near_walls`)
        let mut near = list.near_walls[i];
        while near != 0 {
            let k = near.trailing_zeros() as usize;
            near &= near - 1;
            let w = &geom.walls[k];
            if let Some(xi) = wall_overlap(w, g.x[i][0], g.radius[i]) {
                let partner = WALL_ID + k as u32;
                let eps_old = if p.static_friction { table_in.spring(i, partner) } else { DVec3::ZERO };
                // the coefficients and 1/J as `WallTouch::new` computes them, from the list
                let coef = list.wall_coefficients.get(i).copied().unwrap_or_else(|| Coefficients::at(p, xi, g.mass[i], g.radius[i]));
                touches.push(WallTouch { grain: i as u32, partner, n: -w.normal, xi, mu: w.friction, eps_old, coef, inv_j: list.grain_terms[i].inv_j });
            }
        }
    }
    let rolling_on = p.rolling_on();
    // the grain of the last wall contact and the springs stored for it
    let (mut last, mut stored) = (usize::MAX, 0);
    let touches = &scratch.touches;
    wall_forces_each(p, g, touches, #[inline(always)] |t, cf, rolling| {
        let (i, partner) = (touches[t].grain as usize, touches[t].partner);
        let o = i - first;
        if o != last {
            (last, stored) = (o, 0);
        }
        let mut s = out.sum(o);
        s.add(cf, rolling_on.then_some(rolling), &list.grain_terms[i]);
        if p.static_friction {
            let mut writer = SlotWriter::resume(&mut out.slots[o * mc..(o + 1) * mc], stored);
            writer.push(partner, cf.spring, &mut s.overflow);
            stored = writer.stored();
            writer.finish();
        }
        out.put(o, &s);
    });
    // (the obstacle forces are written wherever the output holds them)
    if !out.obstacle.is_empty() || !geom.spheres.is_empty() || !geom.boxes.is_empty() {
        for o in 0..n {
            let i = first + o;
            let terms = list.grain_terms[i];
            let mut s = out.sum(o);
            let obstacle: &mut [DVec3] = if out.obstacle.is_empty() { &mut [] } else { &mut out.obstacle[o * MAX_OBSTACLES..(o + 1) * MAX_OBSTACLES] };
            obstacle.fill(DVec3::ZERO);
            let slots = &mut out.slots[o * mc..(o + 1) * mc];
            // after the walls' springs
            let walls = slots_in_use(slots);
            let mut writer = SlotWriter::resume(slots, walls);
            for_each_obstacle_contact(p, geom, g, i, |c| add_contact(p, g, table_in, i, c, &terms, &mut s, obstacle, &mut writer));
            writer.finish();
            out.put(o, &s);
        }
    }
}

/// Add to grain i's sum what its listed pairs do to it (the first grain of a pair gets the
/// pair's force and rolling moment, the second their negatives; both `r n x F_t`).
#[inline]
pub(crate) fn add_pairs(g: &Grains, list: &PairList, results: &[PairForce], touching: &[bool], i: usize, s: &mut GrainSum) {
    let ri = g.radius[i];
    let GrainTerms { inv_m, inv_j, .. } = list.grain_terms[i];
    // the sums in locals, so that they stay in registers through the loop
    let (mut force, mut torque, mut damping, mut count) = (s.force, s.torque, s.damping, s.count);
    for &a in list.adjacent(i) {
        let k = (a & PAIR_INDEX) as usize;
        if !touching[k] {
            continue;
        }
        let r = &results[k];
        let sign = if a & SECOND != 0 { -1.0 } else { 1.0 };
        force += r.force * sign;
        torque += r.moment_arm * ri + r.rolling * sign;
        damping[0] += r.c_v * inv_m;
        damping[1] += (r.c_t * ri * ri + r.c_r) * inv_j;
        count += 1;
    }
    (s.force, s.torque, s.damping, s.count) = (force, torque, damping, count);
}
