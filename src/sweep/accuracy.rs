//! `granflow-gpu run CONFIG --accuracy H=0.2cm,L=0.5cm`: the cheapest setting of a finished
//! sweep of the same scene whose error is within the request.
//!
//! The error of a setting for one output is |mean - mean of the finest setting| plus the
//! setting's own seed scatter (half range over its seeds): what one run of that setting,
//! with any seed, may be off from the finest setting's mean. The finest setting (the most
//! steps per simulated second) has only its seed scatter. Among the settings within every
//! requested limit the one of the least mean wall time is chosen; when none is, the run is
//! refused with the smallest errors the sweep reaches.
//!
//! The sweep: `--accuracy-from` (a sweep folder or its `sweep.csv`), else every shipped
//! table of `docs/sweeps/` whose `.json` names this config file (`base`), read as one
//! ([`read_tables`]: a table's fixed keys, its sweep's `[set]`, belong to its settings).
//!
//! Without a sweep, an LBM scene is probed ([`probe_plan`], [`choose_from_probe`]): two
//! short runs on lattices 4 and 2 times coarser than the config's (diffusive scaling, dt ~
//! dx^2) give the first-order error e(dx) = |f(4 dx0) - f(2 dx0)| dx / (2 dx0), floored at
//! one cell for H and L (they are measured in whole cells); the coarsest of 2 dx0, dx0,
//! dx0/2, dx0/4 within the request runs. The estimate is rough: where the two coarse
//! lattices agree by chance (H in whole cells) it is the floor alone, and a liquid column
//! measured so was off by 1.4 cm where one cell (8 mm) was predicted (docs/accuracy.md). A DEM scene is not probed: the column
//! is chaotic, and two single runs differ by the seed scatter more than by the step
//! (docs/accuracy.md), so two runs cannot tell the step's error; it needs a sweep with
//! seeds.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One requested limit: an output and the largest error allowed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limit {
    /// As written: `H`, `L`, `angle`.
    pub name: String,
    /// The largest error, SI (m; degrees for the angle).
    pub value: f64,
    /// As written (`0.2cm`).
    pub text: String,
}

/// Columns of a sweep table an output name may stand for (DEM, LBM main deposit).
fn columns(name: &str) -> &'static [&'static str] {
    match name {
        "H" => &["H_f", "H_f_main"],
        "L" => &["L_f", "L_f_main"],
        "angle" => &["angle_deg", "angle_main_deg"],
        _ => &[],
    }
}

/// Parse `H=0.2cm,L=0.5cm` (outputs H, L [m, cm, mm], angle [deg]).
pub fn parse_request(text: &str) -> Result<Vec<Limit>> {
    let bad = |why: String| Error::Config(format!("--accuracy `{text}`: {why}"));
    let mut out: Vec<Limit> = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, value) = part.split_once('=').ok_or_else(|| bad(format!("`{part}` is not OUTPUT=VALUE (e.g. H=0.2cm)")))?;
        let name = name.trim();
        if columns(name).is_empty() {
            return Err(bad(format!("`{name}` is not an output that can be asked for (H, L, angle)")));
        }
        let v = value.trim();
        let (number, scale) = if name == "angle" {
            (v.strip_suffix("deg").unwrap_or(v), 1.0)
        } else if let Some(n) = v.strip_suffix("mm") {
            (n, 1e-3)
        } else if let Some(n) = v.strip_suffix("cm") {
            (n, 1e-2)
        } else if let Some(n) = v.strip_suffix('m') {
            (n, 1.0)
        } else {
            return Err(bad(format!("`{v}` for {name} has no unit (m, cm, mm)")));
        };
        let x: f64 = number.trim().parse().map_err(|_| bad(format!("`{v}` for {name} is not a number with a unit")))?;
        if !(x.is_finite() && x > 0.0) {
            return Err(bad(format!("{name} = {v}: the allowed error must be positive")));
        }
        if out.iter().any(|l| l.name == name) {
            return Err(bad(format!("{name} is asked for twice")));
        }
        out.push(Limit { name: name.to_string(), value: x * scale, text: v.to_string() });
    }
    if out.is_empty() {
        return Err(bad("no output asked for (e.g. H=0.2cm,L=0.5cm)".into()));
    }
    Ok(out)
}

/// What a sweep folder records of itself (`sweep.json`, written by `granflow-gpu sweep`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepRecord {
    /// File name of the base config (`column.toml`).
    pub base: String,
    /// Backend of the runs.
    pub backend: String,
    /// The swept keys.
    pub keys: Vec<String>,
    /// The outputs of the table.
    pub outputs: Vec<String>,
    /// The keys the sweep held fixed for every run (its `[set]`), as (key, value written as
    /// TOML): part of every setting of the table.
    #[serde(default)]
    pub set: Vec<(String, String)>,
}

/// A sweep table (`sweep.csv`): the swept keys, the outputs and the finished runs.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Swept keys (the columns between `run` and `seed`), and the keys a table read with
    /// it held fixed ([`read_tables`]).
    pub keys: Vec<String>,
    /// Per key: whether a table swept it (a key only held fixed is applied only where the
    /// settings differ in it).
    pub swept: Vec<bool>,
    /// Output columns (after `steps_per_simulated_s`).
    pub outputs: Vec<String>,
    /// Finished runs: key values (as written), wall time [s], steps per simulated second,
    /// outputs.
    pub rows: Vec<(Vec<String>, f64, f64, Vec<f64>)>,
}

/// Read a `sweep.csv`.
pub fn read_table(path: &Path) -> Result<Table> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(format!("reading the sweep table {}", path.display()), e))?;
    let bad = |why: &str| Error::Input(format!("sweep table {}: {why}", path.display()));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().ok_or_else(|| bad("empty"))?.split(',').collect();
    let at = |name: &str| head.iter().position(|h| *h == name).ok_or_else(|| bad(&format!("no column {name}")));
    let (seed, status, wall, fine) = (at("seed")?, at("status")?, at("wall_s")?, at("steps_per_simulated_s")?);
    let mut t = Table { keys: head[1..seed].iter().map(|s| s.to_string()).collect(), swept: vec![true; seed - 1], outputs: head[fine + 1..].iter().map(|s| s.to_string()).collect(), rows: Vec::new() };
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != head.len() {
            return Err(bad(&format!("a row of {} columns under a header of {}: {line}", c.len(), head.len())));
        }
        if c[status] != "finished" {
            continue;
        }
        let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
        t.rows.push((c[1..seed].iter().map(|s| s.to_string()).collect(), num(c[wall]), num(c[fine]), c[fine + 1..].iter().map(|s| num(s)).collect()));
    }
    if t.rows.is_empty() {
        return Err(bad("no finished run"));
    }
    Ok(t)
}

/// The tables to choose from, each with its record where there is one: `given` (a sweep
/// folder or a `sweep.csv`), else every shipped table of `docs/sweeps/` made for the config
/// file `config` (sorted by name), which [`read_tables`] reads as one; empty when there is
/// neither.
pub fn find_tables(config: &Path, given: Option<&Path>, shipped: &Path) -> Result<Vec<(PathBuf, Option<SweepRecord>)>> {
    let name = config.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    if let Some(g) = given {
        let csv = if g.is_dir() { g.join("sweep.csv") } else { g.to_path_buf() };
        let record = csv.with_file_name("sweep.json");
        let mut r = None;
        if let Ok(text) = std::fs::read_to_string(&record) {
            let rec: SweepRecord = serde_json::from_str(&text).map_err(|e| Error::Input(format!("{}: {e}", record.display())))?;
            if rec.base != name {
                return Err(Error::Config(format!("--accuracy-from {}: that sweep ran {}, not {name}", g.display(), rec.base)));
            }
            r = Some(rec);
        }
        return Ok(vec![(csv, r)]);
    }
    let mut found = Vec::new();
    if let Ok(entries) = std::fs::read_dir(shipped) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json") {
                if let Some(r) = std::fs::read_to_string(&p).ok().and_then(|t| serde_json::from_str::<SweepRecord>(&t).ok()) {
                    if r.base == name && p.with_extension("csv").exists() {
                        found.push((p.with_extension("csv"), Some(r)));
                    }
                }
            }
        }
    }
    found.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(found)
}

/// The tables `tables` ([`find_tables`]) read as one: a setting is the values of every key
/// that a table swept or held fixed (its record's `set`), and "" (the config's own value)
/// for a key a table neither swept nor set; an output a table lacks is NaN there. So a
/// shipped sweep with Gear's `[set]` and one of the config as it is give distinct settings,
/// and the same setting in two tables pools its runs.
pub fn read_tables(tables: &[(PathBuf, Option<SweepRecord>)]) -> Result<Table> {
    let mut read = Vec::new();
    for (csv, record) in tables {
        read.push((read_table(csv)?, record.as_ref().map(|r| r.set.clone()).unwrap_or_default()));
    }
    let mut merged = Table::default();
    for (t, set) in &read {
        for k in set.iter().map(|(k, _)| k).chain(&t.keys) {
            if !merged.keys.contains(k) {
                merged.keys.push(k.clone());
                merged.swept.push(false);
            }
        }
        for k in &t.keys {
            let at = merged.keys.iter().position(|x| x == k).expect("added above");
            merged.swept[at] = true;
        }
        for o in &t.outputs {
            if !merged.outputs.contains(o) {
                merged.outputs.push(o.clone());
            }
        }
    }
    for (t, set) in &read {
        for (values, wall, fine, outs) in &t.rows {
            let value = |k: &String| match t.keys.iter().position(|x| x == k) {
                Some(i) => values[i].clone(),
                None => set.iter().find(|(x, _)| x == k).map(|(_, v)| v.clone()).unwrap_or_default(),
            };
            let out = |o: &String| t.outputs.iter().position(|x| x == o).map_or(f64::NAN, |i| outs[i]);
            merged.rows.push((merged.keys.iter().map(value).collect(), *wall, *fine, merged.outputs.iter().map(out).collect()));
        }
    }
    Ok(merged)
}

/// The two probe runs of an LBM scene: (unit_length, unit_time) 4 and 2 times coarser in
/// dx (16 and 4 times in dt). `Err` for a DEM scene, with the reason.
pub fn probe_plan(l: &crate::config::LoadedConfig) -> Result<[(f64, f64); 2]> {
    let c = &l.config;
    let name = l.path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    if !c.solvers.lbm {
        return Err(Error::Config(format!(
            "--accuracy: no sweep of {name} is shipped or given, and a DEM scene is not probed: the column is chaotic, two single runs differ by the seed scatter more than by the step; run a sweep with seeds (`granflow-gpu sweep SWEEP.toml` with base = \"{name}\", e.g. configs/sweeps/column_verlet.toml) and pass its folder with --accuracy-from"
        )));
    }
    let (dx, dt) = (c.lbm.unit_length, c.lbm.unit_time);
    Ok([(4.0 * dx, 16.0 * dt), (2.0 * dx, 4.0 * dt)])
}

/// Choose a lattice from the two probe runs' summaries (`probe_plan`'s order) for the
/// config's `(dx0, dt0)`.
pub fn choose_from_probe(folder: &Path, dx0: f64, dt0: f64, probes: &[serde_json::Value; 2], request: &[Limit]) -> Result<Choice> {
    let mut cols = Vec::new();
    for l in request {
        let col = columns(&l.name)
            .iter()
            .rev()
            .find(|c| probes[0].get(**c).and_then(|v| v.as_f64()).is_some())
            .ok_or_else(|| Error::Config(format!("--accuracy {}: the probe runs do not report it", l.name)))?;
        cols.push(*col);
    }
    let h2 = 2.0 * dx0;
    let delta: Vec<f64> = cols.iter().map(|c| (probes[0][*c].as_f64().unwrap_or(f64::NAN) - probes[1][*c].as_f64().unwrap_or(f64::NAN)).abs()).collect();
    let error = |h: f64| -> Vec<f64> {
        delta.iter().zip(request).map(|(d, l)| {
            let e = d * h / h2;
            if l.name == "angle" { e } else { e.max(h) }
        }).collect()
    };
    let candidates = [2.0, 1.0, 0.5, 0.25];
    let pick = candidates.iter().find(|&&k| error(k * dx0).iter().zip(request).all(|(e, l)| e.is_finite() && *e <= l.value));
    let wall = |p: &serde_json::Value| p["wall_s"].as_f64().unwrap_or(f64::NAN);
    let Some(&k) = pick else {
        let e = error(0.25 * dx0);
        return Err(Error::Config(format!(
            "--accuracy: the probe (lattices of {:.4} and {:.4} m) predicts errors of {} at dx = {:.5} m, a quarter of the config's: more than asked; ask for more, or sweep finer lattices",
            4.0 * dx0,
            2.0 * dx0,
            cols.iter().zip(&e).map(|(c, e)| format!("{c} {e:.3e}")).collect::<Vec<_>>().join(", "),
            0.25 * dx0
        )));
    };
    let setting = vec![("lbm.unit_length".to_string(), format!("{:e}", k * dx0)), ("lbm.unit_time".to_string(), format!("{:e}", k * k * dt0))];
    // the cost of a run grows as dx^-(d + 2) in d dimensions, dx^-5 in 3D; from the probe at 2 dx0
    let dims = probes[1]["dims"].as_array().map(|a| a.iter().filter(|v| v.as_u64().unwrap_or(1) > 1).count()).unwrap_or(3) as i32;
    let est = wall(&probes[1]) * (2.0 / k).powi(dims + 2);
    Ok(Choice {
        table: folder.to_path_buf(),
        method: "probe".into(),
        request: request.to_vec(),
        setting,
        expected_error: cols.iter().map(|c| c.to_string()).zip(error(k * dx0)).collect(),
        sweep_wall_s: est,
        finest_wall_s: f64::NAN,
        finest: Vec::new(),
        settings: 2,
        probe: delta.iter().zip(&cols).map(|(d, c)| (c.to_string(), *d)).collect(),
    })
}

/// The chosen setting and why.
#[derive(Debug, Clone, Serialize)]
pub struct Choice {
    /// The table it came from (or the probe runs' folder).
    pub table: PathBuf,
    /// "sweep" or "probe".
    pub method: String,
    /// The request.
    pub request: Vec<Limit>,
    /// The setting: (key, value as written), applied as `--set` overrides.
    pub setting: Vec<(String, String)>,
    /// Per requested output: (column, expected error [SI]).
    pub expected_error: Vec<(String, f64)>,
    /// Mean wall time of the setting in the sweep [s].
    pub sweep_wall_s: f64,
    /// Mean wall time of the finest setting [s].
    pub finest_wall_s: f64,
    /// The finest setting.
    pub finest: Vec<(String, String)>,
    /// Settings looked at.
    pub settings: usize,
    /// Probe only: per output, |f(4 dx0) - f(2 dx0)|.
    pub probe: Vec<(String, f64)>,
}

impl Choice {
    /// The lines printed before the run.
    pub fn lines(&self) -> Vec<String> {
        let set = |s: &[(String, String)]| s.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ");
        let errs = self.expected_error.iter().map(|(c, e)| format!("{c} {e:.3e}")).collect::<Vec<_>>().join(", ");
        let req = self.request.iter().map(|l| format!("{} <= {}", l.name, l.text)).collect::<Vec<_>>().join(", ");
        if self.method == "probe" {
            let d = self.probe.iter().map(|(c, d)| format!("{c} {d:.3e}")).collect::<Vec<_>>().join(", ");
            return vec![
                format!("accuracy {req}: chose {} from a probe of two coarser lattices ({})", set(&self.setting), self.table.display()),
                format!("  probe differences {d}; expected error (first order, at least one cell for H and L; rough): {errs}; estimated {:.0} s", self.sweep_wall_s),
            ];
        }
        vec![
            format!("accuracy {req}: chose {} from {} ({} settings)", set(&self.setting), self.table.display(), self.settings),
            format!(
                "  expected error (|mean - finest mean| + seed half range): {errs}; {:.0} s in the sweep against {:.0} s for the finest ({})",
                self.sweep_wall_s,
                self.finest_wall_s,
                set(&self.finest)
            ),
        ]
    }
}

/// The cheapest setting of `t` within every limit of `request`.
pub fn choose(t: &Table, table: &Path, request: &[Limit]) -> Result<Choice> {
    // settings in first-seen order, with their rows
    let mut settings: Vec<Vec<String>> = Vec::new();
    for r in &t.rows {
        if !settings.contains(&r.0) {
            settings.push(r.0.clone());
        }
    }
    fn rows_of<'a>(t: &'a Table, s: &'a [String]) -> impl Iterator<Item = &'a (Vec<String>, f64, f64, Vec<f64>)> + 'a {
        t.rows.iter().filter(move |r| r.0 == s)
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let stat = |s: &Vec<String>, k: usize| {
        let v: Vec<f64> = rows_of(t, s).map(|r| r.3[k]).filter(|x| x.is_finite()).collect();
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        (mean(&v), if v.len() > 1 { 0.5 * (hi - lo) } else { 0.0 })
    };
    let wall = |s: &Vec<String>| mean(&rows_of(t, s).map(|r| r.1).collect::<Vec<_>>());
    let fineness = |s: &Vec<String>| mean(&rows_of(t, s).map(|r| r.2).collect::<Vec<_>>());
    let finest = settings.iter().max_by(|a, b| fineness(a).total_cmp(&fineness(b))).expect("a finished run").clone();
    let mut cols = Vec::new();
    for l in request {
        let k = columns(&l.name)
            .iter()
            .find_map(|c| t.outputs.iter().position(|o| o == c))
            .ok_or_else(|| Error::Config(format!("--accuracy {}: the sweep table {} has no column for it (its outputs: {})", l.name, table.display(), t.outputs.join(", "))))?;
        cols.push(k);
    }
    let errors = |s: &Vec<String>| -> Vec<f64> {
        cols.iter()
            .map(|&k| {
                let (m, spread) = stat(s, k);
                let (mf, _) = stat(&finest, k);
                (m - mf).abs() + spread
            })
            .collect()
    };
    let within = |s: &Vec<String>| errors(s).iter().zip(request).all(|(e, l)| e.is_finite() && *e <= l.value);
    // what a setting applies: the swept keys and the fixed keys in which the settings
    // differ (a key that every table held alike is the scene the sweep studied, not a
    // choice), where it gives a value ("" leaves the config's own)
    let varies: Vec<bool> = (0..t.keys.len()).map(|k| t.swept.get(k).copied().unwrap_or(true) || settings.iter().any(|s| s[k] != settings[0][k])).collect();
    let pairs = |s: &Vec<String>| t.keys.iter().zip(s).zip(&varies).filter(|((_, v), &vary)| vary && !v.is_empty()).map(|((k, v), _)| (k.clone(), v.clone())).collect::<Vec<_>>();
    let Some(best) = settings.iter().filter(|s| within(s)).min_by(|a, b| wall(a).total_cmp(&wall(b))) else {
        let least: Vec<String> = cols
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let e = settings.iter().map(|s| errors(s)[i]).fold(f64::INFINITY, f64::min);
                format!("{} {:.3e}", t.outputs[k], e)
            })
            .collect();
        return Err(Error::Config(format!(
            "--accuracy: no setting of {} is within the request; the smallest errors there are {} (the finest setting's seed scatter bounds them): ask for more, or sweep finer settings",
            table.display(),
            least.join(", ")
        )));
    };
    Ok(Choice {
        table: table.to_path_buf(),
        method: "sweep".into(),
        request: request.to_vec(),
        setting: pairs(best),
        expected_error: cols.iter().zip(errors(best)).map(|(&k, e)| (t.outputs[k].clone(), e)).collect(),
        sweep_wall_s: wall(best),
        finest_wall_s: wall(&finest),
        finest: pairs(&finest),
        settings: settings.len(),
        probe: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_parse_with_units_and_bad_ones_name_the_part() {
        let r = parse_request("H=0.2cm, L=5mm,angle=1.5deg").unwrap();
        assert_eq!(r.iter().map(|l| l.value).collect::<Vec<_>>(), vec![0.002, 0.005, 1.5]);
        for (bad, says) in [("H=0.2", "no unit"), ("X=1cm", "not an output"), ("H=-1cm", "positive"), ("H", "not OUTPUT=VALUE"), ("H=1cm,H=2cm", "twice"), ("", "no output")] {
            let e = parse_request(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    fn table() -> Table {
        let row = |cr: &str, wall: f64, fine: f64, h: f64, l: f64| (vec![cr.to_string()], wall, fine, vec![h, l]);
        Table {
            keys: vec!["dem.critical_ratio".into()],
            swept: vec![true],
            outputs: vec!["H_f".into(), "L_f".into()],
            rows: vec![
                row("0.01", 100.0, 4.0, 0.0640, 0.180),
                row("0.01", 100.0, 4.0, 0.0644, 0.182),
                row("0.02", 50.0, 2.0, 0.0650, 0.184),
                row("0.02", 50.0, 2.0, 0.0652, 0.186),
                row("0.05", 20.0, 1.0, 0.0700, 0.200),
                row("0.05", 20.0, 1.0, 0.0720, 0.204),
            ],
        }
    }

    /// Two tables of one config, one of them with a `[set]` (as the shipped Gear sweep of
    /// the column): read as one, the set becomes part of its settings, the other table's
    /// settings leave those keys to the config, the same setting in both pools its runs, and
    /// a chosen setting carries its table's set.
    #[test]
    fn tables_read_together_keep_each_tables_fixed_keys() {
        let dir = tempfile::tempdir().unwrap();
        let head = "run,dem.critical_ratio,seed,status,wall_s,steps_per_simulated_s,H_f,L_f\n";
        let gear = dir.path().join("gear.csv");
        std::fs::write(&gear, format!("{head}a,0.005,1,finished,300,16,0.0640,0.180\na,0.005,2,finished,300,16,0.0642,0.181\n")).unwrap();
        let verlet = dir.path().join("verlet.csv");
        std::fs::write(&verlet, format!("{head}b,0.05,1,finished,20,1,0.0650,0.184\nb,0.05,2,finished,20,1,0.0652,0.186\nb,0.005,1,finished,90,8,0.0600,0.170\n")).unwrap();
        let record = |set: Vec<(String, String)>| SweepRecord { base: "column.toml".into(), backend: "cpu".into(), keys: vec!["dem.critical_ratio".into()], outputs: vec!["H_f".into(), "L_f".into()], set };
        let fixed = vec![("dem.integrator".to_string(), "\"gear\"".to_string()), ("dem.corrector_iterations".to_string(), "2".to_string())];
        let t = read_tables(&[(gear, Some(record(fixed.clone()))), (verlet, Some(record(Vec::new())))]).unwrap();
        assert_eq!(t.keys, vec!["dem.integrator", "dem.corrector_iterations", "dem.critical_ratio"]);
        assert_eq!(t.rows[0].0, vec!["\"gear\"", "2", "0.005"]);
        assert_eq!(t.rows[2].0, vec!["", "", "0.05"]);
        // Verlet at 0.005 is not Gear at 0.005
        assert_eq!(t.rows[4].0, vec!["", "", "0.005"]);
        // tight: only Gear at 0.005 (the finest), with its set
        let c = choose(&t, Path::new("t"), &parse_request("H=0.2mm").unwrap()).unwrap();
        let mut want = fixed.clone();
        want.push(("dem.critical_ratio".into(), "0.005".into()));
        assert_eq!(c.setting, want);
        assert_eq!(c.finest, want);
        // loose: Verlet at 0.05, without the Gear keys
        let c = choose(&t, Path::new("t"), &parse_request("H=2mm,L=1cm").unwrap()).unwrap();
        assert_eq!(c.setting, vec![("dem.critical_ratio".to_string(), "0.05".to_string())]);
        assert_eq!(c.settings, 3);
        // one table whose set every setting shares (the scene it studied): only the swept
        // key is applied
        let t = read_tables(&[(dir.path().join("verlet.csv"), Some(record(vec![("scene.rows".into(), "5".into())])))]).unwrap();
        let c = choose(&t, Path::new("t"), &parse_request("H=6mm,L=2cm").unwrap()).unwrap();
        assert_eq!(c.setting, vec![("dem.critical_ratio".to_string(), "0.05".to_string())]);
    }

    #[test]
    fn the_cheapest_setting_within_the_request_is_chosen() {
        let t = table();
        // cr 0.02: H error |0.0651 - 0.0642| + 0.0001 = 1.0e-3, L |0.185 - 0.181| + 0.001 = 5e-3
        let c = choose(&t, Path::new("t.csv"), &parse_request("H=1.5mm,L=6mm").unwrap()).unwrap();
        assert_eq!(c.setting, vec![("dem.critical_ratio".to_string(), "0.02".to_string())]);
        assert!((c.expected_error[0].1 - 1.0e-3).abs() < 1e-9, "{:?}", c.expected_error);
        // loose: the coarsest
        let c = choose(&t, Path::new("t.csv"), &parse_request("H=1cm,L=3cm").unwrap()).unwrap();
        assert_eq!(c.setting[0].1, "0.05");
        // tight: only the finest (its own scatter 0.2 mm in H)
        let c = choose(&t, Path::new("t.csv"), &parse_request("H=0.3mm").unwrap()).unwrap();
        assert_eq!(c.setting[0].1, "0.01");
        // below the finest's scatter: refused with the smallest errors
        let e = choose(&t, Path::new("t.csv"), &parse_request("H=0.1mm").unwrap()).unwrap_err().to_string();
        assert!(e.contains("no setting") && e.contains("H_f 2.000e-4"), "{e}");
    }
}
