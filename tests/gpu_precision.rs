//! f32 GPU positions keep increments far below the f32 resolution of the coordinate
//! (physics.md 1.9): a grain at 1 mm/s with dt = 5e-8 s moves 5e-11 m per step.

mod common;

use common::*;
use glam::DVec3;
use granflow::dem::geometry::Geometry;
use granflow::dem::gpu::GpuDem;
use granflow::dem::grid::Grid;
use granflow::dem::step::DemBackend;

#[test]
fn slow_grain_moves_the_right_distance_on_the_gpu() {
    let Some(ctx) = gpu() else { return };
    let mut p = params([0.0; 3], 1e-3, |c| c.rolling_coefficient = 0.0);
    p.set_dt(5e-8);
    let size = [0.2, 0.01, 0.2];
    let v = 1e-3;
    let g = grains(&[(DVec3::new(0.1, 0.005, 0.1), 1e-3, DVec3::new(v, 0.0, -v), DVec3::ZERO)]);
    let steps = 2_000u64;
    let mut s = GpuDem::new(ctx, p.clone(), Geometry::default(), Grid::new(size, 1e-3, 1), g, 5000).unwrap();
    s.advance(steps).unwrap();
    let end = s.snapshot().unwrap().grains.pos(0);
    let expect = v * steps as f64 * p.dt;
    let dx = end.x - 0.1;
    let dz = 0.1 - end.z;
    assert!((dx - expect).abs() / expect < 1e-3, "moved {dx:.6e} m in x, expected {expect:.6e} m");
    assert!((dz - expect).abs() / expect < 1e-3, "moved {dz:.6e} m in -z, expected {expect:.6e} m");
}
