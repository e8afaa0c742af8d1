//! TOML configuration: schema (serde), `--set` overrides, validation.
//!
//! Every key of the original research code that concerns the DEM has a home here; the
//! mapping is in the README ("Configuration keys"). Unknown keys, wrong types and impossible
//! values are rejected with the file, the key, the value and the reason, before anything
//! runs or is written.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The whole scene description of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Time, stopping criteria and output intervals.
    #[serde(default)]
    pub run: RunConfig,
    /// Which solvers run (`demSolve`, `lbSolve`, ...).
    #[serde(default)]
    pub solvers: SolverSwitches,
    /// The computational domain.
    pub domain: DomainConfig,
    /// DEM material and contact parameters.
    #[serde(default)]
    pub dem: DemConfig,
    /// The scene builder: how the initial grains are made.
    pub scene: SceneConfig,
    /// Obstacles in the flow path (`objectFile`, or boxes).
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
    /// LBM lattice, units, boundaries and free surface (physics.md section 2).
    #[serde(default)]
    pub lbm: LbmConfig,
    /// LBM rheology: the apparent viscosity law (physics.md 2.3).
    #[serde(default)]
    pub rheology: RheologyConfig,
}

/// Solver switches of the original code (1 = on). Only what is on runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSwitches {
    /// `demSolve`: run the DEM.
    pub dem: bool,
    /// `lbSolve`: run the LBM.
    pub lbm: bool,
    /// `freeSurfaceSolve`: mass-tracking free surface (off: the box is full of fluid).
    pub free_surface: bool,
    /// `forceFieldsSolve`: body forces (gravity) on.
    pub body_forces: bool,
    /// `turbulenceSolve`: Smagorinsky eddy viscosity added to the rheology.
    pub turbulence: bool,
    /// `coriolisSolve`: rotating frame Coriolis term (not implemented: rejected when true).
    pub coriolis: bool,
    /// `centrifugalSolve`: rotating frame centrifugal term (not implemented: rejected when true).
    pub centrifugal: bool,
}

impl Default for SolverSwitches {
    fn default() -> Self {
        Self { dem: true, lbm: false, free_surface: true, body_forces: true, turbulence: false, coriolis: false, centrifugal: false }
    }
}

/// Run control (`maxTime`, `maximumTimeSteps`, output intervals in simulated seconds).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// `maxTime`: simulated time after the gate opens [s] (0 = no limit).
    pub max_time: f64,
    /// `maximumTimeSteps`: stop after this many steps (0 = no limit).
    pub max_steps: u64,
    /// Gravity vector [m/s^2] (`lbFX/lbFY/lbFZ` for the LBM; the DEM uses the same).
    pub gravity: [f64; 3],
    /// `screenExpTime`: interval of the progress line [s].
    pub screen_interval: f64,
    /// `partExpTime`: interval of particle VTK files [s] (0 = only first and last).
    pub particle_output_interval: f64,
    /// `partRecycleExpTime`: interval of restart particle files [s] (0 = only the last).
    pub recycle_interval: f64,
    /// Interval of the CSV time series (H, L, energies) [s].
    pub series_interval: f64,
    /// `objectExpTime`: interval of the obstacle force series [s] (0 = series_interval).
    pub object_interval: f64,
    /// `fluidExpTime`: interval of fluid VTK image files [s] (0 = only first and last).
    pub fluid_output_interval: f64,
    /// `fluidLagrangianExpTime`: fluid nodes as points (not written by this program:
    /// must be 0).
    pub fluid_lagrangian_interval: f64,
    /// `fluidRecycleExpTime`: fluid restart files (not written by this program: must be 0).
    pub fluid_recycle_interval: f64,
    /// `fluid2DExpTime`: interval of the topographic map `topography.csv`, the height of
    /// the material (fill >= 0.5) over each (x, y) column [s] (0 = only the last).
    pub fluid_2d_interval: f64,
    /// Stop time: kinetic energy below this fraction of the initial potential energy
    /// (measured above the floor), scenes.md section 5.
    pub rest_energy_ratio: f64,
    /// End the run as soon as the flow is at rest (otherwise run to `max_time`).
    pub stop_at_rest: bool,
    /// Divergence: total energy above its running minimum by more than this fraction of
    /// the initial potential energy stops the run as unstable.
    pub energy_growth_tolerance: f64,
    /// GPU: steps encoded per queue submission.
    pub steps_per_submit: u32,
    /// Wall-clock seconds between checkpoints (`checkpoint.bin` in the run folder, for
    /// `run --resume`); 0 = only when stopped by SIGINT / SIGTERM. Checkpoints are taken at
    /// sample times (`series_interval`).
    pub checkpoint_interval: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            max_time: 2.0,
            max_steps: 0,
            gravity: [0.0, 0.0, -9.81],
            screen_interval: 0.01,
            particle_output_interval: 0.1,
            recycle_interval: 0.0,
            series_interval: 0.005,
            object_interval: 0.0,
            fluid_output_interval: 0.1,
            fluid_lagrangian_interval: 0.0,
            fluid_recycle_interval: 0.0,
            fluid_2d_interval: 0.0,
            rest_energy_ratio: 1e-6,
            stop_at_rest: false,
            energy_growth_tolerance: 0.02,
            steps_per_submit: 500,
            checkpoint_interval: 600.0,
        }
    }
}

/// Domain box from the origin to `size` [m]; x = flow direction, y = across, z = up.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainConfig {
    /// `lbSizeX/Y/Z`: extent of the domain [m].
    pub size: [f64; 3],
    /// Which of the faces -x, +x, -y, +y, -z, +z are solid walls for the DEM
    /// (the top face is usually open).
    #[serde(default = "default_walls")]
    pub walls: [bool; 6],
}

fn default_walls() -> [bool; 6] {
    [true, true, true, true, true, false]
}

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
        }
    }
}

/// Scene builders (`problemName`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SceneKind {
    /// The granular column behind a gate (`DAMBREAK`), scenes.md section 1.
    Column,
    /// Grains read from `particle_file` as they are (no settling, no gate).
    ParticleFile,
    /// LBM: a block of fluid from `block_min` to `block_max` at rest with hydrostatic
    /// density (the column of scenes.md 2, the liquid column of scenes.md 3).
    FluidBlock,
}

/// Format of a particle file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleFormat {
    /// Guess from the first line.
    Auto,
    /// This program's own file (header line `# granflow particles v1`).
    Granflow,
    /// The original code's file: count, then `index type r x y z vx vy vz wx wy wz q0..q3`.
    Original,
}

/// How the initial grains are made.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// `problemName`.
    pub kind: SceneKind,
    /// Seed of the preparation (diameters and jitter).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Grid columns along x.
    #[serde(default = "default_columns")]
    pub columns: u32,
    /// Grid rows along z.
    #[serde(default = "default_rows")]
    pub rows: u32,
    /// Mean grain diameter d [m].
    #[serde(default = "default_diameter")]
    pub diameter: f64,
    /// Relative diameter spread: d uniform in [d (1 - s), d (1 + s)].
    #[serde(default = "default_spread")]
    pub diameter_spread: f64,
    /// Grid spacing = spacing_factor * (d + spread d) (1.05 in the study).
    #[serde(default = "default_spacing_factor")]
    pub spacing_factor: f64,
    /// Position of the gate (= column width L_i) [m].
    #[serde(default = "default_gate")]
    pub gate_x: f64,
    /// Half-width of the uniform random x jitter of the grid [m].
    #[serde(default = "default_jitter_x")]
    pub jitter_x: f64,
    /// Half-width of the uniform random y jitter about the cell centre [m].
    #[serde(default = "default_jitter_y")]
    pub jitter_y: f64,
    /// `demInitialRepeat`: longest settling time behind the gate [s].
    #[serde(default = "default_settle_time")]
    pub settle_max_time: f64,
    /// Settled when the kinetic energy is below this fraction of the potential energy.
    #[serde(default = "default_settle_ratio")]
    pub settle_energy_ratio: f64,
    /// `criticalRatio` used while settling (0 = same as the run).
    #[serde(default)]
    pub settle_critical_ratio: f64,
    /// `particleFile`: grains to load instead of generating (for `column`: the settled
    /// state; for `particle_file`: the initial state).
    #[serde(default)]
    pub particle_file: Option<PathBuf>,
    /// Format of `particle_file`.
    #[serde(default = "default_format")]
    pub particle_format: ParticleFormat,
    /// `translateX/Y/Z`: shift applied to the particle file [m].
    #[serde(default)]
    pub translate: [f64; 3],
    /// `scale`: factor applied to positions and radii of the particle file.
    #[serde(default = "one")]
    pub scale: f64,
    /// Folder where settled columns are stored and found again (keyed by the preparation
    /// parameters and the seed); a relative path lies in the current working folder.
    #[serde(default = "default_prepared")]
    pub prepared_dir: PathBuf,
    /// `fluid_block`: lower corner of the fluid block [m].
    #[serde(default)]
    pub block_min: [f64; 3],
    /// `fluid_block`: upper corner of the fluid block [m] (the column: [L_i, W, H_i]).
    #[serde(default)]
    pub block_max: [f64; 3],
}

fn default_seed() -> u64 {
    1
}
fn default_columns() -> u32 {
    15
}
fn default_rows() -> u32 {
    85
}
fn default_diameter() -> f64 {
    2.0e-3
}
fn default_spread() -> f64 {
    0.05
}
fn default_spacing_factor() -> f64 {
    1.05
}
fn default_gate() -> f64 {
    0.035
}
fn default_jitter_x() -> f64 {
    5.0e-5
}
fn default_jitter_y() -> f64 {
    1.0e-4
}
fn default_settle_time() -> f64 {
    1.5
}
fn default_settle_ratio() -> f64 {
    1e-7
}
fn default_format() -> ParticleFormat {
    ParticleFormat::Auto
}
fn one() -> f64 {
    1.0
}
fn default_prepared() -> PathBuf {
    PathBuf::from(".granflow-cache/prepared")
}

/// An obstacle: a rigid body that grains hit; the force on it is written as a series.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum ObstacleConfig {
    /// Axis-aligned box from `min` to `max` [m].
    Box {
        /// Name used in the output columns.
        name: String,
        /// Lower corner [m].
        min: [f64; 3],
        /// Upper corner [m].
        max: [f64; 3],
        /// Grain-obstacle friction (defaults to `friction_wall`).
        #[serde(default)]
        friction: Option<f64>,
    },
    /// `objectFile`: fixed spheres, one `x y z r` per line [m].
    Spheres {
        /// Name used in the output columns.
        name: String,
        /// Path of the sphere file (relative to the config file).
        file: PathBuf,
        /// Grain-obstacle friction (defaults to `friction_wall`).
        #[serde(default)]
        friction: Option<f64>,
    },
}

impl ObstacleConfig {
    /// The obstacle's name.
    pub fn name(&self) -> &str {
        match self {
            ObstacleConfig::Box { name, .. } | ObstacleConfig::Spheres { name, .. } => name,
        }
    }
}

/// Boundary of one face of the LBM domain (`boundary0..5`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "toml::Value", into = "String")]
pub enum BoundaryKind {
    /// Static no-slip wall, half-way bounce-back (original code 7).
    Wall,
    /// Static slip wall (original code 5): a fraction `lbm.slip_coefficient` of each
    /// population is reflected specularly, the rest bounced back (1 = free slip).
    Slip,
    /// Periodic (original code 4).
    Periodic,
}

impl TryFrom<toml::Value> for BoundaryKind {
    type Error = String;
    fn try_from(v: toml::Value) -> std::result::Result<Self, String> {
        match &v {
            toml::Value::String(s) => match s.as_str() {
                "wall" | "no_slip" => Ok(BoundaryKind::Wall),
                "slip" => Ok(BoundaryKind::Slip),
                "periodic" => Ok(BoundaryKind::Periodic),
                other => Err(format!("unknown boundary `{other}`: use \"wall\", \"slip\" or \"periodic\" (or the original codes 7, 5, 4)")),
            },
            toml::Value::Integer(4) => Ok(BoundaryKind::Periodic),
            toml::Value::Integer(5) => Ok(BoundaryKind::Slip),
            toml::Value::Integer(7) => Ok(BoundaryKind::Wall),
            toml::Value::Integer(c @ (6 | 8)) => Err(format!("boundary code {c} (moving wall) is not implemented: use 7 (wall), 5 (slip) or 4 (periodic)")),
            other => Err(format!("unknown boundary {other}: use \"wall\", \"slip\", \"periodic\" or the codes 7, 5, 4")),
        }
    }
}

impl From<BoundaryKind> for String {
    fn from(b: BoundaryKind) -> String {
        match b {
            BoundaryKind::Wall => "wall",
            BoundaryKind::Slip => "slip",
            BoundaryKind::Periodic => "periodic",
        }
        .into()
    }
}

/// LBM lattice, units and free surface (physics.md 2.1-2.5, original keys in the README).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LbmConfig {
    /// `unitLength`: lattice spacing dx [m].
    pub unit_length: f64,
    /// `unitTime`: time step dt [s].
    pub unit_time: f64,
    /// `unitDensity`: density of the fluid at rest [kg/m^3].
    pub unit_density: f64,
    /// Lower clamp of the relaxation time (0.500001 in the reference runs).
    pub tau_min: f64,
    /// Upper clamp of the relaxation time (1.8 in the reference runs).
    pub tau_max: f64,
    /// `boundary0..5`: faces -x, +x, -y, +y, -z, +z.
    pub boundaries: [BoundaryKind; 6],
    /// `slipCoefficient`: fraction of specular reflection at `slip` faces (1 = free slip).
    pub slip_coefficient: f64,
    /// `initVelocityX/Y/Z`: initial velocity of the fluid [m/s].
    pub initial_velocity: [f64; 3],
    /// Collision operator: `bgk` (physics.md 2.2), or `regularized` BGK (Latt & Chopard
    /// 2006: the non-equilibrium part is rebuilt from its momentum flux before relaxing,
    /// which removes the ghost modes that make BGK blow up near tau = 1/2).
    pub collision: CollisionKind,
    /// Relaxation time of the trace of the non-equilibrium flux (bulk viscosity
    /// nu_b = 2/3 (tau_b - 1/2) / 3), with the regularised collision only; absent: the node's
    /// tau (as BGK). A tau_b near 1 damps the acoustic waves of a low-Mach run without
    /// touching the shear viscosity the rheology sets.
    pub bulk_relaxation_time: Option<f64>,
    /// Fill / empty margin k of the free surface: an interface cell fills above
    /// (1 + k) rho and empties below -k rho.
    pub mass_margin: f64,
    /// Largest Mach number u / c_s allowed: checked on the expected speed before the run
    /// and on the largest node speed during it.
    pub mach_limit: f64,
    /// Width of the moving average of the obstacle force [s].
    pub force_window: f64,
    /// `lbRestart` + `lbRestartFile`: start from a saved fluid state (not implemented:
    /// must be absent).
    pub restart_file: Option<PathBuf>,
    /// `lbTopography` + `lbTopographyFile`: terrain from a file (not implemented: must be
    /// absent).
    pub topography_file: Option<PathBuf>,
    /// `lbRotX/Y/Z`: frame rotation [rad/s] (needs `solvers.coriolis`/`centrifugal`).
    pub rotation: [f64; 3],
    /// `lbRotCenterX/Y/Z`: centre of the frame rotation [m].
    pub rotation_center: [f64; 3],
}

impl Default for LbmConfig {
    fn default() -> Self {
        Self {
            unit_length: 1.6e-3,
            unit_time: 2.0e-6,
            unit_density: 1713.0,
            tau_min: 0.500001,
            tau_max: 1.8,
            boundaries: [BoundaryKind::Wall, BoundaryKind::Wall, BoundaryKind::Periodic, BoundaryKind::Periodic, BoundaryKind::Wall, BoundaryKind::Wall],
            slip_coefficient: 0.0,
            initial_velocity: [0.0; 3],
            collision: CollisionKind::Bgk,
            bulk_relaxation_time: None,
            mass_margin: 1e-3,
            mach_limit: 0.3,
            force_window: 0.005,
            restart_file: None,
            topography_file: None,
            rotation: [0.0; 3],
            rotation_center: [0.0; 3],
        }
    }
}

/// LBM collision operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    /// Single-relaxation-time BGK.
    Bgk,
    /// Regularised BGK: f = f_eq + (1 - 1/tau) f_neq(Pi) + S.
    Regularized,
}

/// Rheology model (`rheologyModel`), physics.md 2.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RheologyModel {
    /// eta = `viscosity` (NEWTONIAN).
    Newtonian,
    /// eta = eta_B + sigma_y / gamma_dot (BINGHAM).
    Bingham,
    /// eta = eta_0 + p tan(phi) / gamma_dot (FRICTIONAL).
    Frictional,
    /// eta = (p tan(phi) + rho g u^2 / xi) / gamma_dot (VOELLMY).
    Voellmy,
    /// eta = eta_0 + p mu(I) / gamma_dot (mu(I), Jop et al.).
    MuI,
}

/// Parameters of the rheology, SI units (physics.md 2.3, original keys in the README).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RheologyConfig {
    /// `rheologyModel`.
    pub model: RheologyModel,
    /// `initVisc`: Newtonian viscosity, or eta_0 of the frictional and mu(I) laws [Pa s].
    pub viscosity: f64,
    /// `plasticVisc`: Bingham plastic viscosity eta_B [Pa s].
    pub plastic_viscosity: f64,
    /// `yieldStress`: Bingham yield stress sigma_y [Pa].
    pub yield_stress: f64,
    /// `frictionCoefFluid`: tan(phi) of the frictional and Voellmy laws.
    pub friction_coefficient: f64,
    /// `voellmyConstant`: Voellmy's turbulence coefficient xi [m/s^2].
    pub voellmy_constant: f64,
    /// mu(I): static friction coefficient mu_s.
    pub mu_s: f64,
    /// mu(I): limiting friction coefficient mu_2.
    pub mu_2: f64,
    /// mu(I): inertial number scale I_0.
    pub i_0: f64,
    /// mu(I): grain diameter d [m].
    pub grain_diameter: f64,
    /// mu(I): grain density rho_p [kg/m^3].
    pub grain_density: f64,
    /// `turbConst`: Smagorinsky constant C = C_s^2 (with `solvers.turbulence`).
    pub turbulence_constant: f64,
    /// How tau enters the shear rate (physics.md 2.3): `exact` solves the implicit relation
    /// for the Bingham, frictional and Voellmy laws; `previous` takes the shear rate with
    /// the node's tau of the previous step for every law.
    pub tau_scheme: TauScheme,
    /// Where the pressure of the pressure-dependent laws (frictional, Voellmy, mu(I)) comes
    /// from: `density`, the lattice density as in the reference code (physics.md 2.3), or
    /// `overburden`, the weight of the material above the node (rho g depth, the original
    /// text's form).
    pub pressure: PressureModel,
}

/// The pressure the frictional, Voellmy and mu(I) laws read (physics.md 2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureModel {
    /// p = max(0, (rho - rho_0) / 3) from the lattice density (the reference code).
    Density,
    /// p = rho_0 |g| d: d the fill summed over the cells above the node in its column along
    /// gravity (with half the node's own fill); immune to the sound waves that the lattice
    /// density carries.
    Overburden,
}

/// How the relaxation time of a node is found from its non-equilibrium flux.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TauScheme {
    /// Solve tau = q (1/2 + 3 eta_0 / rho) / (q - 2 sigma_0) where the law allows it.
    Exact,
    /// gamma_dot = 3 q / (2 rho tau_previous), then tau of the law.
    Previous,
}

impl Default for RheologyConfig {
    fn default() -> Self {
        Self {
            model: RheologyModel::Frictional,
            viscosity: 0.001,
            plastic_viscosity: 0.01,
            yield_stress: 225.0,
            friction_coefficient: 0.35,
            voellmy_constant: 50.0,
            mu_s: 0.38,
            mu_2: 0.64,
            i_0: 0.279,
            grain_diameter: 2.0e-3,
            grain_density: 3750.0,
            turbulence_constant: 0.0256,
            tau_scheme: TauScheme::Exact,
            pressure: PressureModel::Density,
        }
    }
}

/// A config as loaded: the parsed values, the effective TOML text and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    /// Parsed and validated values.
    pub config: Config,
    /// The effective configuration (after `--set`) as TOML, copied into the run folder.
    pub effective_toml: String,
    /// File it was read from.
    pub path: PathBuf,
}

impl LoadedConfig {
    /// Resolve a path given in the config relative to the config file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

/// Folder of the configs that come with the program (`configs/` of the source tree).
pub const BUNDLED_CONFIGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs");

/// Find a config named on the command line: the path as given, then `configs/NAME` in the
/// current folder, then NAME in the bundled configs folder ([`BUNDLED_CONFIGS`]).
pub fn find(path: &Path) -> Result<PathBuf> {
    if path.exists() {
        return Ok(path.to_path_buf());
    }
    let candidates = [Path::new("configs").join(path), Path::new(BUNDLED_CONFIGS).join(path)];
    if path.is_relative() {
        if let Some(c) = candidates.iter().find(|c| c.exists()) {
            return Ok(c.clone());
        }
    }
    Err(Error::Config(format!(
        "{}: no such config (looked for it as given, in ./configs/ and in {BUNDLED_CONFIGS})",
        path.display()
    )))
}

/// Read a config file, apply `KEY=VALUE` overrides, parse and validate.
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Config(format!("{}: cannot read: {e}", path.display())))?;
    load_str(&text, path, overrides)
}

/// As [`load`], from text (`path` is used in messages and to resolve relative paths).
///
/// Checks, in order, each naming the key (and for syntax the line and column): TOML
/// syntax; the `--set` overrides; every number finite; known keys and types; arrays of
/// the length the schema has; then the physical checks of [`validate`].
pub fn load_str(text: &str, path: &Path, overrides: &[String]) -> Result<LoadedConfig> {
    let file = path.display().to_string();
    let mut value: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Config(format!("{file}: {}", describe_de_error(&e, text))))?;
    for o in overrides {
        apply_override(&mut value, o).map_err(|m| Error::Config(format!("{file}: --set {o}: {m}")))?;
    }
    non_finite(&toml::Value::Table(value.clone()), "").map_or(Ok(()), |m| Err(Error::Config(format!("{file}: {m}"))))?;
    let effective_toml = toml::to_string(&value).map_err(|e| Error::Config(format!("{file}: {e}")))?;
    // without overrides the user's own text is parsed, so that messages point at its lines
    let source = if overrides.is_empty() { text } else { effective_toml.as_str() };
    let config: Config = toml::from_str(source).map_err(|e: toml::de::Error| Error::Config(format!("{file}: {}", describe_de_error(&e, source))))?;
    let schema = toml::Value::try_from(&config).map_err(|e| Error::Config(format!("{file}: {e}")))?;
    array_lengths(&toml::Value::Table(value), &schema, "").map_or(Ok(()), |m| Err(Error::Config(format!("{file}: {m}"))))?;
    let loaded = LoadedConfig { config, effective_toml, path: path.to_path_buf() };
    validate(&loaded).map_err(|m| Error::Config(format!("{file}: {m}")))?;
    Ok(loaded)
}

fn join_key(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The first number of a TOML tree that is NaN or infinite, as "key `a.b[2]` = nan: ...".
fn non_finite(v: &toml::Value, key: &str) -> Option<String> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some(format!("key `{key}` = {x}: every number must be finite")),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| non_finite(v, &join_key(key, k))),
        toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| non_finite(v, &format!("{key}[{i}]"))),
        _ => None,
    }
}

/// The first array of the input whose length differs from the parsed config's (serde
/// would drop the extra elements of a fixed-size array without a word).
fn array_lengths(input: &toml::Value, parsed: &toml::Value, key: &str) -> Option<String> {
    match (input, parsed) {
        (toml::Value::Table(a), toml::Value::Table(b)) => a.iter().find_map(|(k, v)| b.get(k).and_then(|w| array_lengths(v, w, &join_key(key, k)))),
        (toml::Value::Array(a), toml::Value::Array(b)) if a.len() != b.len() => {
            Some(format!("key `{key}` has {} elements, expected {}", a.len(), b.len()))
        }
        (toml::Value::Array(a), toml::Value::Array(b)) => a.iter().zip(b).enumerate().find_map(|(i, (v, w))| array_lengths(v, w, &format!("{key}[{i}]"))),
        _ => None,
    }
}

/// Turn a TOML error into "message (line L, column C: `text` in section [s])" using the
/// span it points at.
fn describe_de_error(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().to_string();
    if let Some(span) = e.span() {
        let start = span.start.min(text.len());
        let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line_end = text[start..].find('\n').map(|i| start + i).unwrap_or(text.len());
        let line = text[line_start..line_end].trim();
        let line_no = text[..line_start].matches('\n').count() + 1;
        let column = text[line_start..start].chars().count() + 1;
        let header = text[..line_start].lines().rev().find(|l| l.trim_start().starts_with('[')).map(|l| l.trim().to_string());
        let section = header.as_ref().map(|h| format!(" in section {h}")).unwrap_or_default();
        // the key of a `name = value` line, with its section
        let key = line.split_once('=').map(|(k, _)| k.trim()).filter(|k| !k.is_empty() && !k.starts_with('[')).map(|k| {
            let sec = header.as_deref().unwrap_or("").trim_matches(|c| c == '[' || c == ']');
            if sec.is_empty() { format!("key `{k}`: ") } else { format!("key `{sec}.{k}`: ") }
        });
        format!("{}{msg} (line {line_no}, column {column}: `{line}`{section})", key.unwrap_or_default())
    } else {
        msg
    }
}

/// Apply one `a.b.c=VALUE` override; VALUE is parsed as TOML, or taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> std::result::Result<(), String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let raw = raw.trim();
    let value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap(),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad key `{key}`"));
    }
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("`{p}` in `{key}` is not a section")),
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

fn check(ok: bool, key: &str, value: impl std::fmt::Display, reason: &str) -> std::result::Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!("key `{key}` = {value}: {reason}"))
    }
}

/// Validate values that parse but are impossible (physics.md section 1, scenes.md).
pub fn validate(l: &LoadedConfig) -> std::result::Result<(), String> {
    let c = &l.config;
    let d = &c.dem;
    let finite = |v: f64| v.is_finite();
    check(!c.solvers.coriolis, "solvers.coriolis", true, "rotating frames are not implemented")?;
    check(!c.solvers.centrifugal, "solvers.centrifugal", true, "rotating frames are not implemented")?;
    check(c.solvers.dem || c.solvers.lbm, "solvers.dem", false, "no solver is switched on: nothing would run")?;
    check(
        !(c.solvers.dem && c.solvers.lbm),
        "solvers.lbm",
        true,
        "DEM-LBM coupling is not implemented: switch one of solvers.dem / solvers.lbm off",
    )?;
    for (i, s) in c.domain.size.iter().enumerate() {
        check(finite(*s) && *s > 0.0, &format!("domain.size[{i}]"), s, "domain extent must be positive")?;
    }
    if c.solvers.lbm {
        return crate::lbm::params::validate(c);
    }
    for (i, s) in c.domain.size.iter().enumerate() {
        check(finite(*s) && *s > 0.0, &format!("domain.size[{i}]"), s, "domain extent must be positive")?;
    }
    check(finite(d.density) && d.density > 0.0, "dem.density", d.density, "must be positive")?;
    match d.contact_model {
        ContactModel::Linear => check(
            finite(d.linear_stiffness) && d.linear_stiffness > 0.0,
            "dem.linear_stiffness",
            d.linear_stiffness,
            "stiffness must be positive",
        )?,
        ContactModel::Hertzian => {
            check(finite(d.young_modulus) && d.young_modulus > 0.0, "dem.young_modulus", d.young_modulus, "must be positive")?;
            check(d.poisson > -1.0 && d.poisson < 0.5, "dem.poisson", d.poisson, "must lie in (-1, 0.5)")?;
        }
    }
    check(d.restitution > 0.0 && d.restitution <= 1.0, "dem.restitution", d.restitution, "must lie in (0, 1]")?;
    check(d.tangential_damping >= 0.0 && finite(d.tangential_damping), "dem.tangential_damping", d.tangential_damping, "must be >= 0")?;
    check(d.friction_particle >= 0.0 && finite(d.friction_particle), "dem.friction_particle", d.friction_particle, "must be >= 0")?;
    check(d.friction_wall >= 0.0 && finite(d.friction_wall), "dem.friction_wall", d.friction_wall, "must be >= 0")?;
    check(d.rolling_coefficient >= 0.0 && finite(d.rolling_coefficient), "dem.rolling_coefficient", d.rolling_coefficient, "must be >= 0")?;
    check(d.tangential_stiffness_ratio > 0.0, "dem.tangential_stiffness_ratio", d.tangential_stiffness_ratio, "must be positive")?;
    check(
        d.dynamic_friction_ratio > 0.0 && d.dynamic_friction_ratio <= 1.0,
        "dem.dynamic_friction_ratio",
        d.dynamic_friction_ratio,
        "must lie in (0, 1]",
    )?;
    check(d.critical_ratio > 0.0 && finite(d.critical_ratio), "dem.critical_ratio", d.critical_ratio, "must be > 0 (dt = critical_ratio * t_coll)")?;
    check(d.critical_ratio <= 0.5, "dem.critical_ratio", d.critical_ratio, "must be <= 0.5: a contact must last several steps")?;
    check(d.numerical_viscosity >= 0.0, "dem.numerical_viscosity", d.numerical_viscosity, "must be >= 0")?;
    check((4..=64).contains(&d.max_contacts), "dem.max_contacts", d.max_contacts, "must lie in 4..=64")?;
    check(
        (1..=8).contains(&d.corrector_iterations),
        "dem.corrector_iterations",
        d.corrector_iterations,
        "must lie in 1..=8 (force evaluations per step)",
    )?;
    check(c.run.max_time >= 0.0 && finite(c.run.max_time), "run.max_time", c.run.max_time, "must be >= 0")?;
    check(c.run.max_time > 0.0 || c.run.max_steps > 0, "run.max_time", c.run.max_time, "with run.max_steps = 0 the run would never end")?;
    check(c.run.series_interval > 0.0, "run.series_interval", c.run.series_interval, "must be positive")?;
    check(c.run.screen_interval >= 0.0, "run.screen_interval", c.run.screen_interval, "must be >= 0")?;
    check(c.run.particle_output_interval >= 0.0, "run.particle_output_interval", c.run.particle_output_interval, "must be >= 0")?;
    check(c.run.recycle_interval >= 0.0, "run.recycle_interval", c.run.recycle_interval, "must be >= 0")?;
    check(c.run.object_interval >= 0.0, "run.object_interval", c.run.object_interval, "must be >= 0")?;
    check(c.run.rest_energy_ratio > 0.0, "run.rest_energy_ratio", c.run.rest_energy_ratio, "must be positive")?;
    check(c.run.energy_growth_tolerance > 0.0, "run.energy_growth_tolerance", c.run.energy_growth_tolerance, "must be positive")?;
    check(c.run.steps_per_submit >= 1, "run.steps_per_submit", c.run.steps_per_submit, "must be >= 1")?;
    check(c.run.checkpoint_interval >= 0.0, "run.checkpoint_interval", c.run.checkpoint_interval, "must be >= 0 [s of wall time; 0 = only on a signal]")?;
    for (i, g) in c.run.gravity.iter().enumerate() {
        check(finite(*g), &format!("run.gravity[{i}]"), g, "must be finite")?;
    }
    let s = &c.scene;
    check(s.diameter > 0.0 && finite(s.diameter), "scene.diameter", s.diameter, "must be positive")?;
    check((0.0..1.0).contains(&s.diameter_spread), "scene.diameter_spread", s.diameter_spread, "must lie in [0, 1)")?;
    check(s.spacing_factor >= 1.0, "scene.spacing_factor", s.spacing_factor, "must be >= 1: grid grains would start overlapping")?;
    check(s.scale > 0.0, "scene.scale", s.scale, "must be positive")?;
    check(s.jitter_x >= 0.0 && s.jitter_y >= 0.0, "scene.jitter_x", s.jitter_x, "jitters must be >= 0")?;
    check(s.settle_critical_ratio >= 0.0 && s.settle_critical_ratio <= 0.5, "scene.settle_critical_ratio", s.settle_critical_ratio, "must lie in [0, 0.5]")?;
    check(s.settle_max_time > 0.0, "scene.settle_max_time", s.settle_max_time, "must be positive: settling ends there at the latest")?;
    check(s.settle_energy_ratio > 0.0, "scene.settle_energy_ratio", s.settle_energy_ratio, "must be positive")?;
    if s.kind == SceneKind::Column {
        check(s.columns >= 1 && s.rows >= 1, "scene.columns", s.columns, "need at least one column and one row")?;
        let grains = s.columns as u64 * s.rows as u64;
        crate::run::memory::check_host("scene.columns", grains, crate::dem::params::host_bytes_per_grain(d.max_contacts), "grains")?;
        check(s.gate_x > 0.0 && s.gate_x < c.domain.size[0], "scene.gate_x", s.gate_x, "the gate must lie inside the domain")?;
        let rmax = 0.5 * s.diameter * (1.0 + s.diameter_spread);
        let spacing = s.spacing_factor * s.diameter * (1.0 + s.diameter_spread);
        let x_last = (s.columns as f64 - 0.5) * spacing + s.jitter_x + rmax;
        check(
            x_last <= s.gate_x,
            "scene.columns",
            s.columns,
            &format!("the last grid column reaches x = {x_last:.5} m, through the gate at {:.5} m", s.gate_x),
        )?;
        let z_top = (s.rows as f64 - 0.5) * spacing + rmax;
        check(
            z_top <= c.domain.size[2],
            "scene.rows",
            s.rows,
            &format!("the top row reaches z = {z_top:.4} m, above the domain ({} m)", c.domain.size[2]),
        )?;
        let w = c.domain.size[1];
        check(
            2.0 * rmax <= w && s.jitter_y <= 0.5 * w - rmax + 1e-12,
            "scene.jitter_y",
            s.jitter_y,
            &format!("grains of diameter up to {:.5} m with this jitter do not fit in the cell thickness {w} m", 2.0 * rmax),
        )?;
    }
    if s.kind == SceneKind::ParticleFile {
        check(s.particle_file.is_some(), "scene.particle_file", "(none)", "scene.kind = particle_file needs a file")?;
    }
    for (i, o) in c.obstacles.iter().enumerate() {
        if let ObstacleConfig::Box { min, max, friction, .. } = o {
            for k in 0..3 {
                check(max[k] > min[k], &format!("obstacles[{i}].max[{k}]"), max[k], "must be larger than min")?;
            }
            if let Some(f) = friction {
                check(*f >= 0.0, &format!("obstacles[{i}].friction"), f, "must be >= 0")?;
            }
        }
        if let ObstacleConfig::Spheres { friction: Some(f), .. } = o {
            check(*f >= 0.0, &format!("obstacles[{i}].friction"), f, "must be >= 0")?;
        }
    }
    check(c.obstacles.len() <= 4, "obstacles", c.obstacles.len(), "at most 4 obstacles")?;
    Ok(())
}
