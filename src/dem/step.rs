//! The DEM step as a list of named stages, and the backend interface shared by the CPU
//! reference and the GPU driver.

use std::time::Instant;

use super::cpu::{
    gear_correct::gear_correct, gear_predict::gear_predict, verlet_drift::verlet_drift,
    verlet_kick::verlet_kick,
};
use crate::config::Integrator;
use super::geometry::Geometry;
use super::cpu::neighbours::PairList;
use super::cpu::pairs::{contacts_from_pairs, pair_forces, GatherScratch, PairResults};
use super::cpu::sort_grains::{in_input_order, in_slot_order, sort_grains, GrainOrder, SortScratch};
use super::grid::{CellBins, Grid};
use super::params::DemParams;
use super::state::{ContactTable, GrainForces, Grains};
use crate::error::Result;

/// The stages of one DEM step, in order (the rolling moment is part of `contacts`, only
/// when c > 0). With `dem.corrector_iterations = k` the last three (bin, contacts, gear_correct) run
/// k times: P(EC)^k. Every evaluation reads the springs of the step's start, and only the
/// last one's become the next step's.
pub const STAGES: [&str; 4] = ["gear_predict", "bin", "contacts", "gear_correct"];

/// The stages of a velocity Verlet step (`dem.integrator = "verlet"`): drift, forces, kick.
pub const VERLET_STAGES: [&str; 4] = ["verlet_drift", "bin", "contacts", "verlet_kick"];

/// The stage names of a step with this integrator.
pub fn stages(integrator: Integrator) -> [&'static str; 4] {
    match integrator {
        Integrator::Gear => STAGES,
        Integrator::Verlet => VERLET_STAGES,
    }
}

/// Skin of the CPU neighbour list, in largest grain diameters.
pub const NEIGHBOUR_SKIN: f64 = 0.1;

/// State and forces read back for output and measurement.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Grains (f64; from the GPU: hi + lo positions summed in f64).
    pub grains: Grains,
    /// Forces of the last step's force evaluation.
    pub forces: GrainForces,
}

/// A DEM solver: the CPU reference or the GPU driver.
pub trait DemBackend {
    /// "cpu" or "gpu".
    fn backend(&self) -> &'static str;
    /// Device description (adapter name, or the CPU thread count).
    fn adapter(&self) -> String;
    /// Advance `steps` steps.
    fn advance(&mut self, steps: u64) -> Result<()>;
    /// Read the state back.
    fn snapshot(&mut self) -> Result<Snapshot>;
    /// Replace the walls and obstacles (e.g. the gate opens).
    fn set_geometry(&mut self, geom: &Geometry) -> Result<()>;
    /// Seconds spent per stage so far.
    fn stage_seconds(&self) -> Vec<(&'static str, f64)>;
    /// Rebuilds of the contact candidates so far (the CPU's pair list, the GPU's neighbour
    /// lists): each when a grain had moved half the skin.
    fn list_rebuilds(&mut self) -> Result<u64>;
    /// Put the state a resumed run needs into a checkpoint (`dem::checkpoint`).
    fn save(&mut self, s: &mut crate::run::checkpoint::Sections) -> Result<()>;
    /// Take the state from a checkpoint of the same scene and backend.
    fn restore(&mut self, s: &crate::run::checkpoint::Sections) -> Result<()>;
}

/// The CPU reference solver (f64, threads from rayon).
pub struct CpuDem {
    /// Model constants.
    pub params: DemParams,
    /// Walls and obstacles.
    pub geom: Geometry,
    /// Binning grid.
    pub grid: Grid,
    /// Grain state, in the slots of `order` (the input's order until the first sort).
    pub grains: Grains,
    /// Forces of the last evaluation.
    pub forces: GrainForces,
    /// Cell bins of the GPU's `bin` pass (for the comparisons of `tests/gpu_vs_cpu.rs`; the
    /// CPU step finds contacts through `pairs`).
    pub bins: CellBins,
    /// Contact tables (ping-pong: read [0], write [1]).
    pub tables: [ContactTable; 2],
    /// Pair list with a skin and the pairs' springs (rebuilt in the `bin` stage when a
    /// grain has moved half the skin); `tables` then hold the springs of walls and
    /// obstacles only.
    pub pairs: PairList,
    /// Results of the pair evaluations of the last `contacts` stage.
    pub pair_results: PairResults,
    /// Scratch of the serial gather.
    pub gather: GatherScratch,
    /// The input's index of the grain in each slot, and when the grains were last sorted by
    /// cell (`dem.sort_interval`, `cpu::sort_grains`).
    pub order: GrainOrder,
    /// Steps taken so far.
    pub steps: u64,
    sort_scratch: SortScratch,
    times: [f64; 4],
    /// The team's shares of the work, kept from one `team::advance` to the next.
    pub(crate) team_balance: Option<super::cpu::team::Balance>,
}

impl CpuDem {
    /// A solver over `grains` (their scaled derivatives are brought to `params.dt`).
    pub fn new(params: DemParams, geom: Geometry, grid: Grid, mut grains: Grains) -> Self {
        grains.set_dt(params.dt);
        let n = grains.len();
        let (_, r_max) = grains.radius_range();
        let size = [0, 1, 2].map(|a| grid.cell_size * grid.dims[a] as f64);
        let pairs = PairList::new(NEIGHBOUR_SKIN * 2.0 * r_max, size, r_max, n);
        let mc = if params.static_friction { params.max_contacts } else { 0 };
        Self {
            forces: GrainForces::new(n),
            bins: CellBins::default(),
            tables: [ContactTable::new(n, mc), ContactTable::new(n, mc)],
            pairs,
            pair_results: PairResults::default(),
            gather: GatherScratch::default(),
            order: GrainOrder::default(),
            steps: 0,
            sort_scratch: SortScratch::default(),
            params,
            geom,
            grid,
            grains,
            times: [0.0; 4],
            team_balance: None,
        }
    }

    /// One step: the stages of [`STAGES`] in order, the evaluate-correct part
    /// `corrector_iterations` times; with Verlet those of [`VERLET_STAGES`], once; with
    /// subnormal values flushed to zero (`subnormals::FlushToZero`).
    pub fn step(&mut self) {
        // on the thread that steps, as on each thread of the team (`team::advance`): the
        // grains at rest keep no subnormal values (`crate::subnormals`)
        let _flush = crate::subnormals::FlushToZero::new();
        let mut t = Instant::now();
        let mut lap = |k: usize, times: &mut [f64; 4]| {
            let now = Instant::now();
            times[k] += (now - t).as_secs_f64();
            t = now;
        };
        let verlet = self.params.integrator == Integrator::Verlet;
        if verlet {
            verlet_drift(&mut self.grains);
        } else {
            gear_predict(&mut self.grains);
        }
        lap(0, &mut self.times);
        self.sort_if_due(self.steps);
        let k = if verlet { 1 } else { self.params.corrector_iterations.max(1) };
        for _ in 0..k {
            self.evaluate(&mut lap);
            if verlet {
                verlet_kick(&self.params, &mut self.grains, &self.forces);
            } else {
                gear_correct(&self.params, &mut self.grains, &self.forces);
            }
            lap(3, &mut self.times);
        }
        self.tables.swap(0, 1);
        self.pairs.springs.swap(0, 1);
        self.steps += 1;
    }

    /// `sort_grains` at step `step` (the steps taken before it) where the step's pair list
    /// is stale and a sort is due (`dem.sort_interval` steps since the last): the grains
    /// renumbered by cell, the list told how, so that the build that follows carries the
    /// springs over. Returns whether it sorted. The team of threads calls it where the
    /// serial step does (thread 0, after the predictor or drift), so both sort at the same
    /// steps.
    pub fn sort_if_due(&mut self, step: u64) -> bool {
        if !self.order.due(step, self.params.sort_interval) || !self.pairs.stale(&self.grains) {
            return false;
        }
        let grid = self.pairs.grid;
        let prev = sort_grains(&grid, &mut self.grains, &mut self.forces, &mut self.tables, &mut self.order, step, &mut self.sort_scratch);
        self.pairs.renumber(prev);
        true
    }

    /// The grains and their last forces in the input's order (each grain where the scene or
    /// the particle file put it), whatever the slots' order.
    pub fn grains_in_input_order(&self) -> (Grains, GrainForces) {
        let (g, f, o) = (&self.grains, &self.forces, &self.order);
        if o.is_identity() {
            return (g.clone(), f.clone());
        }
        let n = g.len();
        let grains = Grains {
            radius: in_input_order(&g.radius, 1, o),
            mass: in_input_order(&g.mass, 1, o),
            inertia: in_input_order(&g.inertia, 1, o),
            x: in_input_order(&g.x, 1, o),
            w: in_input_order(&g.w, 1, o),
            dt: g.dt,
        };
        let per = |len: usize| len.checked_div(n).unwrap_or(0);
        let forces = GrainForces {
            force: in_input_order(&f.force, per(f.force.len()), o),
            torque: in_input_order(&f.torque, per(f.torque.len()), o),
            damping: in_input_order(&f.damping, per(f.damping.len()), o),
            contacts: in_input_order(&f.contacts, per(f.contacts.len()), o),
            overflow: in_input_order(&f.overflow, per(f.overflow.len()), o),
            obstacle_force: in_input_order(&f.obstacle_force, per(f.obstacle_force.len()), o),
        };
        (grains, forces)
    }

    /// The force stages (bin, contacts) from the current state. `bin` rebuilds the pair
    /// list only when it is stale; `contacts` evaluates each pair once and gathers.
    fn evaluate(&mut self, lap: &mut impl FnMut(usize, &mut [f64; 4])) {
        self.pairs.update(&self.params, &self.grains, &self.geom.walls);
        lap(1, &mut self.times);
        pair_forces(&self.params, &self.grains, &mut self.pairs, &mut self.pair_results);
        let [t_in, t_out] = &mut self.tables;
        contacts_from_pairs(&self.params, &self.geom, &self.grains, &self.pairs, &self.pair_results, t_in, t_out, &mut self.forces, &mut self.gather);
        lap(2, &mut self.times);
    }

    /// Threads a step uses: the pool's (`RAYON_NUM_THREADS`) from `cpu::TEAM_MIN` grains, else 1.
    pub fn threads(&self) -> usize {
        if self.grains.len() >= super::cpu::TEAM_MIN {
            rayon::current_num_threads()
        } else {
            1
        }
    }

    /// Add seconds per stage measured outside `step` (the team's thread 0).
    pub fn add_stage_seconds(&mut self, s: &[f64; 4]) {
        for (t, v) in self.times.iter_mut().zip(s) {
            *t += v;
        }
    }

}

/// The forces and contact counts of `grains` as they stand, from one evaluation of the
/// CPU reference with no contact history (what the first step of a run starts from):
/// what the frame at t = 0 shows.
pub fn first_forces(params: &DemParams, geom: &Geometry, grid: Grid, grains: &Grains) -> GrainForces {
    let mut d = CpuDem::new(params.clone(), geom.clone(), grid, grains.clone());
    d.evaluate(&mut |_, _| {});
    d.forces
}

impl DemBackend for CpuDem {
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> String {
        let threads = self.threads();
        let how = if threads < 2 { "" } else if self.grains.len() < super::cpu::PARALLEL_MIN { " in lockstep" } else { " (pool)" };
        crate::run::cpu_reference_name(threads, how)
    }
    fn advance(&mut self, steps: u64) -> Result<()> {
        let n = self.grains.len();
        let threads = self.threads();
        if threads >= 2 && n < super::cpu::PARALLEL_MIN {
            super::cpu::team::advance(self, steps, threads);
            return Ok(());
        }
        // on a worker of the thread pool, so that the parallel stages of each step fork and
        // join there instead of waking the pool from outside twice per stage
        rayon::scope(|_| {
            for _ in 0..steps {
                self.step();
            }
        });
        Ok(())
    }
    fn snapshot(&mut self) -> Result<Snapshot> {
        let (grains, forces) = self.grains_in_input_order();
        Ok(Snapshot { grains, forces })
    }
    fn set_geometry(&mut self, geom: &Geometry) -> Result<()> {
        self.geom = geom.clone();
        // the list's near walls were those of the old geometry
        self.pairs.built_at.clear();
        Ok(())
    }
    fn list_rebuilds(&mut self) -> Result<u64> {
        Ok(self.pairs.builds)
    }
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        stages(self.params.integrator).iter().copied().zip(self.times).collect()
    }
    fn save(&mut self, s: &mut crate::run::checkpoint::Sections) -> Result<()> {
        // in the slots' order, with the order itself: a resumed run goes on in the same slots
        super::checkpoint::save_grains(s, &self.grains);
        super::checkpoint::save_table(s, &self.tables[0]);
        self.pairs.save(s);
        super::checkpoint::save_order(s, &self.order, self.steps, self.grains.len());
        Ok(())
    }
    fn restore(&mut self, s: &crate::run::checkpoint::Sections) -> Result<()> {
        let n = self.grains.len();
        let (order, steps) = super::checkpoint::restore_order(s, n)?;
        // this solver's grains are the scene's, in the input's order: put them in the slots
        // the checkpoint's values are in
        let g = &mut self.grains;
        g.radius = in_slot_order(&g.radius, 1, &order);
        g.mass = in_slot_order(&g.mass, 1, &order);
        g.inertia = in_slot_order(&g.inertia, 1, &order);
        self.order = order;
        self.steps = steps;
        super::checkpoint::restore_grains(s, &mut self.grains)?;
        self.tables[0] = super::checkpoint::restore_table(s, self.tables[0].slots.len())?;
        self.pairs.restore(s, &self.params, &self.grains, &self.geom.walls)
    }
}
