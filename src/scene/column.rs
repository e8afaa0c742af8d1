//! The granular column of scenes.md section 1: an ordered grid of grains behind a gate,
//! settled under gravity, stored, and reloaded by later runs.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{particle_file, Scene};
use crate::config::LoadedConfig;
use crate::dem::geometry::Geometry;
use crate::dem::state::Grains;
use crate::error::Result;

/// Grid grains of the preparation: `columns x layers x rows` at spacing
/// `spacing_factor (d + spread d)`, centres at `(i + 0.5) spacing` (counted from 0),
/// x jitter +-`jitter_x`, y = W/2 +- `jitter_y` (one layer) or `(j + 0.5) spacing +-
/// jitter_y` (`layers` > 1), diameters uniform in `d (1 +- spread)`,
/// all at rest. Reproducible from `seed`.
pub fn grid_grains(l: &LoadedConfig) -> Grains {
    let c = &l.config;
    let s = &c.scene;
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let spacing = s.spacing_factor * s.diameter * (1.0 + s.diameter_spread);
    let w = c.domain.size[1];
    let mut g = Grains::default();
    for k in 0..s.rows {
        for j in 0..s.layers {
            let y = if s.layers == 1 { 0.5 * w } else { (j as f64 + 0.5) * spacing };
            for i in 0..s.columns {
                let d = s.diameter * (1.0 + s.diameter_spread * rng.random_range(-1.0..=1.0));
                let jx = s.jitter_x * rng.random_range(-1.0..=1.0);
                let jy = s.jitter_y * rng.random_range(-1.0..=1.0);
                let pos = DVec3::new((i as f64 + 0.5) * spacing + jx, y + jy, (k as f64 + 0.5) * spacing);
                g.push(pos, 0.5 * d, c.dem.density, DVec3::ZERO, DVec3::ZERO);
            }
        }
    }
    g
}

/// Key of a settled state: every parameter the preparation depends on.
pub fn preparation_key(l: &LoadedConfig) -> String {
    let c = &l.config;
    let s = &c.scene;
    let d = &c.dem;
    let mut text = format!(
        "{:?}|{:?}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{:?}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{:?}|{}|{}|{}|{}|{}",
        c.domain.size,
        c.domain.walls,
        s.seed,
        s.columns,
        s.rows,
        s.diameter,
        s.diameter_spread,
        s.spacing_factor,
        s.gate_x,
        s.jitter_x,
        s.jitter_y,
        d.contact_model,
        d.density,
        d.linear_stiffness,
        d.young_modulus,
        d.restitution,
        d.friction_particle,
        d.friction_wall,
        d.rolling_coefficient,
        d.tangential_damping,
        d.static_friction,
        c.run.gravity,
        s.settle_energy_ratio,
        s.settle_max_time,
        if s.settle_critical_ratio > 0.0 { s.settle_critical_ratio } else { d.critical_ratio },
        d.tangential_stiffness_ratio,
        d.poisson,
    );
    // added only when it differs from the single correction, so that states settled
    // before the key existed keep their names
    if d.corrector_iterations != 1 {
        text.push_str(&format!("|pec{}", d.corrector_iterations));
    }
    if d.implicit_damping {
        text.push_str("|implicit");
    }
    if s.settle_stiffness_scale != 1.0 {
        text.push_str(&format!("|soft{}x{}", s.settle_stiffness_scale, crate::dem::run::STIFFNESS_STEP));
    }
    if s.layers != 1 {
        text.push_str(&format!("|layers{}", s.layers));
    }
    if d.integrator != crate::config::Integrator::Gear {
        text.push_str(&format!("|{:?}", d.integrator));
    }
    // FNV-1a, 64 bit
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("column_{}x{}_seed{}_{h:016x}", s.columns, s.rows, s.seed)
}

/// The column scene: the stored settled state if there is one (or `particle_file`), else the
/// grid grains, which the run settles behind the gate first.
pub fn build(l: &LoadedConfig, mut geom: Geometry) -> Result<Scene> {
    let c = &l.config;
    geom.add_gate(c.scene.gate_x, c.dem.friction_wall);
    if let Some(f) = &c.scene.particle_file {
        let path = l.resolve(f);
        let grains = particle_file::read(&path, c.scene.particle_format, c.dem.density, c.scene.translate, c.scene.scale)?;
        particle_file::check_inside(&grains, c.domain.size, &path)?;
        return Ok(Scene { grains, geom, needs_settling: false, prepared_path: Some(path) });
    }
    // a relative cache folder lies in the current (working) folder, not beside the config
    let dir = if c.scene.prepared_dir.is_absolute() { c.scene.prepared_dir.clone() } else { std::env::current_dir().unwrap_or_default().join(&c.scene.prepared_dir) };
    let path = dir.join(format!("{}.particles", preparation_key(l)));
    if path.exists() {
        let grains = particle_file::read_prepared(&path, c.dem.density)?;
        return Ok(Scene { grains, geom, needs_settling: false, prepared_path: Some(path) });
    }
    Ok(Scene { grains: grid_grains(l), geom, needs_settling: true, prepared_path: Some(path) })
}
