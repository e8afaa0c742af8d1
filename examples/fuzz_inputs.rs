//! The long fuzz run of the config and particle-file readers: `cargo run --release
//! --example fuzz_inputs -- SECONDS [SEED]` mutates the bundled configs and a particle
//! file until SECONDS have passed and reports the cases run; it stops at the first input
//! that panics or hangs, and prints it.

#[path = "../tests/common/fuzz.rs"]
mod fuzz;

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(600);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let dir = std::env::temp_dir().join(format!("granflow-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // the readers' own error messages are expected; panics are what the run looks for
    let (configs, particles) = fuzz::inputs();
    let start = std::time::Instant::now();
    let until = start + std::time::Duration::from_secs(seconds);
    let n = fuzz::run(&configs, &particles, seed, u64::MAX, Some(until), &dir);
    println!("{n} config and {n} particle-file mutations in {:.0} s (seed {seed}): no panic, no case over {:?}", start.elapsed().as_secs_f64(), fuzz::CASE_LIMIT);
    let _ = std::fs::remove_dir_all(&dir);
}
