//! The sweep's tables and plot, from the run folders' `summary.json`:
//! - `sweep.csv`: one row per run (setting, seed, status, wall time, steps, outputs);
//! - `sweep.md`: per setting, the mean and half range of each output over the seeds, the
//!   wall time, and the error of the mean against the finest setting (the one with the
//!   most steps per simulated second); an error within the finest setting's own seed
//!   scatter (half range) is "not distinguishable";
//! - `sweep.svg` and `sweep.png`: the error of the first output against the mean wall
//!   time per setting;
//! - `sweep_outputs.svg` and `.png`: each output (mean and seed half range) against the
//!   first key.

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::Value;

use super::spec::{setting_label, value_text, Setting, SweepRun};
use crate::error::Result;
use crate::output::figure::drawing_error;

/// How one run of a sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It ran to its end.
    Finished,
    /// It stopped early (a divergence): the cause from its summary.
    Stopped(String),
    /// The config checks refused its setting (stability sweeps): not started.
    Refused(String),
    /// It ended before writing a summary: the error its log ends with.
    Failed(String),
    /// No summary and no error (not run yet, or killed).
    Missing,
}

impl RunStatus {
    /// Whether the run says its setting is not stable: stopped, refused or failed.
    pub fn unstable(&self) -> bool {
        matches!(self, RunStatus::Stopped(_) | RunStatus::Refused(_) | RunStatus::Failed(_))
    }
}

impl std::fmt::Display for RunStatus {
    /// As `sweep.csv` and `sweep.md` give it: `finished`, `stopped: WHY`, `refused: WHY`,
    /// `failed: WHY`, `missing`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunStatus::Finished => write!(f, "finished"),
            RunStatus::Stopped(why) => write!(f, "stopped: {why}"),
            RunStatus::Refused(why) => write!(f, "refused: {why}"),
            RunStatus::Failed(why) => write!(f, "failed: {why}"),
            RunStatus::Missing => write!(f, "missing"),
        }
    }
}

/// One run's numbers.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// The run.
    pub run: SweepRun,
    /// How it ended.
    pub status: RunStatus,
    /// Wall time [s].
    pub wall_s: f64,
    /// Steps per simulated second (the step's fineness).
    pub steps_per_s: f64,
    /// Steps run (of a stopped run: to its last good sample).
    pub steps: f64,
    /// The outputs (NaN where absent, e.g. t_stop of a run that never came to rest).
    pub values: Vec<f64>,
}

/// Per setting: the runs' statistics.
#[derive(Debug, Clone)]
pub struct SettingStats {
    /// The setting.
    pub setting: Setting,
    /// Runs with a finished summary.
    pub runs: usize,
    /// Mean of each output over the runs.
    pub mean: Vec<f64>,
    /// Half range of each output over the runs (the seed scatter).
    pub spread: Vec<f64>,
    /// Mean wall time [s].
    pub wall_s: f64,
    /// Mean steps per simulated second.
    pub steps_per_s: f64,
}

/// Read the rows of every run.
pub fn rows(out: &Path, runs: &[SweepRun], outputs: &[String]) -> Vec<RunRow> {
    runs.iter()
        .map(|r| {
            let text = std::fs::read_to_string(out.join("runs").join(&r.name).join("summary.json")).ok();
            let s: Option<Value> = text.and_then(|t| serde_json::from_str(&t).ok());
            let num = |key: &str| s.as_ref().and_then(|s| s.get(key)).and_then(Value::as_f64).unwrap_or(f64::NAN);
            let status = match (&s, &r.refused) {
                (_, Some(why)) => RunStatus::Refused(why.clone()),
                (None, None) => failure(out, &r.name).map(RunStatus::Failed).unwrap_or(RunStatus::Missing),
                (Some(v), None) => match v.get("stopped").and_then(Value::as_str) {
                    Some(why) => RunStatus::Stopped(why.to_string()),
                    None => RunStatus::Finished,
                },
            };
            let (steps, t_end) = (num("steps"), num("t_end"));
            RunRow { run: r.clone(), status, wall_s: num("wall_s"), steps_per_s: steps / t_end, steps, values: outputs.iter().map(|k| num(k)).collect() }
        })
        .collect()
}

/// The error a run's log (`runs/NAME.log`) reports, for a run that ended without a
/// summary (e.g. its prepared state was refused).
fn failure(out: &Path, name: &str) -> Option<String> {
    let log = std::fs::read_to_string(out.join("runs").join(format!("{name}.log"))).ok()?;
    log.lines().rev().find_map(|l| l.strip_prefix("error: ")).map(str::to_string)
}

/// Statistics per setting over its finished runs, in the order of the settings.
pub fn stats(settings: &[Setting], rows: &[RunRow], outputs: usize) -> Vec<SettingStats> {
    settings
        .iter()
        .map(|s| {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| &r.run.setting == s && r.status == RunStatus::Finished).collect();
            let n = mine.len();
            let col = |f: &dyn Fn(&RunRow) -> f64| -> Vec<f64> { mine.iter().map(|r| f(r)).filter(|v| v.is_finite()).collect() };
            let mean_of = |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
            let mut mean = Vec::new();
            let mut spread = Vec::new();
            for k in 0..outputs {
                let v = col(&|r| r.values[k]);
                mean.push(mean_of(&v));
                let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
                spread.push(if v.is_empty() { f64::NAN } else { 0.5 * (hi - lo) });
            }
            SettingStats { setting: s.clone(), runs: n, mean, spread, wall_s: mean_of(&col(&|r| r.wall_s)), steps_per_s: mean_of(&col(&|r| r.steps_per_s)) }
        })
        .collect()
}

/// The finest setting: the most steps per simulated second among those with runs; of
/// equally fine ones the first in the sweep's order (with the grid key `backend` =
/// ["cpu", "gpu"], the f64 CPU path is the reference).
pub fn finest(stats: &[SettingStats]) -> Option<usize> {
    (0..stats.len()).filter(|&k| stats[k].runs > 0).fold(None, |best: Option<usize>, k| match best {
        Some(b) if stats[k].steps_per_s <= stats[b].steps_per_s => Some(b),
        _ => Some(k),
    })
}

/// Write `sweep.csv`, `sweep.md` and the plots (SVG and PNG) into `out`.
/// With `stability` (a swept key), `sweep.md` gains its stability table and the map is
/// plotted as `stability.svg` / `.png` ([`super::stability`]).
pub fn write(out: &Path, keys: &[String], outputs: &[String], rows: &[RunRow], stats: &[SettingStats], stability: Option<&str>) -> Result<()> {
    let mut csv = String::new();
    let _ = writeln!(csv, "run,{},seed,status,wall_s,steps_per_simulated_s,{}", keys.join(","), outputs.join(","));
    for r in rows {
        let vals: Vec<String> = r.run.setting.iter().map(|(_, v)| super::spec::value_text(v).trim_matches('"').to_string()).collect();
        let outs: Vec<String> = r.values.iter().map(|v| format!("{v:.6e}")).collect();
        let status = r.status.to_string().replace(',', ";").replace('\n', " ");
        let _ = writeln!(csv, "{},{},{},{},{:.3},{:.6e},{}", r.run.name, vals.join(","), r.run.seed.map(|s| s.to_string()).unwrap_or_default(), status, r.wall_s, r.steps_per_s, outs.join(","));
    }
    crate::output::atomic::write_bytes(&out.join("sweep.csv"), csv.as_bytes())?;

    let reference = finest(stats);
    let mut md = String::from("# Sweep\n\n");
    if let Some(f) = reference {
        let _ = writeln!(md, "Finest setting (most steps per simulated second): `{}`. Errors are |mean - mean of the finest|; \"n.d.\" (not distinguishable) where the error is within the finest setting's seed scatter (half range over its seeds).\n", setting_label(&stats[f].setting));
    }
    let head: Vec<String> = outputs.iter().map(|o| format!("{o} (mean ± half range) | error {o}")).collect();
    let _ = writeln!(md, "| setting | runs | wall [s] | {} |", head.join(" | "));
    let _ = writeln!(md, "|---|---|---|{}", "---|---|".repeat(outputs.len()));
    for s in stats {
        let mut cells = Vec::new();
        for k in 0..outputs.len() {
            cells.push(format!("{:.4} ± {:.4}", s.mean[k], s.spread[k]));
            cells.push(match reference {
                Some(f) if stats[f].runs > 0 => {
                    let e = (s.mean[k] - stats[f].mean[k]).abs();
                    if !e.is_finite() {
                        "-".into()
                    } else if e <= stats[f].spread[k] {
                        format!("{e:.4} n.d.")
                    } else {
                        format!("{e:.4}")
                    }
                }
                _ => "-".into(),
            });
        }
        let _ = writeln!(md, "| `{}` | {} | {:.1} | {} |", setting_label(&s.setting), s.runs, s.wall_s, cells.join(" | "));
    }
    md.push_str(&richardson_section(stats, outputs));
    let stopped: Vec<&RunRow> = rows.iter().filter(|r| r.status != RunStatus::Finished).collect();
    if !stopped.is_empty() {
        let _ = writeln!(md, "\nRuns that did not finish:\n");
        for r in stopped {
            let _ = writeln!(md, "- `{}`: {}", r.run.name, r.status);
        }
    }
    let limits = stability.map(|key| (key, super::stability::limits(key, rows)));
    if let Some((key, l)) = &limits {
        md.push_str(&super::stability::section(key, l));
    }
    crate::output::atomic::write_bytes(&out.join("sweep.md"), md.as_bytes())?;
    for ext in ["svg", "png"] {
        if let Some((key, l)) = &limits {
            let path = out.join(format!("stability.{ext}"));
            crate::figure!(&path, (900, 600), |root| super::stability::plot(&root, &path, key, l))?;
        }
        if let (Some(f), Some(first)) = (reference, outputs.first()) {
            let path = out.join(format!("sweep.{ext}"));
            crate::figure!(&path, (900, 600), |root| plot(&root, &path, first, stats, f))?;
        }
        if let Some(key) = keys.first() {
            let path = out.join(format!("sweep_outputs.{ext}"));
            crate::figure!(&path, (900, 300 * outputs.len().max(1) as u32), |root| plot_outputs(&root, &path, key, outputs, stats))?;
        }
    }
    Ok(())
}

/// Each output (mean with its seed half range as an error bar) against the first swept
/// key, one panel per output; where that key is not a number (`backend`, `dem.integrator`)
/// the settings stand side by side, each labelled with its values.
fn plot_outputs<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, path: &Path, key: &str, outputs: &[String], stats: &[SettingStats]) -> Result<()> {
    let err = drawing_error(path);
    let number = |s: &SettingStats| s.setting.iter().find(|(k, _)| k == key).and_then(|(_, v)| v.as_float().or(v.as_integer().map(|i| i as f64)));
    let categorical = stats.iter().any(|s| number(s).is_none());
    let index = |s: &SettingStats| stats.iter().position(|t| std::ptr::eq(t, s)).map(|i| i as f64);
    let x_of = |s: &SettingStats| if categorical { index(s) } else { number(s) };
    let mut labels: Vec<String> = stats.iter().map(|s| s.setting.iter().map(|(_, v)| value_text(v).trim_matches('"').to_string()).collect::<Vec<_>>().join(" ")).collect();
    // values too long to stand side by side (arrays) become the settings' numbers in sweep.md
    let numbered = labels.iter().any(|l| l.len() > 90 / labels.len().max(1));
    if numbered {
        labels = (1..=labels.len()).map(|k| format!("#{k}")).collect();
    }
    let label_at = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
            labels[i as usize].clone()
        } else {
            String::new()
        }
    };
    let xs: Vec<f64> = stats.iter().filter_map(x_of).collect();
    if xs.is_empty() {
        return Ok(());
    }
    let (x_lo, x_hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let pad = if categorical { 0.5 } else { 0.1 * (x_hi - x_lo).max(x_hi.abs() * 0.1).max(1e-12) };
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (k, panel) in root.split_evenly((outputs.len().max(1), 1)).iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = stats.iter().filter(|s| s.runs > 0).filter_map(|s| x_of(s).map(|x| (x, s.mean[k], s.spread[k]))).filter(|p| p.1.is_finite()).collect();
        if pts.is_empty() {
            continue;
        }
        let lo = pts.iter().map(|p| p.1 - p.2.max(0.0)).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|p| p.1 + p.2.max(0.0)).fold(f64::NEG_INFINITY, f64::max);
        let m = 0.1 * (hi - lo).max(hi.abs() * 0.05).max(1e-12);
        let mut chart = ChartBuilder::on(panel).margin(12).x_label_area_size(36).y_label_area_size(60).build_cartesian_2d((x_lo - pad)..(x_hi + pad), (lo - m)..(hi + m)).map_err(|e| err(e.to_string()))?;
        // small values (a mass change of 1e-7) in exponent form
        let tiny = hi.abs().max(lo.abs()) < 1e-3;
        let y_label = |y: &f64| if tiny { format!("{y:.2e}") } else { format!("{y}") };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(if numbered { "setting (its row in sweep.md)" } else if categorical { "setting" } else { key }).y_desc(outputs[k].as_str());
        if tiny {
            mesh.y_label_formatter(&y_label);
        }
        if categorical {
            mesh.x_labels(labels.len()).x_label_formatter(&label_at);
        }
        mesh.draw().map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(pts.iter().map(|&(x, y, d)| ErrorBar::new_vertical(x, y - d.max(0.0), y, y + d.max(0.0), BLUE.filled(), 8)))
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Richardson extrapolation of `f` under refinement `h` (three levels, coarse to fine, any
/// ratios): f(h) = f_0 + C h^p with the observed order p found by bisection on
/// (f_1 - f_2) / (f_2 - f_3) = (h_1^p - h_2^p) / (h_2^p - h_3^p). Returns (f_0, p), or None
/// why not: the values oscillate or stand still, or their differences do not shrink the
/// way any order in (0.05, 8) would make them.
pub fn richardson(h: [f64; 3], f: [f64; 3]) -> std::result::Result<(f64, f64), &'static str> {
    let (d1, d2) = (f[0] - f[1], f[1] - f[2]);
    if !(h[0] > h[1] && h[1] > h[2]) {
        return Err("the lattices are not three refinements");
    }
    if d2 == 0.0 || d1 == 0.0 {
        return Err("two lattices give the same value");
    }
    if d1.signum() != d2.signum() {
        return Err("the values oscillate under refinement");
    }
    let want = d1 / d2;
    let g = |p: f64| (h[0].powf(p) - h[1].powf(p)) / (h[1].powf(p) - h[2].powf(p)) - want;
    let (mut lo, mut hi) = (0.05, 8.0);
    if g(lo).signum() == g(hi).signum() {
        return Err("the differences do not shrink under refinement (no order in 0.05-8)");
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == g(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let p = 0.5 * (lo + hi);
    let c = d2 / (h[1].powf(p) - h[2].powf(p));
    Ok((f[2] - c * h[2].powf(p), p))
}

/// The extrapolated outputs when the settings are lattices (`lbm.unit_length` swept, with
/// or without `lbm.unit_time`, nothing else): the three finest, their observed order.
fn richardson_section(stats: &[SettingStats], outputs: &[String]) -> String {
    let lattice_only = stats.iter().all(|s| s.setting.iter().all(|(k, _)| k == "lbm.unit_length" || k == "lbm.unit_time"));
    let dx = |s: &SettingStats| s.setting.iter().find(|(k, _)| k == "lbm.unit_length").and_then(|(_, v)| v.as_float().or(v.as_integer().map(|i| i as f64)));
    let mut levels: Vec<(f64, &SettingStats)> = stats.iter().filter(|s| s.runs > 0).filter_map(|s| dx(s).map(|d| (d, s))).collect();
    if !lattice_only || levels.len() < 3 {
        return String::new();
    }
    levels.sort_by(|a, b| b.0.total_cmp(&a.0));
    let three = &levels[levels.len() - 3..];
    let h = [three[0].0, three[1].0, three[2].0];
    let mut md = format!("\nRichardson extrapolation over the three finest lattices (dx = {:.2}, {:.2}, {:.2} mm):\n\n| output | finest | extrapolated (dx -> 0) | observed order |\n|---|---|---|---|\n", h[0] * 1e3, h[1] * 1e3, h[2] * 1e3);
    for (k, o) in outputs.iter().enumerate() {
        let f = [three[0].1.mean[k], three[1].1.mean[k], three[2].1.mean[k]];
        match richardson(h, f) {
            Ok((f0, p)) => md.push_str(&format!("| {o} | {:.5} | {f0:.5} | {p:.2} |\n", f[2])),
            Err(why) => md.push_str(&format!("| {o} | {:.5} | none: {why} | - |\n", f[2])),
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::richardson;

    #[test]
    fn richardson_recovers_the_limit_and_order_of_a_power_law() {
        let f = |h: f64| 2.0 + 3.0 * h.powf(1.5);
        let h = [3.2e-3, 2.4e-3, 1.6e-3];
        let (f0, p) = richardson(h, h.map(f)).unwrap();
        assert!((f0 - 2.0).abs() < 1e-9 && (p - 1.5).abs() < 1e-6, "{f0} {p}");
        // oscillating values have no order
        assert!(richardson(h, [1.0, 1.2, 1.1]).unwrap_err().contains("oscillate"));
        assert!(richardson(h, [1.0, 1.1, 1.4]).unwrap_err().contains("do not shrink"));
    }
}

/// Error of the first output against wall time, one point per setting (the finest at
/// error 0), with the finest setting's seed scatter as a horizontal line.
fn plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, path: &Path, output: &str, stats: &[SettingStats], finest: usize) -> Result<()> {
    let err = drawing_error(path);
    let points: Vec<(f64, f64, String)> = stats
        .iter()
        .filter(|s| s.runs > 0 && s.wall_s.is_finite())
        .map(|s| (s.wall_s, (s.mean[0] - stats[finest].mean[0]).abs(), setting_label(&s.setting)))
        .filter(|p| p.1.is_finite())
        .collect();
    let x_max = points.iter().map(|p| p.0).fold(0.0, f64::max).max(1e-3) * 1.1;
    let floor = stats[finest].spread[0];
    let y_max = points.iter().map(|p| p.1).fold(floor, f64::max).max(1e-12) * 1.2;
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(root).margin(16).x_label_area_size(40).y_label_area_size(60).build_cartesian_2d(0.0..x_max, 0.0..y_max).map_err(|e| err(e.to_string()))?;
    chart.configure_mesh().x_desc("mean wall time per run [s]").y_desc(format!("error of {output} against the finest setting")).draw().map_err(|e| err(e.to_string()))?;
    chart.draw_series(std::iter::once(PathElement::new(vec![(0.0, floor), (x_max, floor)], RED.stroke_width(1)))).map_err(|e| err(e.to_string()))?.label("seed scatter of the finest setting").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
    chart
        .draw_series(points.iter().map(|(x, y, l)| EmptyElement::at((*x, *y)) + Circle::new((0, 0), 4, BLUE.filled()) + Text::new(l.clone(), (6, -6), ("sans-serif", 11).into_font())))
        .map_err(|e| err(e.to_string()))?;
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}
