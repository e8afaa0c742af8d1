//! Grain state: radii, masses and the Gear values of position and angular velocity (f64).

use glam::DVec3;

use super::gear;

/// Grains as structure of arrays. `x[i]` holds the 6 scaled position derivatives
/// (`x, dt u, dt^2/2 a, ...`), `w[i]` the 6 scaled angular-velocity derivatives.
#[derive(Debug, Clone, Default)]
pub struct Grains {
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Moment of inertia 2/5 m r^2 [kg m^2].
    pub inertia: Vec<f64>,
    /// Gear position values [m].
    pub x: Vec<[DVec3; 6]>,
    /// Gear angular-velocity values [rad/s].
    pub w: Vec<[DVec3; 6]>,
    /// Time step the scaled derivatives refer to [s].
    pub dt: f64,
}

impl Grains {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// True when there are no grains.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// Add a grain of density `rho` [kg/m^3] at rest or moving.
    pub fn push(&mut self, pos: DVec3, radius: f64, rho: f64, vel: DVec3, omega: DVec3) {
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.radius.push(radius);
        self.mass.push(m);
        self.inertia.push(0.4 * m * radius * radius);
        let mut x = [DVec3::ZERO; 6];
        x[0] = pos;
        x[1] = if self.dt > 0.0 { vel * self.dt } else { vel };
        self.x.push(x);
        let mut w = [DVec3::ZERO; 6];
        w[0] = omega;
        self.w.push(w);
    }

    /// Position [m].
    pub fn pos(&self, i: usize) -> DVec3 {
        self.x[i][0]
    }

    /// Velocity [m/s].
    pub fn vel(&self, i: usize) -> DVec3 {
        if self.dt > 0.0 {
            self.x[i][1] / self.dt
        } else {
            self.x[i][1]
        }
    }

    /// Angular velocity [rad/s].
    pub fn omega(&self, i: usize) -> DVec3 {
        self.w[i][0]
    }

    /// Change the step the scaled derivatives refer to.
    pub fn set_dt(&mut self, dt: f64) {
        if self.dt > 0.0 && dt != self.dt {
            for x in &mut self.x {
                gear::rescale(x, self.dt, dt);
            }
            for w in &mut self.w {
                gear::rescale(w, self.dt, dt);
            }
        } else if self.dt == 0.0 {
            // velocities were stored unscaled (dt = 0 marks "not yet scaled")
            for x in &mut self.x {
                x[1] *= dt;
            }
        }
        self.dt = dt;
    }

    /// Set all grains at rest (keeping positions), with the free-fall acceleration as x2.
    pub fn set_at_rest(&mut self, gravity: DVec3) {
        for x in &mut self.x {
            let p = x[0];
            *x = [DVec3::ZERO; 6];
            x[0] = p;
            x[2] = gravity * (0.5 * self.dt * self.dt);
        }
        for w in &mut self.w {
            *w = [DVec3::ZERO; 6];
        }
    }

    /// Largest and smallest radius [m].
    pub fn radius_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = 0.0f64;
        for &r in &self.radius {
            lo = lo.min(r);
            hi = hi.max(r);
        }
        (lo, hi)
    }
}

/// Per-grain results of the force passes.
#[derive(Debug, Clone, Default)]
pub struct GrainForces {
    /// Contact force [N] (gravity and drag are added by the corrector).
    pub force: Vec<DVec3>,
    /// Contact and rolling moment [N m].
    pub torque: Vec<DVec3>,
    /// Damping rates [1/s] of the grain's translation and rotation: the summed coefficients
    /// of the forces linear in its own velocity (dashpots, capped rolling moment) over its
    /// mass and moment of inertia, `Lambda_v = sum max(c_n, c_t) / m`,
    /// `Lambda_w = sum (c_t r^2 + c_r) / J` (physics.md 1.6, stiff dissipation).
    pub damping: Vec<[f64; 2]>,
    /// Number of contacts.
    pub contacts: Vec<u32>,
    /// Contacts that did not fit the contact table.
    pub overflow: Vec<u32>,
    /// Force of grain i on obstacle k, at `i * MAX_OBSTACLES + k` [N].
    pub obstacle_force: Vec<DVec3>,
}

impl GrainForces {
    /// Zeroed results for n grains.
    pub fn new(n: usize) -> Self {
        Self {
            force: vec![DVec3::ZERO; n],
            torque: vec![DVec3::ZERO; n],
            damping: vec![[0.0; 2]; n],
            contacts: vec![0; n],
            overflow: vec![0; n],
            obstacle_force: vec![DVec3::ZERO; n * super::geometry::MAX_OBSTACLES],
        }
    }
}

/// Partner id of an empty contact-table slot.
pub const EMPTY: u32 = 0xFFFF_FFFF;

/// How many of a grain's slots `slots` are in use: those before the first empty one (all
/// of them where none is empty).
#[inline]
pub fn slots_in_use(slots: &[ContactSlot]) -> usize {
    slots.iter().position(|c| c.partner == EMPTY).unwrap_or(slots.len())
}

/// One slot of the per-grain contact table: the partner and the Cundall-Strack spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSlot {
    /// Partner: grain index, or one of the `geometry::*_ID` ranges.
    pub partner: u32,
    /// Tangential spring elongation eps [m].
    pub spring: DVec3,
}

impl Default for ContactSlot {
    fn default() -> Self {
        Self { partner: EMPTY, spring: DVec3::ZERO }
    }
}

/// Per-grain table of active contacts with their springs (contact history), `max_contacts`
/// slots per grain.
#[derive(Debug, Clone, Default)]
pub struct ContactTable {
    /// Slots, grain i at `i * max_contacts ..`.
    pub slots: Vec<ContactSlot>,
    /// Slots per grain.
    pub max_contacts: usize,
}

impl ContactTable {
    /// An empty table for n grains.
    pub fn new(n: usize, max_contacts: usize) -> Self {
        Self { slots: vec![ContactSlot::default(); n * max_contacts], max_contacts }
    }

    /// The slots of grain i in use: those before the first empty one (the contacts pass
    /// ends a grain's list with an empty slot where it has room).
    pub fn active(&self, i: usize) -> &[ContactSlot] {
        let s = &self.slots[i * self.max_contacts..(i + 1) * self.max_contacts];
        &s[..slots_in_use(s)]
    }

    /// The spring stored for the pair (i, partner), or zero for a new contact.
    #[inline]
    pub fn spring(&self, i: usize, partner: u32) -> DVec3 {
        for c in &self.slots[i * self.max_contacts..(i + 1) * self.max_contacts] {
            if c.partner == partner {
                return c.spring;
            }
            if c.partner == EMPTY {
                break;
            }
        }
        DVec3::ZERO
    }
}
