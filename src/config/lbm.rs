//! `[lbm]`: lattice, units, faces and collision of the LBM (physics.md section 2).

#[allow(unused_imports)]
use super::*;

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
    /// How the GPU stores the populations of the general pass: `f32`, or `f16` (IEEE
    /// binary16 of the deviation f_i - w_i scaled by [`crate::lbm::storage::F16_SCALE`],
    /// two directions per 32-bit word, as FluidX3D's FP16S): half the population memory
    /// and traffic, at a rounding of 2^-11 of each deviation per step. The CPU path keeps
    /// f64 (it is the reference) and refuses `f16`.
    pub population_storage: PopulationStorage,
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
            population_storage: PopulationStorage::F32,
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

/// Number format of the GPU's population copies (`lbm.population_storage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PopulationStorage {
    /// One f32 per population (76 B per copy and node).
    F32,
    /// One IEEE binary16 per population, scaled, two per word (40 B per copy and node).
    F16,
}
