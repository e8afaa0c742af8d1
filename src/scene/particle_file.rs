//! Particle files: this program's own format (also the restart / "recycle" file) and the
//! original code's format (`particleFile`).
//!
//! Own format:
//! ```text
//! # granflow particles v1
//! # radius x y z vx vy vz wx wy wz   (SI)
//! N
//! r x y z vx vy vz wx wy wz          (N lines)
//! ```
//! Original format: the count, then `index type radius x y z vx vy vz wx wy wz q0 q1 q2 q3`.

use std::io::Write;
use std::path::Path;

use glam::DVec3;

use crate::config::ParticleFormat;
use crate::dem::state::Grains;
use crate::error::{Error, Result};

const HEADER: &str = "# granflow particles v1";

/// Column names of the own format (the original format has `index type` before them).
const COLUMNS: [&str; 10] = ["radius", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"];

/// Overlap depth, as a fraction of the smaller radius, above which two grains of a
/// particle file are refused (a settled pile overlaps by about 1e-3 of a radius).
pub const MAX_OVERLAP: f64 = 0.1;

/// Read grains of density `rho`; positions and radii are scaled by `scale`, then shifted by
/// `translate` (the original `scale`, `translateX/Y/Z`). Each line is checked: a number in
/// every column, finite, a positive radius; the count must match the header and be
/// positive, fit the host's memory, and no two grains may overlap by more than
/// [`MAX_OVERLAP`] of the smaller radius. Errors name the file, the line, the grain and the
/// column.
pub fn read(path: &Path, format: ParticleFormat, rho: f64, translate: [f64; 3], scale: f64) -> Result<Grains> {
    let (g, line_of) = parse(path, format, rho, translate, scale)?;
    if let Some((i, j, depth, share)) = too_deep(&g) {
        return Err(Error::Input(format!(
            "{}: grains {i} (line {}) and {j} (line {}) overlap by {depth:.3e} m, {:.0}% of the smaller radius (at most {:.0}%): the file does not hold a physical packing",
            path.display(),
            line_of[i],
            line_of[j],
            100.0 * share,
            100.0 * MAX_OVERLAP
        )));
    }
    Ok(g)
}

/// The deepest overlap (grains i, j, depth [m], depth / smaller radius) when it exceeds
/// [`MAX_OVERLAP`] of the smaller radius.
fn too_deep(g: &Grains) -> Option<(usize, usize, f64, f64)> {
    let (i, j, depth) = deepest_overlap(g)?;
    let share = depth / g.radius[i].min(g.radius[j]);
    (share > MAX_OVERLAP).then_some((i, j, depth, share))
}

/// Read a state this program settled and stored (`.granflow-cache/prepared/`): the checks
/// of [`read`] but the overlap limit, which is for packings from elsewhere. Soft contacts
/// settle with deep overlaps (a column at k_n = 300 N/m: up to 14% of a radius); that is the
/// physics of the configured stiffness, so it is reported with a warning, not refused.
pub fn read_prepared(path: &Path, rho: f64) -> Result<Grains> {
    let (g, _) = parse(path, ParticleFormat::Granflow, rho, [0.0; 3], 1.0)?;
    if let Some((i, j, _, share)) = too_deep(&g) {
        eprintln!(
            "warning: the settled packing has grains {i} and {j} overlapping by {:.0}% of the smaller radius (soft contacts under the column's weight; raise dem.linear_stiffness for less)",
            100.0 * share
        );
    }
    Ok(g)
}

/// The grains of a particle file and the line of each (the checks of [`read`] but the
/// overlap limit).
fn parse(path: &Path, format: ParticleFormat, rho: f64, translate: [f64; 3], scale: f64) -> Result<(Grains, Vec<usize>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(format!("particle file {}", path.display()), e))?;
    let format = match format {
        ParticleFormat::Auto => {
            if text.starts_with(HEADER) {
                ParticleFormat::Granflow
            } else {
                ParticleFormat::Original
            }
        }
        f => f,
    };
    let bad = |ln: usize, m: &str| Error::Input(format!("{}:{}: {m}", path.display(), ln));
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });
    let (ln, count) = lines.next().ok_or_else(|| bad(1, "empty file: expected the number of grains"))?;
    let n: usize = count.trim().parse().map_err(|_| bad(ln + 1, &format!("first line must be the number of grains, found `{}`", count.trim())))?;
    if n == 0 {
        return Err(bad(ln + 1, "the file holds 0 grains: nothing to simulate"));
    }
    crate::run::memory::check_host(&path.display().to_string(), n as u64, crate::dem::params::host_bytes_per_grain(16), "grains").map_err(Error::Input)?;
    let (skip, min_fields) = match format {
        ParticleFormat::Granflow => (0, 10),
        _ => (2, 12),
    };
    let shift = DVec3::from(translate);
    let mut g = Grains::default();
    let mut line_of = Vec::with_capacity(n);
    for (ln, line) in lines {
        let k = g.len();
        if k == n {
            return Err(bad(ln + 1, &format!("more grains than the {n} the header announces")));
        }
        let mut f = Vec::with_capacity(min_fields);
        for (c, tok) in line.split_whitespace().enumerate() {
            let name = if c < skip { ["index", "type"][c] } else { COLUMNS.get(c - skip).copied().unwrap_or("extra column") };
            let v: f64 = tok.parse().map_err(|_| bad(ln + 1, &format!("grain {k}: {name} = `{tok}` is not a number")))?;
            if !v.is_finite() {
                return Err(bad(ln + 1, &format!("grain {k}: {name} = {v} is not a finite number")));
            }
            f.push(v);
        }
        if f.len() < min_fields {
            return Err(bad(ln + 1, &format!("grain {k}: expected at least {min_fields} columns ({}), found {}", COLUMNS.join(" "), f.len())));
        }
        let v = &f[skip..];
        let r = v[0] * scale;
        if !(r > 0.0) {
            return Err(bad(ln + 1, &format!("grain {k}: radius must be positive, found {}", v[0])));
        }
        let pos = DVec3::new(v[1], v[2], v[3]) * scale + shift;
        g.push(pos, r, rho, DVec3::new(v[4], v[5], v[6]), DVec3::new(v[7], v[8], v[9]));
        line_of.push(ln + 1);
    }
    if g.len() != n {
        return Err(Error::Input(format!("{}: header says {n} grains, found {}", path.display(), g.len())));
    }
    Ok((g, line_of))
}

/// The pair of grains with the deepest overlap r_i + r_j - |x_i - x_j| > 0, if any (cells
/// of the largest diameter, each grain against its 27 cells).
pub fn deepest_overlap(g: &Grains) -> Option<(usize, usize, f64)> {
    let (_, r_max) = g.radius_range();
    let cell = 2.0 * r_max;
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for i in 0..g.len() {
        cells.entry(key(g.pos(i))).or_default().push(i);
    }
    let mut worst: Option<(usize, usize, f64)> = None;
    for i in 0..g.len() {
        let (cx, cy, cz) = key(g.pos(i));
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in cells.get(&(cx.saturating_add(dx), cy.saturating_add(dy), cz.saturating_add(dz))).map(|v| v.as_slice()).unwrap_or(&[]) {
                        if j <= i {
                            continue;
                        }
                        let depth = g.radius[i] + g.radius[j] - (g.pos(i) - g.pos(j)).length();
                        if depth > 0.0 && worst.is_none_or(|w| depth > w.2) {
                            worst = Some((i, j, depth));
                        }
                    }
                }
            }
        }
    }
    worst
}

/// Fail when a grain lies outside the domain box.
pub fn check_inside(g: &Grains, size: [f64; 3], path: &Path) -> Result<()> {
    for i in 0..g.len() {
        let p = g.pos(i);
        for a in 0..3 {
            if p[a] < 0.0 || p[a] > size[a] {
                return Err(Error::Input(format!(
                    "{}: grain {i} at ({:.5}, {:.5}, {:.5}) m lies outside the domain [0, {:?}]",
                    path.display(),
                    p.x,
                    p.y,
                    p.z,
                    size
                )));
            }
        }
    }
    Ok(())
}

/// Write grains in the own format, safely (`output::atomic`: a temporary file flushed,
/// fsynced and renamed into place, so an interrupted write never leaves a corrupt file).
pub fn write(path: &Path, g: &Grains) -> Result<()> {
    crate::output::atomic::write_file(path, |f| {
        writeln!(f, "{HEADER}\n# radius x y z vx vy vz wx wy wz   (SI)\n{}", g.len())?;
        for i in 0..g.len() {
            let (p, v, w) = (g.pos(i), g.vel(i), g.omega(i));
            writeln!(
                f,
                "{:.17e} {:.17e} {:.17e} {:.17e} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e}",
                g.radius[i], p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z
            )?;
        }
        Ok(())
    })
}
