//! The interactive sandbox: the world drawn by our own wgpu pipeline inside an egui layout,
//! keyboard flight, policy playback, and training or UED runs on a background thread.
//!
//! - [`scene`] and [`camera`]: what a frame shows and where (pure, tested without a GPU).
//! - [`render`]: the instanced wgpu pipeline (`shaders/world.wgsl`) and its egui callback.
//! - [`gpu`] and [`offscreen`]: headless devices with an explicit adapter, and renders to
//!   images through the same pipeline and egui renderer as the window.
//! - [`sandbox`], [`playback`], [`controls`], [`runner`]: the model, play/pause/speed and
//!   the steps a frame asks for, the key mapping, and the run worker (none of them draws).
//! - [`workshop`], [`editor`], [`feasibility_watch`], [`race`]: the level workshop: what
//!   the Level tab holds, the editor's gestures, snap and history, the A* check on a thread
//!   of its own, and two pilots raced on one level (none of them draws either).
//! - [`error`]: what can fail, and what to do about it ([`error::AppError`]).
//! - [`ui`]: the egui frame, a file per panel, and the training form's job
//!   ([`ui::job_form`]); [`window`]: winit plumbing around it; [`bundled`]: the policy
//!   shipped in the binary.

pub mod bundled;
pub mod camera;
pub mod controls;
pub mod editor;
pub mod error;
pub mod feasibility_watch;
pub mod gpu;
pub mod offscreen;
pub mod playback;
pub mod race;
pub mod render;
pub mod runner;
pub mod sandbox;
pub mod scene;
pub mod ui;
#[cfg(feature = "window")]
pub mod window;
pub mod workshop;

pub use gpu::AdapterChoice;
pub use offscreen::Offscreen;
pub use playback::Playback;
pub use sandbox::Sandbox;
pub use ui::SandboxApp;
