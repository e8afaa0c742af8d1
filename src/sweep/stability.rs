//! The stability map of a sweep (scenes.md section 7): with `stability = "KEY"` in the
//! sweep file, the runs are grouped by the values of the other swept keys, and for each
//! group the values of KEY are taken in ascending order: a value is stable when every run
//! at it (every seed) finished, unstable when one stopped (diverged: non-finite state,
//! energy growth, the Mach limit, a full contact table) or the config checks refused it
//! (e.g. a Newtonian viscosity whose tau falls outside the clamps). The group's **largest stable**
//! value is the largest value below which every value is stable; the first unstable
//! value is given with its runs' cause and the step they stopped at. Written into
//! `sweep.md` and as `stability.svg` / `stability.png`: the largest stable value against
//! the first other key, one line per combination of the remaining keys.

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::report::{RunRow, RunStatus};
use super::spec::{setting_label, value_text, Setting};
use crate::error::Result;
use crate::output::figure::drawing_error;

/// The stability limit of one group of runs (one value of each other key).
#[derive(Debug, Clone)]
pub struct Limit {
    /// The other keys' values.
    pub group: Setting,
    /// The values of the stability key tried, ascending, each with: every run finished
    /// (Some(true)), one stopped (Some(false)), or a run is missing (None).
    pub tried: Vec<(f64, Option<bool>)>,
    /// The largest stable value (None: the smallest value tried is not stable).
    pub largest_stable: Option<f64>,
    /// The first value above it that is not stable, with the cause of its first stopped
    /// run (None: every value tried is stable, or the scan hit a missing run).
    pub first_unstable: Option<(f64, String)>,
    /// The first value that is not stable was refused by the config checks (the limit is
    /// the program's, not a divergence).
    pub refused: bool,
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or(v.as_integer().map(|i| i as f64))
}

/// The limits of every group, in the order the groups first appear in `rows`.
pub fn limits(key: &str, rows: &[RunRow]) -> Vec<Limit> {
    // each run's group: its values of the other keys
    let group_of: Vec<Setting> = rows.iter().map(|r| r.run.setting.iter().filter(|(k, _)| k != key).cloned().collect()).collect();
    let mut groups: Vec<&Setting> = Vec::new();
    for g in &group_of {
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    groups
        .into_iter()
        .map(|group| {
            let mine: Vec<&RunRow> = rows.iter().zip(&group_of).filter(|(_, g)| *g == group).map(|(r, _)| r).collect();
            let group = group.clone();
            let value_of = |r: &RunRow| r.run.setting.iter().find(|(k, _)| k == key).and_then(|(_, v)| number(v));
            let mut values: Vec<f64> = mine.iter().filter_map(|r| value_of(r)).collect();
            values.sort_by(f64::total_cmp);
            values.dedup();
            let mut tried = Vec::new();
            let (mut largest_stable, mut first_unstable, mut open, mut refused) = (None, None, true, false);
            for v in values {
                let at: Vec<&&RunRow> = mine.iter().filter(|r| value_of(r) == Some(v)).collect();
                let state = if at.iter().any(|r| r.status.unstable()) {
                    Some(false)
                } else if at.iter().all(|r| r.status == RunStatus::Finished) {
                    Some(true)
                } else {
                    None
                };
                tried.push((v, state));
                if !open {
                    continue;
                }
                match state {
                    Some(true) => largest_stable = Some(v),
                    Some(false) => {
                        let r = at.iter().find(|r| r.status.unstable()).expect("an unstable run at this value");
                        refused = matches!(r.status, RunStatus::Refused(_));
                        first_unstable = Some((v, match &r.status {
                            RunStatus::Stopped(why) => format!("{why} (after {} steps)", r.steps),
                            // the check's message without its "config error: FILE: " prefix
                            RunStatus::Refused(why) => format!("refused by the config checks: {}", why.find("key `").map(|i| &why[i..]).unwrap_or(why)),
                            other => format!("{other} (before its first step)"),
                        }));
                        open = false;
                    }
                    None => open = false,
                }
            }
            Limit { group, tried, largest_stable, first_unstable, refused }
        })
        .collect()
}

/// The section of `sweep.md`: one row per group.
pub fn section(key: &str, limits: &[Limit]) -> String {
    let mut md = format!(
        "\n## Stability of `{key}`\n\nPer setting of the other keys: the values of `{key}` tried (+ every run finished, x one stopped, ? a run missing), the largest value up to which every run finished, and the first value at which one stopped, with its cause.\n\n| setting | tried | largest stable | first unstable | cause |\n|---|---|---|---|---|\n"
    );
    for l in limits {
        let tried: Vec<String> = l.tried.iter().map(|(v, s)| format!("{v}{}", match s { Some(true) => "+", Some(false) => "x", None => "?" })).collect();
        let largest = match (l.largest_stable, &l.first_unstable, l.tried.last()) {
            (Some(v), None, Some((last, Some(true)))) if *last == v => format!("≥ {v} (all stable)"),
            (Some(v), _, _) => format!("{v}"),
            (None, _, _) => "below the smallest tried".into(),
        };
        let (first, cause) = match &l.first_unstable {
            Some((v, why)) => (format!("{v}"), why.replace('|', "/")),
            None => ("-".into(), "-".into()),
        };
        let label = if l.group.is_empty() { "(all)".to_string() } else { format!("`{}`", setting_label(&l.group)) };
        let _ = writeln!(md, "| {label} | {} | {largest} | {first} | {cause} |", tried.join(" "));
    }
    md
}

/// A tick label: plain for 1e-3 <= |v| < 1e4 (up to four significant digits), else
/// scientific.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let t = format!("{v:.digits$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        format!("{v:.1e}")
    }
}

/// The series' colours (dark enough on white).
const COLORS: [RGBColor; 6] = [RGBColor(200, 30, 60), RGBColor(30, 90, 200), RGBColor(20, 140, 60), RGBColor(150, 60, 180), RGBColor(220, 120, 0), RGBColor(0, 0, 0)];

/// How one group's limit is drawn.
#[derive(Clone, Copy, PartialEq)]
enum Mark {
    /// The next value diverged: a filled circle at the largest stable value.
    Diverged,
    /// The next value was refused by the config checks: a square.
    Refused,
    /// Every value tried is stable: an open circle (the limit lies above).
    AllStable,
    /// Even the smallest value is not stable: a cross on the lower edge.
    NoneStable,
}

/// Draw the map: the largest stable value of `key` against the first numeric other key,
/// one line per combination of the remaining keys (log x axis where the values span more
/// than a factor of 20, log y axis). Markers: filled circle, the next value diverged;
/// square, the next value was refused by the config checks; open circle, every value
/// tried is stable; cross on the lower edge, none is. Returns Ok without drawing when no
/// other key is numeric.
pub fn plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, path: &Path, key: &str, limits: &[Limit]) -> Result<()> {
    let err = drawing_error(path);
    let Some(x_key) = limits.first().and_then(|l| l.group.iter().find(|(_, v)| number(v).is_some()).map(|(k, _)| k.clone())) else {
        return Ok(());
    };
    // series: the remaining keys' values; points (x, largest stable, mark)
    let mut series: Vec<(String, Vec<(f64, f64, Mark)>)> = Vec::new();
    for l in limits {
        let Some(x) = l.group.iter().find(|(k, _)| *k == x_key).and_then(|(_, v)| number(v)) else { continue };
        let rest: Vec<String> = l.group.iter().filter(|(k, _)| *k != x_key).map(|(k, v)| format!("{}={}", k, value_text(v).trim_matches('"'))).collect();
        let name = if rest.is_empty() { key.to_string() } else { rest.join(" ") };
        let mark = match (l.largest_stable, &l.first_unstable) {
            (None, _) => Mark::NoneStable,
            (Some(_), None) => Mark::AllStable,
            (Some(_), Some(_)) if l.refused => Mark::Refused,
            _ => Mark::Diverged,
        };
        let y = l.largest_stable.unwrap_or(f64::NAN);
        match series.iter_mut().find(|s| s.0 == name) {
            Some(s) => s.1.push((x, y, mark)),
            None => series.push((name, vec![(x, y, mark)])),
        }
    }
    let tried: Vec<f64> = limits.iter().flat_map(|l| l.tried.iter().map(|t| t.0)).filter(|v| *v > 0.0).collect();
    let xs: Vec<f64> = series.iter().flat_map(|s| s.1.iter().map(|p| p.0)).collect();
    if xs.is_empty() || tried.is_empty() {
        return Ok(());
    }
    let span = |v: &[f64]| v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let (x_lo, x_hi) = span(&xs);
    let (y_lo, y_hi) = span(&tried);
    let floor = y_lo / 1.4;
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let caption = format!("largest stable {key}");
    let mut builder = ChartBuilder::on(root);
    builder.margin(16).margin_bottom(34).caption(caption, ("sans-serif", 18)).x_label_area_size(44).y_label_area_size(80);
    let y_range = ((y_lo / 1.6)..(y_hi * 1.6)).log_scale();
    let log_x = x_lo > 0.0 && x_hi / x_lo > 20.0;
    let n = series.len();
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc(x_key.as_str())
                .y_desc(key)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .x_labels(8)
                .y_labels(8)
                .draw()
                .map_err(|e| err(e.to_string()))?;
            for (i, (name, pts)) in series.iter().enumerate() {
                let mut pts = pts.clone();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let color = COLORS[i % COLORS.len()];
                // earlier series wider, so that coinciding lines stay visible
                let width = 2 + 3 * (n - 1 - i) as u32;
                let size = 5 + 2 * (n - 1 - i) as i32;
                let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, if p.1.is_finite() { p.1 } else { floor })).collect();
                chart
                    .draw_series(LineSeries::new(line, color.mix(0.7).stroke_width(width)))
                    .map_err(|e| err(e.to_string()))?
                    .label(name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], COLORS[i % COLORS.len()].stroke_width(3)));
                for p in &pts {
                    let at = (p.0, if p.1.is_finite() { p.1 } else { floor });
                    let e = match p.2 {
                        Mark::Diverged => chart.draw_series(std::iter::once(Circle::new(at, size, color.filled()))),
                        Mark::AllStable => chart.draw_series(std::iter::once(Circle::new(at, size, color.stroke_width(2)))),
                        Mark::Refused => chart.draw_series(std::iter::once(EmptyElement::at(at) + Rectangle::new([(-size, -size), (size, size)], color.filled()))),
                        Mark::NoneStable => chart.draw_series(std::iter::once(Cross::new(at, size, color.stroke_width(3)))),
                    };
                    e.map_err(|e| err(e.to_string()))?;
                    if p.1.is_finite() {
                        let style = TextStyle::from(("sans-serif", 12).into_font()).color(&color);
                        chart.draw_series(std::iter::once(EmptyElement::at(at) + Text::new(tick(&p.1), (size + 3, -size - 3 - 14 * i as i32), style))).map_err(|e| err(e.to_string()))?;
                    }
                }
            }
            chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).position(SeriesLabelPosition::LowerRight).draw().map_err(|e| err(e.to_string()))?;
        }};
    }
    if log_x {
        draw!(builder.build_cartesian_2d(((x_lo / 1.5)..(x_hi * 1.5)).log_scale(), y_range));
    } else {
        let pad = 0.08 * (x_hi - x_lo).max(x_hi.abs() * 0.1).max(1e-12);
        draw!(builder.build_cartesian_2d((x_lo - pad)..(x_hi + pad), y_range));
    }
    let note = "filled circle: the next value diverged   square: the next value is refused by the config checks   open circle: every value tried is stable   cross (lower edge): none is";
    let (_, height) = root.dim_in_pixel();
    root.draw(&Text::new(note, (16, height as i32 - 16), ("sans-serif", 12).into_font())).map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(&0.0003), "3.0e-4");
        assert_eq!(tick(&0.005), "0.005");
        assert_eq!(tick(&0.15), "0.15");
        assert_eq!(tick(&30000.0), "3.0e4");
        assert_eq!(tick(&1.0), "1");
    }
}
