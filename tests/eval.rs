//! Evaluation: scripted policies give known success factors, the grid and the results do
//! not depend on the thread count, and every output file is written.

mod common;

use std::path::Path;

use common::scratch;
use quadseek_learn::agent::{ActionMode, Policy};
use quadseek_learn::eval::levels::{NamedLevel, load_suite};
use quadseek_learn::eval::report::{self, GridHeader, GridResults, Results, SuiteResults};
use quadseek_learn::eval::{
    EvalOptions, EvalOptionsDraft, THESIS_GRID_SEED, evaluate_grid, evaluate_suite, thesis_grid,
};
use quadseek_sim::level::{DroneStart, TargetSpec};
use quadseek_sim::{Action, ActionSet, Level, LevelDraft, SimConfig, SimRng, rng_from_seed};
use rand::RngExt;

fn action(name: &str) -> u32 {
    (0..12)
        .find(|&i| ActionSet::Thesis12.action_name(i) == Some(name))
        .unwrap() as u32
}

/// Always the same action.
struct Constant(u32);

impl Policy for Constant {
    fn observation_size(&self) -> usize {
        SimConfig::default().observation_size()
    }
    fn action_count(&self) -> usize {
        12
    }
    fn probabilities(&mut self, _obs: &[f32], out: &mut [f32]) {
        out.fill(0.0);
        out[self.0 as usize] = 1.0;
    }
    fn act(&mut self, _obs: &[f32], _mode: ActionMode, actions: &mut [Action]) {
        actions.fill(Action::Index(self.0));
    }
}

/// Uniformly random actions from its own seeded stream.
struct Random(SimRng);

impl Policy for Random {
    fn observation_size(&self) -> usize {
        SimConfig::default().observation_size()
    }
    fn action_count(&self) -> usize {
        12
    }
    fn probabilities(&mut self, _obs: &[f32], out: &mut [f32]) {
        out.fill(1.0 / 12.0);
    }
    fn act(&mut self, _obs: &[f32], _mode: ActionMode, actions: &mut [Action]) {
        for a in actions {
            *a = Action::Index(self.0.random_range(0..12));
        }
    }
}

/// An empty 400×320 level: the drone at the left facing +x, the target straight ahead.
fn straight_level(ahead: bool) -> Level {
    let target_x = if ahead { 340.0 } else { 20.0 };
    LevelDraft::empty(
        400.0,
        320.0,
        DroneStart {
            x: 60.0,
            y: 160.0,
            angle_deg: 0.0,
        },
        TargetSpec {
            x: target_x,
            y: 160.0,
        },
    )
    .build()
    .unwrap()
}

fn suite(ahead: bool, n: usize) -> Vec<NamedLevel> {
    (0..n)
        .map(|i| NamedLevel {
            name: format!("level {i}"),
            level: straight_level(ahead),
        })
        .collect()
}

#[test]
fn flying_straight_at_the_target_always_succeeds() {
    let config = SimConfig::default();
    let options = EvalOptionsDraft {
        episodes_per_level: 3,
        ..EvalOptionsDraft::default()
    }
    .build()
    .unwrap();
    let out = evaluate_suite(&config, &suite(true, 4), &options, |_| {
        Constant(action("forward"))
    })
    .unwrap();
    for level in &out {
        assert_eq!((level.tally.episodes, level.tally.successes), (3, 3));
        assert_eq!(level.tally.success_factor(), 1.0);
        // 280 px apart, reached within 32 px, at 4 px/step.
        assert_eq!(level.tally.mean_steps_to_success(), Some(63.0));
    }
}

#[test]
fn flying_away_from_the_target_always_crashes() {
    let config = SimConfig::default();
    let out = evaluate_suite(&config, &suite(false, 5), &EvalOptions::default(), |_| {
        Constant(action("forward"))
    })
    .unwrap();
    for level in &out {
        assert_eq!(level.tally.success_factor(), 0.0);
        assert_eq!(level.tally.collision_rate(), 1.0);
    }
    // On the grid, a drone that only rotates never arrives (unless it spawns on target,
    // which the generator forbids): every episode times out.
    let grid = thesis_grid(3, 32.0, THESIS_GRID_SEED).unwrap();
    let cells = evaluate_grid(&config, &grid, &EvalOptions::default(), |_| {
        Constant(action("rotate cw"))
    })
    .unwrap();
    for cell in &cells {
        assert_eq!(
            (cell.tally.successes, cell.tally.timeouts),
            (0, 3),
            "env {}",
            cell.preset
        );
    }
}

#[test]
fn the_grid_and_its_results_do_not_depend_on_threads() {
    let one = thesis_grid(4, 32.0, THESIS_GRID_SEED).unwrap();
    let again = thesis_grid(4, 32.0, THESIS_GRID_SEED).unwrap();
    assert_eq!(one, again);
    assert_eq!(one.len(), 9);
    for cell in &one {
        assert_eq!(cell.levels.len(), 4);
        assert_eq!(cell.levels[0].width(), cell.preset.width());
        assert_eq!(cell.levels[0].obstacles().len(), cell.obstacles);
        assert!(cell.levels.iter().all(quadseek_sim::level::feasible));
    }
    assert_ne!(one, thesis_grid(4, 32.0, 1).unwrap(), "the seed matters");

    let config = SimConfig::default();
    let run = |threads| {
        let options = EvalOptionsDraft {
            mode: ActionMode::Sample,
            episodes_per_level: 2,
            seed: 9,
            threads,
            save_trajectories: 5,
            ..EvalOptionsDraft::default()
        }
        .build()
        .unwrap();
        evaluate_grid(&config, &one, &options, |s| Random(rng_from_seed(s))).unwrap()
    };
    let serial = run(1);
    assert_eq!(serial, run(2));
    assert_eq!(serial, run(3));
    let trajectories: usize = serial.iter().map(|c| c.trajectories.len()).sum();
    assert_eq!(trajectories, 5);
}

#[test]
fn trajectories_record_every_step() {
    let config = SimConfig::default();
    let options = EvalOptionsDraft {
        save_trajectories: 1,
        ..EvalOptionsDraft::default()
    }
    .build()
    .unwrap();
    let out = evaluate_suite(&config, &suite(true, 2), &options, |_| {
        Constant(action("forward"))
    })
    .unwrap();
    let t = &out[0].trajectories[0];
    assert_eq!(t.steps.len(), 64, "the start and 63 steps");
    assert_eq!(t.steps[0].action, None);
    assert_eq!((t.steps[0].x, t.steps[63].x), (60.0, 312.0));
    assert_eq!(t.steps[1].lidar_hits.len(), config.sensors().rays);
    assert!(out[1].trajectories.is_empty());
    let dir = scratch("trajectory");
    let path = dir.join("t.json");
    t.save(&path).unwrap();
    assert_eq!(&quadseek_learn::eval::Trajectory::load(&path).unwrap(), t);
}

fn is_png(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 1000, "{} is nearly empty", path.display());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let image = image::load_from_memory(&bytes).unwrap();
    (image.width(), image.height())
}

#[test]
fn reports_and_figures_are_written_and_compared() {
    let config = SimConfig::default();
    let grid = thesis_grid(2, 32.0, THESIS_GRID_SEED).unwrap();
    let dir = scratch("report");
    let mut outs = Vec::new();
    for (name, a) in [
        ("forward", action("forward")),
        ("rotate", action("rotate cw")),
    ] {
        let cells =
            evaluate_grid(&config, &grid, &EvalOptions::default(), |_| Constant(a)).unwrap();
        let header = GridHeader {
            policy: name.into(),
            grid: "thesis".into(),
            grid_seed: THESIS_GRID_SEED,
            levels_per_cell: 2,
            episodes_per_level: 1,
            mode: ActionMode::Greedy,
            training: None,
            conditions: None,
        };
        let results = GridResults::new(header, &cells);
        let out = dir.join(name);
        report::write_grid(&out, &results, &[]).unwrap();
        let (w, h) = is_png(&out.join("heatmap.png"));
        assert!(w > 300 && h > 300);
        is_png(&out.join("boxplot.png"));
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert!(summary.contains("| 2 (400×320) |"), "{summary}");
        match report::read_results(&out).unwrap() {
            Results::Grid(g) => assert_eq!(g, results),
            Results::Suite(_) => panic!("a grid reads back as a grid"),
        }
        outs.push(out);
    }
    let compared = dir.join("compare");
    report::compare(&outs, &compared).unwrap();
    let (two_wide, _) = is_png(&compared.join("heatmaps.png"));
    let (one_wide, _) = is_png(&outs[0].join("heatmap.png"));
    assert_eq!(two_wide, 2 * one_wide, "side by side");
    is_png(&compared.join("boxplot.png"));
    let summary = std::fs::read_to_string(compared.join("summary.md")).unwrap();
    assert!(
        summary.contains("| forward |") && summary.contains("| rotate |"),
        "{summary}"
    );
    assert!(report::compare(&outs[..1], &compared).is_err());

    let suite_out = dir.join("suite");
    let levels = evaluate_suite(&config, &suite(true, 2), &EvalOptions::default(), |_| {
        Constant(action("forward"))
    })
    .unwrap();
    let results = SuiteResults::new("forward".into(), 1, ActionMode::Greedy, None, None, &levels);
    assert_eq!(results.mean_success_factor, 1.0);
    report::write_suite(&suite_out, &results, &[]).unwrap();
    let err = report::compare(&[outs[0].clone(), suite_out], &compared).unwrap_err();
    assert!(err.to_string().contains("cannot compare grid"), "{err}");
}

#[test]
fn bad_level_folders_are_clear_errors() {
    let dir = scratch("bad-suite");
    let err = load_suite(&dir, 32.0).unwrap_err().to_string();
    assert!(err.contains("no .json level files"), "{err}");
    let err = load_suite(&dir.join("missing"), 32.0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing"), "{err}");
    std::fs::write(dir.join("a.json"), straight_level(true).to_json()).unwrap();
    std::fs::write(dir.join("b.json"), "{\"width\": 100").unwrap();
    let err = load_suite(&dir, 32.0).unwrap_err().to_string();
    assert!(err.contains("b.json"), "{err}");
    std::fs::remove_file(dir.join("b.json")).unwrap();
    let levels = load_suite(&dir, 32.0).unwrap();
    assert_eq!(levels.len(), 1);
    assert_eq!(levels[0].name, "a.json");
}

#[test]
fn a_level_flies_under_its_own_conditions_where_the_config_leaves_the_defaults() {
    let dir = scratch("own-conditions");
    let mut json: serde_json::Value =
        serde_json::from_str(&straight_level(true).to_json()).unwrap();
    // Five steps cannot cover the 280 px to the target.
    json["conditions"] = serde_json::json!({ "max_steps": 5 });
    std::fs::write(dir.join("short.json"), json.to_string()).unwrap();
    let suite = load_suite(&dir, 32.0).unwrap();
    let success = |config: &SimConfig| {
        let levels = evaluate_suite(config, &suite, &EvalOptions::default(), |_| {
            Constant(action("forward"))
        })
        .unwrap();
        SuiteResults::new("forward".into(), 1, ActionMode::Greedy, None, None, &levels)
            .mean_success_factor
    };
    assert_eq!(success(&SimConfig::default()), 0.0, "the file's limit");
    let longer = SimConfig::default()
        .edited(|d| d.rules.max_steps = Some(1000))
        .unwrap();
    assert_eq!(success(&longer), 1.0, "the config's own limit wins");
    // The windy level's wind refuses the kinematic point, naming the level.
    let windy = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/levels/windy");
    let suite = load_suite(&windy, 32.0).unwrap();
    let err = evaluate_suite(
        &SimConfig::default(),
        &suite,
        &EvalOptions::default(),
        |_| Constant(action("forward")),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("crosswind.json") && err.contains("quadrotor"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The SFL protocol on a sampled set: every level of every family, with conditions of its
/// own; the worst picked on one seed and scored on another; the same seeds, the same tails.
#[test]
fn the_worst_levels_are_picked_on_one_seed_and_scored_on_another() {
    use quadseek_learn::eval::{EvalLevels, EvalOptionsDraft, PolicySource, RunEval};
    use quadseek_learn::worst_case::{
        CVAR_FILE, CVAR_SUMMARY_FILE, evaluate_cvar, sample_levels, sampled_conditions,
    };
    let base = SimConfig::default();
    let sampled = sample_levels(40, 5, &base).unwrap();
    assert_eq!(sampled.len(), 40);
    assert!(sampled.iter().all(|l| l.level.conditions().is_some()));
    let walled = sampled
        .iter()
        .filter(|l| l.level.obstacles().iter().any(|o| o.w != o.h))
        .count();
    assert!(
        walled > 10,
        "every family is drawn: {walled} of 40 have walls"
    );
    let conditions = sampled_conditions(base.motion().dynamics).unwrap();
    let dir = scratch("cvar");
    let tails = |out: &Path| {
        let eval = RunEval {
            policy: PolicySource::Planner,
            name: "planner".to_owned(),
            levels: EvalLevels::Suite(&sampled),
            options: EvalOptionsDraft {
                seed: 2,
                ..EvalOptionsDraft::default()
            }
            .build()
            .unwrap(),
            out,
            params: None,
            conditions: Some(&conditions),
        };
        evaluate_cvar(&eval, &sampled, 5, |_| None).unwrap()
    };
    let r = tails(&dir.join("a"));
    assert_eq!(r.levels, 40);
    let sizes: Vec<usize> = r.tails.iter().map(|t| t.levels).collect();
    assert_eq!(
        sizes,
        [4, 1],
        "ceil(10 %) and ceil(1 %) of 40, at least one"
    );
    assert!(r.tails[0].picked_success <= r.mean, "{r:?}");
    assert_ne!(r.pick_seed, r.score_seed);
    for file in [
        CVAR_FILE,
        CVAR_SUMMARY_FILE,
        "pick/results.json",
        "score/results.json",
    ] {
        assert!(dir.join("a").join(file).exists(), "{file}");
    }
    assert_eq!(tails(&dir.join("b")), r, "seeded: the same tails");
    let error = sample_levels(0, 5, &base).unwrap_err().to_string();
    assert!(error.contains("1 to"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}
