//! The sweep file:
//!
//! ```toml
//! base = "column.toml"            # the config every run starts from (found as `run` does)
//! backend = "cpu"                 # "cpu" or "gpu" (a grid key `backend` = ["cpu", "gpu"] sweeps it)
//! outputs = ["H_f", "L_f", "t_stop"]   # summary.json numbers to tabulate
//! seeds = [1, 2, 3]               # scene.seed values (leave out for a deterministic solver)
//! [set]                           # overrides of every run
//! "run.max_time" = 2.0
//! [grid]                          # keys crossed: one run per combination and seed
//! "dem.critical_ratio" = [0.01, 0.02, 0.03]
//! "dem.integrator" = ["verlet", "gear"]
//! stability = "dem.critical_ratio"  # optional: the largest stable value per setting of the rest
//! [zip]                           # keys taken together (same length), crossed with the grid
//! "lbm.unit_length" = [3.2e-3, 1.6e-3]
//! "lbm.unit_time" = [8e-6, 2e-6]
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};

/// A sweep file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Base config (relative to the sweep file, else found as `run` finds a config).
    pub base: PathBuf,
    /// "cpu" (default) or "gpu".
    #[serde(default = "default_backend")]
    pub backend: String,
    /// Numbers of `summary.json` to tabulate.
    #[serde(default = "default_outputs")]
    pub outputs: Vec<String>,
    /// Values of `scene.seed`; empty: one run per setting, without a seed override.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Overrides of every run.
    #[serde(default)]
    pub set: toml::Table,
    /// Keys and their values, crossed.
    #[serde(default)]
    pub grid: toml::Table,
    /// Keys whose value lists are taken together, element by element (a refinement path:
    /// dx with its dt), crossed with the grid.
    #[serde(default)]
    pub zip: toml::Table,
    /// A numeric grid key whose largest stable value is sought per setting of the other
    /// keys (the stability map, [`super::stability`]).
    #[serde(default)]
    pub stability: Option<String>,
    /// Runs whose config the value checks refuse on a swept key (name, reason): with
    /// `stability` they are results (the setting is outside what the program accepts)
    /// and are not started; without it, or for any other error, the sweep is refused.
    #[serde(skip)]
    pub refused: Vec<(String, String)>,
}

fn default_backend() -> String {
    "cpu".into()
}

fn default_outputs() -> Vec<String> {
    ["H_f", "L_f", "angle_deg", "t_stop"].map(String::from).to_vec()
}

/// One setting: a value for each grid key, in the grid's order.
pub type Setting = Vec<(String, toml::Value)>;

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// Its setting.
    pub setting: Setting,
    /// Its seed, if the sweep has seeds.
    pub seed: Option<u64>,
    /// Folder name inside the sweep's `runs/` (`critical_ratio=0.02+integrator=verlet+seed=1`).
    pub name: String,
    /// The `--set` overrides: the sweep's `[set]`, the setting, the seed.
    pub overrides: Vec<String>,
    /// Why the config checks refuse this run, if they do (stability sweeps only).
    pub refused: Option<String>,
    /// Its backend: the grid key `backend` (f64 CPU path against f32 GPU path), else the
    /// sweep's.
    pub backend: String,
}

/// The grid key that is not a config key: the run's `--backend`.
pub const BACKEND_KEY: &str = "backend";

/// A value as written in an override (`0.01`, `"verlet"`).
pub fn value_text(v: &toml::Value) -> String {
    toml::to_string(&toml::Table::from_iter([("v".to_string(), v.clone())])).map(|s| s.trim_start_matches("v = ").trim().to_string()).unwrap_or_default()
}

/// A setting as printed (`dem.critical_ratio=0.01 dem.integrator=verlet`).
pub fn setting_label(s: &Setting) -> String {
    s.iter().map(|(k, v)| format!("{k}={}", value_text(v).trim_matches('"'))).collect::<Vec<_>>().join(" ")
}

impl SweepSpec {
    /// Read and check a sweep file.
    pub fn read(path: &Path) -> Result<(Self, PathBuf)> {
        let bad = |m: String| Error::Config(format!("{}: {m}", path.display()));
        let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
        let mut spec: SweepSpec = toml::from_str(&text).map_err(|e| bad(e.message().to_string()))?;
        if spec.grid.is_empty() && spec.zip.is_empty() {
            return Err(bad("`grid` and `zip` name no key: nothing to sweep".into()));
        }
        let zip_len = spec.zip.values().next().and_then(|v| v.as_array()).map(|a| a.len());
        for (k, v) in &spec.zip {
            if v.as_array().map(|a| a.len()) != zip_len || zip_len == Some(0) {
                return Err(bad(format!("zip key `{k}` must be an array as long as the other zip keys' ({})", zip_len.unwrap_or(0))));
            }
        }
        for (k, v) in &spec.grid {
            match v.as_array() {
                Some(a) if !a.is_empty() => {}
                _ => return Err(bad(format!("grid key `{k}` must be a non-empty array of values"))),
            }
        }
        if let Some(k) = &spec.stability {
            match spec.grid.get(k).and_then(|v| v.as_array()) {
                Some(a) if a.iter().all(|v| v.is_float() || v.is_integer()) => {}
                Some(_) => return Err(bad(format!("stability = \"{k}\": its grid values must be numbers"))),
                None => return Err(bad(format!("stability = \"{k}\": not a key of [grid]"))),
            }
        }
        if !["cpu", "gpu"].contains(&spec.backend.as_str()) {
            return Err(bad(format!("backend = \"{}\": must be \"cpu\" or \"gpu\"", spec.backend)));
        }
        if let Some(v) = spec.grid.get(BACKEND_KEY).and_then(|v| v.as_array()) {
            if let Some(bad_value) = v.iter().find(|b| !matches!(b.as_str(), Some("cpu" | "gpu"))) {
                return Err(bad(format!("grid key `backend` = {bad_value}: each value must be \"cpu\" or \"gpu\"")));
            }
        }
        let beside = path.parent().unwrap_or(Path::new(".")).join(&spec.base);
        let base = if beside.exists() { beside } else { crate::config::find(&spec.base)? };
        // every run's config must load: a bad key or value stops the sweep before it
        // starts, except in a stability sweep, where a refused setting is a result
        for r in spec.runs() {
            if let Err(e) = crate::scene::load(&base, &r.overrides) {
                // a value check on a swept key ("key `K` = V: why") is a result of a
                // stability sweep; anything else (a bad key, a bad [set]) is a mistake
                let text = e.to_string();
                let on_swept_key = spec.grid.keys().chain(spec.zip.keys()).any(|k| text.contains(&format!("key `{k}`")));
                if spec.stability.is_none() || !on_swept_key {
                    return Err(bad(format!("run {}: {e}", r.name)));
                }
                spec.refused.push((r.name.clone(), text));
            }
        }
        Ok((spec, base))
    }

    /// The settings: every combination of the grid's values (first key slowest), each
    /// with every row of the zip keys.
    pub fn settings(&self) -> Vec<Setting> {
        let mut out: Vec<Setting> = vec![vec![]];
        for (k, v) in &self.grid {
            let values = v.as_array().cloned().unwrap_or_default();
            out = out.into_iter().flat_map(|s| values.iter().map(move |x| [s.clone(), vec![(k.clone(), x.clone())]].concat())).collect();
        }
        let rows = self.zip.values().next().and_then(|v| v.as_array()).map(|a| a.len()).unwrap_or(0);
        if rows > 0 {
            out = out
                .into_iter()
                .flat_map(|s| (0..rows).map(move |i| [s.clone(), self.zip.iter().map(|(k, v)| (k.clone(), v.as_array().unwrap()[i].clone())).collect()].concat()))
                .collect();
        }
        out
    }

    /// Every run: each setting with each seed.
    pub fn runs(&self) -> Vec<SweepRun> {
        let seeds: Vec<Option<u64>> = if self.seeds.is_empty() { vec![None] } else { self.seeds.iter().map(|s| Some(*s)).collect() };
        let fixed: Vec<String> = self.set.iter().map(|(k, v)| format!("{k}={}", value_text(v))).collect();
        let mut v = Vec::new();
        for s in self.settings() {
            for seed in &seeds {
                let mut overrides = fixed.clone();
                overrides.extend(s.iter().filter(|(k, _)| k != BACKEND_KEY).map(|(k, x)| format!("{k}={}", value_text(x))));
                let backend = s.iter().find(|(k, _)| k == BACKEND_KEY).and_then(|(_, v)| v.as_str()).unwrap_or(&self.backend).to_string();
                let mut name: String = s.iter().map(|(k, x)| format!("{}={}", k.rsplit('.').next().unwrap_or(k), value_text(x).trim_matches('"'))).collect::<Vec<_>>().join("+");
                if let Some(seed) = seed {
                    overrides.push(format!("scene.seed={seed}"));
                    name.push_str(&format!("+seed={seed}"));
                }
                let name = name.chars().map(|c| if c.is_ascii_alphanumeric() || "=+.-_".contains(c) { c } else { '_' }).collect();
                let refused = self.refused.iter().find(|(n, _)| *n == name).map(|(_, why)| why.clone());
                v.push(SweepRun { setting: s.clone(), seed: *seed, name, overrides, refused, backend });
            }
        }
        v
    }
}
