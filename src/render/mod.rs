//! The wgpu renderer: device setup, the Phong pass and headless rendering to an image.
//!
//! It reads plain [`crate::scene::view::SceneView`] data and owns every GPU resource; it knows
//! nothing of egui.

pub mod budget;
pub mod coarse;
pub mod culling;
pub(crate) mod draw_list;
pub mod gpu_buffer;
pub mod gpu_data;
pub mod gpu_mesh;
pub mod gpu_timer;
pub mod headless;
pub mod mesh_prep;
pub mod overlay;
pub mod phong;
pub mod pipelines;
pub mod scene_buffers;
pub mod settings;
pub mod shadow;
pub mod shadow_cache;
pub mod shadow_maps;
pub mod shadow_state;
pub mod texels;
pub mod view_changes;
pub mod viewport;

/// Depth format of every Lantern pass: reverse-Z, cleared to 0, nearer is greater.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What the last `prepare` of a pass did, for the Stats panel and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PrepareStats {
    pub bytes_uploaded: u64,
    pub draw_calls: u32,
    /// Triangles drawn, every visible instance counted.
    pub triangles: u64,
    pub visible_objects: u32,
    pub culled_objects: u32,
    /// Pipelines built so far (each specialisation once).
    pub pipelines: u32,
    /// Lights evaluated, summed over visible lit objects (each object's mask).
    pub light_evaluations: u64,
    /// Object slots written to the GPU by the last frame.
    pub slots_uploaded: u32,
    /// Bytes of shadow acceleration structure written by the last frame (part of `bytes_uploaded`).
    pub shadow_bytes_uploaded: u64,
    /// Shadow map views rendered by the last frame.
    pub shadow_passes: u32,
}

/// Why the GPU renderer could not run.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter the headless renderer can use: none at all (no GPU and no software
    /// rasteriser), or only ones that cannot render its float targets. Says which were seen.
    #[error(
        "no GPU adapter found that can render Lantern's images (for a software one install mesa-vulkan-drivers): {0}"
    )]
    NoAdapter(String),
    /// The adapter cannot do what the quality settings ask (a sample count, say).
    #[error("the GPU adapter {adapter} cannot {what}")]
    Unsupported { adapter: String, what: String },
    /// The adapter refused to create a device.
    #[error("the GPU adapter could not create a device: {0}")]
    NoDevice(#[from] wgpu::RequestDeviceError),
    /// The image size is zero or larger than the adapter allows.
    #[error("image size {width}x{height} is not supported; expected 1 to {max} pixels on each side")]
    BadSize { width: u32, height: u32, max: u32 },
    /// The image would need a read-back buffer larger than the adapter's largest buffer.
    #[error(
        "image size {width}x{height} needs {bytes} bytes to read back; this GPU adapter's buffers hold at most {max_bytes}"
    )]
    TooManyPixels { width: u32, height: u32, bytes: u64, max_bytes: u64 },
    /// Reading the rendered image back failed.
    #[error("reading the rendered image back from the GPU failed: {0}")]
    Readback(String),
    /// The GPU refused the work (a buffer past its limits, out of memory, a lost device).
    #[error("the GPU could not draw it: {0}")]
    Gpu(String),
}

/// Makes a device's errors outside any error scope a logged message instead of wgpu's default
/// panic: whatever a scene asks of the GPU, Lantern reports and goes on (the headless renderer
/// also scopes each render and returns [`RenderError::Gpu`]).
pub fn log_uncaptured_errors(device: &wgpu::Device) {
    keep_uncaptured_errors(device, std::sync::Arc::default());
}

/// [`log_uncaptured_errors`], also keeping the first error since the caller last took it in
/// `last` (the cause: what fails after it only follows from it).
pub fn keep_uncaptured_errors(device: &wgpu::Device, last: std::sync::Arc<std::sync::Mutex<Option<String>>>) {
    device.on_uncaptured_error(std::sync::Arc::new(move |error: wgpu::Error| {
        let message = describe_error(&error);
        tracing::error!("the GPU refused work: {message}");
        if let Ok(mut last) = last.lock()
            && last.is_none()
        {
            *last = Some(message);
        }
    }));
}

/// A wgpu error on one line: its kind and what wgpu says of it (the limit passed, say).
fn describe_error(error: &wgpu::Error) -> String {
    let one_line = |text: &str| text.split_whitespace().collect::<Vec<_>>().join(" ");
    match error {
        wgpu::Error::OutOfMemory { source } => format!("out of memory ({})", one_line(&source.to_string())),
        wgpu::Error::Validation { description, .. } => one_line(description),
        wgpu::Error::Internal { description, .. } => format!("internal error: {}", one_line(description)),
    }
}

/// Runs `work` in out-of-memory and validation error scopes on `device`: its result, or the
/// first error the GPU reported for it.
pub fn scoped<T>(device: &wgpu::Device, work: impl FnOnce() -> Result<T, RenderError>) -> Result<T, RenderError> {
    let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
    let invalid = pollster::block_on(validation.pop());
    let out_of_memory = pollster::block_on(memory.pop());
    if let Some(error) = invalid.or(out_of_memory) {
        return Err(RenderError::Gpu(describe_error(&error)));
    }
    match result {
        Ok(result) => result,
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_else(|| "an internal error".to_owned());
            Err(RenderError::Gpu(message))
        }
    }
}

/// The limits Lantern asks of a device: the downlevel defaults, with the adapter's texture size,
/// six storage buffers per stage (the Phong pass's four and the exact shadows' two) and the
/// adapter's largest buffers (a big model's shadow BVH).
pub fn required_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let available = adapter.limits();
    let base = wgpu::Limits::downlevel_defaults().using_resolution(available.clone());
    wgpu::Limits {
        max_storage_buffers_per_shader_stage: base.max_storage_buffers_per_shader_stage.max(6),
        max_storage_buffer_binding_size: available.max_storage_buffer_binding_size,
        max_buffer_size: available.max_buffer_size,
        ..base
    }
}

/// A wgpu device and queue, with the adapter they came from.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Opens the adapter wgpu prefers, honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`, or else
    /// the first one that can render the headless targets (see [`headless_shortfall`]).
    pub fn new_headless() -> Result<Self, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(headless_adapter(&instance))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lantern::device"),
            required_limits: required_limits(&adapter),
            // Timestamps where the adapter has them (the benchmarks' GPU time); nothing else.
            required_features: adapter.features() & gpu_timer::TIMER_FEATURES,
            ..Default::default()
        }))?;
        log_uncaptured_errors(&device);
        Ok(Self { adapter, device, queue })
    }

    /// The adapter's name and backend, for messages.
    pub fn describe(&self) -> String {
        describe(&self.adapter)
    }
}

fn describe(adapter: &wgpu::Adapter) -> String {
    let info = adapter.get_info();
    format!("{} ({:?})", info.name, info.backend)
}

/// Why `adapter` cannot run the headless renderer, or `None` when it can. OpenGL ES adapters
/// without float colour buffers (llvmpipe through EGL, for one) cannot render to the linear
/// float targets, and wgpu would only find out when the pipeline is created.
pub fn headless_shortfall(adapter: &wgpu::Adapter) -> Option<String> {
    if adapter.limits().max_storage_buffers_per_shader_stage < 6 {
        return Some("has fewer than 6 storage buffers per shader stage".into());
    }
    [headless::COLOR_FORMAT, headless::MSAA_COLOR_FORMAT, DEPTH_FORMAT].into_iter().find_map(|format| {
        let features = adapter.get_texture_format_features(format);
        (!features.allowed_usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT))
            .then(|| format!("cannot render to {format:?}"))
    })
}

/// wgpu's preferred adapter when it can render the headless targets; otherwise, unless the
/// environment named one, the first adapter of any backend that can.
async fn headless_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter, RenderError> {
    let mut passed_over = Vec::new();
    match wgpu::util::initialize_adapter_from_env_or_default(instance, None).await {
        Ok(adapter) => match headless_shortfall(&adapter) {
            None => return Ok(adapter),
            Some(why) => passed_over.push(format!("{} {why}", describe(&adapter))),
        },
        Err(e) => passed_over.push(e.to_string()),
    }
    let chosen_by_env = ["WGPU_ADAPTER_NAME", "WGPU_BACKEND"].iter().any(|name| std::env::var_os(name).is_some());
    if !chosen_by_env {
        for adapter in instance.enumerate_adapters(wgpu::Backends::all()).await {
            match headless_shortfall(&adapter) {
                None => {
                    tracing::info!("using {}; passed over: {}", describe(&adapter), passed_over.join("; "));
                    return Ok(adapter);
                }
                Some(why) => passed_over.push(format!("{} {why}", describe(&adapter))),
            }
        }
    }
    passed_over.dedup();
    Err(RenderError::NoAdapter(passed_over.join("; ")))
}
