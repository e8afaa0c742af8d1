//! The crate's error type: every failure says what went wrong and where.

/// Errors of configuration, input files, the GPU and the run itself.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad configuration: file, key, value and reason.
    #[error("config error: {0}")]
    Config(String),
    /// A bad input file (particle file, obstacle file).
    #[error("input error: {0}")]
    Input(String),
    /// No adapter, or the scene does not fit the adapter's limits.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The run diverged (NaN, energy growth, contact table overflow): the cause.
    #[error("run diverged: {0}")]
    Diverged(String),
    /// Output could not be written.
    #[error("output error: {0}")]
    Output(String),
    /// I/O error with context.
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
    /// The run was stopped by SIGINT or SIGTERM after writing a checkpoint.
    #[error("interrupted: {0}")]
    Interrupted(String),
}

/// Exit status of `granflow-gpu` for each kind of failure (README, "Exit codes"), so that a
/// batch script can tell a config error from a divergence. 2 is a command-line usage
/// error (clap's own).
pub mod exit_code {
    /// Finished.
    pub const OK: u8 = 0;
    /// Command-line usage error (unknown option, missing argument).
    pub const USAGE: u8 = 2;
    /// Bad config or input file (particle file, checkpoint that does not match).
    pub const CONFIG: u8 = 3;
    /// A file could not be read or written (full disk, read-only folder).
    pub const IO: u8 = 4;
    /// The run diverged (non-finite values, energy growth, Mach limit).
    pub const DIVERGED: u8 = 5;
    /// Stopped by SIGINT / SIGTERM; a checkpoint was written (`run --resume`).
    pub const INTERRUPTED: u8 = 6;
    /// No GPU adapter, or the scene does not fit it.
    pub const GPU: u8 = 7;
}

impl Error {
    /// The exit status for this error ([`exit_code`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Config(_) | Error::Input(_) => exit_code::CONFIG,
            Error::Output(_) | Error::Io(..) => exit_code::IO,
            Error::Diverged(_) => exit_code::DIVERGED,
            Error::Interrupted(_) => exit_code::INTERRUPTED,
            Error::Gpu(_) => exit_code::GPU,
        }
    }
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
