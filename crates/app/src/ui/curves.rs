//! The bottom panel: the live curves of the Training tab's run, a training run's or a
//! curriculum's.
//!
//! Which plots and curves a run gets is [`curve_columns`], a plain function of
//! [`CurvesOf`], so it is tested without a window; the ticks are [`tick_marks`] and
//! [`tick_label`].

use std::ops::RangeInclusive;

use egui::Ui;
use egui_plot::{GridInput, GridMark, Legend, Line, Plot, PlotPoints};

use super::SandboxApp;
use crate::runner::JobKind;
use quadseek_learn::agent::MetricsRow;
use quadseek_learn::ued::{Method, UedRow};

/// The kind of run the curves are of, which decides what they can show.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CurvesOf {
    #[default]
    Training,
    Ued(Method),
}

impl CurvesOf {
    pub fn of(kind: &JobKind) -> CurvesOf {
        match kind {
            JobKind::Train(_) => CurvesOf::Training,
            JobKind::Ued(config) => CurvesOf::Ued(config.method),
        }
    }

    /// Whether the run trains an antagonist (PAIRED, the thesis method).
    pub fn has_antagonist(self) -> bool {
        matches!(self, CurvesOf::Ued(m) if m.has_antagonist())
    }

    /// Whether the run's rows carry a regret: the runner estimates it from the antagonist's
    /// scores, so a method without one writes 0.
    pub fn estimates_regret(self) -> bool {
        self.has_antagonist()
    }

    /// Whether the run keeps a level buffer whose mean score its rows carry (PLR⊥, ACCEL,
    /// SFL).
    pub fn has_buffer(self) -> bool {
        matches!(self, CurvesOf::Ued(m) if m.no_buffer_reason().is_none())
    }
}

/// One curve: a column of the run's rows against env steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Series {
    SuccessFactor,
    MeanReturn,
    PolicyLoss,
    ValueLoss,
    Entropy,
    StepsPerS,
    ProtagonistSf,
    AntagonistSf,
    Regret,
    BufferScore,
    Obstacles,
    /// Percent of the level's area.
    Density,
    Width,
    Height,
}

impl Series {
    pub fn name(self) -> &'static str {
        match self {
            Series::SuccessFactor => "success factor",
            Series::MeanReturn => "mean return",
            Series::PolicyLoss => "policy loss",
            Series::ValueLoss => "value loss",
            Series::Entropy => "entropy",
            Series::StepsPerS => "steps/s",
            Series::ProtagonistSf => "protagonist SF",
            Series::AntagonistSf => "antagonist SF",
            Series::Regret => "regret",
            Series::BufferScore => "buffer mean score",
            Series::Obstacles => "obstacles",
            Series::Density => "density",
            Series::Width => "width",
            Series::Height => "height",
        }
    }

    /// This series over the env steps of a run's `metrics` (training) or `ued_rows`.
    fn points(self, metrics: &[MetricsRow], ued_rows: &[UedRow]) -> PlotPoints<'static> {
        let train = |f: fn(&MetricsRow) -> f32| -> PlotPoints<'static> {
            metrics
                .iter()
                .map(|r| [r.env_steps as f64, f64::from(f(r))])
                .collect()
        };
        let ued = |f: fn(&UedRow) -> f32| -> PlotPoints<'static> {
            ued_rows
                .iter()
                .map(|r| [r.env_steps as f64, f64::from(f(r))])
                .collect()
        };
        match self {
            Series::SuccessFactor => train(|r| r.success_factor),
            Series::MeanReturn => train(|r| r.mean_return),
            Series::PolicyLoss => train(|r| r.policy_loss),
            Series::ValueLoss => train(|r| r.value_loss),
            Series::Entropy => train(|r| r.entropy),
            Series::StepsPerS => train(|r| r.steps_per_s),
            Series::ProtagonistSf => ued(|r| r.protagonist_sf),
            Series::AntagonistSf => ued(|r| r.antagonist_sf),
            Series::Regret => ued(|r| r.regret),
            Series::BufferScore => ued(|r| r.buffer_mean_score),
            Series::Obstacles => ued(|r| r.obstacles),
            Series::Density => ued(|r| r.density * 100.0),
            Series::Width => ued(|r| r.width),
            Series::Height => ued(|r| r.height),
        }
    }
}

/// One plot: curves that share a unit, which its y axis names.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec {
    pub id: &'static str,
    pub y_label: &'static str,
    pub series: Vec<Series>,
}

impl PlotSpec {
    fn new(id: &'static str, y_label: &'static str, series: Vec<Series>) -> PlotSpec {
        PlotSpec {
            id,
            y_label,
            series,
        }
    }
}

/// The bottom panel's columns, each a stack of plots, for a run of `of`: only the curves
/// the run records, and no plot mixing units.
pub fn curve_columns(of: CurvesOf) -> Vec<Vec<PlotSpec>> {
    use Series::*;
    let CurvesOf::Ued(_) = of else {
        return vec![
            vec![PlotSpec::new(
                "success",
                "success factor",
                vec![SuccessFactor],
            )],
            vec![PlotSpec::new(
                "return",
                "return, loss",
                vec![MeanReturn, PolicyLoss, ValueLoss, Entropy],
            )],
            vec![PlotSpec::new("speed", "steps/s", vec![StepsPerS])],
        ];
    };
    let mut success = vec![ProtagonistSf];
    if of.has_antagonist() {
        success.push(AntagonistSf);
    }
    let mut columns = vec![vec![PlotSpec::new("success", "success factor", success)]];
    if of.estimates_regret() {
        columns.push(vec![PlotSpec::new(
            "regret",
            "regret (disc. return)",
            vec![Regret],
        )]);
    }
    if of.has_buffer() {
        columns.push(vec![PlotSpec::new(
            "buffer",
            "buffer mean score",
            vec![BufferScore],
        )]);
    }
    columns.push(vec![
        PlotSpec::new("obstacles", "obstacles", vec![Obstacles]),
        PlotSpec::new("density", "density (%)", vec![Density]),
    ]);
    columns.push(vec![PlotSpec::new(
        "size",
        "size (px)",
        vec![Width, Height],
    )]);
    columns
}

/// The smallest gap, in points, between two grid lines (egui_plot's default, set
/// explicitly since [`tick_marks`] reads its step from it).
const GRID_MIN_PX: f32 = 8.0;
/// Gaps between labelled ticks: egui_plot hides an x label closer than 60 points to the
/// next, and fades a y label closer than 30.
const X_LABEL_PX: f64 = 80.0;
const Y_LABEL_PX: f64 = 30.0;

/// Grid marks at 1, 2 or 5 × 10ⁿ, the largest ones (which carry the labels) at least
/// `label_px` points apart on an axis of `value_per_px`. egui_plot's default steps by
/// powers of ten, which on a narrow plot can leave no labelled tick but 0.
pub fn tick_marks(bounds: (f64, f64), value_per_px: f64, label_px: f64) -> Vec<GridMark> {
    let wanted = value_per_px * label_px;
    if !(wanted.is_finite() && wanted > 0.0 && bounds.0.is_finite() && bounds.1.is_finite()) {
        return Vec::new();
    }
    let decade = 10f64.powf(wanted.log10().floor());
    let (major, minors) = match wanted / decade {
        m if m <= 1.0 => (decade, 5),
        m if m <= 2.0 => (2.0 * decade, 4),
        m if m <= 5.0 => (5.0 * decade, 5),
        _ => (10.0 * decade, 5),
    };
    let minor = major / f64::from(minors);
    let first = (bounds.0 / minor).ceil() as i64;
    let last = (bounds.1 / minor).floor() as i64;
    (first..=last)
        .map(|k| GridMark {
            value: k as f64 * minor,
            step_size: if k % i64::from(minors) == 0 {
                major
            } else {
                minor
            },
        })
        .collect()
}

/// A tick's text: short enough to fit a narrow plot (`50k`, `1.5M`), with the decimals
/// its step needs.
pub fn tick_label(value: f64, step: f64, range: &RangeInclusive<f64>) -> String {
    if value == 0.0 {
        return "0".to_owned();
    }
    let magnitude = range.start().abs().max(range.end().abs());
    let (scale, suffix) = if magnitude >= 1e6 {
        (1e6, "M")
    } else if magnitude >= 1e4 {
        (1e3, "k")
    } else {
        (1.0, "")
    };
    let decimals = (-(step / scale).log10().floor()).max(0.0) as usize;
    format!("{:.*}{suffix}", decimals, value / scale)
}

fn marks(label_px: f64) -> impl Fn(GridInput) -> Vec<GridMark> {
    move |input| {
        let value_per_px = input.base_step_size / f64::from(GRID_MIN_PX);
        tick_marks(input.bounds, value_per_px, label_px)
    }
}

impl SandboxApp {
    /// The plots of [`curve_columns`] side by side, a column's plots stacked.
    pub(super) fn curves(&mut self, ui: &mut Ui) {
        let t = &self.training;
        let columns = curve_columns(t.curves_of);
        let height = (ui.available_height() - 8.0).max(150.0);
        ui.columns(columns.len(), |uis| {
            for (ui, stack) in uis.iter_mut().zip(&columns) {
                let gap = ui.spacing().item_spacing.y;
                let each = (height - gap * (stack.len() - 1) as f32) / stack.len() as f32;
                for (i, spec) in stack.iter().enumerate() {
                    let mut plot = Plot::new(spec.id)
                        .height(each)
                        .y_axis_label(spec.y_label)
                        .grid_spacing(egui::Rangef::new(GRID_MIN_PX, 300.0))
                        .x_grid_spacer(marks(X_LABEL_PX))
                        .y_grid_spacer(marks(Y_LABEL_PX))
                        .x_axis_formatter(|m, r| tick_label(m.value, m.step_size, r))
                        .y_axis_formatter(|m, r| tick_label(m.value, m.step_size, r))
                        // A flat curve (no regret yet, a fixed obstacle count) would
                        // otherwise get egui_plot's fallback scale, the x axis's span.
                        .include_y(0.0)
                        .include_y(1.0);
                    if i + 1 == stack.len() {
                        plot = plot.x_axis_label("env steps");
                    }
                    if spec.series.len() > 1 {
                        plot = plot.legend(Legend::default());
                    }
                    plot.show(ui, |plot| {
                        for series in &spec.series {
                            plot.line(Line::new(
                                series.name(),
                                series.points(&t.metrics, &t.ued_rows),
                            ));
                        }
                    });
                }
            }
        });
    }
}
