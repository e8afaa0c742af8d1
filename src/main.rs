//! `granflow-gpu`: command-line front end (run, check, info).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use granflow::config::{self, LoadedConfig};
use granflow::dem::run as dem_run;
use granflow::error::{Error, Result};
use granflow::lbm::run as lbm_run;
use granflow::run::{self, Backend, Finished, RunOptions};

#[derive(Parser)]
#[command(name = "granflow-gpu", version, about = "Granular flows (DEM and free-surface LBM) on the GPU with an f64 CPU reference")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// `--backend` of `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BackendChoice {
    /// A hardware GPU adapter if there is one, else the CPU path.
    Auto,
    /// WGSL compute shaders through wgpu.
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

/// Add the `--accuracy` choice to a run's summary (`accuracy`).
fn record_choice(summary: &Path, c: &granflow::sweep::accuracy::Choice) -> granflow::error::Result<()> {
    let Ok(text) = std::fs::read_to_string(summary) else { return Ok(()) };
    let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Output(format!("{}: {e}", summary.display())))?;
    if let Some(o) = v.as_object_mut() {
        o.insert("accuracy".into(), serde_json::to_value(c).unwrap_or_default());
    }
    granflow::output::summary::write(summary, &v)
}

/// The backend `choice` names; `auto` looks for a hardware adapter (matching `adapter`).
fn resolve_backend(choice: BackendChoice, adapter: &Option<String>, quiet: bool) -> Backend {
    match choice {
        BackendChoice::Gpu => {
            let adapters = granflow::gpu::context::list_adapters();
            if !quiet && !adapters.is_empty() && adapters.iter().all(|(info, _)| info.device_type == wgpu::DeviceType::Cpu) {
                eprintln!(
                    "note: the only GPU adapter is a software one ({}): it checks the shaders, and --backend cpu is about 20x faster here on the DEM column, 2-3x on a plain LBM box",
                    adapters[0].0.name
                );
            }
            Backend::Gpu
        }
        BackendChoice::Cpu => Backend::Cpu,
        BackendChoice::Auto => {
            let hardware = granflow::gpu::context::list_adapters()
                .into_iter()
                .any(|(info, _)| info.device_type != wgpu::DeviceType::Cpu && adapter.as_ref().is_none_or(|n| info.name.contains(n.as_str())));
            if !quiet && !hardware {
                eprintln!("backend: cpu (no hardware GPU adapter found; --backend gpu runs the software adapter)");
            }
            if hardware {
                Backend::Gpu
            } else {
                Backend::Cpu
            }
        }
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene and write its output folder, or continue an interrupted run.
    ///
    /// CONFIG is looked for as given, then in ./configs/, then in the bundled configs/
    /// folder (so `granflow-gpu run column.toml` runs the default column). Exit status:
    /// 0 finished, 2 usage, 3 bad config or input, 4 a file could not be read or written,
    /// 5 diverged, 6 interrupted (a checkpoint was written: `--resume`), 7 GPU unavailable
    /// or too small.
    Run {
        /// Scene config (TOML); not with --resume.
        #[arg(required_unless_present = "resume", conflicts_with = "resume")]
        config: Option<PathBuf>,
        /// Continue the interrupted run in this folder from its checkpoint (same config,
        /// backend and adapter as it started with).
        #[arg(long, value_name = "RUN_DIR", conflicts_with_all = ["out", "set", "backend", "adapter"])]
        resume: Option<PathBuf>,
        /// Solver path: `auto` takes a hardware GPU adapter when there is one, else the CPU
        /// path (a software adapter such as lavapipe is a correctness check, 10-25x slower
        /// than the CPU path on the DEM column; `--backend gpu` still picks it).
        #[arg(long, value_enum, default_value = "auto")]
        backend: BackendChoice,
        /// Output folder (new or empty; default runs/<config name>[-N]).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a config key, e.g. --set dem.critical_ratio=0.02 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Use the adapter whose name contains this text.
        #[arg(long)]
        adapter: Option<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Choose the setting for a requested accuracy, e.g. `H=0.2cm,L=0.5cm` (outputs H,
        /// L in m, cm or mm, angle in deg): the cheapest setting of a sweep of this scene
        /// whose error (against its finest setting, seed scatter included) is within every
        /// limit; applied after --set and recorded in summary.json.
        #[arg(long, value_name = "OUTPUT=ERROR,...", conflicts_with = "resume")]
        accuracy: Option<String>,
        /// The sweep to choose from (its folder or sweep.csv); default: the shipped sweep of
        /// this config in docs/sweeps/.
        #[arg(long, value_name = "SWEEP", requires = "accuracy")]
        accuracy_from: Option<PathBuf>,
    },
    /// Validate a config and print the derived quantities.
    Check {
        /// Scene config (TOML; looked for as `run` does).
        config: PathBuf,
        /// Override a config key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// List the GPU adapters found and their limits.
    Info,
    /// Compare run folders of one scene at different settings (scenes.md section 6): a
    /// Markdown table of the deposits and of the histories against the finest setting.
    Compare {
        /// Output folders of finished runs (with summary.json and series.csv).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Also plot H(t)/H_i and L(t)/L_i of every run into this file (.svg or .png).
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Run a base config over a grid of keys and seeds (SWEEP.toml: base, backend, outputs,
    /// seeds, [set], [grid], [zip]), in parallel, resumable; writes sweep.csv, sweep.md,
    /// sweep.svg.
    Sweep {
        /// The sweep file.
        sweep: PathBuf,
        /// Runs at a time, each single-threaded (default: the cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// The sweep folder (default runs/sweep-<file name>); run again to continue it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the runs (name and overrides) without running them.
        #[arg(long)]
        list: bool,
    },
    /// Time the DEM or LBM step of a scene on the chosen backends (no output written).
    Bench {
        /// Scene config (TOML; looked for as `run` does).
        config: PathBuf,
        /// Steps to time per backend.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Backends to time.
        #[arg(long, value_enum, num_args = 1.., default_values = ["cpu", "gpu"])]
        backend: Vec<Backend>,
        /// Override a config key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// DEM column: time the settled column at rest behind its closed gate (every
        /// contact of the settled packing, as in the deposit) instead of the collapse's
        /// first steps, in which most contacts open for a while.
        #[arg(long)]
        gate_closed: bool,
    },
}

fn default_out(config: &std::path::Path) -> PathBuf {
    let stem = config.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "run".into());
    let base = PathBuf::from("runs").join(&stem);
    if !base.exists() {
        return base;
    }
    (2..).map(|k| PathBuf::from("runs").join(format!("{stem}-{k}"))).find(|p| !p.exists()).unwrap()
}

/// Run the scene with the solver its config switches on.
fn run_scene(l: &LoadedConfig, opts: &RunOptions) -> Result<Finished> {
    if l.config.solvers.lbm {
        // refused before the run folder is made
        lbm_run::check_backend(&lbm_run::derive(l).params, opts.backend)?;
        run::execute(l, opts, lbm_run::LbmRun::open)?.1
    } else {
        run::execute(l, opts, dem_run::DemRun::open)?.1
    }
}

fn load(config: &std::path::Path, set: &[String]) -> Result<LoadedConfig> {
    granflow::scene::load(&config::find(config)?, set)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run { config, resume, backend, out, set, adapter, quiet, accuracy, accuracy_from } => (|| {
            let mut set = set;
            let mut choice = None;
            if let (Some(request), Some(config)) = (&accuracy, &config) {
                use granflow::sweep::accuracy;
                let limits = accuracy::parse_request(request)?;
                let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/sweeps");
                let found = granflow::config::find(config)?;
                let tables = accuracy::find_tables(&found, accuracy_from.as_deref(), &shipped)?;
                let c = match tables.as_slice() {
                    [_, ..] => {
                        // the table, or the shipped tables read together as `docs/sweeps/{a.csv,b.csv}`
                        let names: Vec<String> = tables.iter().filter_map(|(t, _)| t.file_name()).map(|n| n.to_string_lossy().to_string()).collect();
                        let label = if tables.len() == 1 { tables[0].0.clone() } else { shipped.join(format!("{{{}}}", names.join(","))) };
                        accuracy::choose(&accuracy::read_tables(&tables)?, &label, &limits)?
                    }
                    [] => {
                        // no sweep: two short runs on coarser lattices (LBM only)
                        let l0 = load(config, &set)?;
                        let plan = accuracy::probe_plan(&l0)?;
                        let main_out = out.clone().unwrap_or_else(|| default_out(config));
                        let folder = PathBuf::from(format!("{}.probe", main_out.display()));
                        if !quiet {
                            eprintln!("no sweep of {} found: probing two coarser lattices into {}", found.display(), folder.display());
                        }
                        let mut summaries = Vec::new();
                        for (dx, dt) in plan {
                            let mut s2 = set.clone();
                            s2.push(format!("lbm.unit_length={dx:e}"));
                            s2.push(format!("lbm.unit_time={dt:e}"));
                            let lp = load(config, &s2)?;
                            let o = RunOptions { backend: Backend::Cpu, out: folder.join(format!("dx={dx:e}")), adapter: None, quiet: true, resume: false, overrides: s2 };
                            run_scene(&lp, &o)?;
                            let text = std::fs::read_to_string(o.out.join("summary.json")).map_err(|e| Error::Io(format!("reading {}", o.out.display()), e))?;
                            summaries.push(serde_json::from_str::<serde_json::Value>(&text).map_err(|e| Error::Output(e.to_string()))?);
                        }
                        let probes: [serde_json::Value; 2] = [summaries[0].clone(), summaries[1].clone()];
                        accuracy::choose_from_probe(&folder, l0.config.lbm.unit_length, l0.config.lbm.unit_time, &probes, &limits)?
                    }
                };
                for line in c.lines() {
                    println!("{line}");
                }
                set.extend(c.setting.iter().map(|(k, v)| format!("{k}={v}")));
                choice = Some(c);
            }
            let (l, opts) = match (config, resume) {
                (_, Some(dir)) => {
                    let (text, config_path, opts) = run::resume_options(&dir, quiet)?;
                    (granflow::scene::load_str(&text, &config_path, &[])?, opts)
                }
                (Some(config), None) => {
                    let l = load(&config, &set)?;
                    let out = out.unwrap_or_else(|| default_out(&config));
                    let backend = resolve_backend(backend, &adapter, quiet);
                    (l, RunOptions { backend, out, adapter, quiet, resume: false, overrides: set })
                }
                (None, None) => unreachable!("clap requires a config or --resume"),
            };
            let result = run_scene(&l, &opts);
            if let Some(c) = &choice {
                record_choice(&opts.out.join("summary.json"), c)?;
            }
            let f = result?;
            println!("output: {}", opts.out.display());
            for line in f.lines {
                println!("{line}");
            }
            Ok(())
        })(),
        Cmd::Check { config, set } => (|| {
            let l = load(&config, &set)?;
            if l.config.solvers.lbm {
                println!("config: {} (valid)", l.path.display());
                for line in lbm_run::check_report(&l) {
                    println!("{line}");
                }
                return Ok(());
            }
            let (_, d) = dem_run::derive(&l)?;
            let p = &d.params;
            println!("config: {} (valid)", l.path.display());
            println!("grains: {}", d.grains);
            println!("contact model: {:?}, alpha_n = {:.4}", p.normal_law, p.alpha_n);
            println!("contact time t_coll = {:.4e} s", p.t_coll);
            println!("critical_ratio = {}  ->  dt = {:.4e} s", p.critical_ratio, p.dt);
            println!("steps: {} (run.max_time = {} s)", d.steps, l.config.run.max_time);
            println!("grid: {:?} cells of {:.3e} m", d.grid.dims, d.grid.cell_size);
            println!("estimated GPU memory: {:.2} MiB", d.gpu_bytes as f64 / 1048576.0);
            println!("{}", granflow::run::memory::host_fit_line(d.grains as u64, granflow::dem::params::host_bytes_per_grain(p.max_contacts as u32), "grains"));
            for line in dem_run::adapter_fit(d.grains, p) {
                println!("{line}");
            }
            println!("passes per step: {}", d.passes.join(", "));
            println!(
                "GPU dispatches per step: {}, and {} more in a step that rebuilds the neighbour lists (bin, list_neighbours: when a grain has moved half the skin; indirect, empty otherwise); steps_per_submit = {} steps in one compute pass per submission (the last pass of a step and the first of the next are one: verlet_kick_drift, gear_correct_predict)",
                d.dispatches, d.rebuild_dispatches, l.config.run.steps_per_submit
            );
            println!(
                "integrator: {:?}, implicit damping {} (dem.integrator, dem.implicit_damping)",
                p.integrator,
                if p.implicit_damping { "on" } else { "off" }
            );
            println!(
                "corrector: P(EC)^{k}, {k} force evaluation(s) per step (dem.corrector_iterations)",
                k = p.corrector_iterations
            );
            println!(
                "friction: {}",
                if p.static_friction { "Cundall-Strack springs (contact table on)" } else { "viscous (no contact table)" }
            );
            if let Some(path) = &d.prepared_path {
                if d.needs_settling {
                    println!("preparation: grid grains settle behind the gate first, stored as {}", path.display());
                    let sc = &l.config.scene;
                    let ramp = granflow::dem::run::stiffness_ramp(sc.settle_stiffness_scale);
                    println!(
                        "settling: at critical_ratio {} (scene.settle_critical_ratio), contact stiffness {} of the run's (scene.settle_stiffness_scale), at most {} s, until E_kin / E_pot < {:.1e}",
                        if sc.settle_critical_ratio > 0.0 { sc.settle_critical_ratio } else { l.config.dem.critical_ratio },
                        ramp.iter().map(|s| format!("{s:.3}")).collect::<Vec<_>>().join(", then "),
                        sc.settle_max_time,
                        sc.settle_energy_ratio
                    );
                } else {
                    println!("preparation: settled state loaded from {}", path.display());
                }
            }
            Ok(())
        })(),
        Cmd::Compare { runs, plot } => (|| {
            let records = runs.iter().map(|d| granflow::compare::read_run(d)).collect::<Result<Vec<_>>>()?;
            print!("{}", granflow::compare::table(&records));
            if let Some(p) = plot {
                granflow::compare::plot(&records, &p)?;
                println!("plot: {}", p.display());
            }
            Ok(())
        })(),
        Cmd::Bench { config, steps, backend, set, gate_closed } => (|| {
            let l = load(&config, &set)?;
            if l.config.solvers.lbm {
                for b in backend {
                    let r = lbm_run::bench(&l, b, steps)?;
                    println!(
                        "{:>3}: {} nodes ({} fluid), {} steps in {:.2} s: {:.2} MLUPS, {:.2} fluid MLUPS ({})",
                        r.backend,
                        r.nodes,
                        r.fluid_nodes,
                        r.steps,
                        r.wall_s,
                        r.mlups,
                        r.mlups * r.fluid_nodes as f64 / r.nodes as f64,
                        r.adapter
                    );
                    let stages: Vec<String> = r.stage_seconds.iter().map(|(n, s)| format!("{n} {:.1}", 1e6 * s / r.steps as f64)).collect();
                    println!("     us/step per pass: {}", stages.join(", "));
                    if let Some(t) = r.traffic {
                        let copy = r.copy_bandwidth.map(|c| format!(", {:.0}% of the device's copy bandwidth {:.1} GB/s", 100.0 * t / c, c / 1e9)).unwrap_or_default();
                        println!("     memory traffic of the populations: {:.1} GB/s{copy}", t / 1e9);
                    } else if let Some(c) = r.copy_bandwidth {
                        println!("     device copy bandwidth: {:.1} GB/s", c / 1e9);
                    }
                }
                return Ok(());
            }
            for b in backend {
                let r = dem_run::bench(&l, b, steps, !gate_closed)?;
                println!(
                    "{:>3}: {} grains{}, {} steps in {:.2} s: {:.1} us/step, {:.3e} particle-steps/s ({})",
                    r.backend,
                    r.grains,
                    match (r.settled, r.gate_open) {
                        (false, _) => "",
                        (true, true) => " (settled column, gate open)",
                        (true, false) => " (settled column at rest, gate closed)",
                    },
                    r.steps,
                    r.wall_s,
                    1e6 * r.wall_s / r.steps as f64,
                    r.particle_steps_per_s,
                    r.adapter
                );
                let stages: Vec<String> = r.stage_seconds.iter().map(|(n, s)| format!("{n} {:.1}", 1e6 * s / r.steps as f64)).collect();
                println!("     us/step per stage: {}", stages.join(", "));
                println!("     contact candidates rebuilt {} times in {} steps (when a grain has moved half the skin)", r.list_rebuilds, r.steps);
                let [c0, c1] = r.contacts_per_grain;
                println!("     contacts per grain: {c0:.2} at the first timed step, {c1:.2} at the last{}", if r.settled && r.gate_open { " (the gate open, the column loosens as it starts to collapse; --gate-closed times the settled packing)" } else { "" });
            }
            Ok(())
        })(),
        Cmd::Sweep { sweep, jobs, out, list } => (|| {
            use granflow::sweep::{report, runner, spec::SweepSpec};
            let (spec, base) = SweepSpec::read(&sweep)?;
            if list {
                println!("base: {}", base.display());
                // a closed pipe (`| head`) ends the listing quietly
                use std::io::Write as _;
                let mut out = std::io::stdout().lock();
                for r in spec.runs() {
                    if writeln!(out, "{}: --set {}", r.name, r.overrides.join(" --set ")).is_err() {
                        break;
                    }
                }
                return Ok(());
            }
            let stem = sweep.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("sweep-{stem}")));
            let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
            let runs = spec.runs();
            let exe = std::env::current_exe().map_err(|e| Error::Io("finding this program".into(), e))?;
            runner::run_all(&exe, &base, &runs, &out, jobs)?;
            let rows = report::rows(&out, &runs, &spec.outputs);
            let keys: Vec<String> = spec.grid.keys().chain(spec.zip.keys()).cloned().collect();
            let stats = report::stats(&spec.settings(), &rows, spec.outputs.len());
            report::write(&out, &keys, &spec.outputs, &rows, &stats, spec.stability.as_deref())?;
            // what `run --accuracy` needs to know of this sweep
            let record = granflow::sweep::accuracy::SweepRecord {
                base: base.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
                backend: spec.backend.clone(),
                keys: keys.clone(),
                outputs: spec.outputs.clone(),
                set: spec.set.iter().map(|(k, v)| (k.clone(), v.to_string())).collect(),
            };
            granflow::output::atomic::write_bytes(&out.join("sweep.json"), serde_json::to_string_pretty(&record).unwrap_or_default().as_bytes())?;
            print!("{}", std::fs::read_to_string(out.join("sweep.md")).unwrap_or_default());
            println!("\nsweep: {} (sweep.csv, sweep.md, plots as .svg and .png)", out.display());
            Ok(())
        })(),
        Cmd::Info => {
            let list = granflow::gpu::context::list_adapters();
            if list.is_empty() {
                println!("no Vulkan adapter found (install mesa-vulkan-drivers for lavapipe)");
            }
            for (info, lim) in list {
                println!("{}", granflow::gpu::context::describe(&info));
                println!(
                    "  max storage binding {} MiB, max buffer {} MiB, storage buffers per stage {}, workgroups per dim {}",
                    lim.max_storage_buffer_binding_size >> 20,
                    lim.max_buffer_size >> 20,
                    lim.max_storage_buffers_per_shader_stage,
                    lim.max_compute_workgroups_per_dimension
                );
            }
            Ok::<(), Error>(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
