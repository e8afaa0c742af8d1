//! Diagnostic: run an LBM config on the CPU and print the fastest nodes every interval.
//! `cargo run --release --example lbm_probe -- CONFIG STEPS INTERVAL [KEY=VALUE ...]`
use granflow::lbm::step::{CpuLbm, LbmBackend};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let sets: Vec<String> = a[4..].to_vec();
    let l = granflow::scene::load(std::path::Path::new(&a[1]), &sets).unwrap();
    let steps: u64 = a[2].parse().unwrap();
    let every: u64 = a[3].parse().unwrap();
    let p = granflow::lbm::params::LbmParams::new(&l.config);
    let (lat, _) = granflow::scene::fluid::build(&l, &p).unwrap();
    let mut s = CpuLbm::new(p, lat);
    let mut done = 0;
    while done < steps {
        s.advance(every).unwrap();
        done += every;
        let st = &s.state;
        let mut v: Vec<(f64, usize)> = (0..st.flags.len()).filter(|&n| matches!(st.flags[n] & 3, 1 | 2)).map(|n| (st.cell[n].u.iter().map(|x| x * x).sum::<f64>().sqrt(), n)).collect();
        v.sort_by(|x, y| y.0.partial_cmp(&x.0).unwrap());
        let (umax, n) = v[0];
        let c = st.topo.coords(n);
        let nb: Vec<String> = (1..19).map(|i| match st.topo.step(c, granflow::lbm::lattice::C[i]) { granflow::lbm::state::Source::Node(m) => format!("{}", st.flags[m] & 3), _ => "W".into() }).collect();
        println!("step {done}: umax {umax:.3e} at {c:?} type {} fill {:.3} rho {:.5} tau {:.4} mass {:.4} u {:?} nb {}", st.flags[n] & 3, st.surface[n].fill, st.cell[n].rho, st.cell[n].tau, st.cell[n].mass, st.cell[n].u.map(|x| (x * 1e4).round() / 1e4), nb.join(""));
        if std::env::var("NB").is_ok() {
            // the 5 x 5 neighbourhood in the x-z plane (top row first)
            for dz in (-2i64..=2).rev() {
                let mut line = String::new();
                for dx in -2i64..=2 {
                    let (x, z) = (c[0] as i64 + dx, c[2] as i64 + dz);
                    if x < 0 || z < 0 || x >= st.topo.dims[0] as i64 || z >= st.topo.dims[2] as i64 {
                        line += "      wall            ";
                        continue;
                    }
                    let m = st.topo.index([x as usize, c[1], z as usize]);
                    line += &format!(" t{} f{:.2} uz{:+.1e}", st.flags[m] & 3, st.surface[m].fill, st.cell[m].u[2]);
                }
                println!("   {line}");
            }
        }
        if !umax.is_finite() || umax > 0.3 { break; }
    }
}
