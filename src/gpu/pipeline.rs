//! Buffer, bind group and pipeline helpers shared by the DEM and LBM drivers (explicit
//! layouts, as in the wgpu compute examples).

use wgpu::util::DeviceExt;

/// How a buffer is bound.
#[derive(Clone, Copy)]
pub enum BindKind {
    /// Uniform buffer.
    Uniform,
    /// Read-only storage.
    Read,
    /// Read-write storage.
    ReadWrite,
}

/// An explicit bind group layout: binding b has kind kinds[b], compute stage only.
pub fn bind_layout(device: &wgpu::Device, label: &str, kinds: &[BindKind]) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = kinds
        .iter()
        .enumerate()
        .map(|(b, k)| wgpu::BindGroupLayoutEntry {
            binding: b as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match k {
                    BindKind::Uniform => wgpu::BufferBindingType::Uniform,
                    BindKind::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    BindKind::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries })
}

/// A bind group binding each buffer whole, in order.
pub fn bind_group(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(b, buf)| wgpu::BindGroupEntry { binding: b as u32, resource: buf.as_entire_binding() })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout, entries: &entries })
}

/// One compute pipeline per entry point of a pass (source from `source(pass)`).
pub fn pipelines(device: &wgpu::Device, source: &dyn Fn(&str) -> String, pass: &str, layout: &wgpu::BindGroupLayout, entries: &[&str]) -> Vec<wgpu::ComputePipeline> {
    pipelines_of(device, pass, source(pass), layout, entries)
}

/// One compute pipeline per entry point of the WGSL `source` (a generated shader).
pub fn pipelines_of(device: &wgpu::Device, pass: &str, source: String, layout: &wgpu::BindGroupLayout, entries: &[&str]) -> Vec<wgpu::ComputePipeline> {
    pipelines_with(device, pass, source, &[layout], entries)
}

/// One compute pipeline per entry point of the WGSL `source`, with bind groups 0, 1, ...
/// of `layouts`.
pub fn pipelines_with(device: &wgpu::Device, pass: &str, source: String, layouts: &[&wgpu::BindGroupLayout], entries: &[&str]) -> Vec<wgpu::ComputePipeline> {
    pipelines_overriding(device, pass, source, layouts, entries, &[])
}

/// [`pipelines_with`] with the values of the shader's `override` constants (name, value;
/// booleans as 0 or 1): the pipeline is compiled with them, so a branch on a constant that
/// is off is not in its code.
pub fn pipelines_overriding(device: &wgpu::Device, pass: &str, source: String, layouts: &[&wgpu::BindGroupLayout], entries: &[&str], constants: &[(&str, f64)]) -> Vec<wgpu::ComputePipeline> {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(pass), source: wgpu::ShaderSource::Wgsl(source.into()) });
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(|l| Some(*l)).collect();
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(pass),
        bind_group_layouts: &groups,
        immediate_size: 0,
    });
    entries
        .iter()
        .map(|e| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(e),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(e),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                cache: None,
            })
        })
        .collect()
}

/// A storage buffer initialised with `bytes` (copyable both ways).
pub fn storage(device: &wgpu::Device, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
    })
}

/// Workgroups for `n` items of 64, split over y past 65535 (shaders use `gid.x + gid.y * 65535 * 64`).
pub fn groups(n: usize) -> (u32, u32) {
    let g = n.div_ceil(64).max(1) as u32;
    if g <= 65535 {
        (g, 1)
    } else {
        (65535, g.div_ceil(65535))
    }
}

