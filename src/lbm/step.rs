//! One LBM step as a list of named passes (rapier's stages), and the backend interface the
//! run loop drives: the CPU reference here, the GPU driver in [`super::gpu`].

use std::time::Instant;

use super::cpu::macroscopic::{macroscopic, NodeFields};
use super::cpu::overburden::{self, overburden};
use super::cpu::stream_collide::{mark_deep, stream_collide, StreamInput};
use super::cpu::stream_collide_plain::{stream_collide_plain, stream_collide_plain_twice, PlainLattice, PlainParams, Sweep};
use super::cpu::surface_convert::surface_convert;
use super::cpu::surface_exchange::surface_exchange;
use super::cpu::surface_finalize::{surface_finalize, ReceiverCounts};
use super::cpu::surface_mark::surface_mark;
use super::features::{Features, Kernel};
use super::lattice::Q;
use super::params::LbmParams;
use super::state::Lattice;
use super::tiles::Tiles;
use crate::error::Result;

/// The passes of one step, in order. Without a free surface only `stream_collide` runs.
pub const STAGES: [&str; 4] = ["stream_collide", "surface_mark", "surface_convert", "surface_finalize"];

/// The pass that runs before `stream_collide` with a free surface: the interface mass
/// exchange, which reads the populations before `stream_collide` writes them
/// ([`surface_exchange`]). The CPU step folds it into `stream_collide`
/// ([`StreamInput::exchange`]), which reads two population copies; the per-pass comparison
/// runs it on its own.
pub const EXCHANGE: &str = "surface_exchange";

/// The pass that runs before [`STAGES`] when the rheology reads the overburden pressure
/// ([`overburden::runs`]).
pub const OVERBURDEN: &str = "overburden";

/// The passes a scene runs per step.
pub fn passes(p: &LbmParams) -> Vec<&'static str> {
    if let Kernel::Plain { .. } = Features::of(p).kernel() {
        return vec![PLAIN_STAGE];
    }
    let mut v = if overburden::runs(p) { vec![OVERBURDEN] } else { vec![] };
    if p.free_surface {
        v.push(EXCHANGE);
        v.extend(STAGES);
    } else {
        v.push(STAGES[0]);
    }
    v
}

/// What the first passes of a step wrote (per-pass comparison of the two paths).
#[derive(Debug, Clone)]
pub struct StepProbe {
    /// New post-collision populations.
    pub f_next: Vec<[f64; Q]>,
    /// New cell types (after `surface_convert`).
    pub flags_next: Vec<u32>,
    /// Mark words (after `surface_mark`; cleared by `surface_finalize`).
    pub mark: Vec<u32>,
    /// Node state.
    pub cell: Vec<super::state::CellState>,
    /// Fill and excess mass.
    pub surface: Vec<super::state::Surface>,
}

/// What the run loop needs of a solver path.
pub trait LbmBackend {
    /// Advance `steps` steps.
    fn advance(&mut self, steps: u64) -> Result<()>;
    /// The whole state as f64 (for tests, measurements and output).
    fn lattice(&mut self) -> Result<Lattice>;
    /// Output fields in SI units (the `macroscopic` pass).
    fn fields(&mut self) -> Result<Vec<NodeFields>>;
    /// The obstacle link forces of each node: last step (xyz) and the sum since the last
    /// reset (xyz) [lattice] (only this buffer is read back, not the whole state).
    fn link_forces(&mut self) -> Result<Vec<[f64; 6]>>;
    /// Zero the summed obstacle link forces (start of a new averaging interval).
    fn reset_force_sums(&mut self) -> Result<()>;
    /// "cpu" or "gpu".
    fn backend(&self) -> &'static str;
    /// Device description.
    fn adapter(&self) -> String;
    /// Seconds spent per pass so far.
    fn stage_seconds(&self) -> Vec<(&'static str, f64)>;
}

/// The f64 CPU reference path.
pub struct CpuLbm {
    /// Parameters.
    pub params: LbmParams,
    /// Current state (post-collision populations of the last step).
    pub state: Lattice,
    f_next: Vec<[f64; Q]>,
    flags_next: Vec<u32>,
    mark: Vec<std::sync::atomic::AtomicU32>,
    /// Overburden pressure of every node (empty unless the `overburden` pass runs).
    pressure: Vec<f64>,
    /// The nodes a step visits.
    tiles: Tiles,
    /// Whether the last `surface_convert` changed a node's type (else the active tiles and
    /// the type array stay as they are).
    types_changed: bool,
    /// The receiver counts `surface_finalize` keeps between steps that change no type.
    receivers: ReceiverCounts,
    /// Steps in which `surface_convert` did not run (no cell marked).
    conversions_skipped: u64,
    /// Which active nodes are deep in the material ([`mark_deep`] of the current types;
    /// empty without a free surface).
    deep: Vec<bool>,
    seconds: [f64; 6],
}

impl CpuLbm {
    /// A solver starting from `state`; with a free surface a step visits the active tiles
    /// only ([`Tiles`]).
    pub fn new(params: LbmParams, state: Lattice) -> Self {
        let dense = !params.free_surface;
        Self::with_tiles(params, state, dense)
    }

    /// A solver that visits every node in every step (the reference of the active tiles).
    pub fn dense(params: LbmParams, state: Lattice) -> Self {
        Self::with_tiles(params, state, true)
    }

    fn with_tiles(params: LbmParams, state: Lattice, dense: bool) -> Self {
        let tiles = Tiles::new(state.topo, &state.flags, dense);
        let f_next = state.f.clone();
        let flags_next = state.flags.clone();
        let mark = (0..state.flags.len()).map(|_| std::sync::atomic::AtomicU32::new(0)).collect();
        let pressure = if overburden::runs(&params) { vec![0.0; state.flags.len()] } else { Vec::new() };
        Self { params, state, f_next, flags_next, mark, pressure, tiles, types_changed: true, receivers: ReceiverCounts::default(), deep: Vec::new(), conversions_skipped: 0, seconds: [0.0; 6] }.marked_deep()
    }

    /// `self` with the deep nodes of its active tiles marked (free surface only).
    fn marked_deep(mut self) -> Self {
        if self.params.free_surface {
            self.deep = vec![false; self.state.flags.len()];
            mark_deep(&self.state.topo, &self.state.flags, self.tiles.nodes(), &mut self.deep);
        }
        self
    }

    /// Run the first `k` passes of [`STAGES`] (all that the scene runs for `k` >= 4), timed,
    /// `overburden` and `surface_exchange` first where they run (with `stream_collide`),
    /// without swapping the buffers. With `shortcuts` (the step's own, not the per-pass
    /// comparison's) `stream_collide` takes the interface mass exchange into its streaming
    /// instead ([`StreamInput::exchange`]: one walk over the neighbours instead of two, the
    /// same bits), and `surface_convert` does not run when `surface_mark` marked no cell:
    /// then no type changes, and the new types are the types already (both arrays agree
    /// on the active nodes at the start of a step, [`CpuLbm::step`]). Returns the mark words as
    /// `surface_mark` left them (before `surface_finalize` clears them) when `keep_marks`,
    /// else an empty vector.
    fn run_stages(&mut self, k: usize, keep_marks: bool, shortcuts: bool) -> Vec<u32> {
        let p = &self.params;
        let s = &mut self.state;
        let topo = s.topo;
        let mut marks = Vec::new();
        let mut timed = |i: usize, f: &mut dyn FnMut()| {
            let t = Instant::now();
            f();
            self.seconds[i] += t.elapsed().as_secs_f64();
        };
        let pressure = &mut self.pressure;
        let nodes = self.tiles.nodes();
        if k >= 1 && !pressure.is_empty() {
            timed(4, &mut || overburden(p, &topo, &s.flags, &s.surface, pressure));
        }
        let exchange = p.free_surface && shortcuts;
        if k >= 1 && p.free_surface && !exchange {
            timed(5, &mut || surface_exchange(p, &topo, &s.f, &s.flags, &s.surface, nodes, &mut s.cell));
        }
        if k >= 1 {
            let pressure = (!pressure.is_empty()).then_some(&pressure[..]);
            let mark = p.free_surface.then_some(&self.mark[..]);
            let deep = (!self.deep.is_empty()).then_some(&self.deep[..]);
            let input = StreamInput { f: &s.f, flags: &s.flags, surface: &s.surface, pressure, mark, exchange, deep };
            timed(0, &mut || stream_collide(p, &topo, &input, nodes, &mut self.f_next, &mut s.cell, &mut s.force));
        }
        if !p.free_surface {
            return marks;
        }
        let mut marked = true;
        if k >= 2 {
            timed(1, &mut || marked = surface_mark(p, &topo, &s.flags, &s.cell, nodes, &self.mark));
        }
        if keep_marks {
            marks = self.mark.iter().map(|m| m.load(std::sync::atomic::Ordering::Relaxed)).collect();
        }
        if k >= 3 && shortcuts && !marked {
            self.types_changed = false;
            self.conversions_skipped += 1;
        } else if k >= 3 {
            let mut changed = true;
            timed(2, &mut || changed = surface_convert(&topo, &s.flags, &self.mark, nodes, &mut self.flags_next, &mut self.f_next, &mut s.cell));
            self.types_changed = changed;
        }
        if k >= 4 {
            let (changed, receivers) = (self.types_changed, &mut self.receivers);
            timed(3, &mut || surface_finalize(&topo, &s.flags, &self.flags_next, &self.mark, nodes, &mut s.cell, &mut s.surface, receivers, changed));
        }
        marks
    }

    /// Run the first `k` passes of one step without swapping the buffers, and return what
    /// they wrote (the GPU driver has the same function).
    pub fn partial_step(&mut self, k: usize) -> StepProbe {
        // the types it writes do not become current: the next step counts the receivers again
        self.receivers.invalidate();
        let marks = self.run_stages(k, true, false);
        self.receivers.invalidate();
        let s = &self.state;
        let (flags_next, mark) = if self.params.free_surface {
            (self.flags_next.clone(), marks)
        } else {
            (s.flags.clone(), vec![0; s.flags.len()])
        };
        StepProbe { f_next: self.f_next.clone(), flags_next, mark, cell: s.cell.clone(), surface: s.surface.clone() }
    }

    /// The overburden pressure of every node as the last `overburden` pass wrote it (empty
    /// when the pass does not run).
    pub fn overburden_pressure(&self) -> &[f64] {
        &self.pressure
    }

    /// One step: the passes of [`STAGES`] in order, then the new state becomes current.
    ///
    /// The new types are copied over the active nodes (not swapped), so that both type
    /// arrays agree everywhere else; the active tiles then follow the material. In a step
    /// where no node changed its type both are left as they are: the copy would change
    /// nothing, and the tiles are rebuilt from the types alone.
    pub fn step(&mut self) {
        self.run_stages(STAGES.len(), false, true);
        self.make_current();
    }

    /// [`CpuLbm::step`] with every pass run as the per-pass comparison runs it (the
    /// exchange on its own, `surface_convert` in every step): the reference of the step's
    /// shortcuts (tests).
    pub fn step_every_pass(&mut self) {
        self.run_stages(STAGES.len(), false, false);
        self.make_current();
    }

    /// Steps in which `surface_convert` did not run because no cell was marked.
    pub fn conversions_skipped(&self) -> u64 {
        self.conversions_skipped
    }

    /// The new state becomes current (the end of [`CpuLbm::step`]).
    fn make_current(&mut self) {
        if self.params.free_surface && self.types_changed {
            for &n in self.tiles.nodes() {
                self.state.flags[n as usize] = self.flags_next[n as usize];
            }
            self.tiles.rebuild(&self.state.flags);
            mark_deep(&self.state.topo, &self.state.flags, self.tiles.nodes(), &mut self.deep);
        }
        std::mem::swap(&mut self.state.f, &mut self.f_next);
    }

    /// The receiver counts kept by `surface_finalize` ([`ReceiverCounts::counts`]).
    pub fn receiver_counts(&self) -> Option<&[u8]> {
        self.receivers.counts()
    }

    /// Active tiles and all tiles.
    pub fn tile_counts(&self) -> (usize, usize) {
        self.tiles.counts()
    }

    /// Active nodes.
    pub fn active_nodes(&self) -> usize {
        self.tiles.nodes().len()
    }
}

impl LbmBackend for CpuLbm {
    fn advance(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step();
        }
        Ok(())
    }
    fn lattice(&mut self) -> Result<Lattice> {
        Ok(self.state.clone())
    }
    fn fields(&mut self) -> Result<Vec<NodeFields>> {
        Ok(macroscopic(&self.params, &self.state.topo, &self.state.flags, &self.state.cell, &self.state.surface))
    }
    fn link_forces(&mut self) -> Result<Vec<[f64; 6]>> {
        Ok(self.state.force.clone())
    }
    fn reset_force_sums(&mut self) -> Result<()> {
        for f in &mut self.state.force {
            f[3] = 0.0;
            f[4] = 0.0;
            f[5] = 0.0;
        }
        Ok(())
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> String {
        crate::run::cpu_reference_name(rayon::current_num_threads(), "")
    }
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        let n = if self.params.free_surface { 4 } else { 1 };
        let mut v: Vec<(&'static str, f64)> = STAGES.iter().copied().zip(self.seconds).take(n).collect();
        // listed where it ran on its own (the per-pass comparison; `step` folds it in)
        if self.params.free_surface && self.seconds[5] > 0.0 {
            v.insert(0, (EXCHANGE, self.seconds[5]));
        }
        if !self.pressure.is_empty() {
            v.insert(0, (OVERBURDEN, self.seconds[4]));
        }
        v
    }
}

/// The CPU path of a plain scene ([`super::features::Kernel::Plain`]): one population copy,
/// `stream_collide_plain` only. The node state of [`Lattice`] is rebuilt from the
/// populations when asked for.
pub struct PlainCpuLbm {
    /// Parameters.
    pub params: LbmParams,
    /// The populations.
    pub state: PlainLattice,
    plain: PlainParams,
    flags: Vec<u32>,
    surface: Vec<super::state::Surface>,
    seconds: f64,
}

impl PlainCpuLbm {
    /// A solver starting from the post-collision populations of `lattice` (every node
    /// liquid; the caller checked [`super::features::Features::kernel`]).
    pub fn new(params: LbmParams, lattice: Lattice) -> Self {
        let plain = PlainParams { tau: params.rheology.newtonian_tau(), gravity: params.gravity };
        let state = PlainLattice::from_post_collision(lattice.topo, &lattice.f);
        Self { params, state, plain, flags: lattice.flags, surface: lattice.surface, seconds: 0.0 }
    }

    /// One step.
    pub fn step(&mut self) {
        let t = Instant::now();
        stream_collide_plain(&self.plain, &mut self.state);
        self.seconds += t.elapsed().as_secs_f64();
    }
}

impl LbmBackend for PlainCpuLbm {
    fn advance(&mut self, steps: u64) -> Result<()> {
        let mut left = steps;
        if left > 0 && !self.state.steps.is_multiple_of(2) {
            self.step();
            left -= 1;
        }
        let t = Instant::now();
        let sweep = Sweep::for_lattice(&self.state.topo);
        for _ in 0..left / 2 {
            stream_collide_plain_twice(&self.plain, &mut self.state, sweep);
        }
        self.seconds += t.elapsed().as_secs_f64();
        if left % 2 == 1 {
            self.step();
        }
        Ok(())
    }
    fn lattice(&mut self) -> Result<Lattice> {
        Ok(self.state.to_lattice(&self.plain, &self.flags, &self.surface))
    }
    fn fields(&mut self) -> Result<Vec<NodeFields>> {
        let l = self.lattice()?;
        Ok(macroscopic(&self.params, &l.topo, &l.flags, &l.cell, &l.surface))
    }
    fn link_forces(&mut self) -> Result<Vec<[f64; 6]>> {
        Ok(vec![[0.0; 6]; self.state.topo.len()])
    }
    fn reset_force_sums(&mut self) -> Result<()> {
        Ok(())
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn adapter(&self) -> String {
        crate::run::cpu_reference_name(rayon::current_num_threads(), ", plain kernel")
    }
    fn stage_seconds(&self) -> Vec<(&'static str, f64)> {
        vec![(PLAIN_STAGE, self.seconds)]
    }
}

/// The one pass of a plain step.
pub const PLAIN_STAGE: &str = "stream_collide_plain";
