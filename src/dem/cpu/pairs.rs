//! The CPU solver's `contacts` stage with every grain pair evaluated once
//! (`pair_forces`), then gathered per grain with the walls and obstacles
//! (`contacts_from_pairs`): the same contact laws as the per-grain gather of
//! [`super::contacts::contacts`], the twin of `contacts.wgsl`, at half the pair
//! evaluations, and deterministic (each pair writes its own record; each grain sums its
//! pairs in a fixed order). Both agree to round-off (`tests/neighbours.rs`).

use glam::DVec3;
use rayon::prelude::*;

use super::contacts::{contact_force, gather_with, grain_contact, GrainSum};
use super::neighbours::{PairList, PAIR_INDEX, SECOND};
use super::PARALLEL_MIN;
use crate::dem::contact_law::rolling_moment;
use crate::dem::geometry::Geometry;
use crate::dem::params::DemParams;
use crate::dem::state::{ContactTable, GrainForces, Grains};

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
    /// Whether the grains overlap.
    pub touching: bool,
}

/// Evaluate every listed pair once into `results`, reading the springs `list.springs[0]`
/// and writing `list.springs[1]`.
pub fn pair_forces(p: &DemParams, g: &Grains, list: &mut PairList, results: &mut Vec<PairForce>) {
    results.resize(list.pairs.len(), PairForce::default());
    let [old, new] = &mut list.springs;
    let pairs = &list.pairs;
    let one = |(k, (r, eps_new)): (usize, (&mut PairForce, &mut DVec3))| (*r, *eps_new) = pair_force(p, g, pairs[k], old[k]);
    if g.len() >= PARALLEL_MIN {
        results.par_iter_mut().zip(new.par_iter_mut()).enumerate().with_min_len(64).for_each(one);
    } else {
        results.iter_mut().zip(new.iter_mut()).enumerate().for_each(one);
    }
}

/// The result and the new spring of one pair (i, j), i < j, with its spring `eps_old`.
#[inline]
pub fn pair_force(p: &DemParams, g: &Grains, pair: [u32; 2], eps_old: DVec3) -> (PairForce, DVec3) {
    let (i, j) = (pair[0] as usize, pair[1] as usize);
    match grain_contact(p, g, i, j) {
        None => (PairForce::default(), DVec3::ZERO),
        Some(c) => {
            let cf = contact_force(p, g, i, &c, eps_old);
            let f_t = cf.force + c.n * cf.f_n;
            let (rolling, c_r) =
                if p.rolling_on() { rolling_moment(p, g.w[i][0] - c.w_partner, cf.f_n, c.a_r, 1.0 / g.inertia[i], c.inv_j_partner) } else { (DVec3::ZERO, 0.0) };
            (PairForce { force: cf.force, moment_arm: c.n.cross(f_t), rolling, c_v: cf.c_n.max(cf.c_t), c_t: cf.c_t, c_r, touching: true }, cf.spring)
        }
    }
}

/// Gather per grain the pair results and the contacts with walls and obstacles (whose
/// springs are read from `table_in` and written to `table_out`) into `out`.
pub fn contacts_from_pairs(
    p: &DemParams,
    geom: &Geometry,
    g: &Grains,
    list: &PairList,
    results: &[PairForce],
    table_in: &ContactTable,
    table_out: &mut ContactTable,
    out: &mut GrainForces,
) {
    gather_with(p, geom, g, table_in, table_out, out, |i, s| add_pairs(g, list, results, i, s), |_, _| {});
}

/// Add to grain i's sum what its listed pairs do to it (the first grain of a pair gets the
/// pair's force and rolling moment, the second their negatives; both `r n x F_t`).
#[inline]
pub(crate) fn add_pairs(g: &Grains, list: &PairList, results: &[PairForce], i: usize, s: &mut GrainSum) {
    let ri = g.radius[i];
    let inv_m = 1.0 / g.mass[i];
    let inv_j = 1.0 / g.inertia[i];
    for &a in list.adjacent(i) {
        let r = &results[(a & PAIR_INDEX) as usize];
        if !r.touching {
            continue;
        }
        let sign = if a & SECOND != 0 { -1.0 } else { 1.0 };
        s.force += r.force * sign;
        s.torque += r.moment_arm * ri + r.rolling * sign;
        s.damping[0] += r.c_v * inv_m;
        s.damping[1] += (r.c_t * ri * ri + r.c_r) * inv_j;
        s.count += 1;
    }
}
