//! The bottom panel: the live curves of the Training tab's run, a training run's or a
//! curriculum's.

use egui::Ui;

use super::SandboxApp;
use quadseek_learn::agent::MetricsRow;
use quadseek_learn::ued::UedRow;

impl SandboxApp {
    /// Three plots against env steps: success, return and losses (or regret), and speed (or
    /// the curriculum's level difficulty).
    pub(super) fn curves(&mut self, ui: &mut Ui) {
        use egui_plot::{Legend, Line, Plot, PlotPoints};
        let t = &self.training;
        let series = |f: &dyn Fn(&MetricsRow) -> f64| -> PlotPoints<'static> {
            t.metrics
                .iter()
                .map(|r| [r.env_steps as f64, f(r)])
                .collect()
        };
        let ued = |f: &dyn Fn(&UedRow) -> f64| -> PlotPoints<'static> {
            t.ued_rows
                .iter()
                .map(|r| [r.env_steps as f64, f(r)])
                .collect()
        };
        let height = (ui.available_height() - 8.0).max(150.0);
        ui.columns(3, |columns| {
            Plot::new("success")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[0], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "success factor",
                            series(&|r| f64::from(r.success_factor)),
                        ));
                    } else {
                        plot.line(Line::new(
                            "protagonist SF",
                            ued(&|r| f64::from(r.protagonist_sf)),
                        ));
                        plot.line(Line::new(
                            "antagonist SF",
                            ued(&|r| f64::from(r.antagonist_sf)),
                        ));
                    }
                });
            Plot::new("return")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[1], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "mean return",
                            series(&|r| f64::from(r.mean_return)),
                        ));
                        plot.line(Line::new(
                            "policy loss",
                            series(&|r| f64::from(r.policy_loss)),
                        ));
                        plot.line(Line::new(
                            "value loss",
                            series(&|r| f64::from(r.value_loss)),
                        ));
                        plot.line(Line::new("entropy", series(&|r| f64::from(r.entropy))));
                    } else {
                        plot.line(Line::new("regret", ued(&|r| f64::from(r.regret))));
                    }
                });
            Plot::new("difficulty")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[2], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "steps/s (k)",
                            series(&|r| f64::from(r.steps_per_s) / 1e3),
                        ));
                    } else {
                        plot.line(Line::new("obstacles", ued(&|r| f64::from(r.obstacles))));
                        plot.line(Line::new(
                            "density %",
                            ued(&|r| f64::from(r.density) * 100.0),
                        ));
                        plot.line(Line::new(
                            "width / 100",
                            ued(&|r| f64::from(r.width) / 100.0),
                        ));
                    }
                });
        });
    }
}
