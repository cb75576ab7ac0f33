//! PNG figures drawn with plotters' bitmap backend and the bundled DejaVu Sans font, so
//! nothing depends on the system's fonts.

use std::path::Path;
use std::sync::Once;

use anyhow::Result;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::agent::MetricsRow;

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and valid; registration only fails on a bad font.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Success factor and mean return over env steps, one panel each.
pub fn learning_curve(rows: &[MetricsRow], title: &str, path: &Path) -> Result<()> {
    register();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 26))?;
    let (top, bottom) = root.split_vertically(340);
    let steps = rows.last().map_or(1, |r| r.env_steps.max(1)) as f64 / 1e6;

    let mut sf = ChartBuilder::on(&top)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..steps, 0.0..1.0)?;
    sf.configure_mesh()
        .x_desc("env steps (millions)")
        .y_desc("success factor")
        .label_style(("sans-serif", 15))
        .draw()?;
    sf.draw_series(LineSeries::new(
        rows.iter()
            .map(|r| (r.env_steps as f64 / 1e6, f64::from(r.success_factor))),
        BLUE.stroke_width(2),
    ))?;

    let (lo, hi) = rows.iter().fold((f32::MAX, f32::MIN), |(lo, hi), r| {
        (lo.min(r.mean_return), hi.max(r.mean_return))
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let mut ret = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..steps, f64::from(lo)..f64::from(hi))?;
    ret.configure_mesh()
        .x_desc("env steps (millions)")
        .y_desc("mean return")
        .label_style(("sans-serif", 15))
        .draw()?;
    ret.draw_series(LineSeries::new(
        rows.iter()
            .map(|r| (r.env_steps as f64 / 1e6, f64::from(r.mean_return))),
        RED.stroke_width(2),
    ))?;
    root.present()?;
    Ok(())
}
