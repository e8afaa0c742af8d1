//! SIGINT and SIGTERM: the first one asks the running loop to stop at its next sample
//! with a checkpoint (exit status `INTERRUPTED`); a second one ends the process at once
//! (the last checkpoint stays valid: it is replaced only by a complete file).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Install the handlers (once per process) and return the flag they raise.
pub fn install() -> Arc<AtomicBool> {
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // a second signal while the flag is set exits with the interrupted status
            let _ = signal_hook::flag::register_conditional_shutdown(sig, crate::error::exit_code::INTERRUPTED as i32, flag.clone());
            let _ = signal_hook::flag::register(sig, flag.clone());
        }
        flag
    })
    .clone()
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    FLAG.get().is_some_and(|f| f.load(Ordering::Relaxed))
}
