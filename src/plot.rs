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

/// Points a curve is averaged down to: per-update rows are noisy and can number tens of
/// thousands.
const CURVE_POINTS: usize = 300;

/// `(env steps in millions, value)` averaged over consecutive bins of rows.
fn binned(rows: &[MetricsRow], value: impl Fn(&MetricsRow) -> f32) -> Vec<(f64, f64)> {
    let per_bin = rows.len().div_ceil(CURVE_POINTS).max(1);
    rows.chunks(per_bin)
        .map(|bin| {
            let n = bin.len() as f64;
            let x = bin.iter().map(|r| r.env_steps as f64).sum::<f64>() / n / 1e6;
            let y = bin.iter().map(|r| f64::from(value(r))).sum::<f64>() / n;
            (x, y)
        })
        .collect()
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
        .light_line_style(WHITE)
        .x_desc("env steps (millions)")
        .y_desc("success factor")
        .label_style(("sans-serif", 15))
        .draw()?;
    sf.draw_series(LineSeries::new(
        binned(rows, |r| r.success_factor),
        BLUE.stroke_width(2),
    ))?;

    let returns = binned(rows, |r| r.mean_return);
    let (lo, hi) = returns
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &(_, y)| {
            (lo.min(y), hi.max(y))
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
        .build_cartesian_2d(0.0..steps, lo..hi)?;
    ret.configure_mesh()
        .light_line_style(WHITE)
        .x_desc("env steps (millions)")
        .y_desc("mean return")
        .label_style(("sans-serif", 15))
        .draw()?;
    ret.draw_series(LineSeries::new(returns, RED.stroke_width(2)))?;
    root.present()?;
    Ok(())
}
