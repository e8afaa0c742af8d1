//! Speed against accuracy (scenes.md section 6): read the output folders of several runs of
//! one scene at different settings, and tabulate and plot their final deposits and
//! histories against the finest setting.
//!
//! A setting is the integrator, `critical_ratio` and `corrector_iterations` for the DEM, `unit_length` and
//! `unit_time` for the LBM. Runs of one setting with different preparation seeds are
//! summarised as mean and spread (the runs are chaotic). Histories H(t)/H_i and L(t)/L_i
//! are compared with the run of the same seed at the finest setting (the most force
//! evaluations per simulated second, dt / corrector_iterations; for the LBM the smallest
//! time step): the largest absolute difference over its samples.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use serde_json::Value;

use crate::error::{Error, Result};

/// One run's output folder, read back.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// The folder.
    pub dir: PathBuf,
    /// "dem" or "lbm".
    pub solver: String,
    /// Preparation seed (0 for the LBM).
    pub seed: u64,
    /// Time step [s].
    pub dt: f64,
    /// critical_ratio (DEM) or 0.
    pub critical_ratio: f64,
    /// Corrector iterations (DEM; 1 for runs written before the key existed) or 0.
    pub corrector_iterations: u64,
    /// Integrator (DEM: "gear" for runs written before the key existed; empty for the LBM).
    pub integrator: String,
    /// Lattice spacing [m] (LBM) or 0.
    pub unit_length: f64,
    /// Initial height H_i [m].
    pub h_i: f64,
    /// Final height H_f [m].
    pub h_f: f64,
    /// Final runout L_f [m].
    pub l_f: f64,
    /// Simulated time at the end [s].
    pub t_end: f64,
    /// Stop time [s] (flow at rest), if reached.
    pub t_stop: Option<f64>,
    /// Wall-clock time of the run [s].
    pub wall_s: f64,
    /// Whether the total energy ever grew (DEM).
    pub energy_grew: bool,
    /// History: (t [s], H/H_i, L/L_i).
    pub history: Vec<(f64, f64, f64)>,
}

impl RunRecord {
    /// The setting as printed: `gear cr 0.01 x2`, `verlet cr 0.05 x1` (DEM) or
    /// `dx 1.6 mm, dt 2 us` (LBM).
    pub fn setting(&self) -> String {
        if self.solver == "lbm" {
            format!("dx {:.2} mm, dt {:.3} us", self.unit_length * 1e3, self.dt * 1e6)
        } else {
            format!("{} cr {} x{}", self.integrator, self.critical_ratio, self.corrector_iterations)
        }
    }

    /// Simulated time per force evaluation [s]: dt / corrector_iterations (DEM), dt (LBM).
    /// The finest run of a seed has the smallest.
    fn time_per_evaluation(&self) -> f64 {
        self.dt / self.corrector_iterations.max(1) as f64
    }
}

fn number(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

/// Read `summary.json` and `series.csv` of a run folder.
pub fn read_run(dir: &Path) -> Result<RunRecord> {
    let bad = |what: String| Error::Input(format!("{}: {what}", dir.display()));
    let text = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| bad(format!("summary.json: {e}")))?;
    let s: Value = serde_json::from_str(&text).map_err(|e| bad(format!("summary.json: {e}")))?;
    let need = |key: &str| number(&s, key).ok_or_else(|| bad(format!("summary.json has no number `{key}`")));
    let solver = s.get("solver").and_then(Value::as_str).unwrap_or("dem").to_string();
    let dt = if solver == "lbm" { need("unit_time")? } else { need("dt")? };
    let series = std::fs::read_to_string(dir.join("series.csv")).map_err(|e| bad(format!("series.csv: {e}")))?;
    let mut lines = series.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| bad(format!("series.csv has no column `{name}`")));
    let (ct, ch, cl) = (col("t_s")?, col("H_over_Hi")?, col("L_over_Li")?);
    let mut history = Vec::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let get = |c: usize| f.get(c).and_then(|x| x.trim().parse::<f64>().ok());
        match (get(ct), get(ch), get(cl)) {
            (Some(t), Some(h), Some(l)) => history.push((t, h, l)),
            _ => return Err(bad(format!("series.csv line {}: not three numbers in t_s, H_over_Hi, L_over_Li", k + 2))),
        }
    }
    Ok(RunRecord {
        dir: dir.to_path_buf(),
        seed: s.get("seed").and_then(Value::as_u64).unwrap_or(0),
        dt,
        critical_ratio: number(&s, "critical_ratio").unwrap_or(0.0),
        corrector_iterations: if solver == "lbm" { 0 } else { s.get("corrector_iterations").and_then(Value::as_u64).unwrap_or(1) },
        unit_length: number(&s, "unit_length").unwrap_or(0.0),
        integrator: if solver == "lbm" { String::new() } else { s.get("integrator").and_then(Value::as_str).unwrap_or("gear").to_string() },
        h_i: need("H_i")?,
        h_f: need("H_f")?,
        l_f: need("L_f")?,
        t_end: number(&s, "t_end").unwrap_or(f64::NAN),
        t_stop: number(&s, "t_stop"),
        wall_s: need("wall_s")?,
        energy_grew: s.get("energy_grew").and_then(Value::as_bool).unwrap_or(false),
        solver,
        history,
    })
}

/// Linear interpolation of a history column at time t (None outside its span).
fn at(h: &[(f64, f64, f64)], t: f64, column: usize) -> Option<f64> {
    let pick = |s: &(f64, f64, f64)| if column == 1 { s.1 } else { s.2 };
    let k = h.partition_point(|s| s.0 < t);
    if k == 0 {
        return ((h.first()?.0 - t).abs() < 1e-12).then(|| pick(&h[0]));
    }
    if k == h.len() {
        return None;
    }
    let (a, b) = (&h[k - 1], &h[k]);
    let w = (t - a.0) / (b.0 - a.0);
    Some(pick(a) * (1.0 - w) + pick(b) * w)
}

/// Largest |H/H_i| and |L/L_i| differences of `run` against `reference` over the
/// reference's samples where both exist.
pub fn history_difference(run: &RunRecord, reference: &RunRecord) -> (f64, f64) {
    let mut d = (0.0f64, 0.0f64);
    for s in &reference.history {
        if let (Some(h), Some(l)) = (at(&run.history, s.0, 1), at(&run.history, s.0, 2)) {
            d.0 = d.0.max((h - s.1).abs());
            d.1 = d.1.max((l - s.2).abs());
        }
    }
    d
}

/// Mean and half the range of a list.
fn mean_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    (mean, 0.5 * (hi - lo))
}

/// The comparison as Markdown: one row per run, then one per setting (mean +- half range
/// over seeds).
pub fn table(runs: &[RunRecord]) -> String {
    let finest = |seed: u64| {
        runs.iter()
            .filter(|r| r.seed == seed)
            .min_by(|a, b| a.time_per_evaluation().total_cmp(&b.time_per_evaluation()))
    };
    let mut out = String::new();
    out.push_str("| run | setting | seed | H_i [cm] | H_f [cm] | L_f [cm] | angle [deg] | t_end [s] | at rest | wall [s] | max dH/H_i | max dL/L_i | energy grew |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in runs {
        let reference = finest(r.seed).expect("the run itself");
        let (dh, dl) = if std::ptr::eq(reference, r) {
            ("(reference)".to_string(), "(reference)".to_string())
        } else {
            let (dh, dl) = history_difference(r, reference);
            (format!("{dh:.3}"), format!("{dl:.3}"))
        };
        let name = r.dir.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        out.push_str(&format!(
            "| {name} | {} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.3} | {} | {:.0} | {} | {} | {} |\n",
            r.setting(),
            r.seed,
            r.h_i * 100.0,
            r.h_f * 100.0,
            r.l_f * 100.0,
            (r.h_f / r.l_f).atan().to_degrees(),
            r.t_end,
            r.t_stop.map(|t| format!("{t:.3} s")).unwrap_or_else(|| "no".into()),
            r.wall_s,
            dh,
            dl,
            if r.energy_grew { "yes" } else { "no" },
        ));
    }
    let mut settings: Vec<String> = runs.iter().map(RunRecord::setting).collect();
    settings.sort();
    settings.dedup();
    out.push_str("\n| setting | runs | H_i [cm] | H_f [cm] | L_f [cm] | angle [deg] | wall per run [s] |\n");
    out.push_str("|---|---|---|---|---|---|---|\n");
    for s in settings {
        let g: Vec<&RunRecord> = runs.iter().filter(|r| r.setting() == s).collect();
        let col = |f: &dyn Fn(&RunRecord) -> f64| mean_spread(&g.iter().map(|r| f(r)).collect::<Vec<_>>());
        let (hi, _) = col(&|r| r.h_i * 100.0);
        let (hf, dhf) = col(&|r| r.h_f * 100.0);
        let (lf, dlf) = col(&|r| r.l_f * 100.0);
        let (an, dan) = col(&|r| (r.h_f / r.l_f).atan().to_degrees());
        let (w, _) = col(&|r| r.wall_s);
        out.push_str(&format!(
            "| {s} | {} | {hi:.2} | {hf:.2} +- {dhf:.2} | {lf:.2} +- {dlf:.2} | {an:.1} +- {dan:.1} | {w:.0} |\n",
            g.len()
        ));
    }
    out
}

/// Plot H(t)/H_i and L(t)/L_i of every run into an SVG or PNG file, by its extension
/// (two panels, one line per run).
pub fn plot(runs: &[RunRecord], path: &Path) -> Result<()> {
    crate::figure!(path, (1000, 800), |root| draw(&root, runs, path))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, runs: &[RunRecord], path: &Path) -> Result<()> {
    let err = crate::output::figure::drawing_error(path);
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((2, 1));
    let t_max = runs.iter().flat_map(|r| r.history.last().map(|s| s.0)).fold(0.0, f64::max).max(1e-6);
    for (k, panel) in panels.iter().enumerate() {
        let column = k + 1;
        let y_max = runs
            .iter()
            .flat_map(|r| r.history.iter().map(move |s| if column == 1 { s.1 } else { s.2 }))
            .fold(0.0, f64::max)
            .max(1e-6)
            * 1.05;
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..t_max, 0.0..y_max)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(if column == 1 { "H(t) / H_i" } else { "L(t) / L_i" })
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (i, r) in runs.iter().enumerate() {
            let color = Palette99::pick(i).stroke_width(2);
            let label = format!("{} seed {}", r.setting(), r.seed);
            chart
                .draw_series(LineSeries::new(r.history.iter().map(|s| (s.0, if column == 1 { s.1 } else { s.2 })), color))
                .map_err(|e| err(e.to_string()))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], Palette99::pick(i).stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(if column == 1 { SeriesLabelPosition::UpperRight } else { SeriesLabelPosition::LowerRight })
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
