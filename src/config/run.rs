//! `[run]`: time, stopping criteria, output and checkpoint intervals.

#[allow(unused_imports)]
use super::*;

/// Run control (`maxTime`, `maximumTimeSteps`, output intervals in simulated seconds).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// `maxTime`: simulated time after the gate opens [s] (0 = no limit).
    pub max_time: f64,
    /// `maximumTimeSteps`: stop after this many steps (0 = no limit).
    pub max_steps: u64,
    /// Gravity vector [m/s^2] (`lbFX/lbFY/lbFZ` for the LBM; the DEM uses the same).
    pub gravity: [f64; 3],
    /// `screenExpTime`: interval of the progress line [s].
    pub screen_interval: f64,
    /// `partExpTime`: interval of particle VTK files [s] (0 = only first and last).
    pub particle_output_interval: f64,
    /// `partRecycleExpTime`: interval of restart particle files [s] (0 = only the last).
    pub recycle_interval: f64,
    /// Interval of the CSV time series (H, L, energies) [s].
    pub series_interval: f64,
    /// `objectExpTime`: interval of the obstacle force series [s] (0 = series_interval).
    pub object_interval: f64,
    /// `fluidExpTime`: interval of fluid VTK image files [s] (0 = only first and last).
    pub fluid_output_interval: f64,
    /// `fluidLagrangianExpTime`: fluid nodes as points (not written by this program:
    /// must be 0).
    pub fluid_lagrangian_interval: f64,
    /// `fluidRecycleExpTime`: fluid restart files (not written by this program: must be 0).
    pub fluid_recycle_interval: f64,
    /// `fluid2DExpTime`: interval of the topographic map `topography.csv`, the height of
    /// the material (fill >= 0.5) over each (x, y) column [s] (0 = only the last).
    pub fluid_2d_interval: f64,
    /// Stop time: kinetic energy below this fraction of the initial potential energy
    /// (measured above the floor), scenes.md section 5.
    pub rest_energy_ratio: f64,
    /// End the run as soon as the flow is at rest (otherwise run to `max_time`).
    pub stop_at_rest: bool,
    /// Divergence: total energy above its running minimum by more than this fraction of
    /// the initial potential energy stops the run as unstable.
    pub energy_growth_tolerance: f64,
    /// GPU: steps encoded per queue submission.
    pub steps_per_submit: u32,
    /// Wall-clock seconds between checkpoints (`checkpoint.bin` in the run folder, for
    /// `run --resume`); 0 = only when stopped by SIGINT / SIGTERM. Checkpoints are taken at
    /// sample times (`series_interval`).
    pub checkpoint_interval: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            max_time: 2.0,
            max_steps: 0,
            gravity: [0.0, 0.0, -9.81],
            screen_interval: 0.01,
            particle_output_interval: 0.1,
            recycle_interval: 0.0,
            series_interval: 0.005,
            object_interval: 0.0,
            fluid_output_interval: 0.1,
            fluid_lagrangian_interval: 0.0,
            fluid_recycle_interval: 0.0,
            fluid_2d_interval: 0.0,
            rest_energy_ratio: 1e-6,
            stop_at_rest: false,
            energy_growth_tolerance: 0.02,
            steps_per_submit: 500,
            checkpoint_interval: 600.0,
        }
    }
}

impl RunConfig {
    /// Steps between outputs every `interval` seconds of simulated time at step `dt`
    /// (at least 1); `u64::MAX` for an interval of 0 (only the first and the last).
    pub fn steps_every(interval: f64, dt: f64) -> u64 {
        if interval > 0.0 {
            ((interval / dt).round() as u64).max(1)
        } else {
            u64::MAX
        }
    }

    /// Steps between samples of the series at step `dt`: `series_interval`, or the shorter
    /// `object_interval` when the scene has obstacles and sets one.
    pub fn sample_steps(&self, dt: f64, obstacles: bool) -> u64 {
        let interval = if self.object_interval > 0.0 && obstacles { self.series_interval.min(self.object_interval) } else { self.series_interval };
        ((interval / dt).round() as u64).max(1)
    }
}
