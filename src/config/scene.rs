//! `[scene]`: how the initial grains or the fluid block are made.

#[allow(unused_imports)]
use super::*;

/// Scene builders (`problemName`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SceneKind {
    /// The granular column behind a gate (`DAMBREAK`), scenes.md section 1.
    Column,
    /// Grains read from `particle_file` as they are (no settling, no gate).
    ParticleFile,
    /// LBM: a block of fluid from `block_min` to `block_max` at rest with hydrostatic
    /// density (the column of scenes.md 2, the liquid column of scenes.md 3).
    FluidBlock,
}

/// Format of a particle file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleFormat {
    /// Guess from the first line.
    Auto,
    /// This program's own file (header line `# granflow particles v1`).
    Granflow,
    /// The original code's file: count, then `index type r x y z vx vy vz wx wy wz q0..q3`.
    Original,
}

/// How the initial grains are made.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// `problemName`.
    pub kind: SceneKind,
    /// Seed of the preparation (diameters and jitter).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Grid columns along x.
    #[serde(default = "default_columns")]
    pub columns: u32,
    /// Grid rows along z.
    #[serde(default = "default_rows")]
    pub rows: u32,
    /// Grid layers along y: 1 (the default) is the quasi-two-dimensional column of
    /// scenes.md section 1, one grain between the glass walls at y = W/2 +- `jitter_y`;
    /// more fills a wide channel with `columns x layers x rows` grains at the grid
    /// spacing, centres at `(j + 0.5) spacing` in y (a three-dimensional column).
    #[serde(default = "default_layers")]
    pub layers: u32,
    /// Mean grain diameter d [m].
    #[serde(default = "default_diameter")]
    pub diameter: f64,
    /// Relative diameter spread: d uniform in [d (1 - s), d (1 + s)].
    #[serde(default = "default_spread")]
    pub diameter_spread: f64,
    /// Grid spacing = spacing_factor * (d + spread d) (1.05 in the study).
    #[serde(default = "default_spacing_factor")]
    pub spacing_factor: f64,
    /// Position of the gate (= column width L_i) [m].
    #[serde(default = "default_gate")]
    pub gate_x: f64,
    /// Half-width of the uniform random x jitter of the grid [m].
    #[serde(default = "default_jitter_x")]
    pub jitter_x: f64,
    /// Half-width of the uniform random y jitter about the cell centre [m].
    #[serde(default = "default_jitter_y")]
    pub jitter_y: f64,
    /// `demInitialRepeat`: longest settling time behind the gate [s].
    #[serde(default = "default_settle_time")]
    pub settle_max_time: f64,
    /// Settled when the kinetic energy is below this fraction of the potential energy.
    #[serde(default = "default_settle_ratio")]
    pub settle_energy_ratio: f64,
    /// `criticalRatio` used while settling (0 = same as the run).
    #[serde(default)]
    pub settle_critical_ratio: f64,
    /// Contact stiffness while the grid grains fall and first come to rest, as a fraction of
    /// `dem.linear_stiffness` (Hertz: of `dem.young_modulus`); below 1 the column then
    /// settles again at stiffer contacts up to the full stiffness, each stage until at rest
    /// (`dem::run::stiffness_ramp`). A softer contact lasts longer (linear law: t_coll ~
    /// k^-1/2, physics.md 1.2), and the step is `critical_ratio * t_coll` (1.7), so the fall
    /// takes sqrt(1 / scale) times fewer steps (the packing it gives: tests/settling.rs).
    /// 1 = off.
    #[serde(default = "one")]
    pub settle_stiffness_scale: f64,
    /// `particleFile`: grains to load instead of generating (for `column`: the settled
    /// state; for `particle_file`: the initial state).
    #[serde(default)]
    pub particle_file: Option<PathBuf>,
    /// Format of `particle_file`.
    #[serde(default = "default_format")]
    pub particle_format: ParticleFormat,
    /// `translateX/Y/Z`: shift applied to the particle file [m].
    #[serde(default)]
    pub translate: [f64; 3],
    /// `scale`: factor applied to positions and radii of the particle file.
    #[serde(default = "one")]
    pub scale: f64,
    /// Folder where settled columns are stored and found again (keyed by the preparation
    /// parameters and the seed); a relative path lies in the current working folder.
    #[serde(default = "default_prepared")]
    pub prepared_dir: PathBuf,
    /// `fluid_block`: lower corner of the fluid block [m].
    #[serde(default)]
    pub block_min: [f64; 3],
    /// `fluid_block`: upper corner of the fluid block [m] (the column: [L_i, W, H_i]).
    #[serde(default)]
    pub block_max: [f64; 3],
}

fn default_seed() -> u64 {
    1
}
fn default_columns() -> u32 {
    15
}
fn default_rows() -> u32 {
    85
}
fn default_layers() -> u32 {
    1
}
fn default_diameter() -> f64 {
    2.0e-3
}
fn default_spread() -> f64 {
    0.05
}
fn default_spacing_factor() -> f64 {
    1.05
}
fn default_gate() -> f64 {
    0.035
}
fn default_jitter_x() -> f64 {
    5.0e-5
}
fn default_jitter_y() -> f64 {
    1.0e-4
}
fn default_settle_time() -> f64 {
    1.5
}
fn default_settle_ratio() -> f64 {
    1e-7
}
fn default_format() -> ParticleFormat {
    ParticleFormat::Auto
}
fn one() -> f64 {
    1.0
}
fn default_prepared() -> PathBuf {
    PathBuf::from(".granflow-cache/prepared")
}
