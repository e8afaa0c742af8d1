//! The run loop of a DEM scene: prepare (settle behind the gate, store, reload), open the
//! gate, advance, measure, write output; stop with the cause when the run diverges.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use crate::config::LoadedConfig;
use crate::dem::geometry::{Geometry, MAX_OBSTACLES};
use crate::dem::gpu::GpuDem;
use crate::dem::grid::Grid;
use crate::dem::params::DemParams;
use crate::dem::state::Grains;
use crate::dem::step::{CpuDem, DemBackend, Snapshot};
use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::measure::{measure, surface_slope_deg, Measures};
use crate::output::csv::CsvSeries;
use crate::output::summary::{self, ObstaclePeak, Summary};
use crate::output::vtk::{write_grains_vtu, PvdCollection};
use crate::scene::{self, particle_file, Scene};

/// Which solver path runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// WGSL compute shaders through wgpu (f32, positions hi + lo).
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

/// Options of `granflow-gpu run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Solver path.
    pub backend: Backend,
    /// Output folder (must be new or empty).
    pub out: PathBuf,
    /// Adapter name filter.
    pub adapter: Option<String>,
    /// No progress bar.
    pub quiet: bool,
}

/// Derived quantities of a scene, printed by `check`.
#[derive(Debug, Clone)]
pub struct Derived {
    /// Resolved DEM parameters (dt, t_coll, ...).
    pub params: DemParams,
    /// Binning grid.
    pub grid: Grid,
    /// Grains.
    pub grains: usize,
    /// Steps of the main run.
    pub steps: u64,
    /// Whether the column must be settled first (no stored settled state yet).
    pub needs_settling: bool,
    /// Where the settled state is / will be stored.
    pub prepared_path: Option<PathBuf>,
    /// Estimated GPU memory [bytes].
    pub gpu_bytes: u64,
    /// Passes of one step.
    pub passes: Vec<&'static str>,
    /// GPU compute dispatches of one step.
    pub dispatches: usize,
}

fn params_for(l: &LoadedConfig, g: &Grains, critical_ratio: f64) -> DemParams {
    let (r_min, _) = g.radius_range();
    let h = (0..g.len()).map(|i| g.pos(i).z + g.radius[i]).fold(0.0, f64::max);
    let gmag = DVec3::from(l.config.run.gravity).length();
    let mut dem = l.config.dem.clone();
    dem.critical_ratio = critical_ratio;
    let gravity = if l.config.solvers.body_forces { l.config.run.gravity } else { [0.0; 3] };
    DemParams::new(&dem, gravity, r_min, (2.0 * gmag * h).sqrt())
}

/// Build the scene and derive the quantities `check` prints (nothing is run or written).
pub fn derive(l: &LoadedConfig) -> Result<(Scene, Derived)> {
    let sc = scene::build(l)?;
    let params = params_for(l, &sc.grains, l.config.dem.critical_ratio);
    let (_, r_max) = sc.grains.radius_range();
    let grid = Grid::new(l.config.domain.size, r_max, sc.grains.len());
    let run = &l.config.run;
    let mut steps = if run.max_time > 0.0 { (run.max_time / params.dt).ceil() as u64 } else { u64::MAX };
    if run.max_steps > 0 {
        steps = steps.min(run.max_steps);
    }
    let n = sc.grains.len();
    let gpu_bytes = n as u64 * crate::dem::gpu::layout::bytes_per_grain(params.max_contacts, params.static_friction) + 8 * grid.n_cells() as u64;
    let step_passes = crate::dem::gpu::step_passes(&params);
    let passes = step_passes.iter().map(|p| p.name()).collect();
    let dispatches = step_passes.iter().map(|p| p.dispatches()).sum();
    let d = Derived { params, grid, grains: n, steps, needs_settling: sc.needs_settling, prepared_path: sc.prepared_path.clone(), gpu_bytes, passes, dispatches };
    Ok((sc, d))
}

fn make_backend(
    opts: &RunOptions,
    ctx: &Option<Arc<GpuContext>>,
    params: DemParams,
    geom: Geometry,
    grid: Grid,
    grains: Grains,
    steps_per_submit: u32,
) -> Result<Box<dyn DemBackend>> {
    Ok(match opts.backend {
        Backend::Cpu => Box::new(CpuDem::new(params, geom, grid, grains)),
        Backend::Gpu => Box::new(GpuDem::new(ctx.clone().expect("context"), params, geom, grid, grains, steps_per_submit)?),
    })
}

fn check_finite(s: &Snapshot, t: f64) -> Result<()> {
    for i in 0..s.grains.len() {
        if !s.grains.pos(i).is_finite() || !s.grains.vel(i).is_finite() || !s.grains.omega(i).is_finite() {
            return Err(Error::Diverged(format!("grain {i} has a non-finite position or velocity at t = {t:.6} s")));
        }
    }
    let over: u32 = s.forces.overflow.iter().sum();
    if over > 0 {
        return Err(Error::Diverged(format!(
            "{over} contacts did not fit the contact table at t = {t:.6} s (raise dem.max_contacts, or grains overlap deeply)"
        )));
    }
    Ok(())
}

/// Settle the grid grains behind the gate until at rest; store the settled state at `path`
/// and reload it from there (so that this run and later runs start from the same file).
fn settle(l: &LoadedConfig, opts: &RunOptions, ctx: &Option<Arc<GpuContext>>, sc: &Scene, path: &Path) -> Result<(Grains, f64)> {
    let s = &l.config.scene;
    let ratio = if s.settle_critical_ratio > 0.0 { s.settle_critical_ratio } else { l.config.dem.critical_ratio };
    let params = params_for(l, &sc.grains, ratio);
    let (_, r_max) = sc.grains.radius_range();
    let grid = Grid::new(l.config.domain.size, r_max, sc.grains.len());
    let dt = params.dt;
    let gravity = params.gravity;
    let mut b = make_backend(opts, ctx, params, sc.geom.clone(), grid, sc.grains.clone(), l.config.run.steps_per_submit)?;
    let t0 = Instant::now();
    let chunk = ((0.01 / dt).round() as u64).max(1);
    let mut t = 0.0;
    let gap = 0.1 * s.diameter;
    if !opts.quiet {
        eprintln!("settling {} grains behind the gate (dt = {dt:.3e} s) ...", sc.grains.len());
    }
    loop {
        b.advance(chunk)?;
        t += chunk as f64 * dt;
        let snap = b.snapshot()?;
        check_finite(&snap, t)?;
        let m = measure(&snap.grains, gravity, gap, l.config.domain.size);
        // progress: one line per 0.05 s of settling (its end is not known in advance)
        if !opts.quiet && ((t / 0.05).round() - t / 0.05).abs() < 0.5 * chunk as f64 * dt / 0.05 {
            eprintln!(
                "  settling t = {t:.2} s of at most {:.2} s: H = {:.4} m, E_kin / E_pot = {:.2e} (target {:.1e}), {:.0} s elapsed",
                s.settle_max_time,
                m.height,
                m.kinetic() / m.potential,
                s.settle_energy_ratio,
                t0.elapsed().as_secs_f64()
            );
        }
        if (t > 0.05 && m.kinetic() < s.settle_energy_ratio * m.potential) || t >= s.settle_max_time {
            if !opts.quiet {
                eprintln!("settled at t = {t:.3} s: H_i = {:.4} m, E_kin / E_pot = {:.2e}", m.height, m.kinetic() / m.potential);
            }
            std::fs::create_dir_all(path.parent().unwrap()).map_err(|e| Error::Io(format!("creating {}", path.display()), e))?;
            particle_file::write(path, &snap.grains)?;
            break;
        }
    }
    let g = particle_file::read(path, crate::config::ParticleFormat::Granflow, l.config.dem.density, [0.0; 3], 1.0)?;
    Ok((g, t0.elapsed().as_secs_f64()))
}

/// Prepare the output folder: it must not exist or be empty (nothing already written is
/// overwritten).
pub fn prepare_out_dir(out: &Path) -> Result<()> {
    if out.exists() {
        let mut it = std::fs::read_dir(out).map_err(|e| Error::Io(format!("reading {}", out.display()), e))?;
        if it.next().is_some() {
            return Err(Error::Output(format!(
                "output folder {} is not empty; choose another with --out (nothing was overwritten)",
                out.display()
            )));
        }
    }
    std::fs::create_dir_all(out.join("vtk")).map_err(|e| Error::Io(format!("creating {}", out.display()), e))
}

/// What a finished run reports on screen.
#[derive(Debug, Clone)]
pub enum RunSummary {
    /// A DEM run.
    Dem(Summary),
    /// An LBM run.
    Lbm(crate::lbm::run::LbmSummary),
}

/// Run the scene of a config with the solver it switches on.
pub fn run_scene(l: &LoadedConfig, opts: &RunOptions) -> Result<RunSummary> {
    if l.config.solvers.lbm {
        crate::lbm::run::run(l, opts).map(RunSummary::Lbm)
    } else {
        run(l, opts).map(RunSummary::Dem)
    }
}

/// Run a DEM scene; writes the output folder and returns the summary. A run that diverges
/// writes its summary with the cause, keeps its last good output and returns the error.
pub fn run(l: &LoadedConfig, opts: &RunOptions) -> Result<Summary> {
    let (sc, derived) = derive(l)?;
    let ctx = match opts.backend {
        Backend::Gpu => Some(Arc::new(GpuContext::new(opts.adapter.as_deref(), crate::dem::gpu::needs(sc.grains.len(), &derived.params))?)),
        Backend::Cpu => None,
    };
    prepare_out_dir(&opts.out)?;
    let out = &opts.out;
    std::fs::write(out.join("config.toml"), &l.effective_toml).map_err(|e| Error::Io("writing config.toml".into(), e))?;

    let c = &l.config;
    let (grains, settle_wall) = if sc.needs_settling {
        settle(l, opts, &ctx, &sc, sc.prepared_path.as_ref().expect("column path"))?
    } else {
        (sc.grains.clone(), 0.0)
    };
    let params = derived.params.clone();
    let dt = params.dt;
    let gravity = params.gravity;
    let mut geom = sc.geom.clone();
    geom.open_gate();
    let grid = derived.grid;
    let n = grains.len();
    let gap = 0.1 * 2.0 * (grains.radius.iter().sum::<f64>() / n as f64);
    let mut b = make_backend(opts, &ctx, params.clone(), geom.clone(), grid, grains.clone(), c.run.steps_per_submit)?;

    let m0 = measure(&grains, gravity, gap, c.domain.size);
    let pe0 = m0.potential.max(f64::MIN_POSITIVE);
    let h_i = m0.height;
    let l_i = if geom.gate.is_some() { c.scene.gate_x } else { m0.front };
    let mut series = CsvSeries::create(
        &out.join("series.csv"),
        &["t_s", "H_m", "L_m", "H_over_Hi", "L_over_Li", "E_kin_J", "E_kin_rot_J", "E_pot_J", "E_total_J", "max_speed_m_s", "isolated", "outside"],
    )?;
    let mut obstacle_csv = if geom.n_obstacles() > 0 {
        let mut h = vec!["t_s".to_string()];
        for name in &geom.obstacle_names {
            for comp in ["Fx_N", "Fy_N", "Fz_N"] {
                h.push(format!("{name}_{comp}"));
            }
        }
        let hr: Vec<&str> = h.iter().map(|s| s.as_str()).collect();
        Some(CsvSeries::create(&out.join("obstacle_force.csv"), &hr)?)
    } else {
        None
    };
    let mut pvd = PvdCollection::new(out.join("grains.pvd"));
    let total_steps = derived.steps;
    let sample_dt = if c.run.object_interval > 0.0 && obstacle_csv.is_some() { c.run.series_interval.min(c.run.object_interval) } else { c.run.series_interval };
    let sample_steps = ((sample_dt / dt).round() as u64).max(1);
    let vtk_steps = if c.run.particle_output_interval > 0.0 { ((c.run.particle_output_interval / dt).round() as u64).max(1) } else { u64::MAX };
    let recycle_steps = if c.run.recycle_interval > 0.0 { ((c.run.recycle_interval / dt).round() as u64).max(1) } else { u64::MAX };

    let mut summary = Summary {
        solver: "dem".into(),
        backend: b.backend().into(),
        adapter: b.adapter(),
        grains: n,
        seed: c.scene.seed,
        h_i,
        l_i,
        dt,
        t_coll: params.t_coll,
        critical_ratio: params.critical_ratio,
        corrector_iterations: if params.integrator == crate::config::Integrator::Gear { params.corrector_iterations } else { 1 },
        integrator: format!("{:?}", params.integrator).to_lowercase(),
        implicit_damping: params.implicit_damping,
        settle_wall_s: settle_wall,
        potential_initial_j: m0.potential,
        obstacle_peaks: geom.obstacle_names.iter().map(|nm| ObstaclePeak { name: nm.clone(), ..Default::default() }).collect(),
        ..Default::default()
    };
    let write_frame = |pvd: &mut PvdCollection, step: u64, t: f64, s: &Snapshot| -> Result<()> {
        let name = format!("grains_{step:010}.vtu");
        write_grains_vtu(&out.join("vtk").join(&name), &s.grains, &s.forces)?;
        pvd.add(t, &format!("vtk/{name}"))
    };
    let first = b.snapshot()?;
    write_frame(&mut pvd, 0, 0.0, &first)?;
    record(&mut series, 0.0, &m0, h_i, l_i)?;

    let bar = crate::output::progress::steps_bar(total_steps, opts.quiet);
    // without a terminal (a log file, a batch job) a plain line every screen_interval instead
    let plain_lines = !opts.quiet && !std::io::IsTerminal::is_terminal(&std::io::stderr()) && c.run.screen_interval > 0.0;
    let mut next_line = c.run.screen_interval;
    let t_start = Instant::now();
    let mut step = 0u64;
    let mut e_min = m0.total();
    let mut max_rise: f64 = 0.0;
    let mut moving_seen = false;
    let mut last_good = first;
    let mut last_m = m0;
    let rest_limit = c.run.rest_energy_ratio * pe0;
    let mut stop_reason: Option<Error> = None;
    while step < total_steps {
        let k = sample_steps.min(total_steps - step);
        if let Err(e) = b.advance(k) {
            stop_reason = Some(e);
            break;
        }
        step += k;
        let t = step as f64 * dt;
        let snap = b.snapshot()?;
        if let Err(e) = check_finite(&snap, t) {
            stop_reason = Some(e);
            break;
        }
        let m = measure(&snap.grains, gravity, gap, c.domain.size);
        let rise = m.total() - e_min;
        max_rise = max_rise.max(rise);
        e_min = e_min.min(m.total());
        if rise > c.run.energy_growth_tolerance * pe0 {
            summary.energy_grew = true;
            stop_reason = Some(Error::Diverged(format!(
                "total energy rose by {rise:.3e} J ({:.1}% of the initial potential energy) at t = {t:.5} s: dem.critical_ratio = {} is too large",
                100.0 * rise / pe0,
                params.critical_ratio
            )));
            break;
        }
        record(&mut series, t, &m, h_i, l_i)?;
        if let Some(csv) = obstacle_csv.as_mut() {
            let mut row = vec![t];
            for k in 0..geom.n_obstacles() {
                let f: DVec3 = (0..n).map(|i| snap.forces.obstacle_force[i * MAX_OBSTACLES + k]).sum();
                row.extend_from_slice(&f.to_array());
                let p = &mut summary.obstacle_peaks[k];
                if p.first_contact_s.is_none() && f.length() > 0.0 {
                    p.first_contact_s = Some(t);
                }
                if f.x > p.peak_fx_n {
                    p.peak_fx_n = f.x;
                    p.peak_t_s = t;
                }
            }
            csv.row(&row)?;
        }
        if m.kinetic() > rest_limit {
            moving_seen = true;
            summary.t_stop = None;
        } else if moving_seen && summary.t_stop.is_none() {
            summary.t_stop = Some(t);
        }
        if step / vtk_steps != (step - k) / vtk_steps {
            write_frame(&mut pvd, step, t, &snap)?;
        }
        if step / recycle_steps != (step - k) / recycle_steps {
            particle_file::write(&out.join("recycle.particles"), &snap.grains)?;
        }
        bar.set_position(step);
        bar.set_message(format!("{t:.3} s"));
        if plain_lines && t >= next_line {
            next_line += c.run.screen_interval * ((t - next_line) / c.run.screen_interval).floor().max(0.0) + c.run.screen_interval;
            let done = step as f64 / total_steps as f64;
            let el = t_start.elapsed().as_secs_f64();
            eprintln!(
                "t = {t:.3} s  step {step}/{total_steps}  H = {:.4} m  L = {:.4} m  E_kin = {:.3e} J  elapsed {el:.0} s  ETA {:.0} s",
                m.height,
                m.front,
                m.kinetic(),
                el * (1.0 - done) / done.max(1e-9)
            );
        }
        last_good = snap;
        last_m = m;
        if c.run.stop_at_rest && summary.t_stop.is_some() {
            break;
        }
    }
    bar.finish_and_clear();
    summary.wall_s = t_start.elapsed().as_secs_f64();
    summary.steps = step;
    summary.t_end = step as f64 * dt;
    summary.particle_steps_per_s = n as f64 * step as f64 / summary.wall_s.max(1e-9);
    summary.h_f = last_m.height;
    summary.l_f = last_m.front;
    summary.angle_deg = (last_m.height / last_m.front).atan().to_degrees();
    summary.slope_beta_deg = surface_slope_deg(&last_good.grains, last_m.front, gap);
    summary.isolated_grains = last_m.isolated;
    summary.grains_outside = last_m.outside;
    summary.max_energy_rise_j = max_rise;
    summary.dissipated_j = m0.total() - last_m.total();
    summary.stage_seconds = b.stage_seconds().into_iter().map(|(a, s)| (a.to_string(), s)).collect();
    // the last good state, always kept
    write_frame(&mut pvd, step, summary.t_end, &last_good)?;
    particle_file::write(&out.join("final.particles"), &last_good.grains)?;
    if let Some(e) = stop_reason {
        summary.stopped = Some(e.to_string());
        summary::write(&out.join("summary.json"), &summary)?;
        return Err(e);
    }
    summary::write(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

fn record(series: &mut CsvSeries, t: f64, m: &Measures, h_i: f64, l_i: f64) -> Result<()> {
    series.row(&[
        t,
        m.height,
        m.front,
        m.height / h_i,
        m.front / l_i,
        m.kinetic(),
        m.kinetic_rotational,
        m.potential,
        m.total(),
        m.max_speed,
        m.isolated as f64,
        m.outside as f64,
    ])
}

/// Result of `granflow-gpu bench`.
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// "cpu" or "gpu".
    pub backend: &'static str,
    /// Device description.
    pub adapter: String,
    /// Grains.
    pub grains: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Grains x steps per second.
    pub particle_steps_per_s: f64,
    /// Seconds per stage over the timed steps.
    pub stage_seconds: Vec<(&'static str, f64)>,
    /// Whether the timed state is the settled column (else the scene's initial state).
    pub settled: bool,
}

/// Time `steps` DEM steps of the settled column with the gate open (the scene's state
/// at t = 0 of a run: a column scene is settled and stored first when no prepared state
/// exists), after 10 warm-up steps.
pub fn bench(l: &LoadedConfig, backend: Backend, steps: u64) -> Result<BenchResult> {
    let (sc, d) = derive(l)?;
    let opts = RunOptions { backend, out: PathBuf::new(), adapter: None, quiet: false };
    let ctx = match backend {
        Backend::Gpu => Some(Arc::new(GpuContext::new(None, crate::dem::gpu::needs(sc.grains.len(), &d.params))?)),
        Backend::Cpu => None,
    };
    let grains = if sc.needs_settling { settle(l, &opts, &ctx, &sc, sc.prepared_path.as_ref().expect("column path"))?.0 } else { sc.grains.clone() };
    let mut geom = sc.geom.clone();
    geom.open_gate();
    let mut b = make_backend(&opts, &ctx, d.params.clone(), geom, d.grid, grains, l.config.run.steps_per_submit)?;
    b.advance(10)?;
    b.snapshot()?;
    let before = b.stage_seconds();
    let t = Instant::now();
    b.advance(steps)?;
    b.snapshot()?;
    let wall_s = t.elapsed().as_secs_f64();
    let stage_seconds = b.stage_seconds().into_iter().zip(before).map(|((name, s), (_, s0))| (name, s - s0)).collect();
    Ok(BenchResult {
        backend: b.backend(),
        adapter: b.adapter(),
        grains: sc.grains.len(),
        steps,
        wall_s,
        particle_steps_per_s: sc.grains.len() as f64 * steps as f64 / wall_s,
        stage_seconds,
        settled: l.config.scene.kind == crate::config::SceneKind::Column,
    })
}
