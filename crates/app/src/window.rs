//! The window: winit's event loop, egui-winit for input, egui-wgpu's painter for the surface.
//!
//! Only plumbing lives here; everything drawn is [`SandboxApp::ui`]. The world renderer is
//! installed into the painter's egui renderer once the surface (and so the device and its
//! format) exists.

use std::num::NonZeroU32;
use std::sync::Arc;
use std::time::Instant;

use crate::error::{AppError, Result};
use egui::ViewportId;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::offscreen::install_world_renderer;
use super::ui::SandboxApp;
use quadseek_telemetry::palette;

struct Running {
    window: Arc<Window>,
    input: egui_winit::State,
    painter: egui_wgpu::winit::Painter,
    ctx: egui::Context,
    /// When egui asked to be redrawn next, if it did.
    repaint_at: Option<Instant>,
}

struct Handler {
    app: SandboxApp,
    running: Option<Running>,
    error: Option<crate::error::AppError>,
}

/// Opens the window and runs until it is closed. With no display this is an error that
/// says what to use instead.
pub fn run(app: SandboxApp) -> Result<()> {
    let no_display = std::env::var_os("DISPLAY").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && cfg!(all(unix, not(target_os = "macos")));
    if no_display {
        return Err(AppError::Window(
            "no display to open a window on (neither DISPLAY nor WAYLAND_DISPLAY is set). \
             Run `quadseek render ...` for images, or `quadseek train|ued|eval|bench` headless"
                .into(),
        ));
    }
    let event_loop = EventLoop::new().map_err(|e| {
        AppError::Window(format!(
            "cannot open a window: {e}. Use `quadseek render` for images"
        ))
    })?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut handler = Handler {
        app,
        running: None,
        error: None,
    };
    event_loop
        .run_app(&mut handler)
        .map_err(|e| AppError::Window(format!("the window's event loop failed: {e}")))?;
    handler.error.map_or(Ok(()), Err)
}

impl Handler {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running> {
        let monitor = event_loop
            .primary_monitor()
            .or_else(|| event_loop.available_monitors().next())
            .map(|m| m.size().to_logical::<f64>(m.scale_factor()));
        let attributes = Window::default_attributes()
            .with_title("quadseek")
            .with_inner_size(first_size(monitor));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| AppError::Window(format!("cannot create the window: {e}")))?,
        );
        let ctx = egui::Context::default();
        let mut painter = pollster::block_on(egui_wgpu::winit::Painter::new(
            ctx.clone(),
            egui_wgpu::WgpuConfiguration::default(),
            false,
            egui_wgpu::RendererOptions::default(),
        ));
        pollster::block_on(painter.set_window(ViewportId::ROOT, Some(Arc::clone(&window))))
            .map_err(|e| AppError::Window(format!("cannot draw into the window: {e}")))?;
        let state = painter
            .render_state()
            .ok_or_else(|| AppError::Window("the window has no GPU device".into()))?;
        eprintln!(
            "quadseek: drawing with {}",
            egui_wgpu::adapter_info_summary(&state.adapter.get_info())
        );
        install_world_renderer(&state);
        let input = egui_winit::State::new(
            ctx.clone(),
            ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            painter.max_texture_side(),
        );
        Ok(Running {
            window,
            input,
            painter,
            ctx,
            repaint_at: None,
        })
    }

    fn redraw(&mut self) {
        let Some(running) = &mut self.running else {
            return;
        };
        let raw = running.input.take_egui_input(&running.window);
        let app = &mut self.app;
        let mut full = running.ctx.run_ui(raw, |ui| app.ui(ui));
        running
            .input
            .handle_platform_output(&running.window, std::mem::take(&mut full.platform_output));
        let primitives = running.ctx.tessellate(full.shapes, full.pixels_per_point);
        running.painter.paint_and_update_textures(
            ViewportId::ROOT,
            full.pixels_per_point,
            palette::OUTSIDE,
            &primitives,
            &mut full.textures_delta,
            Vec::new(),
            &running.window,
        );
        running.repaint_at = full
            .viewport_output
            .get(&ViewportId::ROOT)
            .and_then(|v| Instant::now().checked_add(v.repaint_delay));
    }
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(running) => {
                running.window.request_redraw();
                self.running = Some(running);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(running) = &mut self.running else {
            return;
        };
        let response = running.input.on_window_event(&running.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let (Some(w), Some(h)) =
                    (NonZeroU32::new(size.width), NonZeroU32::new(size.height))
                {
                    running.painter.on_window_resized(ViewportId::ROOT, w, h);
                }
            }
            WindowEvent::RedrawRequested => self.redraw(),
            _ => {}
        }
        if response.repaint
            && let Some(running) = &self.running
        {
            running.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(running) = &self.running else {
            return;
        };
        match running.repaint_at {
            Some(at) if at <= Instant::now() => {
                running.window.request_redraw();
                event_loop.set_control_flow(ControlFlow::Poll);
            }
            Some(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}

/// The window's first size: 1440×900, or 90 % of the monitor it opens on where that is
/// smaller, so title bar, task bar and every panel fit on a 1366×768 or 1280×720 screen.
fn first_size(monitor: Option<winit::dpi::LogicalSize<f64>>) -> winit::dpi::LogicalSize<f64> {
    let (mut width, mut height) = (1440.0, 900.0);
    if let Some(m) = monitor {
        width = f64::min(width, 0.9 * m.width);
        height = f64::min(height, 0.9 * m.height);
    }
    winit::dpi::LogicalSize::new(width, height)
}

#[cfg(test)]
mod tests {
    use super::*;
    use winit::dpi::LogicalSize;

    #[test]
    fn the_first_window_fits_its_monitor() {
        assert_eq!(first_size(None), LogicalSize::new(1440.0, 900.0));
        let large = first_size(Some(LogicalSize::new(2560.0, 1440.0)));
        assert_eq!(large, LogicalSize::new(1440.0, 900.0));
        let small = first_size(Some(LogicalSize::new(1366.0, 768.0)));
        assert!(small.width <= 1366.0 * 0.9 && small.height <= 768.0 * 0.9);
        let hd = first_size(Some(LogicalSize::new(1280.0, 720.0)));
        assert_eq!(hd, LogicalSize::new(1152.0, 648.0));
    }
}
