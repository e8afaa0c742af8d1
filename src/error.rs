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
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
