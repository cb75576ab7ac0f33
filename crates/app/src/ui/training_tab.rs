//! The Training tab: the form of a training or UED run, then the run's controls (pause,
//! resume, stop), its status and last figures, and saving its policy elsewhere. The job the
//! form describes is built by [`JobForm::job_spec`]; `training_run.rs` starts the run and
//! takes in what it reports.

use std::path::{Path, PathBuf};

use egui::{RichText, Ui};

use super::SandboxApp;
use super::curves::CurvesOf;
use super::job_form::{JobForm, RunKind, UED_ALGORITHMS};
use crate::runner::Job;
use quadseek_learn::agent::{Algorithm, MetricsRow};
use quadseek_learn::ued::{BufferView, Method, UedRow};
use quadseek_sim::error::describe;
use quadseek_sim::{EnvPreset, Level};

/// The training tab: its form, the run it started and what the run reported.
pub struct TrainingPanel {
    pub form: JobForm,
    pub job: Option<Job>,
    pub metrics: Vec<MetricsRow>,
    pub ued_rows: Vec<UedRow>,
    /// The kind of run the rows are of, kept after it ends.
    pub curves_of: CurvesOf,
    /// The level the curriculum proposed last.
    pub live_level: Option<Level>,
    /// The curriculum's buffer as of its last iteration.
    pub curriculum: Option<BufferView>,
    /// Fly each fresh copy of the policy in the sandbox.
    pub watch_live: bool,
    pub save_to: String,
    pub status: String,
}

impl Default for TrainingPanel {
    fn default() -> Self {
        TrainingPanel {
            form: JobForm::default(),
            job: None,
            metrics: Vec::new(),
            ued_rows: Vec::new(),
            curves_of: CurvesOf::default(),
            live_level: None,
            curriculum: None,
            watch_live: true,
            save_to: String::new(),
            status: String::new(),
        }
    }
}

impl TrainingPanel {
    /// Notes the kind of the running job's rows; called before polling it, since the poll
    /// that brings its last rows also drops it.
    pub(super) fn note_run(&mut self) {
        if let Some(job) = &self.job {
            self.curves_of = CurvesOf::of(&job.spec.kind);
        }
    }
}

impl SandboxApp {
    /// The form while no run goes, then the run's controls, status and last figures.
    pub(super) fn training_tab(&mut self, ui: &mut Ui) {
        let running = self.training.job.is_some();
        ui.add_enabled_ui(!running, |ui| job_form_ui(ui, &mut self.training.form));
        ui.separator();
        let t = &mut self.training;
        match &t.job {
            None => {
                if ui.button("Start").clicked() {
                    self.start_job();
                }
            }
            Some(job) => {
                ui.horizontal(|ui| {
                    let paused = job.paused();
                    if ui.button(if paused { "Resume" } else { "Pause" }).clicked() {
                        job.set_paused(!paused);
                    }
                    if ui.button("Stop").clicked() {
                        job.stop();
                        t.status = "stopping after this update…".to_owned();
                    }
                });
            }
        }
        let t = &mut self.training;
        if !t.status.is_empty() {
            ui.label(&t.status);
        }
        ui.checkbox(&mut t.watch_live, "Fly the live policy here");
        if let Some(row) = t.metrics.last() {
            ui.label(format!(
                "{} env steps · {} episodes · SF {:.2} · {:.0} steps/s",
                row.env_steps, row.episodes, row.success_factor, row.steps_per_s
            ));
        }
        if let Some(row) = t.ued_rows.last() {
            let regret = if t.curves_of.estimates_regret() {
                format!(" · regret {:.2}", row.regret)
            } else {
                String::new()
            };
            ui.label(format!(
                "iteration {} · {:.0}×{:.0} px, {:.1} obstacles ({:.1} %) · SF {:.2}{regret}",
                row.iteration,
                row.width,
                row.height,
                row.obstacles,
                100.0 * row.density,
                row.protagonist_sf
            ));
        }
        if let Some(job) = &t.job
            && let crate::runner::JobKind::Ued(config) = &job.spec.kind
            && let Some(reason) = config.method.no_buffer_reason()
        {
            ui.label(RichText::new(reason).weak());
        }
        self.curriculum_view(ui);
        let t = &mut self.training;
        if t.job.is_none() && (!t.metrics.is_empty() || !t.ued_rows.is_empty()) {
            // The button first: the field then takes the width left, never more.
            ui.horizontal(|ui| {
                if ui.button("Save policy").clicked() {
                    let result =
                        copy_policy(&PathBuf::from(&t.form.out_dir), &PathBuf::from(&t.save_to));
                    match result {
                        Ok(()) => t.status = format!("saved the policy to {}", t.save_to),
                        Err(e) => t.status = describe(&e),
                    }
                }
                ui.add(egui::TextEdit::singleline(&mut t.save_to).hint_text("copy policy to…"));
            });
        }
    }
}

/// The form of the run to start.
fn job_form_ui(ui: &mut Ui, f: &mut JobForm) {
    egui::Grid::new("training").num_columns(2).show(ui, |ui| {
        ui.label("Run");
        egui::ComboBox::from_id_salt("run kind")
            .selected_text(match f.kind {
                RunKind::Train => "train".to_owned(),
                RunKind::Ued(m) => format!("ued: {}", m.name()),
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.kind, RunKind::Train, "train");
                for method in Method::ALL {
                    ui.selectable_value(
                        &mut f.kind,
                        RunKind::Ued(method),
                        format!("ued: {}", method.name()),
                    );
                }
            });
        ui.end_row();
        ui.label("Algorithm");
        ui.horizontal(|ui| {
            for algo in [Algorithm::Ppo, Algorithm::A2c, Algorithm::Dqn] {
                ui.add_enabled_ui(f.offers(algo), |ui| {
                    ui.radio_value(&mut f.algorithm, algo, algo.name())
                        .on_disabled_hover_text(UED_ALGORITHMS);
                });
            }
        });
        ui.end_row();
        ui.label("Memory");
        ui.horizontal(|ui| {
            ui.checkbox(&mut f.recurrent, "GRU")
                .on_hover_text("A recurrent core between the encoder and the heads (A2C, PPO)");
            ui.add_enabled(
                f.recurrent,
                egui::DragValue::new(&mut f.gru_units)
                    .range(1..=256)
                    .suffix(" units"),
            );
        });
        ui.end_row();
        if f.kind == RunKind::Train {
            ui.label("Env");
            egui::ComboBox::from_id_salt("train env")
                .selected_text(f.env.map_or("grid".to_owned(), |p| format!("env {p}")))
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut f.env, None, "grid");
                    for preset in EnvPreset::grid() {
                        ui.selectable_value(&mut f.env, Some(preset), format!("env {preset}"));
                    }
                });
            ui.end_row();
        }
        if f.kind == RunKind::Ued(Method::Thesis) {
            ui.label("Antagonist");
            ui.add(
                egui::TextEdit::singleline(&mut f.antagonist).hint_text("trained run directory"),
            );
            ui.end_row();
        }
        ui.label("Env steps");
        ui.add(
            egui::DragValue::new(&mut f.million_steps)
                .range(0.01..=1000.0)
                .speed(0.1)
                .suffix(" M"),
        );
        ui.end_row();
        ui.label("Minutes");
        ui.add(
            egui::DragValue::new(&mut f.max_minutes)
                .range(0.1..=1440.0)
                .speed(0.1),
        );
        ui.end_row();
        ui.label("Seed");
        ui.add(egui::DragValue::new(&mut f.seed));
        ui.end_row();
        ui.label("Output");
        ui.text_edit_singleline(&mut f.out_dir);
        ui.end_row();
        ui.checkbox(&mut f.record, "Rerun log");
        ui.add_enabled(
            f.record,
            egui::TextEdit::singleline(&mut f.rerun_path).hint_text("FILE.rrd"),
        );
        ui.end_row();
    });
    ui.label(RichText::new("Sensors, actions and reward come from the Simulation tab.").weak());
}

/// Copies a run's policy and config into `to` (the "Save policy" button).
fn copy_policy(from: &Path, to: &Path) -> crate::error::Result<()> {
    use crate::error::AppError;
    if to.as_os_str().is_empty() {
        return Err(AppError::Usage(
            "give a directory to save the policy to".into(),
        ));
    }
    let files = &quadseek_learn::agent::checkpoint::POLICY_FILES;
    Ok(quadseek_learn::fsutil::copy_files(from, to, files)?)
}
