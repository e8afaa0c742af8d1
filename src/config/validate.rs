//! The value checks: every key that parses but is impossible is refused with the key,
//! the value and the reason (physics.md section 1, scenes.md).

#[allow(unused_imports)]
use super::*;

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
    c.output.validate()?;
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
        // the lattice checks need the unit conversions: `lbm::params::validate`, run by
        // `scene::load`
        return Ok(());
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
    check(
        s.settle_stiffness_scale > 0.0 && s.settle_stiffness_scale <= 1.0,
        "scene.settle_stiffness_scale",
        s.settle_stiffness_scale,
        "must lie in (0, 1]: a fraction of the contact stiffness",
    )?;
    check(s.settle_max_time > 0.0, "scene.settle_max_time", s.settle_max_time, "must be positive: settling ends there at the latest")?;
    check(s.settle_energy_ratio > 0.0, "scene.settle_energy_ratio", s.settle_energy_ratio, "must be positive")?;
    if s.kind == SceneKind::Column {
        check(s.columns >= 1 && s.rows >= 1, "scene.columns", s.columns, "need at least one column and one row")?;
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
        check(s.layers >= 1, "scene.layers", s.layers, "need at least one layer")?;
        let y_last = (s.layers as f64 - 0.5) * spacing + s.jitter_y + rmax;
        check(
            s.layers == 1 || y_last <= w,
            "scene.layers",
            s.layers,
            &format!("the last grid layer reaches y = {y_last:.5} m, through the wall at {w} m"),
        )?;
        check(
            s.layers > 1 || (2.0 * rmax <= w && s.jitter_y <= 0.5 * w - rmax + 1e-12),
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
