//! Adapter selection and device creation with the limits a scene needs.

use crate::error::{Error, Result};

/// What a scene needs of the device.
#[derive(Debug, Clone, Copy, Default)]
pub struct Needs {
    /// Largest single storage binding [bytes].
    pub max_binding_bytes: u64,
    /// Storage buffers bound to one compute shader.
    pub storage_buffers_per_stage: u32,
    /// Human description of the scene size, for messages ("1275 grains").
    pub what: &'static str,
}

/// A device and queue on a chosen adapter.
pub struct GpuContext {
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter description: name, type, backend.
    pub info: wgpu::AdapterInfo,
}

/// The native backends compiled in for this platform (Cargo.toml): Vulkan on Linux
/// (lavapipe where no GPU exists), Metal on macOS, DX12 and Vulkan on Windows.
pub const BACKENDS: wgpu::Backends = wgpu::Backends::PRIMARY;

/// A new wgpu instance over the platform's native backends ([`BACKENDS`]).
pub fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = BACKENDS;
    // The indirect dispatches (the DEM's neighbour-list rebuild, the LBM's active tiles)
    // take counts that this program's own passes compute within the limits; wgpu's
    // validation of them would add a dispatch before each (unless WGPU_VALIDATION_INDIRECT_CALL asks).
    if std::env::var_os("WGPU_VALIDATION_INDIRECT_CALL").is_none() {
        desc.flags.remove(wgpu::InstanceFlags::VALIDATION_INDIRECT_CALL);
    }
    wgpu::Instance::new(desc)
}

/// All adapters found, with their limits (for `granflow-gpu info`).
pub fn list_adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits)> {
    let inst = instance();
    pollster::block_on(inst.enumerate_adapters(BACKENDS))
        .into_iter()
        .map(|a| (a.get_info(), a.limits()))
        .collect()
}

/// One-line description of an adapter.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
}

impl GpuContext {
    /// Pick an adapter (the first whose name contains `name`, or the default high-performance
    /// one) and request a device with the limits in `needs`; fails with a clear message when
    /// none exists or the scene does not fit.
    pub fn new(name: Option<&str>, needs: Needs) -> Result<Self> {
        Self::open(name, &mut |_| Ok(needs))
    }

    /// As [`GpuContext::new`], with what the scene needs decided from the chosen adapter's
    /// limits (e.g. how to split a lattice over buffers); `needs_of` may refuse with a
    /// message.
    pub fn open(name: Option<&str>, needs_of: &mut dyn FnMut(&wgpu::Limits) -> Result<Needs>) -> Result<Self> {
        let inst = instance();
        let adapter = match name {
            Some(n) => pollster::block_on(inst.enumerate_adapters(BACKENDS))
                .into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&n.to_lowercase()))
                .ok_or_else(|| Error::Gpu(format!("no adapter whose name contains `{n}` (see `granflow-gpu info`)")))?,
            None => pollster::block_on(inst.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                ..Default::default()
            }))
            .map_err(|e| {
                Error::Gpu(format!(
                    "no Vulkan adapter found ({e}); install mesa-vulkan-drivers for the software adapter, or use --backend cpu"
                ))
            })?,
        };
        let info = adapter.get_info();
        let have = adapter.limits();
        let needs = needs_of(&have)?;
        let mut limits = wgpu::Limits::default();
        if needs.max_binding_bytes > limits.max_storage_buffer_binding_size as u64 {
            if needs.max_binding_bytes > have.max_storage_buffer_binding_size as u64 || needs.max_binding_bytes > have.max_buffer_size {
                return Err(Error::Gpu(format!(
                    "{} needs a storage binding of {} MiB; adapter {} allows {} MiB",
                    needs.what,
                    needs.max_binding_bytes >> 20,
                    info.name,
                    have.max_storage_buffer_binding_size >> 20
                )));
            }
            limits.max_storage_buffer_binding_size = have.max_storage_buffer_binding_size;
            limits.max_buffer_size = have.max_buffer_size;
        }
        if needs.storage_buffers_per_stage > limits.max_storage_buffers_per_shader_stage {
            if needs.storage_buffers_per_stage > have.max_storage_buffers_per_shader_stage {
                return Err(Error::Gpu(format!(
                    "{} binds {} storage buffers per shader; adapter {} allows {}",
                    needs.what, needs.storage_buffers_per_stage, info.name, have.max_storage_buffers_per_shader_stage
                )));
            }
            limits.max_storage_buffers_per_shader_stage = needs.storage_buffers_per_stage;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("granflow"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open device on {}: {e}", info.name)))?;
        Ok(Self { adapter, device, queue, info })
    }

    /// Adapter description for summaries.
    pub fn describe(&self) -> String {
        describe(&self.info)
    }
}
