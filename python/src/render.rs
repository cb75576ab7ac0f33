//! Frames of `render_mode="rgb_array"`: the app's offscreen renderer, made once per
//! process (a software rasteriser takes about a second to start).

use std::sync::{Mutex, OnceLock};

use anyhow::{Result, anyhow};
use quadseek_app::scene::{Layers, Scene};
use quadseek_app::{AdapterChoice, Offscreen};

static RENDERER: OnceLock<Result<Mutex<Offscreen>, String>> = OnceLock::new();

/// `env`'s world drawn at `width × height` pixels, as the app draws it.
pub fn frame(env: &quadseek_sim::Env, width: u32, height: u32) -> Result<image::RgbaImage> {
    let renderer = RENDERER.get_or_init(|| {
        Offscreen::new(AdapterChoice::Auto)
            .map(Mutex::new)
            .map_err(|e| quadseek_sim::error::describe(&e))
    });
    let offscreen = renderer
        .as_ref()
        .map_err(|e| anyhow!("cannot start the offscreen renderer: {e}"))?
        .lock()
        .map_err(|_| anyhow!("the offscreen renderer failed in another thread"))?;
    let scene = Scene::of_env(env, &[], None, Layers::default());
    Ok(offscreen.render_world(&scene, None, width, height)?)
}
