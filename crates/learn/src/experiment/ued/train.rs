//! Training one method and seed: the UED run itself (and the thesis method's antagonist
//! before it), chunk by chunk, with the test curve and the validation points between the
//! chunks.

use std::path::{Path, PathBuf};

use crate::error::{LearnError, Result};

use super::selection::{HeldOut, Selection, ValidationPoint};
use super::{
    ANTAGONIST_SHARE, Arm, CURVE_FILE, SELECTION_FILE, TEST_POINTS, UedExperiment, UedProgress,
    VALIDATION_POINTS,
};
use crate::agent::checkpoint::CHECKPOINT_FILE;
use crate::agent::{Budget, Control, MetricsRow, RunConfig, TrainConfig, Trainer};
use crate::eval::EvalOptionsDraft;
use crate::fsutil::{read_json, write_json};
use crate::ued::{Method, Step, UedConfig, UedConfigDraft, UedRow, UedRun};
use crate::workers::or_every_core;
use quadseek_sim::{EnvPreset, LevelSource, RandomisedConditions, SimConfig, derive_seed};

/// Whether the run in `dir` has its whole test curve: trained to its end.
pub(super) fn is_finished(dir: &Path) -> bool {
    read_json::<Vec<(f64, f64)>>(&dir.join(CURVE_FILE)).is_ok_and(|c| c.len() as u64 == TEST_POINTS)
}

/// Trains one method and seed, or resumes it from its last checkpoint, or, when its test
/// curve is complete, only returns that. The caller holds the run's lock.
///
/// At every [`VALIDATION_POINTS`]-th of the budget the protagonist is flown greedily on the
/// validation levels, and the best so far is kept in `selected/` (see [`Selection`]); every
/// second of those points is also a point of the test curve.
pub(super) fn train_method(
    experiment: &UedExperiment,
    arm: Arm,
    seed: u32,
    budget: u64,
    dir: &Path,
    held_out: &HeldOut,
    progress: &mut dyn FnMut(UedProgress<'_>),
) -> Result<Vec<(f64, f64)>> {
    let curve_file = dir.join(CURVE_FILE);
    let selection_file = dir.join(SELECTION_FILE);
    // Missing (a fresh run) or unreadable, they start empty.
    if is_finished(dir) {
        return read_json(&curve_file);
    }
    let mut curve: Vec<(f64, f64)> = read_json(&curve_file).unwrap_or_default();
    let mut selection: Selection = read_json(&selection_file).unwrap_or_default();
    let method = arm.method;
    let mut config = UedConfigDraft::new(method, u64::from(seed));
    config.train = TrainConfig::defaults(experiment.algorithm).edited(|t| {
        t.recurrent = arm.recurrent;
        t.threads = or_every_core(experiment.threads);
    })?;
    config.ranges.families = experiment.families;
    config.sim = config.sim.edited(|d| {
        d.rules.reward = experiment.reward;
        d.motion.dynamics = experiment.dynamics;
        d.sensors.state = experiment.state;
    })?;
    if experiment.design_conditions {
        config.design_conditions()?;
    }
    let pre = PathBuf::from(format!("{}-antagonist", dir.display()));
    if method == Method::Thesis {
        config.antagonist = Some(pre.clone());
    }
    let config = config.build()?;
    let mut run = if UedRun::has_checkpoint(dir) {
        let run = UedRun::resume(dir)?;
        if *run.config() != config {
            return Err(LearnError::Usage(format!(
                "{} holds a run with other settings than this experiment's; move it away or choose another --out",
                dir.display()
            )));
        }
        run
    } else {
        curve.clear();
        selection = Selection::default();
        if method == Method::Thesis {
            pretrain_antagonist(seed, &config, budget, &pre)?;
        }
        UedRun::new(config, dir)?
    };
    // A crash between the two writes below leaves the curve one point ahead.
    curve.truncate(selection.points.len() / 2);
    let options = EvalOptionsDraft {
        threads: experiment.threads,
        ..EvalOptionsDraft::default()
    }
    .build()?;
    for point in selection.points.len() as u64 + 1..=VALIDATION_POINTS {
        let target = budget * point / VALIDATION_POINTS;
        if run.budget_steps() < target {
            let chunk = Budget {
                env_steps: Some(target),
                ..Budget::default()
            };
            run.run(chunk, &mut |row: &UedRow, _: &Step, _: &UedRun| {
                progress(UedProgress::Iteration(row));
                Control::Continue
            })?;
            crate::interrupt::check()?;
        }
        let policy = run.protagonist().policy()?;
        let sim = run.config().sim.clone();
        let env_steps = run.budget_steps() as f64 / 1e6;
        if point % 2 == 0 {
            curve.push((env_steps, held_out.test_success(&sim, &options, &policy)?));
            write_json(&curve_file, &curve)?;
        }
        let validation = match selection.points.last() {
            // Not trained since (the thesis method's antagonist took this part of the budget).
            Some(last) if last.env_steps == env_steps => last.validation,
            _ => held_out.validation_success(&sim, &options, &policy)?,
        };
        // The run's checkpoint at the end of the chunk wrote the files a selection copies.
        selection.add(
            dir,
            ValidationPoint {
                env_steps,
                validation,
            },
        )?;
        write_json(&selection_file, &selection)?;
    }
    Ok(curve)
}

/// The thesis method's antagonist: a normal agent trained at env 2.2 for
/// [`ANTAGONIST_SHARE`] of the budget, on the protagonist's reward (regret compares their
/// returns), resumed if an earlier invocation was interrupted.
fn pretrain_antagonist(seed: u32, config: &UedConfig, budget: u64, dir: &Path) -> Result<()> {
    let steps = (budget as f64 * ANTAGONIST_SHARE).round() as u64;
    let mut trainer = if dir.join(CHECKPOINT_FILE).exists() {
        Trainer::resume(dir)?
    } else {
        // The protagonists' drone, under the space the curriculum designs in as domain
        // randomisation, so that the thesis's antagonist trains under the conditions too.
        let sim = SimConfig::for_preset(EnvPreset::ENV_2_2).edited(|d| {
            d.rules.reward = config.sim.rules().reward;
            d.rules.actions = config.sim.rules().actions;
            d.motion.dynamics = config.sim.motion().dynamics;
            d.sensors.state = config.sim.sensors().state;
            let airframe = config.sim.randomised();
            d.randomised = RandomisedConditions {
                dr_action_latency: airframe.dr_action_latency,
                dr_mass: airframe.dr_mass,
                dr_drag: airframe.dr_drag,
                dr_lag: airframe.dr_lag,
                ..config.ranges.conditions
            };
        })?;
        let run = RunConfig::new(
            derive_seed(u64::from(seed), 0xA5),
            LevelSource::Generated,
            sim,
            config.train.clone(),
        )?;
        Trainer::new(run, dir)?
    };
    trainer.train(
        Budget {
            env_steps: Some(steps),
            ..Budget::default()
        },
        &mut |_: &MetricsRow| Control::Continue,
    )?;
    Ok(crate::interrupt::check()?)
}

#[cfg(test)]
mod tests {
    use super::super::{SELECTED_DIR, scratch, tiny};
    use super::*;
    use crate::agent::checkpoint::POLICY_FILE;

    #[test]
    fn an_interrupted_run_resumes_where_it_stopped() {
        let dir = scratch("experiment-resume");
        let experiment = tiny(&dir);
        let held_out = HeldOut::new(1, 4, SimConfig::default().object_size()).unwrap();
        let dr = Arm {
            method: Method::Dr,
            recurrent: None,
        };
        // One 16,384-step iteration (64 envs × 256 steps) per validation point.
        let budget = VALIDATION_POINTS * 16_384;
        // Trains run `run`, panicking at iteration `stop_at`; returns the curve and the
        // iterations flown.
        let train = |run: &str, stop_at: Option<u64>| {
            let mut flown = Vec::new();
            let mut progress = |p: UedProgress<'_>| {
                if let UedProgress::Iteration(row) = p {
                    assert_ne!(Some(row.iteration), stop_at, "interrupted");
                    flown.push(row.iteration);
                }
            };
            let dir = dir.join(run);
            let curve = train_method(&experiment, dr, 0, budget, &dir, &held_out, &mut progress);
            (curve.unwrap(), flown)
        };
        let (whole, _) = train("whole", None);
        assert_eq!(whole.len() as u64, TEST_POINTS);
        let interrupted =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| train("split", Some(6))));
        assert!(interrupted.is_err());
        let split = dir.join("split");
        let partial: Vec<(f64, f64)> = read_json(&split.join(CURVE_FILE)).unwrap();
        assert_eq!(
            partial.len(),
            2,
            "the points before the interruption are kept"
        );
        let mut quiet = |_: UedProgress<'_>| {};
        let other_seed = train_method(&experiment, dr, 1, budget, &split, &held_out, &mut quiet);
        let message = other_seed.unwrap_err().to_string();
        assert!(message.contains("other settings"), "{message}");
        let (resumed, flown) = train("split", None);
        let rest: Vec<u64> = (6..=VALIDATION_POINTS).collect();
        assert_eq!(flown, rest, "from the last checkpoint");
        assert_eq!(resumed, whole);
        assert_eq!(
            std::fs::read(split.join(POLICY_FILE)).unwrap(),
            std::fs::read(dir.join("whole").join(POLICY_FILE)).unwrap()
        );
        let selection: Selection = read_json(&split.join(SELECTION_FILE)).unwrap();
        assert_eq!(selection.points.len() as u64, VALIDATION_POINTS);
        let best = selection.best().unwrap();
        assert!(
            selection
                .points
                .iter()
                .all(|p| p.validation <= best.validation)
        );
        assert!(split.join(SELECTED_DIR).join(POLICY_FILE).exists());
        // Finished, it is not trained again.
        assert_eq!(train("split", Some(1)).0, whole);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
