//! `granflow-gpu sweep SWEEP.toml`: a base config, a grid of config keys crossed with a
//! list of seeds, run as separate processes in parallel (each single-threaded), resumable
//! (a finished run is skipped, an interrupted one continued with `run --resume`), then
//! summarised: `sweep.csv` (one row per run), `sweep.md` (per setting: mean and spread over
//! seeds, error against the finest setting with the finest setting's seed scatter as the
//! noise floor), `sweep.svg`/`.png` (error against wall time), `sweep_outputs.svg`/`.png`
//! (each output against the first swept key) and, with `stability = KEY`, the stability
//! map (`stability.svg`/`.png`).
//!
//! - [`spec`]: the sweep file and the runs it names;
//! - [`runner`]: the parallel runs and their progress;
//! - [`report`]: the tables and the plots;
//! - [`stability`]: the largest stable value of a key per setting of the others (the map);
//! - [`accuracy`]: `run --accuracy`, the cheapest setting of a sweep within a request.

pub mod accuracy;
pub mod report;
pub mod runner;
pub mod spec;
pub mod stability;
