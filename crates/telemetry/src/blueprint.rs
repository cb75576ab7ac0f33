//! The layout a recording opens on.

use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TimeSeriesView, Vertical};

/// The world on the left, curves on the right, grouped so that series of one scale share a
/// plot (step counters would flatten the rest).
pub fn blueprint() -> Blueprint {
    let plot = |name: &str, series: &[&str]| {
        TimeSeriesView::new(name)
            .with_contents(series.iter().map(|s| format!("+ /metrics/{s}")))
            .into()
    };
    Blueprint::new(Horizontal::new([
        Spatial2DView::new("world").with_origin("/world").into(),
        Vertical::new([
            plot(
                "success",
                &[
                    "success_factor",
                    "protagonist_sf",
                    "antagonist_sf",
                    "**/success_factor",
                ],
            ),
            plot(
                "returns and losses",
                &[
                    "mean_return",
                    "mean_discounted_return",
                    "policy_loss",
                    "value_loss",
                    "entropy",
                    "regret",
                ],
            ),
            TimeSeriesView::new("curriculum")
                .with_origin("/curriculum")
                .into(),
            plot("throughput", &["steps_per_s"]),
        ])
        .into(),
    ]))
}
