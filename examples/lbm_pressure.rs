//! Diagnostic: how the lattice pressure p = (rho - 1)/3 that the pressure-dependent
//! rheologies read compares with the overburden rho |g| (depth below the free surface),
//! every interval of a CPU run of an LBM config.
//! `cargo run --release --example lbm_pressure -- CONFIG STEPS INTERVAL [KEY=VALUE ...]`
//! Environment: WORST=1 the 12 nodes furthest from the overburden, XLINE=z the cells of
//! layer z, PROFILE=1 the material height of every third column and the fastest node,
//! ROWS=1 a vertical profile at x = 2 and x = nx / 8 (layer y = 0 throughout).
use granflow::lbm::state::{INTERFACE, LIQUID, TYPE_MASK};
use granflow::lbm::step::{CpuLbm, LbmBackend};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let sets: Vec<String> = a[4..].to_vec();
    let l = granflow::scene::load(std::path::Path::new(&a[1]), &sets).unwrap();
    let steps: u64 = a[2].parse().unwrap();
    let every: u64 = a[3].parse().unwrap();
    let p = granflow::lbm::params::LbmParams::new(&l.config);
    let (lat, _) = granflow::scene::fluid::build(&l, &p).unwrap();
    let g = p.gravity[2].abs();
    let mut s = CpuLbm::new(p, lat);
    let mut done = 0;
    while done < steps {
        s.advance(every).unwrap();
        done += every;
        let st = &s.state;
        let mut worst: Vec<(f64, usize, usize, f64, f64)> = Vec::new();
        let [nx, _, nz] = st.topo.dims;
        // per x column: material surface = sum of fill (column of material, y = 0)
        let (mut sum_sq, mut sum_h, mut zero_p, mut nliq, mut sum_dev) = (0.0, 0.0, 0, 0, 0.0);
        let mut tau_hist = [0usize; 4];
        let mut rows = Vec::new();
        for x in 0..nx {
            let mut depth_fill = 0.0;
            for z in (0..nz).rev() {
                let n = st.topo.index([x, 0, z]);
                let ty = st.flags[n] & TYPE_MASK;
                if ty != LIQUID && ty != INTERFACE {
                    continue;
                }
                let f = st.surface[n].fill.clamp(0.0, 1.0);
                depth_fill += 0.5 * f;
                let hydro = g * depth_fill; // rho ~ 1
                depth_fill += 0.5 * f;
                if ty == LIQUID {
                    let pl = (st.cell[n].rho - 1.0) / 3.0;
                    nliq += 1;
                    sum_sq += (pl - hydro).powi(2);
                    worst.push(((pl - hydro).abs(), x, z, pl, hydro));
                    sum_dev += pl - hydro;
                    sum_h += hydro * hydro;
                    if pl <= 0.0 {
                        zero_p += 1;
                    }
                    let t = st.cell[n].tau;
                    tau_hist[if t < 0.51 { 0 } else if t < 1.0 { 1 } else if t < 1.79 { 2 } else { 3 }] += 1;
                    if x == 2 || x == nx / 8 {
                        rows.push(format!("  x {x} z {z} p/hydro {:.3} tau {:.3} |u| {:.2e}", pl / hydro, t, st.cell[n].u.iter().map(|v| v * v).sum::<f64>().sqrt()));
                    }
                }
            }
        }
        println!(
            "step {done} t {:.4} s: liquid {nliq}, rms(p - p_hydro)/rms(p_hydro) {:.3}, mean dev/rms hydro {:.3}, p <= 0 at {:.1}%, tau <0.51 {} <1 {} <1.79 {} max {}",
            done as f64 * s.params.units.dt,
            (sum_sq / sum_h).sqrt(),
            sum_dev / nliq as f64 / (sum_h / nliq as f64).sqrt(),
            100.0 * zero_p as f64 / nliq as f64,
            tau_hist[0], tau_hist[1], tau_hist[2], tau_hist[3]
        );
        worst.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
        let hmax = g * nz as f64;
        let k = worst.len();
        println!("  |p - p_hydro| / (g H_domain): max {:.3} 1% {:.3} 10% {:.3} 50% {:.3}", worst[0].0 / hmax, worst[k / 100].0 / hmax, worst[k / 10].0 / hmax, worst[k / 2].0 / hmax);
        if std::env::var("WORST").is_ok() {
            for w in worst.iter().take(12) {
                println!("  worst x {} z {} p {:.3e} hydro {:.3e}", w.1, w.2, w.3, w.4);
            }
        }
        if let Some(zl) = std::env::var("XLINE").ok().and_then(|v| v.parse::<usize>().ok()) {
            for x in 0..nx {
                let n = st.topo.index([x, 0, zl]);
                let ty = st.flags[n] & TYPE_MASK;
                if ty == 1 || ty == 2 {
                    let c = &st.cell[n];
                    println!("  z {zl} x {x} type {ty} fill {:.3} mass {:.6} p {:.3e} tau {:.3} u [{:.2e} {:.2e}]", st.surface[n].fill, c.mass, (c.rho - 1.0) / 3.0, c.tau, c.u[0], c.u[2]);
                }
            }
        }
        if std::env::var("PROFILE").is_ok() {
            let mut line = String::new();
            let mut umax = (0.0, 0, 0);
            for x in 0..nx {
                let mut h = 0.0;
                for z in 0..nz {
                    let n = st.topo.index([x, 0, z]);
                    let ty = st.flags[n] & TYPE_MASK;
                    if ty == 1 || ty == 2 {
                        h += st.surface[n].fill.clamp(0.0, 1.0);
                        let sp = st.cell[n].u.iter().map(|v| v * v).sum::<f64>().sqrt();
                        if sp > umax.0 {
                            umax = (sp, x, z);
                        }
                    }
                }
                if x % 3 == 0 {
                    line += &format!("{:.1} ", h);
                }
            }
            println!("  h(x) every 3rd column [nodes]: {line}");
            let n = st.topo.index([umax.1, 0, umax.2]);
            println!("  fastest node x {} z {} |u| {:.2e} type {} fill {:.3} tau {:.3} p {:.2e}", umax.1, umax.2, umax.0, st.flags[n] & 3, st.surface[n].fill, st.cell[n].tau, (st.cell[n].rho - 1.0) / 3.0);
        }
        if std::env::var("ROWS").is_ok() {
            for r in rows.iter().step_by(4) {
                println!("{r}");
            }
        }
    }
}
