//! LBM parameters in lattice units, derived once from a config, and the checks that reject
//! configs the lattice cannot run (tau below 1/2, Mach number above the limit).

use crate::config::{BoundaryKind, Config, RheologyModel, SceneKind};
use crate::units::{Units, CS2};

use super::rheology::Rheology;

/// Everything the LBM passes need, in lattice units.
#[derive(Debug, Clone, PartialEq)]
pub struct LbmParams {
    /// SI units of the lattice.
    pub units: Units,
    /// Nodes along x, y, z.
    pub dims: [usize; 3],
    /// Faces -x, +x, -y, +y, -z, +z.
    pub boundaries: [BoundaryKind; 6],
    /// Fraction of specular reflection at slip faces.
    pub slip_coefficient: f64,
    /// Body acceleration g [lattice] (zero with `solvers.body_forces` off).
    pub gravity: [f64; 3],
    /// The rheology (with tau_min, tau_max).
    pub rheology: Rheology,
    /// Mass-tracking free surface on.
    pub free_surface: bool,
    /// Regularised collision (else plain BGK).
    pub regularized: bool,
    /// Bulk relaxation time tau_b (regularised collision), None = tau of the node.
    pub bulk_tau: Option<f64>,
    /// Fill / empty margin k.
    pub mass_margin: f64,
    /// Initial velocity [lattice].
    pub initial_velocity: [f64; 3],
    /// Mach limit u / c_s.
    pub mach_limit: f64,
    /// The scene has obstacles (solid nodes with bounce-back links).
    pub obstacles: bool,
    /// Number format of the GPU's population copies ([`super::storage`]).
    pub population_storage: crate::config::PopulationStorage,
}

impl LbmParams {
    /// Derive from a validated config.
    pub fn new(c: &Config) -> Self {
        let l = &c.lbm;
        let units = Units { dx: l.unit_length, dt: l.unit_time, rho: l.unit_density };
        let dims = lattice_dims(c.domain.size, l.unit_length);
        let g = if c.solvers.body_forces { c.run.gravity } else { [0.0; 3] };
        let gmag = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        Self {
            units,
            dims,
            boundaries: l.boundaries,
            slip_coefficient: l.slip_coefficient,
            gravity: g.map(|a| units.acceleration_to_lattice(a)),
            rheology: Rheology::from_config(&c.rheology, &units, gmag, c.solvers.turbulence, l.tau_min, l.tau_max),
            free_surface: c.solvers.free_surface,
            regularized: l.collision == crate::config::CollisionKind::Regularized,
            bulk_tau: l.bulk_relaxation_time,
            mass_margin: l.mass_margin,
            initial_velocity: l.initial_velocity.map(|u| units.velocity_to_lattice(u)),
            mach_limit: l.mach_limit,
            obstacles: !c.obstacles.is_empty(),
            population_storage: l.population_storage,
        }
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// eta_min and eta_max [Pa s] implied by tau_min and tau_max.
    pub fn viscosity_range(&self) -> (f64, f64) {
        (self.units.viscosity_of_tau(self.rheology.tau_min), self.units.viscosity_of_tau(self.rheology.tau_max))
    }
}

/// Nodes per axis: the nearest whole number of spacings (at least 1).
pub fn lattice_dims(size: [f64; 3], dx: f64) -> [usize; 3] {
    size.map(|s| ((s / dx).round() as usize).max(1))
}

/// The speed a scene is expected to reach [m/s]: the initial speed or the free-fall speed
/// sqrt(2 |g| H) over the height H of the fluid block, whichever is larger.
pub fn expected_speed(c: &Config) -> f64 {
    let g = c.run.gravity;
    let gmag = if c.solvers.body_forces { (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() } else { 0.0 };
    let h = if c.solvers.free_surface { c.scene.block_max[2] - c.scene.block_min[2] } else { c.domain.size[2] };
    let u0 = c.lbm.initial_velocity;
    let u0 = (u0[0] * u0[0] + u0[1] * u0[1] + u0[2] * u0[2]).sqrt();
    u0.max((2.0 * gmag * h.max(0.0)).sqrt())
}

/// Expected Mach number u dt / dx / c_s.
pub fn expected_mach(c: &Config) -> f64 {
    expected_speed(c) * c.lbm.unit_time / c.lbm.unit_length / CS2.sqrt()
}

fn check(ok: bool, key: &str, value: impl std::fmt::Display, reason: &str) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!("key `{key}` = {value}: {reason}"))
    }
}

/// Validate the LBM part of a config (physics.md section 2): every rejection names the key,
/// the value and the reason.
pub fn validate(c: &Config) -> Result<(), String> {
    let l = &c.lbm;
    let r = &c.rheology;
    let pos = |v: f64| v.is_finite() && v > 0.0;
    check(pos(l.unit_length), "lbm.unit_length", l.unit_length, "must be positive [m]")?;
    check(pos(l.unit_time), "lbm.unit_time", l.unit_time, "must be positive [s]")?;
    check(pos(l.unit_density), "lbm.unit_density", l.unit_density, "must be positive [kg/m^3]")?;
    check(l.tau_min > 0.5 && l.tau_min.is_finite(), "lbm.tau_min", l.tau_min, "must be above 0.5: tau = 0.5 is zero viscosity and BGK is unstable below it")?;
    check(l.tau_max > l.tau_min && l.tau_max.is_finite(), "lbm.tau_max", l.tau_max, &format!("must be above lbm.tau_min = {}", l.tau_min))?;
    check((0.0..=1.0).contains(&l.slip_coefficient), "lbm.slip_coefficient", l.slip_coefficient, "must lie in [0, 1]")?;
    if let Some(tb) = l.bulk_relaxation_time {
        check(tb > 0.5 && tb.is_finite(), "lbm.bulk_relaxation_time", tb, "must be above 0.5")?;
        check(
            l.collision == crate::config::CollisionKind::Regularized,
            "lbm.bulk_relaxation_time",
            tb,
            "needs lbm.collision = \"regularized\" (BGK relaxes every moment with tau)",
        )?;
    }
    if r.pressure == crate::config::PressureModel::Overburden {
        use crate::config::RheologyModel::*;
        check(
            matches!(r.model, Frictional | Voellmy | MuI),
            "rheology.pressure",
            "\"overburden\"",
            &format!("only the frictional, Voellmy and mu(I) laws read a pressure (rheology.model = {:?})", r.model),
        )?;
        check(
            c.run.gravity[2] < 0.0,
            "rheology.pressure",
            "\"overburden\"",
            &format!("the overburden is the weight along -z and needs gravity with a negative z component (run.gravity = {:?})", c.run.gravity),
        )?;
    }
    check(l.mass_margin >= 0.0 && l.mass_margin < 0.5, "lbm.mass_margin", l.mass_margin, "must lie in [0, 0.5)")?;
    check(l.mach_limit > 0.0 && l.mach_limit < 1.0, "lbm.mach_limit", l.mach_limit, "must lie in (0, 1): the lattice speed of sound bounds the flow")?;
    check(l.force_window >= 0.0, "lbm.force_window", l.force_window, "must be >= 0 [s]")?;
    check(l.restart_file.is_none(), "lbm.restart_file", "(set)", "restarting from a saved fluid state is not implemented")?;
    check(l.topography_file.is_none(), "lbm.topography_file", "(set)", "terrain from a file is not implemented")?;
    check(l.rotation == [0.0; 3], "lbm.rotation", format!("{:?}", l.rotation), "rotating frames are not implemented")?;
    check(c.run.fluid_lagrangian_interval == 0.0, "run.fluid_lagrangian_interval", c.run.fluid_lagrangian_interval, "fluid nodes as points are not written by this program (use the .vti fields)")?;
    check(c.run.fluid_recycle_interval == 0.0, "run.fluid_recycle_interval", c.run.fluid_recycle_interval, "fluid restart files are not written: every run keeps checkpoint.bin (run.checkpoint_interval) and continues with run --resume")?;
    check(c.run.fluid_output_interval >= 0.0, "run.fluid_output_interval", c.run.fluid_output_interval, "must be >= 0")?;
    check(c.run.fluid_2d_interval >= 0.0, "run.fluid_2d_interval", c.run.fluid_2d_interval, "must be >= 0")?;
    check(c.run.max_time >= 0.0 && c.run.max_time.is_finite(), "run.max_time", c.run.max_time, "must be >= 0")?;
    check(c.run.max_time > 0.0 || c.run.max_steps > 0, "run.max_time", c.run.max_time, "with run.max_steps = 0 the run would never end")?;
    check(c.run.series_interval > 0.0, "run.series_interval", c.run.series_interval, "must be positive")?;
    check(c.run.steps_per_submit >= 1, "run.steps_per_submit", c.run.steps_per_submit, "must be >= 1")?;
    check(c.run.checkpoint_interval >= 0.0, "run.checkpoint_interval", c.run.checkpoint_interval, "must be >= 0 [s of wall time; 0 = only on a signal]")?;
    for a in 0..3 {
        let (lo, hi) = (l.boundaries[2 * a], l.boundaries[2 * a + 1]);
        check(
            (lo == BoundaryKind::Periodic) == (hi == BoundaryKind::Periodic),
            &format!("lbm.boundaries[{}]", 2 * a + 1),
            String::from(hi),
            &format!("a periodic face needs a periodic opposite face (lbm.boundaries[{}] is {})", 2 * a, String::from(lo)),
        )?;
    }
    let dims = lattice_dims(c.domain.size, l.unit_length);
    let nodes: usize = dims.iter().product();
    check(nodes >= 8, "lbm.unit_length", l.unit_length, &format!("the domain is only {dims:?} nodes"))?;
    check(nodes < (1 << 31) / 19, "lbm.unit_length", l.unit_length, &format!("{dims:?} = {nodes} nodes do not fit 32-bit population indices"))?;
    crate::run::memory::check_host("lbm.unit_length", nodes as u64, host_bytes_per_node(), "nodes")?;
    // rheology
    check(r.viscosity >= 0.0 && r.viscosity.is_finite(), "rheology.viscosity", r.viscosity, "must be >= 0 [Pa s]")?;
    check(r.plastic_viscosity >= 0.0, "rheology.plastic_viscosity", r.plastic_viscosity, "must be >= 0 [Pa s]")?;
    check(r.yield_stress >= 0.0, "rheology.yield_stress", r.yield_stress, "must be >= 0 [Pa]")?;
    check(r.friction_coefficient >= 0.0, "rheology.friction_coefficient", r.friction_coefficient, "must be >= 0")?;
    check(r.turbulence_constant >= 0.0, "rheology.turbulence_constant", r.turbulence_constant, "must be >= 0")?;
    let units = Units { dx: l.unit_length, dt: l.unit_time, rho: l.unit_density };
    match r.model {
        RheologyModel::Newtonian => {
            let tau = units.tau_of_viscosity(r.viscosity);
            check(
                tau > 0.5,
                "rheology.viscosity",
                r.viscosity,
                &format!("gives tau = {tau} with these units: tau must be above 0.5 (raise the viscosity or lbm.unit_time, or refine lbm.unit_length)"),
            )?;
            check(
                tau >= l.tau_min && tau <= l.tau_max,
                "rheology.viscosity",
                r.viscosity,
                &format!("gives tau = {tau:.6}, outside [lbm.tau_min, lbm.tau_max] = [{}, {}]: the clamp would change the viscosity", l.tau_min, l.tau_max),
            )?;
        }
        RheologyModel::Voellmy => check(r.voellmy_constant > 0.0, "rheology.voellmy_constant", r.voellmy_constant, "xi must be positive [m/s^2]")?,
        RheologyModel::MuI => {
            check(r.mu_2 >= r.mu_s && r.mu_s >= 0.0, "rheology.mu_2", r.mu_2, &format!("must be >= mu_s = {}", r.mu_s))?;
            check(r.i_0 > 0.0, "rheology.i_0", r.i_0, "must be positive")?;
            check(r.grain_diameter > 0.0, "rheology.grain_diameter", r.grain_diameter, "must be positive [m]")?;
            check(r.grain_density > 0.0, "rheology.grain_density", r.grain_density, "must be positive [kg/m^3]")?;
        }
        _ => {}
    }
    let ma = expected_mach(c);
    check(
        ma <= l.mach_limit,
        "lbm.unit_time",
        l.unit_time,
        &format!(
            "the expected speed {:.3} m/s is Mach {ma:.3} in lattice units, above lbm.mach_limit = {}: lower unit_time or raise unit_length",
            expected_speed(c),
            l.mach_limit
        ),
    )?;
    // scene
    if c.solvers.free_surface {
        check(c.scene.kind == SceneKind::FluidBlock, "scene.kind", format!("{:?}", c.scene.kind), "an LBM scene with a free surface is a `fluid_block`")?;
        for a in 0..3 {
            let (lo, hi) = (c.scene.block_min[a], c.scene.block_max[a]);
            check(lo >= 0.0, &format!("scene.block_min[{a}]"), lo, &format!("the fluid block must lie inside the domain (0 .. {} m)", c.domain.size[a]))?;
            check(hi > lo, &format!("scene.block_max[{a}]"), hi, &format!("must be above scene.block_min[{a}] = {lo}"))?;
            check(hi <= c.domain.size[a] + 1e-12, &format!("scene.block_max[{a}]"), hi, &format!("the fluid block must lie inside the domain (0 .. {} m)", c.domain.size[a]))?;
        }
    }
    for (i, o) in c.obstacles.iter().enumerate() {
        if let crate::config::ObstacleConfig::Box { min, max, .. } = o {
            for k in 0..3 {
                check(max[k] > min[k], &format!("obstacles[{i}].max[{k}]"), max[k], "must be larger than min")?;
            }
        }
    }
    check(c.obstacles.len() <= 4, "obstacles", c.obstacles.len(), "at most 4 obstacles")?;
    Ok(())
}

/// Host memory per node of a run on the CPU path [bytes], an upper bound for every
/// kernel: the general kernel's state plus the output fields of two samples (the last good
/// one and the new one).
pub fn host_bytes_per_node() -> u64 {
    super::features::Kernel::General { storage: crate::config::PopulationStorage::F32, one_copy: false }.host_bytes_per_node() + 2 * std::mem::size_of::<super::cpu::macroscopic::NodeFields>() as u64
}
