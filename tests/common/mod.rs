//! Helpers shared by the tests: small scenes built in code, the GPU context for tests.
#![allow(dead_code)]

use std::sync::Arc;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use granflow::config::DemConfig;
use granflow::dem::geometry::{BoxObstacle, Geometry, ObstacleSphere};
use granflow::dem::grid::Grid;
use granflow::dem::params::DemParams;
use granflow::dem::state::Grains;
use granflow::dem::step::CpuDem;
use granflow::gpu::context::Needs;
use granflow::gpu::GpuContext;

/// Glass beads of the reference column.
pub const RHO: f64 = 3750.0;

/// DEM parameters of the reference runs with overrides applied by `f`. The grains stay in
/// their slots (`sort_interval = 0`), since these tests name grains by slot and compare the
/// CPU's slots with the GPU's; `tests/sort.rs` turns the sort on.
pub fn params(gravity: [f64; 3], r: f64, f: impl FnOnce(&mut DemConfig)) -> DemParams {
    let mut c = DemConfig { sort_interval: 0, ..DemConfig::default() };
    f(&mut c);
    DemParams::new(&c, gravity, r, 1.0)
}

/// A CPU solver in a box of `size` with the given walls.
pub fn cpu(p: DemParams, geom: Geometry, size: [f64; 3], grains: Grains) -> CpuDem {
    let (_, r_max) = grains.radius_range();
    let n = grains.len();
    CpuDem::new(p, geom, Grid::new(size, r_max, n), grains)
}

/// A grain list.
pub fn grains(list: &[(DVec3, f64, DVec3, DVec3)]) -> Grains {
    let mut g = Grains::default();
    for &(p, r, v, w) in list {
        g.push(p, r, RHO, v, w);
    }
    g
}

/// The test GPU context (lavapipe in CI). With CI=true a missing adapter fails the test;
/// elsewhere the test says loudly that it did not run on a GPU and returns None.
pub fn gpu() -> Option<Arc<GpuContext>> {
    match GpuContext::new(None, Needs { max_binding_bytes: 0, storage_buffers_per_stage: granflow::lbm::gpu::STORAGE_BUFFERS, what: "test" }) {
        Ok(c) => Some(Arc::new(c)),
        Err(e) => {
            if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
                panic!("CI=true and no GPU adapter: {e}");
            }
            eprintln!("NOT RUN ON A GPU (no adapter: {e}); set CI=true to make this a failure");
            None
        }
    }
}

/// The error message of loading config text `base` (reported as `path`) with `overrides`;
/// panics when the config is accepted.
pub fn config_error(base: &str, path: &str, overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match granflow::scene::load_str(base, std::path::Path::new(path), &o) {
        Ok(_) => panic!("config with {overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

/// Assert that `msg` contains every one of `parts`.
pub fn has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message `{msg}` lacks `{p}`");
    }
}

/// Box of [`loose_pile`] [m].
pub const PILE_BOX: [f64; 3] = [0.02, 0.0024, 0.02];

/// A loose pile of 150 grains with random velocities and spins, slight overlaps, against
/// walls, a box and a fixed sphere.
pub fn loose_pile(seed: u64) -> (Grains, Geometry) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut g = Grains::default();
    let d = 2.0e-3;
    for k in 0..15 {
        for i in 0..10 {
            let r = 0.5 * d * (1.0 + 0.05 * rng.random_range(-1.0..1.0));
            let p = DVec3::new(
                0.0011 + i as f64 * 0.00199 + rng.random_range(-1e-5..1e-5),
                0.0012 + rng.random_range(-1e-4..1e-4),
                0.0011 + k as f64 * 0.00199,
            );
            let v = DVec3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.01..0.01), rng.random_range(-0.1..0.1));
            let w = DVec3::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
            g.push(p, r, RHO, v, w);
        }
    }
    let mut geom = Geometry::domain_box(PILE_BOX, [true, true, true, true, true, false], 0.35);
    geom.obstacle_names = vec!["box".into(), "spheres".into()];
    geom.boxes.push(BoxObstacle { min: DVec3::new(0.0195, 0.0, 0.0), max: DVec3::new(0.03, 0.0024, 0.01), friction: 0.4, obstacle: 0 });
    geom.spheres.push(ObstacleSphere { centre: DVec3::new(0.0105, 0.0012, 0.031), radius: 0.001, friction: 0.3, obstacle: 1 });
    (g, geom)
}


/// `--set` overrides that make `configs/column.toml` a 12-grain column of 0.02 s (4 x 3
/// grains, settled for 0.02 s, stored in `dir/prepared`): the small DEM run of the CLI and
/// output tests.
pub fn small_column_sets(dir: &std::path::Path) -> Vec<String> {
    [
        "scene.columns=4",
        "scene.rows=3",
        "scene.gate_x=0.012",
        "scene.settle_max_time=0.02",
        "run.max_time=0.02",
        "run.series_interval=0.002",
        "run.particle_output_interval=0.01",
        "dem.critical_ratio=0.01",
        "scene.settle_critical_ratio=0.01",
        "scene.settle_stiffness_scale=1.0",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(std::iter::once(format!("scene.prepared_dir=\"{}\"", dir.join("prepared").display())))
    .collect()
}

/// The small pile of the settling tests: 6 x 10 grains of radius 1 mm +- 10% on a grid of
/// 2.205 mm in a 13.2 x 2.4 mm cell with walls and floor, under gravity, reproducible.
/// Returns the solver and its step [s].
pub fn small_pile(p: DemParams) -> (CpuDem, f64) {
    small_pile_seeded(p, 0)
}

/// [`small_pile`] with the radii and offsets drawn from seed number `k` (0: `small_pile`'s).
pub fn small_pile_seeded(p: DemParams, k: u64) -> (CpuDem, f64) {
    let size = [0.0132, 0.0024, 0.03];
    let geom = Geometry::domain_box(size, [true, true, true, true, true, false], 0.35);
    let mut list = Vec::new();
    let mut seed = 12345u64 + 7919 * k;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5
    };
    let h = 2.205e-3;
    for k in 0..10 {
        for i in 0..6 {
            let r = 1e-3 * (1.0 + 0.1 * rnd());
            let pos = DVec3::new((i as f64 + 0.5) * h + 1e-4 * rnd(), 1.2e-3 + 2e-4 * rnd(), (k as f64 + 0.5) * h);
            list.push((pos, r, DVec3::ZERO, DVec3::ZERO));
        }
    }
    let dt = p.dt;
    (cpu(p, geom, size, grains(&list)), dt)
}

/// The largest grain speed of a solver [m/s].
pub fn max_speed(s: &CpuDem) -> f64 {
    (0..s.grains.len()).map(|i| s.grains.vel(i).length()).fold(0.0, f64::max)
}

/// Kinetic (translation and rotation) and potential energy (above z = 0, gravity 9.81
/// m/s^2 along -z) of a solver's grains [J].
pub fn energies(s: &CpuDem) -> (f64, f64) {
    let g = &s.grains;
    let kin: f64 = (0..g.len()).map(|i| 0.5 * g.mass[i] * g.vel(i).length_squared() + 0.5 * g.inertia[i] * g.omega(i).length_squared()).sum();
    let pot: f64 = (0..g.len()).map(|i| g.mass[i] * 9.81 * g.pos(i).z).sum();
    (kin, pot)
}
