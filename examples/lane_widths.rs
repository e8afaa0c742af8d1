//! Time the contact lanes at each width this processor has, interleaved in one process, on
//! the settled column of `granflow-gpu bench` (stored by a first `bench` or `run`):
//! `cargo run --release --example lane_widths [repeats]`. Prints per width the minimum and the median of a call over the repeats
//! (the minimum is what the kernel costs; the median shows how busy the machine is).
//! Every width computes the same results to the bit (tests/neighbours.rs).

use std::time::Instant;

use glam::DVec3;
use granflow::dem::cpu::contact_lanes::{lanes_apply_in, wall_forces_of_width, LaneWidth, WallTouch};
use granflow::dem::cpu::pairs::PairForce;
use granflow::dem::step::CpuDem;

fn main() {
    let reps: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(2000);
    let l = granflow::scene::load(std::path::Path::new("configs/column.toml"), &[]).unwrap();
    let (sc, d) = granflow::dem::run::derive(&l).unwrap();
    assert!(!sc.needs_settling, "no settled column stored yet: run `granflow-gpu bench configs/column.toml --backend cpu` once first");
    let p = d.params.clone();
    let mut geom = sc.geom.clone();
    geom.open_gate();
    let mut dem = CpuDem::new(p.clone(), geom.clone(), d.grid, sc.grains.clone());
    // the state `granflow-gpu bench` times: the settled column, the gate open
    for _ in 0..10 {
        dem.step();
    }
    let (g, list) = (&dem.grains, &dem.pairs);
    let n = list.pairs.len();
    let touches = WallTouch::all(&p, g, &geom.walls, &dem.tables[0]);
    let widths: Vec<LaneWidth> = LaneWidth::ALL.into_iter().filter(|w| w.available()).collect();
    println!("{} grains, {n} listed pairs, {} wall contacts; widths {widths:?}, {reps} repeats", g.len(), touches.len());
    let (mut results, mut flags, mut new, mut scratch) = (vec![PairForce::default(); n], vec![false; n], vec![DVec3::ZERO; n], Vec::new());
    let mut out = Vec::new();
    let mut pair_t = vec![Vec::with_capacity(reps); widths.len()];
    let mut wall_t = vec![Vec::with_capacity(reps); widths.len()];
    for _ in 0..reps {
        for (w, &width) in widths.iter().enumerate() {
            let t = Instant::now();
            lanes_apply_in(width, &p, g, &list.pairs, &list.constants, &list.springs[0], &mut results, &mut flags, &mut new, &mut scratch);
            pair_t[w].push(t.elapsed().as_secs_f64() * 1e6);
            let t = Instant::now();
            wall_forces_of_width(width, &p, g, &touches, &mut out);
            wall_t[w].push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    let touching = flags.iter().filter(|&&f| f).count();
    println!("touching pairs: {touching}");
    for (w, width) in widths.iter().enumerate() {
        let stats = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[0], v[v.len() / 2])
        };
        let ((pm, pmed), (wm, wmed)) = (stats(&mut pair_t[w]), stats(&mut wall_t[w]));
        println!("{width:?}: pairs min {pm:.2} us median {pmed:.2} us | walls min {wm:.2} us median {wmed:.2} us");
    }
}
