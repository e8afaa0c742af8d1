//! The LBM's run glue: derive a scene's lattice quantities (`check`), build the lattice
//! and plug it into the run driver ([`crate::run::Solver`]): advance, measure (stop at
//! non-finite values or the Mach limit), fields, obstacle forces, maps, checkpoint,
//! summary. `bench` times the stepping.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::cpu::macroscopic::NodeFields;
use super::gpu::GpuLbm;
use super::measure::{measure, surface_slope_deg, topography, LbmMeasures};
use super::params::{expected_mach, expected_speed, LbmParams};
use super::state::{obstacle_of, Lattice, Source, Topology, SOLID, TYPE_MASK};
use super::features::{Features, Kernel};
use super::lattice::Q;
use super::step::{passes, CpuLbm, LbmBackend, PlainCpuLbm};
use crate::config::{LoadedConfig, PopulationStorage};
use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::output::fluid_vti::fluid_frame;
use crate::output::frames::Frame;
use crate::run::checkpoint::Sections;
use crate::run::{Backend, Finished, RunEnd, RunOptions, Sample, Solver};
use crate::units::CS2;

/// What `check` prints for an LBM scene.
#[derive(Debug, Clone)]
pub struct LbmDerived {
    /// Lattice parameters.
    pub params: LbmParams,
    /// Steps of the run.
    pub steps: u64,
    /// Expected speed [m/s] and Mach number.
    pub expected_speed: f64,
    /// Expected Mach number u dt / dx / c_s.
    pub expected_mach: f64,
    /// Estimated GPU memory [bytes].
    pub gpu_bytes: u64,
}

/// Derive the lattice quantities of a validated LBM config.
pub fn derive(l: &LoadedConfig) -> LbmDerived {
    let c = &l.config;
    let params = LbmParams::new(c);
    let mut steps = if c.run.max_time > 0.0 { (c.run.max_time / c.lbm.unit_time).round() as u64 } else { u64::MAX };
    if c.run.max_steps > 0 {
        steps = steps.min(c.run.max_steps);
    }
    let gpu_bytes = params.nodes() as u64 * Features::of(&params).kernel().gpu_bytes_per_node(params.obstacles);
    LbmDerived { steps, expected_speed: expected_speed(c), expected_mach: expected_mach(c), gpu_bytes, params }
}

/// The lines `granflow-gpu check` prints for an LBM scene.
pub fn check_report(l: &LoadedConfig) -> Vec<String> {
    let d = derive(l);
    let p = &d.params;
    let r = &p.rheology;
    let (eta_min, eta_max) = p.viscosity_range();
    let u = &p.units;
    let mut v = vec![
        format!("solver: LBM D3Q19, rheology {:?}{}", r.model, if r.smagorinsky > 0.0 { " + Smagorinsky" } else { "" }),
        format!("lattice: {:?} = {} nodes, dx = {} m, dt = {} s", p.dims, p.nodes(), u.dx, u.dt),
        format!(
            "domain as lattice: {:.4} x {:.4} x {:.4} m",
            p.dims[0] as f64 * u.dx,
            p.dims[1] as f64 * u.dx,
            p.dims[2] as f64 * u.dx
        ),
        format!("tau range [{}, {}]  ->  eta_min = {:.5} Pa s, eta_max = {:.1} Pa s", r.tau_min, r.tau_max, eta_min, eta_max),
        format!(
            "tau of the {} viscosity {} Pa s: {:.7}",
            if r.model == crate::config::RheologyModel::Newtonian { "Newtonian" } else { "minimum (eta_0)" },
            u.viscosity_to_si(r.eta),
            0.5 + 3.0 * r.eta
        ),
        format!("g in lattice units: {:?}", p.gravity),
        format!("expected speed {:.3} m/s -> Mach {:.4} (limit {})", d.expected_speed, d.expected_mach, p.mach_limit),
        format!("steps: {} (run.max_time = {} s)", d.steps, l.config.run.max_time),
        {
            let k = Features::of(p).kernel();
            format!(
                "memory per node: GPU {} B ({}), CPU path {} B (f64); this lattice: GPU {:.1} MiB, host {:.1} MiB",
                k.gpu_bytes_per_node(p.obstacles),
                if p.population_storage == PopulationStorage::F16 { "f16 populations" } else { "f32" },
                k.host_bytes_per_node(),
                d.gpu_bytes as f64 / 1048576.0,
                (p.nodes() as u64 * k.host_bytes_per_node()) as f64 / 1048576.0
            )
        },
        if p.free_surface {
            // the GPU's surface_finalize builds the next step's lists of active tiles
            // (shaders/lbm/tiles.wgsl): no dispatch of their own
            format!(
                "passes per step: {} (on the GPU {} dispatches, the node passes over the active tiles, whose lists surface_finalize builds for the next step; the CPU path folds surface_exchange into stream_collide)",
                passes(p).join(", "),
                passes(p).len()
            )
        } else {
            format!("passes per step: {}", passes(p).join(", "))
        },
        format!(
            "switched on: {}",
            if Features::of(p).names().is_empty() { "nothing beyond BGK with constant tau".to_string() } else { Features::of(p).names().join(", ") }
        ),
        format!("stream-collide kernel: {}", Features::of(p).kernel().describe()),
    ];
    let f = Features::of(p);
    if f.f16_storage && matches!(Features { f16_storage: false, ..f }.kernel(), Kernel::Plain { .. }) {
        // f16 pairs exist in the general pass only: the plain kernel keeps one f32 copy
        v.push(format!(
            "note: with lbm.population_storage = \"f32\" this scene would run the plain kernel in {} B per node (one copy) against {} B with f16 in the general pass, and faster",
            super::gpu::plain::PLAIN_BYTES_PER_NODE,
            f.kernel().gpu_bytes_per_node(p.obstacles)
        ));
    }
    v.push(format!("boundaries (-x +x -y +y -z +z): {:?}", p.boundaries.map(String::from)));
    if r.is_constant() {
        v.push("rheology: constant tau (no per-node evaluation)".into());
    }
    v.push(crate::run::memory::host_fit_line(p.nodes() as u64, super::params::host_bytes_per_node(), "nodes"));
    v.extend(adapter_fit(p));
    v
}

/// For each adapter found: the largest lattice of this scene's kernel within its storage
/// binding limit (the population buffers are split per direction for the plain kernel;
/// the general pass binds all populations at once). wgpu does not report an adapter's
/// memory, so the total is the user's to compare with the estimate above.
fn adapter_fit(p: &LbmParams) -> Vec<String> {
    let kernel = Features::of(p).kernel();
    crate::gpu::context::list_adapters()
        .iter()
        .map(|(info, lim)| {
            let binding = lim.max_storage_buffer_binding_size;
            let largest = match kernel {
                Kernel::Plain { .. } => binding.min(1 << 33) / 4,
                Kernel::General { storage, .. } => binding / super::gpu::largest_binding_bytes_per_node(p.obstacles, storage),
            };
            let fits = if (p.nodes() as u64) <= largest { "fits" } else { "does NOT fit" };
            format!(
                "adapter {}: largest lattice {} nodes (about {:.0}^3) within its {} MiB storage binding; this one ({} nodes) {fits}",
                crate::gpu::context::describe(info),
                largest,
                (largest as f64).cbrt().floor(),
                binding >> 20,
                p.nodes()
            )
        })
        .collect()
}

/// First contact and peak force on one obstacle.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct LbmObstaclePeak {
    /// Obstacle name.
    pub name: String,
    /// First sample with a non-zero force [s].
    pub first_contact_s: Option<f64>,
    /// Largest F_x of the interval means [N], and its time [s].
    pub peak_fx_n: f64,
    /// Time of `peak_fx_n` [s].
    pub peak_t_s: f64,
    /// Largest F_x of the moving average over `lbm.force_window` [N].
    pub peak_fx_window_n: f64,
    /// Time of `peak_fx_window_n` [s].
    pub peak_window_t_s: f64,
    /// Largest single-step F_x sampled [N].
    pub peak_fx_raw_n: f64,
}

/// `summary.json` of an LBM run (scenes.md section 5).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct LbmSummary {
    /// "lbm".
    pub solver: String,
    /// "gpu" or "cpu".
    pub backend: String,
    /// Adapter or CPU description.
    pub adapter: String,
    /// Rheology model.
    pub rheology: String,
    /// Lattice nodes along x, y, z.
    pub dims: [usize; 3],
    /// Nodes.
    pub nodes: usize,
    /// dx [m].
    pub unit_length: f64,
    /// dt [s].
    pub unit_time: f64,
    /// Initial height [m].
    #[serde(rename = "H_i")]
    pub h_i: f64,
    /// Initial front [m].
    #[serde(rename = "L_i")]
    pub l_i: f64,
    /// Final height [m].
    #[serde(rename = "H_f")]
    pub h_f: f64,
    /// Final front [m].
    #[serde(rename = "L_f")]
    pub l_f: f64,
    /// atan(H_f / L_f) [deg].
    pub angle_deg: f64,
    /// H_f of the main (connected) deposit [m] (`measure::main_deposit`).
    #[serde(rename = "H_f_main")]
    pub h_f_main: f64,
    /// L_f of the main (connected) deposit [m].
    #[serde(rename = "L_f_main")]
    pub l_f_main: f64,
    /// atan(H_f_main / L_f_main) [deg].
    pub angle_main_deg: f64,
    /// Mass outside the main deposit at the end [kg].
    pub detached_mass_kg: f64,
    /// Slope of the free surface between 25% and 75% of L_f [deg].
    pub slope_beta_deg: Option<f64>,
    /// Time the flow came to rest [s], or null.
    pub t_stop: Option<f64>,
    /// Simulated time [s].
    pub t_end: f64,
    /// Steps.
    pub steps: u64,
    /// Wall-clock time of the stepping [s].
    pub wall_s: f64,
    /// Million lattice-node updates per second (all nodes).
    pub mlups: f64,
    /// Million fluid (liquid + interface) node updates per second, at the mean fluid count.
    pub mlups_fluid: f64,
    /// Fluid mass at the start [kg].
    pub mass_initial_kg: f64,
    /// Fluid mass at the end [kg].
    pub mass_final_kg: f64,
    /// (final - initial) / initial.
    pub mass_relative_change: f64,
    /// Largest Mach number u / c_s seen.
    pub max_mach: f64,
    /// Obstacle force summary.
    pub obstacle_peaks: Vec<LbmObstaclePeak>,
    /// Wall seconds per pass.
    pub stage_seconds: Vec<(String, f64)>,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
    /// Set when the mechanical energy (kinetic + potential) of the material rose above its
    /// lowest value so far by more than [`ENERGY_GROWTH_TOLERANCE`] of the initial potential
    /// energy: a flowing granular material only loses energy, so this flags a numerical
    /// fault (the run goes on; the Mach limit stops it if it runs away).
    pub energy_growth: Option<String>,
    /// Share of the fluid nodes with tau pinned at tau_min in the last sample
    /// (`measure::pinned_shares`).
    #[serde(default)]
    pub pinned_tau_min_share: f64,
    /// Share of the fluid nodes with tau pinned at tau_max in the last sample.
    #[serde(default)]
    pub pinned_tau_max_share: f64,
    /// Largest share pinned at tau_min over the samples.
    #[serde(default)]
    pub max_pinned_tau_min_share: f64,
    /// Largest share pinned at tau_max over the samples.
    #[serde(default)]
    pub max_pinned_tau_max_share: f64,
}

/// Growth of the mechanical energy above its minimum, as a fraction of the initial
/// potential energy, that `summary.json` reports as `energy_growth`.
pub const ENERGY_GROWTH_TOLERANCE: f64 = 0.01;

/// Refuse what a backend cannot run: f16 population storage on the CPU path.
pub fn check_backend(params: &LbmParams, backend: Backend) -> Result<()> {
    if backend == Backend::Cpu && params.population_storage == PopulationStorage::F16 {
        return Err(Error::Config(
            "key `lbm.population_storage` = \"f16\": the CPU path keeps its populations in f64 (it is the reference); f16 storage is for the GPU path (--backend gpu), or set \"f32\"".into(),
        ));
    }
    Ok(())
}

fn make_backend(opts: &RunOptions, params: &LbmParams, lattice: Lattice, steps_per_submit: u32) -> Result<Box<dyn LbmBackend>> {
    check_backend(params, opts.backend)?;
    Ok(match opts.backend {
        Backend::Cpu => match Features::of(params).kernel() {
            Kernel::Plain { .. } => Box::new(PlainCpuLbm::new(params.clone(), lattice)),
            Kernel::General { .. } => Box::new(CpuLbm::new(params.clone(), lattice)),
        },
        Backend::Gpu if matches!(Features::of(params).kernel(), Kernel::Plain { .. }) => {
            Box::new(super::gpu::plain::GpuPlainLbm::open(opts.adapter.as_deref(), params.clone(), lattice, steps_per_submit)?)
        }
        Backend::Gpu => {
            let ctx = Arc::new(GpuContext::new(opts.adapter.as_deref(), super::gpu::needs(params))?);
            Box::new(GpuLbm::new(ctx, params.clone(), lattice, steps_per_submit)?)
        }
    })
}

/// For each node with links to an obstacle, the obstacle (the first solid neighbour's).
fn link_obstacles(topo: &Topology, flags: &[u32]) -> Vec<Option<usize>> {
    (0..topo.len())
        .map(|n| {
            if flags[n] & TYPE_MASK == SOLID {
                return None;
            }
            let pos = topo.coords(n);
            (1..19).find_map(|i| match topo.upstream(pos, i) {
                Source::Node(s) => obstacle_of(flags[s]),
                _ => None,
            })
        })
        .collect()
}

/// An LBM run as the run driver sees it.
pub struct LbmRun {
    b: Box<dyn LbmBackend>,
    p: LbmParams,
    opts: RunOptions,
    steps_per_submit: u32,
    run: crate::config::RunConfig,
    topo: Topology,
    links: Vec<Option<usize>>,
    names: Vec<String>,
    gmag: f64,
    m0: LbmMeasures,
    total: u64,
    sample_steps: u64,
    frame_steps: u64,
    topo_steps: u64,
    window_samples: usize,
    track: LbmTrack,
    last_good: Vec<NodeFields>,
    last_m: LbmMeasures,
    output: crate::config::OutputConfig,
    /// The summary of the finished run.
    pub summary: LbmSummary,
}

/// The running measurements of an LBM run (saved in checkpoints).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct LbmTrack {
    summary: LbmSummary,
    windows: Vec<std::collections::VecDeque<f64>>,
    /// Lowest mechanical energy so far [J] and its time [s].
    energy_min: (f64, f64),
    fluid_sum: f64,
    samples: f64,
    last_step: u64,
}

fn fluid_count(f: &[NodeFields]) -> usize {
    f.iter().filter(|x| super::measure::is_fluid(x)).count()
}

impl LbmRun {
    /// Prepare an LBM scene: build the lattice and the backend, measure the initial state.
    pub fn open(l: &LoadedConfig, opts: &RunOptions) -> Result<Self> {
        let c = &l.config;
        let d = derive(l);
        let p = d.params.clone();
        let (lattice, names) = crate::scene::fluid::build(l, &p)?;
        let topo = lattice.topo;
        let links = link_obstacles(&topo, &lattice.flags);
        let mut b = make_backend(opts, &p, lattice, c.run.steps_per_submit)?;
        let dt = p.units.dt;
        let g = c.run.gravity;
        let gmag = if c.solvers.body_forces { (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() } else { 0.0 };
        let fields0 = b.fields()?;
        let m0 = measure(&topo, &fields0, p.units.dx, gmag);
        let n_obst = names.len();
        let sample_steps = c.run.sample_steps(dt, n_obst > 0);
        let every = |interval: f64| crate::config::RunConfig::steps_every(interval, dt);
        let summary = LbmSummary {
            solver: "lbm".into(),
            backend: b.backend().into(),
            adapter: b.adapter(),
            rheology: format!("{:?}", p.rheology.model),
            dims: topo.dims,
            nodes: topo.len(),
            unit_length: p.units.dx,
            unit_time: dt,
            h_i: m0.height,
            l_i: m0.front,
            mass_initial_kg: m0.mass,
            obstacle_peaks: names.iter().map(|n| LbmObstaclePeak { name: n.clone(), ..Default::default() }).collect(),
            ..Default::default()
        };
        b.reset_force_sums()?;
        Ok(Self {
            b,
            opts: opts.clone(),
            steps_per_submit: c.run.steps_per_submit,
            run: c.run.clone(),
            topo,
            links,
            gmag,
            m0,
            total: d.steps,
            sample_steps,
            frame_steps: every(c.run.fluid_output_interval),
            topo_steps: every(c.run.fluid_2d_interval),
            window_samples: ((c.lbm.force_window / (sample_steps as f64 * dt)).round() as usize).max(1),
            track: LbmTrack { summary: summary.clone(), windows: vec![Default::default(); n_obst], energy_min: (m0.kinetic + m0.potential, 0.0), ..Default::default() },
            last_good: fields0,
            output: c.output.clone(),
            last_m: m0,
            summary,
            names,
            p,
        })
    }

    fn series_row(&self, t: f64, m: &LbmMeasures, nf: usize) -> Vec<f64> {
        let (m0, p) = (&self.m0, &self.p);
        vec![
            t,
            m.height,
            m.front,
            m.height / m0.height,
            m.front / m0.front,
            m.mass,
            (m.mass - m0.mass) / m0.mass,
            m.max_speed,
            p.units.velocity_to_lattice(m.max_speed) / CS2.sqrt(),
            m.kinetic,
            m.potential,
            nf as f64,
            m.height_main,
            m.front_main,
            m.detached_mass,
        ]
    }

    /// The obstacle row of a sample `k` steps after the previous one (interval means of the
    /// link forces, the last step's raw force and the moving window), updating the peaks.
    fn obstacle_row(&mut self, t: f64, k: u64, fields: &[NodeFields]) -> Result<Vec<f64>> {
        let n_obst = self.names.len();
        let link_force = self.b.link_forces()?;
        let mut mean = vec![[0.0f64; 3]; n_obst];
        let mut raw = vec![0.0f64; n_obst];
        for (node, ob) in self.links.iter().enumerate() {
            if let Some(o) = ob {
                let ty = fields[node].cell_type;
                let fl = &link_force[node];
                for a in 0..3 {
                    mean[*o][a] += fl[3 + a];
                }
                if ty == 1 || ty == 2 {
                    raw[*o] += fl[0];
                }
            }
        }
        self.b.reset_force_sums()?;
        let units = &self.p.units;
        let mut row = vec![t];
        for o in 0..n_obst {
            let f = mean[o].map(|v| units.force_to_si(v) / k as f64);
            let fr = units.force_to_si(raw[o]);
            let w = &mut self.track.windows[o];
            w.push_back(f[0]);
            if w.len() > self.window_samples {
                w.pop_front();
            }
            let fw = w.iter().sum::<f64>() / w.len() as f64;
            row.extend_from_slice(&[f[0], f[1], f[2], fr, fw]);
            let pk = &mut self.track.summary.obstacle_peaks[o];
            if pk.first_contact_s.is_none() && (f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0) {
                pk.first_contact_s = Some(t);
            }
            if f[0] > pk.peak_fx_n {
                pk.peak_fx_n = f[0];
                pk.peak_t_s = t;
            }
            if fw > pk.peak_fx_window_n {
                pk.peak_fx_window_n = fw;
                pk.peak_window_t_s = t;
            }
            pk.peak_fx_raw_n = pk.peak_fx_raw_n.max(fr);
        }
        Ok(row)
    }
}

const SERIES: [&str; 15] = [
    "t_s", "H_m", "L_m", "H_over_Hi", "L_over_Li", "mass_kg", "mass_relative_change", "max_speed_m_s", "max_mach", "E_kin_J", "E_pot_J", "fluid_nodes", "H_main_m",
    "L_main_m", "detached_mass_kg",
];

impl Solver for LbmRun {
    fn solver(&self) -> &'static str {
        "lbm"
    }
    fn backend(&self) -> &'static str {
        self.b.backend()
    }
    fn dt(&self) -> f64 {
        self.p.units.dt
    }
    fn total_steps(&self) -> u64 {
        self.total
    }
    fn sample_steps(&self) -> u64 {
        self.sample_steps
    }
    fn frame_steps(&self) -> u64 {
        self.frame_steps
    }
    fn collection(&self) -> &'static str {
        "fluid.pvd"
    }
    fn series(&self) -> Vec<(&'static str, Vec<String>)> {
        let mut v = vec![("series.csv", SERIES.iter().map(|s| s.to_string()).collect())];
        if !self.names.is_empty() {
            v.push(("obstacle_force.csv", crate::output::csv::per_obstacle_columns(&self.names, &["Fx_N", "Fy_N", "Fz_N", "Fx_raw_N", "Fx_window_N"])));
        }
        v
    }
    fn advance(&mut self, steps: u64) -> Result<()> {
        self.b.advance(steps)
    }
    fn sample(&mut self, step: u64, out: &Path) -> Result<Sample> {
        let dt = self.p.units.dt;
        let t = step as f64 * dt;
        let fields = if step == 0 { self.last_good.clone() } else { self.b.fields()? };
        let m = measure(&self.topo, &fields, self.p.units.dx, self.gmag);
        if m.non_finite {
            return Err(Error::Diverged(format!("non-finite density or velocity at t = {t:.6} s (step {step})")));
        }
        let mach = self.p.units.velocity_to_lattice(m.max_speed) / CS2.sqrt();
        self.track.summary.max_mach = self.track.summary.max_mach.max(mach);
        if mach > self.p.mach_limit {
            return Err(Error::Diverged(format!(
                "Mach number {mach:.3} (speed {:.3} m/s) above lbm.mach_limit = {} at t = {t:.6} s (step {step}): lower lbm.unit_time",
                m.max_speed, self.p.mach_limit
            )));
        }
        let nf = fluid_count(&fields);
        let mut rows = vec![Some(self.series_row(t, &m, nf))];
        if !self.names.is_empty() {
            rows.push(if step > 0 { Some(self.obstacle_row(t, step - self.track.last_step, &fields)?) } else { None });
        }
        let pe0 = self.m0.potential.max(f64::MIN_POSITIVE);
        let tr = &mut self.track;
        if step > 0 {
            tr.fluid_sum += nf as f64;
            tr.samples += 1.0;
        }
        let energy = m.kinetic + m.potential;
        if energy < tr.energy_min.0 {
            tr.energy_min = (energy, t);
        } else if tr.summary.energy_growth.is_none() && energy - tr.energy_min.0 > ENERGY_GROWTH_TOLERANCE * pe0 {
            let w = format!(
                "mechanical energy grew by {:.3e} J ({:.1}% of the initial potential energy) from t = {:.3} s to t = {t:.3} s (kinetic {:.3e} J, largest speed {:.3} m/s)",
                energy - tr.energy_min.0,
                100.0 * (energy - tr.energy_min.0) / pe0,
                tr.energy_min.1,
                m.kinetic,
                m.max_speed
            );
            eprintln!("warning: {w}");
            tr.summary.energy_growth = Some(w);
        }
        if step > 0 && step / self.topo_steps != tr.last_step / self.topo_steps {
            write_topography(&out.join(format!("topography_{step:010}.csv")), &self.topo, &fields, self.p.units.dx)?;
        }
        let r = &self.p.rheology;
        let (at_min, at_max) = super::measure::pinned_shares(&fields, &self.p.units, r.tau_min, r.tau_max);
        let sm = &mut tr.summary;
        sm.pinned_tau_min_share = at_min;
        sm.pinned_tau_max_share = at_max;
        sm.max_pinned_tau_min_share = sm.max_pinned_tau_min_share.max(at_min);
        sm.max_pinned_tau_max_share = sm.max_pinned_tau_max_share.max(at_max);
        let line = format!(
            "H = {:.4} m  L = {:.4} m  mass change {:.2e}  Mach {mach:.4}  tau pinned {:.1}% min {:.1}% max",
            m.height,
            m.front,
            (m.mass - self.m0.mass) / self.m0.mass,
            100.0 * at_min,
            100.0 * at_max
        );
        tr.last_step = step;
        self.last_good = fields;
        self.last_m = m;
        Ok(Sample { t, rows, moving: m.kinetic > self.run.rest_energy_ratio * pe0, line })
    }
    fn frame(&mut self) -> Result<Frame> {
        let step = self.track.last_step;
        Ok(fluid_frame(step, step as f64 * self.p.units.dt, self.topo.dims, self.p.units.dx, &self.last_good, &self.output))
    }
    fn background_frames(&self) -> bool {
        self.output.background
    }
    fn save(&mut self, s: &mut Sections) -> Result<()> {
        s.put_json("lbm.track", &self.track)?;
        super::checkpoint::save_lattice(s, &self.b.lattice()?);
        Ok(())
    }
    fn restore(&mut self, s: &Sections) -> Result<()> {
        self.track = s.get_json("lbm.track")?;
        let lattice = super::checkpoint::restore_lattice(s, self.topo)?;
        self.b = make_backend(&self.opts, &self.p, lattice, self.steps_per_submit)?;
        self.last_good = self.b.fields()?;
        self.last_m = measure(&self.topo, &self.last_good, self.p.units.dx, self.gmag);
        Ok(())
    }
    fn write_final(&mut self, out: &Path) -> Result<()> {
        write_topography(&out.join("topography_final.csv"), &self.topo, &self.last_good, self.p.units.dx)
    }
    fn finish(&mut self, end: &RunEnd) -> Finished {
        let mut s = self.track.summary.clone();
        let (lm, m0, dx) = (&self.last_m, &self.m0, self.p.units.dx);
        let wall = end.wall_s.max(1e-9);
        s.wall_s = end.wall_s;
        s.steps = end.step;
        s.t_end = end.t_end;
        s.t_stop = end.t_stop;
        s.stopped = end.stopped.clone();
        s.mlups = self.topo.len() as f64 * end.step as f64 / wall / 1e6;
        s.mlups_fluid = if self.track.samples > 0.0 { self.track.fluid_sum / self.track.samples * end.step as f64 / wall / 1e6 } else { 0.0 };
        s.h_f = lm.height;
        s.l_f = lm.front;
        s.angle_deg = (lm.height / lm.front).atan().to_degrees();
        s.h_f_main = lm.height_main;
        s.l_f_main = lm.front_main;
        s.angle_main_deg = (lm.height_main / lm.front_main).atan().to_degrees();
        s.detached_mass_kg = lm.detached_mass;
        let topo_h = topography(&self.topo, &self.last_good, dx);
        s.slope_beta_deg = surface_slope_deg(&self.topo, &topo_h, dx, lm.front);
        s.mass_final_kg = lm.mass;
        s.mass_relative_change = (lm.mass - m0.mass) / m0.mass;
        s.stage_seconds = self.b.stage_seconds().into_iter().map(|(a, v)| (a.to_string(), v)).collect();
        let lines = vec![
            crate::run::deposit_line(s.h_i, s.h_f, s.l_f, s.angle_deg, s.t_stop),
            format!(
                "main deposit: H_f = {:.4} m  L_f = {:.4} m  angle = {:.2} deg; detached mass {:.3e} kg",
                s.h_f_main, s.l_f_main, s.angle_main_deg, s.detached_mass_kg
            ),
            format!(
                "{} steps in {:.1} s on {} ({}): {:.2} MLUPS ({:.2} fluid MLUPS); mass change {:.2e}",
                s.steps, s.wall_s, s.backend, s.adapter, s.mlups, s.mlups_fluid, s.mass_relative_change
            ),
            format!(
                "fluid nodes with tau at the clamp: {:.1}% at tau_min, {:.1}% at tau_max (largest over the samples {:.1}%, {:.1}%)",
                100.0 * s.pinned_tau_min_share,
                100.0 * s.pinned_tau_max_share,
                100.0 * s.max_pinned_tau_min_share,
                100.0 * s.max_pinned_tau_max_share
            ),
        ];
        let summary = serde_json::to_value(&s).unwrap_or_default();
        self.summary = s;
        Finished { summary, lines }
    }
}

/// Run an LBM scene into `opts.out` through the run driver; returns the summary. A run
/// that diverges writes its summary with the cause, keeps its last good output and returns
/// the error.
pub fn run(l: &LoadedConfig, opts: &RunOptions) -> Result<LbmSummary> {
    let (solver, result) = crate::run::execute(l, opts, LbmRun::open)?;
    result.map(|_| solver.summary)
}

/// `topography_*.csv`: x, y and the height of the material over each column [m].
fn write_topography(path: &std::path::Path, topo: &Topology, fields: &[NodeFields], dx: f64) -> Result<()> {
    use std::io::Write;
    let h = topography(topo, fields, dx);
    let [nx, ny, _] = topo.dims;
    crate::output::atomic::write_file(path, |w| {
        writeln!(w, "x_m,y_m,height_m")?;
        for j in 0..ny {
            for i in 0..nx {
                writeln!(w, "{:.9e},{:.9e},{:.9e}", (i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, h[i + nx * j])?;
            }
        }
        Ok(())
    })
}

/// Result of `bench` for an LBM scene.
#[derive(Debug, Clone)]
pub struct LbmBench {
    /// "cpu" or "gpu".
    pub backend: &'static str,
    /// Device.
    pub adapter: String,
    /// Nodes.
    pub nodes: usize,
    /// Fluid nodes at the start.
    pub fluid_nodes: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// MLUPS over all nodes.
    pub mlups: f64,
    /// Memory traffic of the stepping [B/s]: bytes read and written per node and step
    /// times the node updates, for the plain kernel (None for the general pass, whose
    /// traffic depends on the node types).
    pub traffic: Option<f64>,
    /// The device's copy bandwidth [B/s] (read + write; GPU path only).
    pub copy_bandwidth: Option<f64>,
    /// Seconds per pass over the timed steps.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// Time `steps` steps of the scene's initial state after 10 warm-up steps.
pub fn bench(l: &LoadedConfig, backend: Backend, steps: u64) -> Result<LbmBench> {
    let d = derive(l);
    let (lattice, _) = crate::scene::fluid::build(l, &d.params)?;
    let fluid_nodes = lattice.flags.iter().filter(|f| matches!(**f & TYPE_MASK, 1 | 2)).count();
    let opts = RunOptions::new(backend, PathBuf::new());
    let nodes = lattice.topo.len();
    let mut b = make_backend(&opts, &d.params, lattice, l.config.run.steps_per_submit)?;
    b.advance(10)?;
    b.fields()?;
    let before = b.stage_seconds();
    // the stepping alone (GPU advance waits for its last submission)
    let t = Instant::now();
    b.advance(steps)?;
    let wall_s = t.elapsed().as_secs_f64();
    let stage_seconds = b.stage_seconds().iter().zip(&before).map(|(a, z)| (a.0, a.1 - z.1)).collect();
    let mlups = nodes as f64 * steps as f64 / wall_s / 1e6;
    let plain = matches!(Features::of(&d.params).kernel(), Kernel::Plain { .. });
    // one copy of 19 populations read and written per node and step: f64 on the CPU, f32 on the GPU
    let word = if b.backend() == "cpu" { 8.0 } else { 4.0 };
    let traffic = plain.then_some(2.0 * Q as f64 * word * mlups * 1e6);
    let copy_bandwidth = if b.backend() == "gpu" {
        let ctx = GpuContext::new(opts.adapter.as_deref(), crate::gpu::context::Needs::default())?;
        Some(crate::gpu::bandwidth::copy_bandwidth(&ctx, 1 << 30, 10)?)
    } else {
        None
    };
    Ok(LbmBench { backend: b.backend(), adapter: b.adapter(), nodes, fluid_nodes, steps, wall_s, mlups, traffic, copy_bandwidth, stage_seconds })
}
