//! Derived DEM quantities: contact time, time step, damping ratios (physics.md 1.2, 1.7).

use glam::DVec3;

use super::contact_law::{hertz_contact_time, hertz_damping_ratio, linear_contact_time, linear_damping_ratio};
use super::gear::GEAR_C0;
use crate::config::{ContactModel, DemConfig, Integrator};

/// The normal contact law and its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Linear spring-dashpot with stiffness `k_n` [N/m].
    Linear {
        /// Normal stiffness [N/m].
        k_n: f64,
    },
    /// Tsuji's pseudo-Hertz with Young's modulus [Pa] and Poisson's ratio.
    Hertz {
        /// Young's modulus E [Pa].
        young: f64,
        /// Poisson's ratio nu.
        poisson: f64,
    },
}

/// Everything a DEM pass needs besides the grains: the resolved model constants.
#[derive(Debug, Clone)]
pub struct DemParams {
    /// Time step [s], `dt = critical_ratio * t_coll`.
    pub dt: f64,
    /// 1 / dt [1/s] (velocities are `x1 / dt`).
    pub inv_dt: f64,
    /// Contact duration used to fix the step [s].
    pub t_coll: f64,
    /// `criticalRatio`.
    pub critical_ratio: f64,
    /// Normal law.
    pub normal_law: NormalLaw,
    /// Normal damping ratio alpha_n (derived from the restitution).
    pub alpha_n: f64,
    /// Tangential damping ratio alpha_t (`viscTang`).
    pub alpha_t: f64,
    /// k_t / k_n (linear model).
    pub kt_ratio: f64,
    /// mu_d / mu_s.
    pub dynamic_ratio: f64,
    /// Particle-particle friction mu_p (static).
    pub mu_p: f64,
    /// Particle-wall friction mu_w (static).
    pub mu_w: f64,
    /// Rolling coefficient c.
    pub rolling_coefficient: f64,
    /// Cundall-Strack springs on.
    pub static_friction: bool,
    /// Gravity [m/s^2].
    pub gravity: DVec3,
    /// Stokes drag coefficient 3 pi eta [Pa s] (force = -3 pi eta d u).
    pub drag: f64,
    /// Gear corrector c_0 (see `gear::GEAR_C0`).
    pub gear_c0: f64,
    /// Capacity of the per-grain contact table.
    pub max_contacts: usize,
    /// Corrector iterations per step (`dem.corrector_iterations`, P(EC)^k).
    pub corrector_iterations: u32,
    /// Time integrator (`dem.integrator`).
    pub integrator: Integrator,
    /// Damping taken implicitly in the corrector (`dem.implicit_damping`, `gear::implicit_factor`).
    pub implicit_damping: bool,
    /// Steps between re-sorts of the grains by cell on the CPU path (`dem.sort_interval`,
    /// 0 = never).
    pub sort_interval: u64,
}

impl DemParams {
    /// Resolve the parameters for grains of radii in [r_min, r_max] and a largest expected
    /// impact speed `v_impact` [m/s] (used by the Hertz contact time only).
    pub fn new(c: &DemConfig, gravity: [f64; 3], r_min: f64, v_impact: f64) -> Self {
        let m_min = c.density * 4.0 / 3.0 * std::f64::consts::PI * r_min.powi(3);
        let m_eff = 0.5 * m_min;
        let r_eff = 0.5 * r_min;
        let (normal_law, alpha_n, t_coll) = match c.contact_model {
            ContactModel::Linear => {
                let a = linear_damping_ratio(c.restitution);
                (NormalLaw::Linear { k_n: c.linear_stiffness }, a, linear_contact_time(c.linear_stiffness, m_eff, a))
            }
            ContactModel::Hertzian => {
                let v = if c.hertz_impact_speed > 0.0 { c.hertz_impact_speed } else { v_impact.max(1e-3) };
                (
                    NormalLaw::Hertz { young: c.young_modulus, poisson: c.poisson },
                    hertz_damping_ratio(c.restitution),
                    hertz_contact_time(c.young_modulus, c.poisson, m_eff, r_eff, v),
                )
            }
        };
        Self {
            dt: c.critical_ratio * t_coll,
            inv_dt: 1.0 / (c.critical_ratio * t_coll),
            t_coll,
            critical_ratio: c.critical_ratio,
            normal_law,
            alpha_n,
            alpha_t: c.tangential_damping,
            kt_ratio: c.tangential_stiffness_ratio,
            dynamic_ratio: c.dynamic_friction_ratio,
            mu_p: c.friction_particle,
            mu_w: c.friction_wall,
            rolling_coefficient: c.rolling_coefficient,
            static_friction: c.static_friction,
            gravity: DVec3::from(gravity),
            drag: 3.0 * std::f64::consts::PI * c.numerical_viscosity,
            gear_c0: GEAR_C0,
            max_contacts: c.max_contacts as usize,
            corrector_iterations: c.corrector_iterations,
            implicit_damping: c.implicit_damping,
            sort_interval: u64::from(c.sort_interval),
            integrator: c.integrator,
        }
    }

    /// Change the time step (and `inv_dt` with it).
    pub fn set_dt(&mut self, dt: f64) {
        self.dt = dt;
        self.inv_dt = 1.0 / dt;
    }

    /// Whether the rolling moment is evaluated (only when c > 0, physics.md section 3).
    pub fn rolling_on(&self) -> bool {
        self.rolling_coefficient > 0.0
    }
}

/// Host memory of one grain on the CPU path [bytes] (an estimate for the check before
/// allocation): the grain state and its forces three times (solver, last good sample, the
/// sample being taken), two contact tables of `max_contacts` slots (partner and spring),
/// its share of the pair list (about 8 pairs with springs and adjacency) and of a frame
/// (about 64 B of f32 fields), and the grains' order with the scratch of a sort by cell
/// (`cpu::sort_grains`: 4 B of order, 21 B while sorting, 8 B of slot maps). Measured
/// against the peak of a 1e6-grain run in docs/large.md.
pub fn host_bytes_per_grain(max_contacts: u32) -> u64 {
    let grain = 3 * 8 + 2 * 6 * 24;
    let forces = 2 * 24 + 16 + 8 + super::geometry::MAX_OBSTACLES as u64 * 24;
    let slot = 32;
    let order = 4 + 21 + 8;
    3 * grain + 3 * forces + 2 * max_contacts as u64 * slot + 8 * (8 + 2 * 24 + 8) + 24 + 64 + order
}

/// The DEM's checks of a config beyond its value ranges: the column's grains fit the
/// host's memory (estimated before anything is built).
pub fn validate(c: &crate::config::Config) -> std::result::Result<(), String> {
    let s = &c.scene;
    if s.kind == crate::config::SceneKind::Column {
        let grains = s.columns as u64 * s.rows as u64 * s.layers.max(1) as u64;
        crate::run::memory::check_host("scene.columns", grains, host_bytes_per_grain(c.dem.max_contacts), "grains")?;
    }
    Ok(())
}
