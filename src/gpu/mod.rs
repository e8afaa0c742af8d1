//! GPU runtime shared by the solvers: device context, buffers, shader loading, readback.

pub mod bandwidth;
pub mod context;
pub mod pipeline;
pub mod readback;
pub mod shaders;

pub use context::GpuContext;
