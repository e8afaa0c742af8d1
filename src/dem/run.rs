//! The DEM's run glue: derive a scene's quantities (`check`), prepare it (settle behind
//! the gate, store, reload, open the gate), and plug it into the run driver
//! ([`crate::run::Solver`]): advance, measure, frames, restart particles, checkpoint,
//! summary. `bench` times the step of the settled column.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use crate::config::LoadedConfig;
use crate::dem::geometry::{Geometry, MAX_OBSTACLES};
use crate::dem::gpu::GpuDem;
use crate::dem::grid::Grid;
use crate::dem::params::DemParams;
use crate::dem::state::{GrainForces, Grains};
use crate::dem::step::{CpuDem, DemBackend, Snapshot};
use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use super::measure::{measure, surface_slope_deg, Measures};
use crate::output::summary::{ObstaclePeak, Summary};
use crate::output::frames::Frame;
use crate::output::grains_vtu::grain_frame;
use crate::run::checkpoint::Sections;
use crate::run::{Backend, Finished, RunEnd, RunOptions, Sample, Solver};
use crate::scene::{self, particle_file, Scene};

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
    /// GPU compute dispatches that one more step of a submission runs every step.
    pub dispatches: usize,
    /// GPU compute dispatches of one step that run only when the neighbour lists are
    /// rebuilt (encoded every step, indirect with zero workgroups otherwise).
    pub rebuild_dispatches: usize,
}

fn params_for(l: &LoadedConfig, g: &Grains, critical_ratio: f64) -> DemParams {
    params_scaled(l, g, critical_ratio, 1.0)
}

/// [`params_for`] with the contact stiffness scaled by `stiffness_scale` (k_n of the linear
/// law, Young's modulus of Hertz's; the step follows from the contact time).
fn params_scaled(l: &LoadedConfig, g: &Grains, critical_ratio: f64, stiffness_scale: f64) -> DemParams {
    let (r_min, _) = g.radius_range();
    let h = (0..g.len()).map(|i| g.pos(i).z + g.radius[i]).fold(0.0, f64::max);
    let gmag = DVec3::from(l.config.run.gravity).length();
    let mut dem = l.config.dem.clone();
    dem.critical_ratio = critical_ratio;
    dem.linear_stiffness *= stiffness_scale;
    dem.young_modulus *= stiffness_scale;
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
    // what one more step adds to a submission (the last pass of a step and the first of
    // the next are one pass)
    let count = |steps: u64, rebuild: bool| -> usize {
        crate::dem::gpu::submission_passes(&params, steps).iter().filter(|p| p.on_rebuild() == rebuild).map(|p| p.dispatches()).sum()
    };
    let dispatches = count(2, false) - count(1, false);
    let rebuild_dispatches = count(2, true) - count(1, true);
    let d = Derived { params, grid, grains: n, steps, needs_settling: sc.needs_settling, prepared_path: sc.prepared_path.clone(), gpu_bytes, passes, dispatches, rebuild_dispatches };
    Ok((sc, d))
}

/// For each adapter found: the largest grain count whose largest storage binding (the
/// contact table, or the grains) fits its limit, against this scene's. wgpu does not report
/// an adapter's memory: compare the estimated GPU memory with the card's.
pub fn adapter_fit(n: usize, p: &DemParams) -> Vec<String> {
    let per_grain = crate::dem::gpu::needs(1, p).max_binding_bytes.max(1);
    crate::gpu::context::list_adapters()
        .iter()
        .map(|(info, lim)| {
            let binding = lim.max_storage_buffer_binding_size;
            let largest = (binding / per_grain).min(65535 * 64);
            format!(
                "adapter {}: largest scene {largest} grains within its {} MiB storage binding and one dispatch; this one ({n}) {}",
                crate::gpu::context::describe(info),
                binding >> 20,
                if n as u64 <= largest { "fits" } else { "does NOT fit" }
            )
        })
        .collect()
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

/// Settling time before the grains may count as at rest [s]: the grid starts at rest, so its
/// kinetic energy is low in the first chunks, before the grains have fallen into contact.
const MIN_SETTLE_S: f64 = 0.05;

/// Settle the grid grains behind the gate until at rest; store the settled state at `path`
/// and reload it from there (so that this run and later runs start from the same file).
/// With `scene.settle_stiffness_scale` below 1 the grains fall and come to rest on softer
/// contacts first (a larger step), then settle again at stiffer and stiffer contacts up to
/// the full stiffness ([`stiffness_ramp`]).
fn settle(l: &LoadedConfig, opts: &RunOptions, ctx: &Option<Arc<GpuContext>>, sc: &Scene, path: &Path) -> Result<(Grains, f64)> {
    let s = &l.config.scene;
    let ratio = if s.settle_critical_ratio > 0.0 { s.settle_critical_ratio } else { l.config.dem.critical_ratio };
    let t0 = Instant::now();
    let ramp = stiffness_ramp(s.settle_stiffness_scale);
    let stages = ramp.iter().enumerate().map(|(k, &scale)| SettleStage { stiffness_scale: scale, min_time: if k == 0 { MIN_SETTLE_S } else { 0.0 }, last: k + 1 == ramp.len() });
    let mut grains = sc.grains.clone();
    let mut t = 0.0;
    for stage in stages {
        grains = settle_stage(l, opts, ctx, sc, grains, ratio, &stage, &mut t, t0)?;
    }
    std::fs::create_dir_all(path.parent().unwrap()).map_err(|e| Error::Io(format!("creating {}", path.display()), e))?;
    particle_file::write(path, &grains)?;
    let g = particle_file::read_prepared(path, l.config.dem.density)?;
    Ok((g, t0.elapsed().as_secs_f64()))
}

/// Largest ratio of the contact stiffness between two stages of [`settle`]. Each stiffer
/// stage pushes the grains apart where they overlapped on the softer contacts (the elastic
/// energy of an overlap grows as the square of the ratio); from 0.2 straight to 1 the
/// column settled 0.7 mm lower after a slip in one of five seeds, through 0.45 it did not.
pub const STIFFNESS_STEP: f64 = 2.5;

/// The stiffness of each stage of [`settle`], as fractions of the config's: `scale`, then
/// equal ratios of at most [`STIFFNESS_STEP`] up to 1 (just `[1]` for `scale` = 1).
pub fn stiffness_ramp(scale: f64) -> Vec<f64> {
    if scale >= 1.0 {
        return vec![1.0];
    }
    let n = ((1.0 / scale).ln() / STIFFNESS_STEP.ln()).ceil().max(1.0) as i32;
    let ratio = (1.0 / scale).powf(1.0 / n as f64);
    (0..n).map(|k| scale * ratio.powi(k)).chain([1.0]).collect()
}

/// One stage of [`settle`]: the contact stiffness it settles at, and when it may end.
struct SettleStage {
    /// Fraction of the config's contact stiffness.
    stiffness_scale: f64,
    /// Settling time of this stage before the grains may count as at rest [s].
    min_time: f64,
    /// The stage whose rest ends the preparation (its messages say "settled").
    last: bool,
}

/// Run one [`SettleStage`] from `grains` in chunks of 0.01 s until the kinetic energy is
/// below `scene.settle_energy_ratio` of the potential energy, or until the settling time
/// `t` [s] (summed over the stages) reaches `scene.settle_max_time` (a stage after the
/// first runs one chunk even then, so that the state is settled a little at each
/// stiffness); returns the grains.
#[allow(clippy::too_many_arguments)]
fn settle_stage(
    l: &LoadedConfig,
    opts: &RunOptions,
    ctx: &Option<Arc<GpuContext>>,
    sc: &Scene,
    grains: Grains,
    ratio: f64,
    stage: &SettleStage,
    t: &mut f64,
    t0: Instant,
) -> Result<Grains> {
    let s = &l.config.scene;
    let params = params_scaled(l, &grains, ratio, stage.stiffness_scale);
    let (_, r_max) = grains.radius_range();
    let grid = Grid::new(l.config.domain.size, r_max, grains.len());
    let dt = params.dt;
    let gravity = params.gravity;
    if !opts.quiet {
        let how = if stage.stiffness_scale < 1.0 { format!(" on contacts {:.3} times as stiff", stage.stiffness_scale) } else if !stage.last || *t > 0.0 { " at the full stiffness".to_string() } else { String::new() };
        eprintln!("settling {} grains behind the gate{how} (dt = {dt:.3e} s) ...", grains.len());
    }
    let mut b = make_backend(opts, ctx, params, sc.geom.clone(), grid, grains, l.config.run.steps_per_submit)?;
    let chunk = ((0.01 / dt).round() as u64).max(1);
    let start = *t;
    let gap = 0.1 * s.diameter;
    loop {
        // chunks of 0.01 s, the last one cut at settle_max_time (not the first of a stiffer stage)
        let k = if *t == start && start > 0.0 { chunk } else { chunk.min(((s.settle_max_time - *t) / dt).ceil().max(1.0) as u64) };
        b.advance(k)?;
        *t += k as f64 * dt;
        let snap = b.snapshot()?;
        check_finite(&snap, *t)?;
        let m = measure(&snap.grains, gravity, gap, l.config.domain.size);
        // progress: one line per 0.05 s of settling (its end is not known in advance)
        if !opts.quiet && ((*t / 0.05).round() - *t / 0.05).abs() < 0.5 * chunk as f64 * dt / 0.05 {
            eprintln!(
                "  settling t = {:.2} s of at most {:.2} s: H = {:.4} m, E_kin / E_pot = {:.2e} (target {:.1e}), {:.0} s elapsed",
                *t,
                s.settle_max_time,
                m.height,
                m.kinetic() / m.potential,
                s.settle_energy_ratio,
                t0.elapsed().as_secs_f64()
            );
        }
        let at_rest = *t - start > stage.min_time && m.kinetic() < s.settle_energy_ratio * m.potential;
        if at_rest || *t >= s.settle_max_time {
            let ratio = m.kinetic() / m.potential;
            if !at_rest {
                let why = if ratio < s.settle_energy_ratio {
                    format!("E_kin / E_pot = {ratio:.2e} is below scene.settle_energy_ratio = {:.1e}, but a settled state needs at least {} s", s.settle_energy_ratio, stage.min_time)
                } else {
                    format!("E_kin / E_pot = {ratio:.2e}, above scene.settle_energy_ratio = {:.1e}", s.settle_energy_ratio)
                };
                if stage.last {
                    eprintln!("warning: settling stopped at scene.settle_max_time = {} s before the grains came to rest: {why}; the run starts from this state", s.settle_max_time);
                } else {
                    eprintln!("warning: the grains did not come to rest on contacts {:.3} times as stiff by scene.settle_max_time = {} s: {why}; each stiffer stage runs 0.01 s", stage.stiffness_scale, s.settle_max_time);
                }
            } else if !opts.quiet {
                let what = if stage.last { "settled" } else { "at rest" };
                eprintln!("{what} at t = {:.3} s: H_i = {:.4} m, E_kin / E_pot = {ratio:.2e}", *t, m.height);
            }
            return Ok(snap.grains);
        }
    }
}

/// A DEM run as the run driver sees it.
pub struct DemRun {
    b: Box<dyn DemBackend>,
    params: DemParams,
    geom: Geometry,
    run: crate::config::RunConfig,
    domain: [f64; 3],
    n: usize,
    gap: f64,
    total_steps: u64,
    sample_steps: u64,
    frame_steps: u64,
    recycle_steps: u64,
    m0: Measures,
    track: DemTrack,
    last_good: Snapshot,
    last_m: Measures,
    output: crate::config::OutputConfig,
    /// The summary of the finished run.
    pub summary: Summary,
}

/// The running measurements of a DEM run (saved in checkpoints).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct DemTrack {
    /// Lowest total energy so far [J].
    e_min: f64,
    /// Largest rise above it [J].
    max_rise: f64,
    energy_grew: bool,
    obstacle_peaks: Vec<ObstaclePeak>,
    /// Step of the last good sample.
    last_step: u64,
    settle_wall_s: f64,
    h_i: f64,
    l_i: f64,
}

impl DemRun {
    /// Prepare a DEM scene: derive, open the adapter, settle when no settled state is
    /// stored, open the gate, build the backend and measure the initial state.
    pub fn open(l: &LoadedConfig, opts: &RunOptions) -> Result<Self> {
        let (mut sc, derived) = derive(l)?;
        let ctx = match opts.backend {
            Backend::Gpu => Some(Arc::new(GpuContext::new(opts.adapter.as_deref(), crate::dem::gpu::needs(sc.grains.len(), &derived.params))?)),
            Backend::Cpu => None,
        };
        let c = &l.config;
        let (grains, settle_wall_s) = if sc.needs_settling {
            let settled = settle(l, opts, &ctx, &sc, sc.prepared_path.as_ref().expect("column path"))?;
            sc.grains = Grains::default();
            settled
        } else {
            (std::mem::take(&mut sc.grains), 0.0)
        };
        let params = derived.params.clone();
        let dt = params.dt;
        let mut geom = sc.geom.clone();
        geom.open_gate();
        let n = grains.len();
        let gap = 0.1 * 2.0 * (grains.radius.iter().sum::<f64>() / n as f64);
        let m0 = measure(&grains, params.gravity, gap, c.domain.size);
        // the forces of the t = 0 frame: one evaluation of the initial state (the backend
        // evaluates only when it steps), before the backend exists so that the two do not
        // hold memory at once
        let forces0 = crate::dem::step::first_forces(&params, &geom, derived.grid, &grains);
        let mut b = make_backend(opts, &ctx, params.clone(), geom.clone(), derived.grid, grains, c.run.steps_per_submit)?;
        let l_i = if geom.gate.is_some() { c.scene.gate_x } else { m0.front };
        let every = |interval: f64| crate::config::RunConfig::steps_every(interval, dt);
        let sample_steps = c.run.sample_steps(dt, geom.n_obstacles() > 0);
        let summary = Summary {
            solver: "dem".into(),
            backend: b.backend().into(),
            adapter: b.adapter(),
            grains: n,
            seed: c.scene.seed,
            dt,
            t_coll: params.t_coll,
            critical_ratio: params.critical_ratio,
            corrector_iterations: if params.integrator == crate::config::Integrator::Gear { params.corrector_iterations } else { 1 },
            integrator: format!("{:?}", params.integrator).to_lowercase(),
            implicit_damping: params.implicit_damping,
            potential_initial_j: m0.potential,
            ..Default::default()
        };
        let track = DemTrack {
            e_min: m0.total(),
            obstacle_peaks: geom.obstacle_names.iter().map(|nm| ObstaclePeak { name: nm.clone(), ..Default::default() }).collect(),
            settle_wall_s,
            h_i: m0.height,
            l_i,
            ..Default::default()
        };
        let mut last_good = b.snapshot()?;
        last_good.forces = forces0;
        Ok(Self {
            b,
            params,
            geom,
            run: c.run.clone(),
            domain: c.domain.size,
            n,
            gap,
            total_steps: derived.steps,
            sample_steps,
            frame_steps: every(c.run.particle_output_interval),
            recycle_steps: every(c.run.recycle_interval),
            m0,
            track,
            last_good,
            last_m: m0,
            output: c.output.clone(),
            summary,
        })
    }

    fn pe0(&self) -> f64 {
        self.m0.potential.max(f64::MIN_POSITIVE)
    }
}

const SERIES: [&str; 12] = ["t_s", "H_m", "L_m", "H_over_Hi", "L_over_Li", "E_kin_J", "E_kin_rot_J", "E_pot_J", "E_total_J", "max_speed_m_s", "isolated", "outside"];

impl Solver for DemRun {
    fn solver(&self) -> &'static str {
        "dem"
    }
    fn backend(&self) -> &'static str {
        self.b.backend()
    }
    fn dt(&self) -> f64 {
        self.params.dt
    }
    fn total_steps(&self) -> u64 {
        self.total_steps
    }
    fn sample_steps(&self) -> u64 {
        self.sample_steps
    }
    fn frame_steps(&self) -> u64 {
        self.frame_steps
    }
    fn collection(&self) -> &'static str {
        "grains.pvd"
    }
    fn series(&self) -> Vec<(&'static str, Vec<String>)> {
        let mut v = vec![("series.csv", SERIES.iter().map(|s| s.to_string()).collect())];
        if self.geom.n_obstacles() > 0 {
            v.push(("obstacle_force.csv", crate::output::csv::per_obstacle_columns(&self.geom.obstacle_names, &["Fx_N", "Fy_N", "Fz_N"])));
        }
        v
    }
    fn advance(&mut self, steps: u64) -> Result<()> {
        self.b.advance(steps)
    }
    fn sample(&mut self, step: u64, out: &Path) -> Result<Sample> {
        let t = step as f64 * self.params.dt;
        let snap = if step == 0 { self.last_good.clone() } else { self.b.snapshot()? };
        check_finite(&snap, t)?;
        let m = measure(&snap.grains, self.params.gravity, self.gap, self.domain);
        let pe0 = self.pe0();
        let tr = &mut self.track;
        let rise = m.total() - tr.e_min;
        tr.max_rise = tr.max_rise.max(rise);
        tr.e_min = tr.e_min.min(m.total());
        if rise > self.run.energy_growth_tolerance * pe0 {
            tr.energy_grew = true;
            return Err(Error::Diverged(format!(
                "total energy rose by {rise:.3e} J ({:.1}% of the initial potential energy) at t = {t:.5} s (step {step}): dem.critical_ratio = {} is too large",
                100.0 * rise / pe0,
                self.params.critical_ratio
            )));
        }
        let mut rows = vec![Some(series_row(t, &m, tr.h_i, tr.l_i))];
        if self.geom.n_obstacles() > 0 {
            rows.push((step > 0).then(|| {
                let mut row = vec![t];
                for k in 0..self.geom.n_obstacles() {
                    let f: DVec3 = (0..self.n).map(|i| snap.forces.obstacle_force[i * MAX_OBSTACLES + k]).sum();
                    row.extend_from_slice(&f.to_array());
                    let p = &mut tr.obstacle_peaks[k];
                    if p.first_contact_s.is_none() && f.length() > 0.0 {
                        p.first_contact_s = Some(t);
                    }
                    if f.x > p.peak_fx_n {
                        p.peak_fx_n = f.x;
                        p.peak_t_s = t;
                    }
                }
                row
            }));
        }
        let prev = tr.last_step;
        if step > 0 && step / self.recycle_steps != prev / self.recycle_steps {
            particle_file::write(&out.join("recycle.particles"), &snap.grains)?;
        }
        let line = format!("H = {:.4} m  L = {:.4} m  E_kin = {:.3e} J", m.height, m.front, m.kinetic());
        let moving = m.kinetic() > self.run.rest_energy_ratio * pe0;
        tr.last_step = step;
        self.last_good = snap;
        self.last_m = m;
        Ok(Sample { t, rows, moving, line })
    }
    fn frame(&mut self) -> Result<Frame> {
        let step = self.track.last_step;
        Ok(grain_frame(step, step as f64 * self.params.dt, &self.last_good.grains, &self.last_good.forces, &self.output))
    }
    fn background_frames(&self) -> bool {
        self.output.background
    }
    fn save(&mut self, s: &mut Sections) -> Result<()> {
        s.put_json("dem.track", &self.track)?;
        self.b.save(s)
    }
    fn restore(&mut self, s: &Sections) -> Result<()> {
        self.track = s.get_json("dem.track")?;
        self.b.restore(s)?;
        self.last_good = self.b.snapshot()?;
        self.last_m = measure(&self.last_good.grains, self.params.gravity, self.gap, self.domain);
        Ok(())
    }
    fn write_final(&mut self, out: &Path) -> Result<()> {
        particle_file::write(&out.join("final.particles"), &self.last_good.grains)
    }
    fn finish(&mut self, end: &RunEnd) -> Finished {
        let rebuilds = self.b.list_rebuilds().unwrap_or(0);
        let s = &mut self.summary;
        s.list_rebuilds = rebuilds;
        let (tr, lm) = (&self.track, &self.last_m);
        s.h_i = tr.h_i;
        s.l_i = tr.l_i;
        s.settle_wall_s = tr.settle_wall_s;
        s.energy_grew = tr.energy_grew;
        s.max_energy_rise_j = tr.max_rise;
        s.obstacle_peaks = tr.obstacle_peaks.clone();
        s.wall_s = end.wall_s;
        s.steps = end.step;
        s.t_end = end.t_end;
        s.t_stop = end.t_stop;
        s.stopped = end.stopped.clone();
        s.particle_steps_per_s = self.n as f64 * end.step as f64 / end.wall_s.max(1e-9);
        s.h_f = lm.height;
        s.l_f = lm.front;
        s.angle_deg = (lm.height / lm.front).atan().to_degrees();
        s.slope_beta_deg = surface_slope_deg(&self.last_good.grains, lm.front, self.gap);
        s.isolated_grains = lm.isolated;
        s.grains_outside = lm.outside;
        s.dissipated_j = self.m0.total() - lm.total();
        s.stage_seconds = self.b.stage_seconds().into_iter().map(|(a, v)| (a.to_string(), v)).collect();
        let lines = vec![
            crate::run::deposit_line(s.h_i, s.h_f, s.l_f, s.angle_deg, s.t_stop),
            format!("{} steps in {:.1} s on {} ({}): {:.3e} particle-steps/s", s.steps, s.wall_s, s.backend, s.adapter, s.particle_steps_per_s),
        ];
        Finished { summary: serde_json::to_value(&*s).unwrap_or_default(), lines }
    }
}

/// Run a DEM scene into `opts.out` through the run driver; returns the summary. A run that
/// diverges writes its summary with the cause, keeps its last good output and returns the
/// error.
pub fn run(l: &LoadedConfig, opts: &RunOptions) -> Result<Summary> {
    let (solver, result) = crate::run::execute(l, opts, DemRun::open)?;
    result.map(|_| solver.summary)
}

fn series_row(t: f64, m: &Measures, h_i: f64, l_i: f64) -> Vec<f64> {
    vec![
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
    ]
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
    /// Rebuilds of the contact candidates (pair list or neighbour lists) over the timed
    /// steps.
    pub list_rebuilds: u64,
    /// Whether the timed state is the settled column (else the scene's initial state).
    pub settled: bool,
    /// Whether the gate was open (the collapse's first steps) or closed (the settled
    /// column at rest).
    pub gate_open: bool,
    /// Contacts per grain (pairs counted at both grains, walls and obstacles once) at the
    /// first and the last of the timed steps: what the contact stages had to evaluate.
    pub contacts_per_grain: [f64; 2],
}

/// Time `steps` DEM steps of the settled column (the scene's state at t = 0 of a run: a
/// column scene is settled and stored first when no prepared state exists), after 10
/// warm-up steps, with the gate open (`gate_open`: the first steps of the collapse) or
/// closed (the settled packing at rest, as the deposit holds it).
///
/// The two differ in what a step costs: when the gate opens, the column's elastic
/// compression comes free and most contacts open for a while (on `configs/column.toml`
/// about 4 contacts per grain at rest, under 1 after 2 ms, about 3 again from 0.5 s on;
/// docs/validation.md, "What the bench times"), so the contact stages of the collapse's
/// first steps cost less than those of most of a run.
pub fn bench(l: &LoadedConfig, backend: Backend, steps: u64, gate_open: bool) -> Result<BenchResult> {
    let (sc, d) = derive(l)?;
    let opts = RunOptions { quiet: false, ..RunOptions::new(backend, PathBuf::new()) };
    let ctx = match backend {
        Backend::Gpu => Some(Arc::new(GpuContext::new(None, crate::dem::gpu::needs(sc.grains.len(), &d.params))?)),
        Backend::Cpu => None,
    };
    let grains = if sc.needs_settling { settle(l, &opts, &ctx, &sc, sc.prepared_path.as_ref().expect("column path"))?.0 } else { sc.grains.clone() };
    let mut geom = sc.geom.clone();
    if gate_open {
        geom.open_gate();
    }
    let mut b = make_backend(&opts, &ctx, d.params.clone(), geom, d.grid, grains, l.config.run.steps_per_submit)?;
    b.advance(10)?;
    let first = contacts_per_grain(&b.snapshot()?.forces);
    let before = b.stage_seconds();
    let rebuilds_before = b.list_rebuilds()?;
    let t = Instant::now();
    b.advance(steps)?;
    let last = contacts_per_grain(&b.snapshot()?.forces);
    let wall_s = t.elapsed().as_secs_f64();
    let list_rebuilds = b.list_rebuilds()? - rebuilds_before;
    let stage_seconds = b.stage_seconds().into_iter().zip(before).map(|((name, s), (_, s0))| (name, s - s0)).collect();
    Ok(BenchResult {
        backend: b.backend(),
        adapter: b.adapter(),
        grains: sc.grains.len(),
        steps,
        wall_s,
        particle_steps_per_s: sc.grains.len() as f64 * steps as f64 / wall_s,
        stage_seconds,
        list_rebuilds,
        settled: l.config.scene.kind == crate::config::SceneKind::Column,
        gate_open,
        contacts_per_grain: [first, last],
    })
}

/// The mean of the grains' contact counts of one force evaluation.
fn contacts_per_grain(f: &GrainForces) -> f64 {
    f.contacts.iter().map(|&c| c as f64).sum::<f64>() / f.contacts.len().max(1) as f64
}
