//! Subnormal numbers flushed to zero on a thread of the CPU path while it steps.
//!
//! A grain at rest keeps decaying values in Gear's scaled derivatives (`x_3 = dt^3/6
//! d^3x/dt^3`, `w_2`, `w_3`, ...): each corrector scales them down, geometrically, until
//! they pass below the smallest normal f64 (2.2e-308) and go on as subnormals, which the
//! processor handles in microcode at tens of times the cost of a normal operation. On the
//! settled column about 700 of 1275 grains carry subnormal `x_3` and `w_2`, `w_3` after
//! 5000 steps. Such a value is below 1e-300 of every length, speed or rotation the model
//! resolves: added to a normal value it leaves every bit as it is, and over 0.1-0.3 s of the
//! column flushing changed only values already below 1e-150. Over a whole collapse the flow's
//! chaos can amplify even those: some runs end otherwise than with gradual underflow, within
//! the seed scatter (docs/validation.md, "Subnormal values flushed to zero"). The GPU's f32
//! passes may flush their own (WGSL allows it).
//!
//! [`FlushToZero`] sets the x86-64 flags FTZ (results) and DAZ (inputs) of the thread's
//! MXCSR for its life and puts back the caller's on drop; elsewhere it changes nothing.

/// While it lives, the thread that made it flushes subnormal f32 and f64 results and
/// inputs to zero (x86-64: MXCSR bits FTZ, 1 << 15, and DAZ, 1 << 6); dropped, the thread's
/// earlier mode is back. On other processors it does nothing.
#[must_use = "the mode holds only while the guard lives"]
pub struct FlushToZero {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

/// MXCSR's flush-to-zero (FTZ) and denormals-are-zero (DAZ) bits.
#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);

#[cfg(target_arch = "x86_64")]
fn read_mxcsr() -> u32 {
    let mut v: u32 = 0;
    // SAFETY: stores the thread's MXCSR into `v`; no other effect
    unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut v, options(nostack, preserves_flags)) };
    v
}

#[cfg(target_arch = "x86_64")]
fn write_mxcsr(v: u32) {
    // SAFETY: loads `v` into the thread's MXCSR; `v` is a value read from it with only the
    // FTZ and DAZ bits changed, which every x86-64 processor with SSE2 has
    unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &v, options(nostack, preserves_flags, readonly)) };
}

impl FlushToZero {
    /// Flush subnormals on this thread until the guard is dropped.
    pub fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let saved = read_mxcsr();
            write_mxcsr(saved | FTZ_DAZ);
            Self { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        Self {}
    }

    /// Whether this thread flushes subnormals now (always false off x86-64).
    pub fn active() -> bool {
        #[cfg(target_arch = "x86_64")]
        return read_mxcsr() & FTZ_DAZ == FTZ_DAZ;
        #[cfg(not(target_arch = "x86_64"))]
        false
    }
}

impl Default for FlushToZero {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for FlushToZero {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        write_mxcsr(self.saved);
    }
}
