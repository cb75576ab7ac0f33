//! Rendering without a window: the world alone (`quadseek render`) or the whole app frame
//! (`render --with-panel`, the screenshots, the GUI tests), through the same pipeline and
//! egui renderer the window uses.

use crate::error::Result;
use glam::Vec2;
use image::RgbaImage;

use super::camera::Camera;
use super::gpu::{self, AdapterChoice};
use super::render::WorldRenderer;
use super::scene::Scene;
use quadseek_telemetry::palette;

/// Puts a [`WorldRenderer`] where egui-wgpu's paint callbacks find it.
pub fn install_world_renderer(state: &egui_wgpu::RenderState) {
    let renderer = WorldRenderer::new(&state.device, state.target_format);
    state.renderer.write().callback_resources.insert(renderer);
}

/// A headless device with the world renderer installed.
pub struct Offscreen {
    pub state: egui_wgpu::RenderState,
}

/// A render pass into `view` that starts from the background colour.
fn clearing_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    label: &str,
) -> wgpu::RenderPass<'e> {
    let [r, g, b, a] = palette::OUTSIDE.map(f64::from);
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                store: wgpu::StoreOp::Store,
            },
            depth_slice: None,
        })],
        ..Default::default()
    })
}

impl Offscreen {
    /// With egui's predictable (software) texture filtering, so images are the same on
    /// every adapter: screenshots and tests.
    pub fn new(choice: AdapterChoice) -> Result<Offscreen> {
        Offscreen::with_options(choice, egui_wgpu::RendererOptions::PREDICTABLE)
    }

    pub fn with_options(
        choice: AdapterChoice,
        options: egui_wgpu::RendererOptions,
    ) -> Result<Offscreen> {
        let state = gpu::headless(choice, options)?;
        install_world_renderer(&state);
        Ok(Offscreen { state })
    }

    /// One line naming the adapter in use.
    pub fn adapter(&self) -> String {
        gpu::adapter_summary(&self.state)
    }

    /// The world alone, fitted to `width`×`height` unless a camera is given.
    pub fn render_world(
        &self,
        scene: &Scene,
        camera: Option<Camera>,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage> {
        let viewport = Vec2::new(width as f32, height as f32);
        let camera = camera.unwrap_or_else(|| Camera::fit(scene.world, viewport));
        let (texture, view, mut encoder) = self.frame(width, height);
        {
            let mut renderer = self.state.renderer.write();
            let world = renderer
                .callback_resources
                .get_mut::<WorldRenderer>()
                .expect("installed by Offscreen::new");
            world.prepare(
                &self.state.device,
                &self.state.queue,
                0,
                scene,
                &camera,
                viewport,
            );
            let mut pass = clearing_pass(&mut encoder, &view, "world offscreen");
            world.paint(&mut pass, 0);
        }
        self.state.queue.submit([encoder.finish()]);
        gpu::read_back(&self.state, &texture)
    }

    /// Runs `frames` passes of `ui` on a `width`×`height` pixel screen without drawing them
    /// (egui's textures are kept up to date); returns the last pass's output.
    pub fn run_frames(
        &self,
        ctx: &egui::Context,
        width: u32,
        height: u32,
        pixels_per_point: f32,
        frames: usize,
        mut ui: impl FnMut(&mut egui::Ui),
    ) -> egui::FullOutput {
        let size = egui::vec2(width as f32, height as f32) / pixels_per_point;
        let mut output = None;
        for _ in 0..frames.max(1) {
            let mut input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size)),
                max_texture_side: Some(
                    self.state.device.limits().max_texture_dimension_2d as usize,
                ),
                predicted_dt: 1.0 / 60.0,
                ..Default::default()
            };
            input
                .viewports
                .entry(egui::ViewportId::ROOT)
                .or_default()
                .native_pixels_per_point = Some(pixels_per_point);
            let mut full = ctx.run_ui(input, &mut ui);
            self.update_textures(&mut full.textures_delta);
            output = Some(full);
        }
        output.expect("at least one frame ran")
    }

    /// Runs `frames` passes of `ui` (several let egui settle sizes that depend on the
    /// previous frame) and renders the last.
    pub fn render_ui(
        &self,
        ctx: &egui::Context,
        width: u32,
        height: u32,
        pixels_per_point: f32,
        frames: usize,
        ui: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage> {
        let full = self.run_frames(ctx, width, height, pixels_per_point, frames, ui);
        let primitives = ctx.tessellate(full.shapes, pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [width, height],
            pixels_per_point,
        };
        let (texture, view, mut encoder) = self.frame(width, height);
        let mut renderer = self.state.renderer.write();
        let user_buffers = renderer.update_buffers(
            &self.state.device,
            &self.state.queue,
            &mut encoder,
            &primitives,
            &screen,
        );
        {
            let mut pass = clearing_pass(&mut encoder, &view, "app offscreen").forget_lifetime();
            renderer.render(&mut pass, &primitives, &screen);
        }
        drop(renderer);
        self.state
            .queue
            .submit(user_buffers.into_iter().chain([encoder.finish()]));
        gpu::read_back(&self.state, &texture)
    }

    /// A fresh target of `width`×`height`, its view, and an encoder to draw into it.
    fn frame(
        &self,
        width: u32,
        height: u32,
    ) -> (wgpu::Texture, wgpu::TextureView, wgpu::CommandEncoder) {
        let texture = gpu::target_texture(&self.state, width, height);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let encoder = self
            .state
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        (texture, view, encoder)
    }

    /// Applies (and empties) a frame's texture changes.
    fn update_textures(&self, delta: &mut egui::TexturesDelta) {
        let mut renderer = self.state.renderer.write();
        for (id, images) in &delta.set {
            for image in images {
                renderer.update_texture(&self.state.device, &self.state.queue, *id, image);
            }
        }
        for id in &delta.free {
            renderer.free_texture(id);
        }
        delta.clear();
    }
}
