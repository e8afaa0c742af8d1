//! `[dem]`: material, contact law and integrator of the DEM (physics.md section 1).

#[allow(unused_imports)]
use super::*;

/// Normal contact law (`contactModel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Linear spring-dashpot, physics.md 1.2.
    Linear,
    /// Tsuji's pseudo-Hertz with constant restitution, physics.md 1.2.
    Hertzian,
}

/// Time integrator of the DEM (`dem.integrator`, physics.md 1.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Gear's 6-value predictor-corrector (the reference).
    Gear,
    /// Velocity Verlet (LIGGGHTS, LAMMPS): half kick, drift, forces, half kick.
    Verlet,
}

/// DEM material and contact parameters (physics.md section 1).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemConfig {
    /// `contactModel`.
    pub contact_model: ContactModel,
    /// Time integrator: "gear" (default) or "verlet".
    pub integrator: Integrator,
    /// `density`: grain density [kg/m^3].
    pub density: f64,
    /// `linearStiff`: normal stiffness k_n [N/m] (linear model).
    pub linear_stiffness: f64,
    /// `youngMod`: Young's modulus E [Pa] (Hertzian model).
    pub young_modulus: f64,
    /// `poisson`: Poisson's ratio nu (Hertzian model).
    pub poisson: f64,
    /// `restitution`: normal restitution coefficient e in (0, 1].
    pub restitution: f64,
    /// `viscTang`: tangential damping ratio alpha_t.
    pub tangential_damping: f64,
    /// `staticFrictionSolve`: Cundall-Strack spring (true) or viscous friction (false).
    pub static_friction: bool,
    /// `frictionCoefPart`: particle-particle friction mu_p (static; dynamic = 0.9 mu_p).
    pub friction_particle: f64,
    /// `frictionCoefWall`: particle-wall friction mu_w.
    pub friction_wall: f64,
    /// `rollingCoefPart`: rolling resistance coefficient c (0 = no rolling pass).
    pub rolling_coefficient: f64,
    /// k_t / k_n for the linear model (1 in the original text, 2/7 in the reference code).
    pub tangential_stiffness_ratio: f64,
    /// mu_d / mu_s (0.9, a laboratory rule for granular materials).
    pub dynamic_friction_ratio: f64,
    /// `criticalRatio`: dt = critical_ratio * t_coll.
    pub critical_ratio: f64,
    /// Impact speed that fixes the Hertz contact time [m/s] (0 = sqrt(2 g H) of the scene).
    pub hertz_impact_speed: f64,
    /// `numVisc`: numerical viscous (Stokes) drag on grains, F = -3 pi eta d u [Pa s].
    pub numerical_viscosity: f64,
    /// `multiStep`: DEM steps per LBM step for coupled runs (0 = derived). DEM-only runs
    /// ignore it; it is kept for coupled scenes.
    pub multi_step: u32,
    /// Capacity of the per-grain contact table (Cundall-Strack springs).
    pub max_contacts: u32,
    /// Corrector iterations per step, P(EC)^k (physics.md 1.6): 1 is the usual single
    /// correction; each further one re-evaluates the forces from the corrected state and
    /// corrects again. 2 widens Gear's stability limits about 5x (`src/dem/gear.rs`).
    pub corrector_iterations: u32,
    /// Take the part of each grain's force and torque that is linear in its own velocity
    /// (normal and tangential dashpots, the capped rolling moment) implicitly in the Gear
    /// corrector (`Delta` scaled by `1 / (1 + c dt Lambda)`, physics.md 1.6, `src/dem/gear.rs`)
    /// or in Verlet's second half kick (`c = 1/2`, `src/dem/verlet.rs`).
    pub implicit_damping: bool,
    /// Steps between re-sorts of the grains by cell on the CPU path (LAMMPS's `atom_modify
    /// sort`): at the first rebuild of the pair list after this many steps (and at the
    /// first), the grains are renumbered in the order of their cells (x fastest) so that grains
    /// that touch lie near each other in memory (`src/dem/cpu/sort_grains.rs`). 0 = never.
    /// Outputs keep the input's order.
    pub sort_interval: u32,
}

impl Default for DemConfig {
    fn default() -> Self {
        Self {
            contact_model: ContactModel::Linear,
            integrator: Integrator::Gear,
            density: 3750.0,
            linear_stiffness: 3.0e4,
            young_modulus: 2.1e11,
            poisson: 0.3,
            restitution: 0.1,
            tangential_damping: 1.0,
            static_friction: true,
            friction_particle: 0.35,
            friction_wall: 0.35,
            rolling_coefficient: 0.02,
            tangential_stiffness_ratio: 1.0,
            dynamic_friction_ratio: 0.9,
            critical_ratio: 0.01,
            hertz_impact_speed: 0.0,
            numerical_viscosity: 0.0,
            multi_step: 0,
            max_contacts: 16,
            corrector_iterations: 1,
            implicit_damping: true,
            sort_interval: 1000,
        }
    }
}
