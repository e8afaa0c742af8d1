//! The device's copy bandwidth: the yardstick of a memory-bound kernel (FluidX3D reports
//! its D3Q19 kernels as a share of it).

use std::time::Instant;

use crate::error::{Error, Result};

use super::GpuContext;

/// Bytes read plus bytes written per second [B/s] of `reps` buffer-to-buffer copies of
/// `bytes` bytes (capped at the adapter's largest buffer), after one warm-up copy.
pub fn copy_bandwidth(ctx: &GpuContext, bytes: u64, reps: u32) -> Result<f64> {
    let d = &ctx.device;
    let bytes = bytes.min(d.limits().max_buffer_size) / 4 * 4;
    let make = |label| {
        d.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: bytes, usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false })
    };
    let (a, b) = (make("copy source"), make("copy target"));
    let wait = || d.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| Error::Gpu(format!("device poll failed: {e}")));
    let submit = |n: u32| {
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("copy bandwidth") });
        for _ in 0..n {
            enc.copy_buffer_to_buffer(&a, 0, &b, 0, bytes);
        }
        ctx.queue.submit([enc.finish()]);
    };
    submit(1);
    wait()?;
    let t = Instant::now();
    submit(reps.max(1));
    wait()?;
    Ok(2.0 * bytes as f64 * reps.max(1) as f64 / t.elapsed().as_secs_f64())
}
