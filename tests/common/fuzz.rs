//! A small mutation fuzzer for the config and particle-file readers: each case mutates a
//! valid input (numbers replaced by extremes, NaN, infinities, wrong types or arrays;
//! lines deleted, duplicated or cut; bytes inserted), reads it as `check` does, and fails
//! on a panic or on a case that takes longer than [`CASE_LIMIT`]. Used by
//! `tests/fuzz_inputs.rs` (bounded) and `examples/fuzz_inputs.rs` (a long run).

use std::path::Path;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The longest a single case may take.
pub const CASE_LIMIT: Duration = Duration::from_secs(10);

const REPLACEMENTS: &[&str] = &[
    "nan", "inf", "-inf", "-1", "0", "-0.0", "1e308", "-1e308", "1e-308", "1e12", "4294967296", "18446744073709551615", "\"x\"", "[]", "[1, 2, 3, 4]", "true",
    "{}", "0.5", "2", "1e-9", "100000",
];

/// One mutation of `text`.
pub fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut s = text.to_string();
    for _ in 0..rng.random_range(1..4) {
        s = match rng.random_range(0..6) {
            0 | 1 => replace_number(&s, rng),
            2 => {
                let lines: Vec<&str> = s.lines().collect();
                let k = rng.random_range(0..lines.len().max(1));
                lines.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
            }
            3 => {
                let lines: Vec<&str> = s.lines().collect();
                let k = rng.random_range(0..lines.len().max(1));
                let mut v: Vec<&str> = lines.clone();
                if let Some(l) = lines.get(k) {
                    v.insert(k, l);
                }
                v.join("\n")
            }
            4 => {
                let cut = rng.random_range(0..s.len().max(1));
                s.char_indices().take_while(|(i, _)| *i < cut).map(|(_, c)| c).collect()
            }
            _ => {
                let at = rng.random_range(0..s.len().max(1));
                let at = (0..=at).rev().find(|i| s.is_char_boundary(*i)).unwrap_or(0);
                let c = [b'[', b']', b'=', b'"', b'\n', b'#', b'.', b',', b'{', 0u8, b'-'][rng.random_range(0..11)] as char;
                let mut t = s.clone();
                t.insert(at, c);
                t
            }
        };
    }
    s
}

fn replace_number(s: &str, rng: &mut ChaCha8Rng) -> String {
    let starts: Vec<usize> = s
        .char_indices()
        .filter(|(i, c)| (c.is_ascii_digit() || *c == '-') && (*i == 0 || !s.as_bytes()[i - 1].is_ascii_alphanumeric() && s.as_bytes()[i - 1] != b'_'))
        .map(|(i, _)| i)
        .collect();
    if starts.is_empty() {
        return s.to_string();
    }
    let a = starts[rng.random_range(0..starts.len())];
    let len = s[a..].find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+')).unwrap_or(s.len() - a);
    format!("{}{}{}", &s[..a], REPLACEMENTS[rng.random_range(0..REPLACEMENTS.len())], &s[a + len..])
}

/// Read a (mutated) config as `check` does: load, validate and build the DEM scene or
/// derive the lattice.
pub fn check_config(text: &str, path: &Path) {
    if let Ok(l) = granflow::scene::load_str(text, path, &[]) {
        if l.config.solvers.lbm {
            let _ = granflow::lbm::run::derive(&l);
        } else {
            let _ = granflow::dem::run::derive(&l);
        }
    }
}

/// Run `cases` mutations of each of `configs` and of `particles` (a particle file's text)
/// from `seed`, or until `until`; panics (naming the input) on the first case that panics
/// or takes longer than [`CASE_LIMIT`]. Returns the number of cases run.
pub fn run(configs: &[(&str, &str)], particles: &str, seed: u64, cases: u64, until: Option<Instant>, dir: &Path) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cfg_path = dir.join("fuzz.toml");
    let part_path = dir.join("fuzz.particles");
    let mut n = 0;
    while n < cases && until.is_none_or(|u| Instant::now() < u) {
        let (name, base) = configs[(n as usize) % configs.len()];
        let text = mutate(base, &mut rng);
        let t = Instant::now();
        if std::panic::catch_unwind(|| check_config(&text, &cfg_path)).is_err() {
            panic!("config reader panicked on a mutation of {name}:\n{text}");
        }
        assert!(t.elapsed() < CASE_LIMIT, "a mutation of {name} took {:?}:\n{text}", t.elapsed());
        let ptext = mutate(particles, &mut rng);
        std::fs::write(&part_path, &ptext).unwrap();
        let t = Instant::now();
        let read = std::panic::catch_unwind(|| granflow::scene::particle_file::read(&part_path, granflow::config::ParticleFormat::Auto, 2500.0, [0.0; 3], 1.0));
        assert!(read.is_ok(), "particle reader panicked on:\n{ptext}");
        assert!(t.elapsed() < CASE_LIMIT, "particle case took {:?}:\n{ptext}", t.elapsed());
        n += 1;
    }
    n
}

/// The inputs the fuzzer mutates: the bundled configs of both solvers and a 20-grain
/// particle file.
pub fn inputs() -> (Vec<(&'static str, &'static str)>, String) {
    let configs = vec![
        ("column.toml", include_str!("../../configs/column.toml")),
        ("obstacle_dem.toml", include_str!("../../configs/obstacle_dem.toml")),
        ("column_lbm.toml", include_str!("../../configs/column_lbm.toml")),
        ("obstacle_lbm.toml", include_str!("../../configs/obstacle_lbm.toml")),
        ("liquid_column.toml", include_str!("../../configs/liquid_column.toml")),
    ];
    let mut p = String::from("# granflow particles v1\n# radius x y z vx vy vz wx wy wz   (SI)\n20\n");
    for k in 0..20 {
        p.push_str(&format!("1.0e-3 {:.4e} 1.2e-3 {:.4e} 0.1 0 -0.2 0 3.5 0\n", 0.002 + 0.0021 * (k % 5) as f64, 0.002 + 0.0021 * (k / 5) as f64));
    }
    (configs, p)
}
