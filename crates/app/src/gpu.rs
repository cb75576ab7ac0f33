//! Headless GPU access: an explicitly chosen adapter, offscreen targets and read-back.
//!
//! On a machine without a GPU, Mesa answers through two software rasterisers: lavapipe
//! (Vulkan, Debian's `mesa-vulkan-drivers`) and llvmpipe (OpenGL through EGL, on every
//! machine with Mesa's EGL). The adapter is picked by a rule the user can override, and
//! reported, because renders (and snapshot tests) differ slightly between rasterisers.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use crate::error::{AppError, Result};
use image::RgbaImage;

/// Which adapter headless rendering uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AdapterChoice {
    /// A software rasteriser if there is one (Vulkan before GL), else any adapter:
    /// software output is the same on every machine.
    #[default]
    Auto,
    Vulkan,
    Gl,
    /// The first hardware GPU.
    Gpu,
}

impl FromStr for AdapterChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(AdapterChoice::Auto),
            "vulkan" => Ok(AdapterChoice::Vulkan),
            "gl" => Ok(AdapterChoice::Gl),
            "gpu" => Ok(AdapterChoice::Gpu),
            _ => Err(format!(
                "adapter: expected `auto`, `vulkan`, `gl` or `gpu`, got `{s}`"
            )),
        }
    }
}

impl fmt::Display for AdapterChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AdapterChoice::Auto => "auto",
            AdapterChoice::Vulkan => "vulkan",
            AdapterChoice::Gl => "gl",
            AdapterChoice::Gpu => "gpu",
        })
    }
}

/// Picks an adapter by `choice`; the error lists what there was.
pub fn pick_adapter(
    adapters: &[wgpu::Adapter],
    choice: AdapterChoice,
) -> Result<wgpu::Adapter, String> {
    let software = |a: &wgpu::Adapter| a.get_info().device_type == wgpu::DeviceType::Cpu;
    let backend = |a: &wgpu::Adapter| a.get_info().backend;
    let found = match choice {
        AdapterChoice::Auto => adapters
            .iter()
            .filter(|a| software(a))
            .min_by_key(|a| backend(a) != wgpu::Backend::Vulkan)
            .or_else(|| adapters.first()),
        AdapterChoice::Vulkan => adapters
            .iter()
            .find(|a| backend(a) == wgpu::Backend::Vulkan),
        AdapterChoice::Gl => adapters.iter().find(|a| backend(a) == wgpu::Backend::Gl),
        AdapterChoice::Gpu => adapters.iter().find(|a| !software(a)),
    };
    found.cloned().ok_or_else(|| {
        let seen: Vec<String> = adapters
            .iter()
            .map(|a| egui_wgpu::adapter_info_summary(&a.get_info()))
            .collect();
        format!(
            "no `{choice}` graphics adapter (found: {}). Without a GPU, install Mesa: \
             `mesa-vulkan-drivers libvulkan1` for lavapipe, or `libegl1 libgl1-mesa-dri` for llvmpipe",
            if seen.is_empty() {
                "none".to_owned()
            } else {
                seen.join("; ")
            }
        )
    })
}

/// A device with egui's renderer on it, created without any window.
pub fn headless(
    choice: AdapterChoice,
    options: egui_wgpu::RendererOptions,
) -> Result<egui_wgpu::RenderState> {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
    setup.native_adapter_selector = Some(Arc::new(move |adapters, _surface| {
        pick_adapter(adapters, choice)
    }));
    let setup = egui_wgpu::WgpuSetup::CreateNew(setup);
    let instance = pollster::block_on(setup.new_instance());
    let config = egui_wgpu::WgpuConfiguration {
        wgpu_setup: setup,
        ..Default::default()
    };
    pollster::block_on(egui_wgpu::RenderState::create(
        &config, &instance, None, options,
    ))
    .map_err(|e| AppError::Gpu(format!("cannot start headless rendering: {e}")))
}

/// One line naming the adapter, for logs and `render`'s report.
pub fn adapter_summary(state: &egui_wgpu::RenderState) -> String {
    egui_wgpu::adapter_info_summary(&state.adapter.get_info())
}

/// A colour target that can be copied back to the CPU.
pub fn target_texture(state: &egui_wgpu::RenderState, width: u32, height: u32) -> wgpu::Texture {
    state.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("offscreen target"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: state.target_format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Copies `texture` (of the state's target format) into an RGBA image.
pub fn read_back(state: &egui_wgpu::RenderState, texture: &wgpu::Texture) -> Result<RgbaImage> {
    let (width, height) = (texture.width(), texture.height());
    let unpadded = width as usize * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = state.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read-back"),
        size: (padded * height as usize) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = state
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded as u32),
                rows_per_image: None,
            },
        },
        texture.size(),
    );
    let submission = state.queue.submit([encoder.finish()]);
    let (sender, receiver) = std::sync::mpsc::channel();
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |r| drop(sender.send(r)));
    state
        .device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(std::time::Duration::from_secs(60)),
        })
        .map_err(|e| AppError::Gpu(format!("the GPU did not finish the frame: {e}")))?;
    receiver
        .recv()
        .map_err(|_| AppError::Gpu("read-back was dropped".into()))?
        .map_err(|e| AppError::Gpu(format!("cannot map the read-back buffer: {e}")))?;
    let mapped = buffer
        .slice(..)
        .get_mapped_range()
        .map_err(|e| AppError::Gpu(format!("cannot read the read-back buffer: {e}")))?;
    let mut pixels = Vec::with_capacity(unpadded * height as usize);
    for row in mapped.chunks_exact(padded) {
        pixels.extend_from_slice(&row[..unpadded]);
    }
    if matches!(
        state.target_format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for px in pixels.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    RgbaImage::from_raw(width, height, pixels)
        .ok_or_else(|| AppError::Gpu("read-back has the wrong size".into()))
}
