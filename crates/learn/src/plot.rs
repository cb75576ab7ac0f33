//! PNG figures: learning curves of a training run's metrics rows, success-factor heatmaps,
//! box plots and named curves, for evaluations and experiments. Drawn with plotters'
//! bitmap backend and the bundled DejaVu Sans font, so nothing depends on the system's
//! fonts.

use std::path::Path;
use std::sync::Once;

use crate::error::{LearnError, Result};
use image::ImageEncoder;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

use crate::agent::MetricsRow;

const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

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

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draws a `size` figure in memory and writes it to `path` as PNG atomically, so that a
/// failed or interrupted plot never leaves half an image behind.
fn png(path: &Path, size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> Result<()>) -> Result<()> {
    register();
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded).write_image(
        &pixels,
        size.0,
        size.1,
        image::ColorType::Rgb8,
    )?;
    crate::fsutil::write_file(path, &encoded)
}

/// Success factor and mean return over env steps, one panel each.
pub fn learning_curve(rows: &[MetricsRow], title: &str, path: &Path) -> Result<()> {
    png(path, (1000, 700), |root| {
        draw_learning_curve(root, rows, title)
    })
}

fn draw_learning_curve(root: &Area<'_>, rows: &[MetricsRow], title: &str) -> Result<()> {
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
    Ok(())
}

/// One 3×3 success-factor map: `values[size - 1][density - 1]` in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    pub title: String,
    pub values: [[f64; 3]; 3],
}

const SIZE_LABELS: [&str; 3] = ["1 (250×200)", "2 (400×320)", "3 (800×640)"];
const DENSITY_LABELS: [&str; 3] = ["1 (≈4 %)", "2 (≈6 %)", "3 (≈7.5 %)"];

/// Colour of a success factor: dark blue for 0 through to light green for 1, the thesis's
/// palette (ColorBrewer's YlGnBu, reversed).
fn success_colour(value: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 6] = [
        (8, 29, 88),
        (34, 94, 168),
        (29, 145, 192),
        (65, 182, 196),
        (127, 205, 187),
        (199, 233, 180),
    ];
    let t = value.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Heatmaps side by side (three to a row), each annotated with percentages in the
/// thesis's layout: size down the rows, density across the columns.
pub fn heatmaps(maps: &[Heatmap], path: &Path) -> Result<()> {
    if maps.is_empty() {
        return Err(LearnError::Usage("no heatmaps to draw".into()));
    }
    let columns = maps.len().min(3);
    let rows = maps.len().div_ceil(3);
    let panel = (460u32, 430u32);
    let size = (panel.0 * columns as u32, panel.1 * rows as u32);
    png(path, size, |root| {
        let panels = root.split_evenly((rows, columns));
        for (map, area) in maps.iter().zip(&panels) {
            draw_heatmap(area, map)?;
        }
        Ok(())
    })
}

fn draw_heatmap(area: &Area<'_>, map: &Heatmap) -> Result<()> {
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(46)
        .y_label_area_size(96)
        // `a..b` segments into b - a + 1 cells.
        .build_cartesian_2d((0u32..2).into_segmented(), (0u32..2).into_segmented())?;
    let label = |labels: [&'static str; 3], flip: bool| {
        move |v: &SegmentValue<u32>| match v {
            SegmentValue::CenterOf(i) if *i < 3 => {
                labels[if flip { 2 - *i as usize } else { *i as usize }].to_string()
            }
            _ => String::new(),
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("obstacle density")
        .y_desc("size")
        .x_label_formatter(&label(DENSITY_LABELS, false))
        .y_label_formatter(&label(SIZE_LABELS, true))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (s, row) in map.values.iter().enumerate() {
        // Size 1 at the top: segment 2 from the bottom.
        let y = 2 - s as u32;
        for (d, &value) in row.iter().enumerate() {
            let x = d as u32;
            chart.draw_series(std::iter::once(Rectangle::new(
                [
                    (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                    (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                ],
                success_colour(value).filled(),
            )))?;
            let ink = if value < 0.55 { WHITE } else { BLACK };
            let style = ("sans-serif", 24)
                .into_font()
                .color(&ink)
                .pos(Pos::new(HPos::Center, VPos::Center));
            chart.draw_series(std::iter::once(Text::new(
                format!("{:.0} %", value * 100.0),
                (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
                style,
            )))?;
        }
    }
    Ok(())
}

/// Box plots of success factors in [0, 1], one box per group: the box spans the
/// quartiles, the whiskers reach the most extreme values within 1.5 × the interquartile
/// range, every value is a dot and the mean a red cross.
pub fn boxplot(groups: &[(String, Vec<f64>)], title: &str, path: &Path) -> Result<()> {
    if groups.is_empty() || groups.iter().any(|(_, v)| v.is_empty()) {
        return Err(LearnError::Usage(
            "a box plot needs at least one value in every group".into(),
        ));
    }
    let width = (200 * groups.len() as u32 + 160).clamp(500, 1800);
    png(path, (width, 520), |root| {
        let n = groups.len() as f64;
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..n - 0.5, 0f64..1.0)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_labels(0)
            .y_desc("success factor")
            .label_style(("sans-serif", 14))
            .draw()?;
        let ink = RGBColor(34, 94, 168);
        for (i, (name, values)) in groups.iter().enumerate() {
            let x = i as f64;
            let b = BoxStats::of(values);
            let half = 0.18;
            chart.draw_series([
                Rectangle::new([(x - half, b.q1), (x + half, b.q3)], ink.stroke_width(2)),
                Rectangle::new(
                    [(x - half, b.median), (x + half, b.median)],
                    ink.stroke_width(3),
                ),
            ])?;
            chart.draw_series(
                [
                    vec![(x, b.q3), (x, b.high)],
                    vec![(x, b.q1), (x, b.low)],
                    vec![(x - half / 2.0, b.high), (x + half / 2.0, b.high)],
                    vec![(x - half / 2.0, b.low), (x + half / 2.0, b.low)],
                ]
                .map(|points| PathElement::new(points, ink.stroke_width(2))),
            )?;
            chart.draw_series(values.iter().map(|&v| Circle::new((x, v), 4, ink.filled())))?;
            chart.draw_series([Cross::new((x, b.mean), 7, RED.stroke_width(3))])?;
            let (px, py) = chart.backend_coord(&(x, 0.0));
            root.draw(&Text::new(
                name.clone(),
                (px, py + 12),
                ("sans-serif", 15)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
        }
        Ok(())
    })
}

/// The numbers a box plot draws.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BoxStats {
    low: f64,
    q1: f64,
    median: f64,
    q3: f64,
    high: f64,
    mean: f64,
}

impl BoxStats {
    fn of(values: &[f64]) -> BoxStats {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        // Linear interpolation between order statistics (numpy's default).
        let quantile = |q: f64| {
            let pos = q * (v.len() - 1) as f64;
            let (i, f) = (pos.floor() as usize, pos.fract());
            v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * f
        };
        let (q1, median, q3) = (quantile(0.25), quantile(0.5), quantile(0.75));
        let reach = 1.5 * (q3 - q1);
        let low = v.iter().copied().find(|&x| x >= q1 - reach).unwrap_or(q1);
        let high = v
            .iter()
            .rev()
            .copied()
            .find(|&x| x <= q3 + reach)
            .unwrap_or(q3);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        BoxStats {
            low,
            q1,
            median,
            q3,
            high,
            mean,
        }
    }
}

/// Named `(x, y)` series on one chart, one colour each.
pub fn curves(
    series: &[(String, Vec<(f64, f64)>)],
    title: &str,
    x_desc: &str,
    y_desc: &str,
    path: &Path,
) -> Result<()> {
    let points = series.iter().flat_map(|(_, s)| s.iter());
    let (mut x_max, mut y_min, mut y_max) = (0.0f64, f64::MAX, f64::MIN);
    for &(x, y) in points {
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    if y_min > y_max {
        // No points (a run too short for an iteration, such as a tiny `experiment ued`
        // whose thesis-method budget its antagonist took): empty axes, not an error that
        // would lose the report.
        (y_min, y_max) = (0.0, 1.0);
    } else if y_min == y_max {
        (y_min, y_max) = (y_min - 1.0, y_max + 1.0);
    }
    png(path, (1000, 520), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max.max(1e-9), y_min..y_max)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, (name, s)) in series.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(s.iter().copied(), colour.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_without_points_draw_empty_axes() {
        let path = std::env::temp_dir().join(format!("quadseek-empty-{}.png", std::process::id()));
        let series = [("dr".to_owned(), Vec::new())];
        curves(&series, "nothing yet", "x", "y", &path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn box_stats_follow_the_quartiles_and_fences() {
        let b = BoxStats::of(&[0.5, 0.1, 0.9, 0.7, 0.3]);
        assert_eq!((b.q1, b.median, b.q3), (0.3, 0.5, 0.7));
        assert_eq!((b.low, b.high), (0.1, 0.9));
        assert!((b.mean - 0.5).abs() < 1e-12);
        // 0.0 lies beyond q1 - 1.5 IQR: the whisker stops at the next value.
        let b = BoxStats::of(&[0.0, 0.8, 0.82, 0.84, 0.86, 0.88]);
        assert_eq!(b.low, 0.8);
    }

    #[test]
    fn colours_run_from_dark_blue_to_light_green() {
        assert_eq!(success_colour(0.0), RGBColor(8, 29, 88));
        assert_eq!(success_colour(1.0), RGBColor(199, 233, 180));
        assert_eq!(success_colour(2.0), success_colour(1.0));
    }
}
