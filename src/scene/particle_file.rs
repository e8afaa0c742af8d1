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

/// Read grains of density `rho`; positions and radii are scaled by `scale`, then shifted by
/// `translate` (the original `scale`, `translateX/Y/Z`).
pub fn read(path: &Path, format: ParticleFormat, rho: f64, translate: [f64; 3], scale: f64) -> Result<Grains> {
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
    let (ln, count) = lines.next().ok_or_else(|| bad(1, "empty file"))?;
    let n: usize = count.trim().parse().map_err(|_| bad(ln + 1, "first line must be the number of grains"))?;
    let (skip, min_fields) = match format {
        ParticleFormat::Granflow => (0, 10),
        _ => (2, 12),
    };
    let shift = DVec3::from(translate);
    let mut g = Grains::default();
    for (ln, line) in lines {
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| bad(ln + 1, &format!("not a number: {e}")))?;
        if f.len() < min_fields {
            return Err(bad(ln + 1, &format!("expected at least {min_fields} columns, found {}", f.len())));
        }
        let v = &f[skip..];
        let r = v[0] * scale;
        if !(r > 0.0) {
            return Err(bad(ln + 1, &format!("radius must be positive, found {}", v[0])));
        }
        let pos = DVec3::new(v[1], v[2], v[3]) * scale + shift;
        g.push(pos, r, rho, DVec3::new(v[4], v[5], v[6]), DVec3::new(v[7], v[8], v[9]));
    }
    if g.len() != n {
        return Err(Error::Input(format!("{}: header says {n} grains, found {}", path.display(), g.len())));
    }
    Ok(g)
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
