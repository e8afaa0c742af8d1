//! `summary.json`: final values and cost of a run (scenes.md section 5).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The summary of a DEM run.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Summary {
    /// "dem".
    pub solver: String,
    /// "gpu" or "cpu".
    pub backend: String,
    /// Adapter or CPU description.
    pub adapter: String,
    /// Grains.
    pub grains: usize,
    /// Preparation seed.
    pub seed: u64,
    /// Initial (settled) height H_i [m].
    #[serde(rename = "H_i")]
    pub h_i: f64,
    /// Initial width L_i [m] (gate position).
    #[serde(rename = "L_i")]
    pub l_i: f64,
    /// Final maximum height H_f [m].
    #[serde(rename = "H_f")]
    pub h_f: f64,
    /// Final runout L_f [m].
    #[serde(rename = "L_f")]
    pub l_f: f64,
    /// Mean angle atan(H_f / L_f) [deg].
    pub angle_deg: f64,
    /// Slope of the free surface between 25% and 75% of L_f [deg].
    pub slope_beta_deg: Option<f64>,
    /// Time the flow came to rest [s], or null.
    pub t_stop: Option<f64>,
    /// Simulated time after the gate opened [s].
    pub t_end: f64,
    /// Steps of the main run.
    pub steps: u64,
    /// Time step [s].
    pub dt: f64,
    /// Contact time t_coll [s].
    pub t_coll: f64,
    /// critical_ratio = dt / t_coll.
    pub critical_ratio: f64,
    /// Corrector iterations per step (force evaluations per step).
    pub corrector_iterations: u32,
    /// Time integrator ("gear" or "verlet").
    pub integrator: String,
    /// Damping implicit in the update (`dem.implicit_damping`).
    pub implicit_damping: bool,
    /// Wall-clock time of the main run [s].
    pub wall_s: f64,
    /// Wall-clock time of the preparation (settling) [s], 0 when loaded.
    pub settle_wall_s: f64,
    /// Grains x steps per second of wall time.
    pub particle_steps_per_s: f64,
    /// Grains not connected to the main deposit at the end.
    pub isolated_grains: usize,
    /// Grains outside the domain at the end.
    pub grains_outside: usize,
    /// Total energy ever rose above its running minimum by more than the tolerance.
    pub energy_grew: bool,
    /// Largest rise of the total energy above its running minimum [J].
    pub max_energy_rise_j: f64,
    /// Initial potential energy [J].
    pub potential_initial_j: f64,
    /// Dissipated work: initial minus final mechanical energy [J] (elastic energy of the
    /// contacts neglected).
    pub dissipated_j: f64,
    /// Peak obstacle force x component [N] and its time [s], per obstacle.
    pub obstacle_peaks: Vec<ObstaclePeak>,
    /// Wall seconds per stage.
    pub stage_seconds: Vec<(String, f64)>,
    /// Rebuilds of the contact candidates (the CPU's pair list, the GPU's neighbour lists),
    /// each when a grain had moved half the skin, over the whole run (a resume carries the
    /// count on; on the GPU it rebuilds once more where it resumes).
    #[serde(default)]
    pub list_rebuilds: u64,
    /// Why the run stopped early, if it did ("diverged: ...").
    pub stopped: Option<String>,
}

/// First contact and peak force on one obstacle.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct ObstaclePeak {
    /// Obstacle name.
    pub name: String,
    /// First time with a non-zero force [s].
    pub first_contact_s: Option<f64>,
    /// Largest F_x [N].
    pub peak_fx_n: f64,
    /// Time of the peak [s].
    pub peak_t_s: f64,
}

/// Write the summary atomically.
pub fn write<S: Serialize>(path: &std::path::Path, s: &S) -> Result<()> {
    let text = serde_json::to_string_pretty(s).map_err(|e| Error::Output(e.to_string()))?;
    super::atomic::write_bytes(path, text.as_bytes())
}
