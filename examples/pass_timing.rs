//! Time each DEM pass on the default adapter and on the CPU for the a = 4 column's grid
//! grains: `cargo run --release --example pass_timing [repeats]`.

use std::sync::Arc;
use std::time::Instant;

use granflow::dem::cpu::{bin::bin_particles, contacts::{contacts, CellWalk}, gear_correct::gear_correct, gear_predict::gear_predict};
use granflow::dem::gpu::{GpuDem, Pass};
use granflow::dem::grid::Grid;
use granflow::dem::params::DemParams;
use granflow::dem::state::ContactTable;
use granflow::dem::step::CpuDem;
use granflow::gpu::GpuContext;

fn main() {
    let reps: u32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(200);
    let l = granflow::scene::load(std::path::Path::new("configs/column.toml"), &[]).unwrap();
    let mut grains = granflow::scene::column::grid_grains(&l);
    let (r_min, r_max) = grains.radius_range();
    let p = DemParams::new(&l.config.dem, l.config.run.gravity, r_min, 1.0);
    grains.set_dt(p.dt);
    let mut geom = granflow::dem::geometry::Geometry::domain_box(l.config.domain.size, l.config.domain.walls, 0.35);
    geom.add_gate(0.035, 0.35);
    let grid = Grid::new(l.config.domain.size, r_max, grains.len());
    let ctx = Arc::new(GpuContext::new(None, granflow::dem::gpu::needs(grains.len(), &p)).unwrap());
    println!("adapter: {}", ctx.describe());
    let mut g = GpuDem::new(ctx, p.clone(), geom.clone(), grid, grains.clone(), 100).unwrap();
    for pass in [Pass::GearPredict, Pass::Bin, Pass::ListNeighbours, Pass::Contacts, Pass::GearCorrect, Pass::GearCorrectPredict, Pass::VerletDrift, Pass::VerletKick, Pass::VerletKickDrift] {
        g.run_pass(pass).unwrap();
        let t = Instant::now();
        for _ in 0..reps {
            g.run_pass(pass).unwrap();
        }
        println!("gpu {pass:?}: {:.1} us per dispatch group (with submit + wait)", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    }
    // in one submission, as a step runs them: what each pass adds per step
    g.run_pass(Pass::Bin).unwrap();
    g.run_pass(Pass::ListNeighbours).unwrap();
    for (what, passes, on_request) in [
        ("drift", vec![Pass::VerletDrift], true),
        ("kick", vec![Pass::VerletKick], true),
        ("contacts", vec![Pass::Contacts], true),
        ("bin + list, not asked for", vec![Pass::Bin, Pass::ListNeighbours], true),
        ("bin + list, run", vec![Pass::Bin, Pass::ListNeighbours], false),
    ] {
        let t = Instant::now();
        g.run_passes(&passes, reps as u64, on_request).unwrap();
        println!("gpu {what}, {reps} in one submission: {:.1} us each", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    }
    use granflow::dem::step::DemBackend;
    let t = Instant::now();
    g.advance(reps as u64).unwrap();
    println!("gpu full step, {reps} steps in one submission: {:.1} us per step", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    let mut c = CpuDem::new(p.clone(), geom.clone(), grid, grains.clone());
    let mut t_out = ContactTable::new(grains.len(), p.max_contacts);
    let t = Instant::now();
    for _ in 0..reps {
        gear_predict(&mut c.grains);
    }
    println!("cpu gear_predict: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    let t = Instant::now();
    for _ in 0..reps {
        bin_particles(&mut c.bins, &c.grid, &c.grains);
    }
    println!("cpu bin: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    let t = Instant::now();
    for _ in 0..reps {
        contacts(&c.params, &c.geom, &CellWalk { grid: &c.grid, bins: &c.bins }, &c.grains, &c.tables[0], &mut t_out, &mut c.forces);
    }
    println!("cpu contacts: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
    let t = Instant::now();
    for _ in 0..reps {
        gear_correct(&c.params, &mut c.grains, &c.forces);
    }
    println!("cpu gear_correct: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / reps as f64);
}
