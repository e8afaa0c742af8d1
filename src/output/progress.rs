//! The progress bar of a run (indicatif), hidden with `--quiet`.

/// A progress bar over `total` steps showing the simulated time as its message.
pub fn steps_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(total);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  t = {msg}  elapsed {elapsed_precise}  ETA {eta_precise}").unwrap(),
    );
    pb
}
