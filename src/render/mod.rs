//! The wgpu renderer: device setup, the Phong pass and headless rendering to an image.
//!
//! It reads plain [`crate::scene::view::SceneView`] data and owns every GPU resource; it knows
//! nothing of egui.

pub mod culling;
pub mod gpu_data;
pub mod headless;
pub mod overlay;
pub mod phong;
pub mod viewport;

/// Why the GPU renderer could not run.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter at all: no GPU and no software rasteriser (install Mesa's lavapipe or llvmpipe).
    #[error("no GPU adapter found (for a software one install mesa-vulkan-drivers or libgl1-mesa-dri): {0}")]
    NoAdapter(#[from] wgpu::RequestAdapterError),
    /// The adapter refused to create a device.
    #[error("the GPU adapter could not create a device: {0}")]
    NoDevice(#[from] wgpu::RequestDeviceError),
    /// The image size is zero or larger than the adapter allows.
    #[error("image size {width}x{height} is not supported; expected 1 to {max} pixels on each side")]
    BadSize { width: u32, height: u32, max: u32 },
    /// Reading the rendered image back failed.
    #[error("reading the rendered image back from the GPU failed: {0}")]
    Readback(String),
}

/// A wgpu device and queue, with the adapter they came from.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Opens the first adapter wgpu finds, honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`.
    pub fn new_headless() -> Result<Self, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lantern::device"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))?;
        Ok(Self { adapter, device, queue })
    }

    /// The adapter's name and backend, for messages.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }
}
