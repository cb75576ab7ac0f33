//! The command-line contract: outputs, exit codes and error messages.

mod common;

use std::path::Path;
use std::process::Command;

use common::{eval_grid_once, png_size, quadseek, read_json, scratch, stderr, stdout};
use quadseek_sim::Level;
use quadseek_sim::level::feasible;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn level_gen_then_check_is_feasible() {
    let dir = scratch("gen");
    let out = dir.join("level.json");
    let out = out.to_str().unwrap();
    let generated = quadseek(&["level", "gen", "--env", "2.2", "--seed", "7", "--out", out]);
    assert!(generated.status.success(), "{}", stderr(&generated));
    let level = Level::load(Path::new(out), 32.0).unwrap();
    assert_eq!(
        (level.width(), level.height(), level.obstacles().len()),
        (400.0, 320.0, 8)
    );
    let check = quadseek(&["level", "check", out]);
    assert_eq!(check.status.code(), Some(0));
    assert_eq!(stdout(&check).trim(), "feasible");
    // Same seed, same level; without --out the JSON goes to stdout.
    let again = quadseek(&["level", "gen", "--env", "2.2", "--seed", "7"]);
    assert_eq!(Level::from_json(&stdout(&again), 32.0).unwrap(), level);
}

#[test]
fn level_check_reports_infeasible_with_exit_3() {
    let dir = scratch("infeasible");
    let file = write(
        &dir,
        "walled.json",
        r#"{"width": 400, "height": 320, "drone": {"x": 50, "y": 160, "angle_deg": 0},
            "target": {"x": 350, "y": 160}, "obstacles": [{"x": 200, "y": 160, "w": 20, "h": 320}]}"#,
    );
    let check = quadseek(&["level", "check", &file]);
    assert_eq!(check.status.code(), Some(3));
    assert_eq!(stdout(&check).trim(), "infeasible");
}

#[test]
fn bad_level_files_are_clear_errors_with_exit_2() {
    let dir = scratch("bad");
    let base = |obstacles: &str| {
        format!(
            r#"{{"width": 400, "height": 320, "drone": {{"x": 50, "y": 50, "angle_deg": 0}},
                "target": {{"x": 350, "y": 270}}, "obstacles": [{obstacles}]}}"#
        )
    };
    let cases = [
        (
            "truncated.json",
            r#"{"width": 400, "height""#.to_owned(),
            "EOF",
        ),
        (
            "negative.json",
            base(r#"{"x": 200, "y": 160, "w": -5}"#),
            "obstacles[0].w",
        ),
        (
            "overflow.json",
            base(r#"{"x": 1e999, "y": 160}"#),
            "obstacles[0].x",
        ),
        (
            "f32_overflow.json",
            base(r#"{"x": 200, "y": 1e39}"#),
            "obstacles[0].y",
        ),
        (
            "spawn.json",
            base(r#"{"x": 60, "y": 60}"#),
            "overlaps the drone",
        ),
        (
            "outside.json",
            base(r#"{"x": 500, "y": 160}"#),
            "obstacles[0]",
        ),
        (
            "typo.json",
            base(r#"{"x": 200, "y": 160, "wdith": 3}"#),
            "unknown field",
        ),
        // Sizes past the bounds (sim::bounds) used to crash allocating for them.
        (
            "huge.json",
            r#"{"width": 1e30, "height": 320, "drone": {"x": 50, "y": 50, "angle_deg": 0},
                "target": {"x": 350, "y": 270}, "obstacles": []}"#
                .to_owned(),
            "level field `width`: must be at most 10000 px",
        ),
        (
            "crowded.json",
            base(&vec![r#"{"x": 200, "y": 160, "w": 1, "h": 1}"#; 10_001].join(",")),
            "at most 10000 are allowed",
        ),
    ];
    for (name, text, needle) in cases {
        let file = write(&dir, name, &text);
        let check = quadseek(&["level", "check", &file]);
        assert_eq!(check.status.code(), Some(2), "{name}");
        let err = stderr(&check);
        assert!(
            err.starts_with("error:") && err.contains(needle),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let missing = quadseek(&["level", "check", "/nonexistent/level.json"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(stderr(&missing).contains("cannot read"));
}

#[test]
fn bench_sim_ends_with_steps_per_second() {
    for threads in ["1", "2"] {
        let bench = quadseek(&[
            "bench",
            "sim",
            "--env",
            "1.1",
            "--envs",
            "8",
            "--steps",
            "20000",
            "--threads",
            threads,
        ]);
        assert!(bench.status.success(), "{}", stderr(&bench));
        let out = stdout(&bench);
        let value = |key: &str| -> f64 {
            let at = out.find(key).expect(key) + key.len();
            let number = out[at..].split_whitespace().next().unwrap();
            number.parse().unwrap()
        };
        let last = out.lines().last().unwrap();
        let rate: f64 = last.strip_prefix("steps_per_s: ").unwrap().parse().unwrap();
        // Every figure is of the 20,000 steps asked for, cut into episodes at env 1.1's step
        // limit of 338 at the most; elapsed_s is printed to the millisecond.
        let (episodes, mean_length) = (value("episodes: "), value("(mean length "));
        assert!(
            (episodes * mean_length - 20_000.0).abs() <= episodes * 0.05 + 1.0,
            "{out}"
        );
        let elapsed = value("elapsed_s: ");
        assert!(
            (rate * elapsed - 20_000.0).abs() <= rate * 0.0005 + 1.0,
            "{out}"
        );
        assert!(
            (value("ns_per_step: ") * rate / 1e9 - 1.0).abs() < 1e-3,
            "{out}"
        );
        assert!(episodes >= 20_000.0 / 338.0, "{out}");
    }
}

#[test]
fn sim_overrides_apply_and_bad_values_are_named() {
    let dir = scratch("overrides");
    let out = dir.join("big.json");
    let out = out.to_str().unwrap();
    let generated = quadseek(&[
        "level",
        "gen",
        "--width",
        "1000",
        "--height",
        "800",
        "--obstacles",
        "50",
        "--out",
        out,
    ]);
    assert!(generated.status.success(), "{}", stderr(&generated));
    let level = Level::load(Path::new(out), 32.0).unwrap();
    assert_eq!((level.width(), level.obstacles().len()), (1000.0, 50));

    for (args, needle) in [
        (vec!["--env", "4.1"], "env"),
        (vec!["--rays", "0"], "rays"),
        (vec!["--lidar-range=-3"], "lidar_range"),
        (vec!["--lidar-mode", "box"], "[possible values: swept, ray]"),
        (vec!["--lidar-range", "10"], "a swept lidar must reach past"),
        (vec!["--reward", "nope"], "reward"),
        (vec!["--width", "20000"], "`width`: must be at most 10000"),
        (
            vec!["--obstacles", "20000"],
            "`obstacles`: must be at most 10000",
        ),
        (vec!["--rays", "1000"], "`rays`: must be between 1 and 720"),
        (
            vec!["--max-steps", "9999999"],
            "`max_steps`: must be between 1 and 1000000",
        ),
        (
            vec!["--object-size", "1"],
            "`object_size`: must be at least 4",
        ),
        (
            vec!["--width", "60", "--obstacles", "99"],
            "could not place",
        ),
    ] {
        let mut full = vec!["level", "gen"];
        full.extend(args.iter());
        let o = quadseek(&full);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_thread_count_past_the_bound_is_named_and_zero_means_every_core() {
    let dir = scratch("threads");
    let out = dir.join("run");
    let out = out.to_str().unwrap();
    let run = |threads: &str| {
        let args = [
            "train",
            "--env",
            "1.1",
            "--env-steps",
            "2048",
            "--eval-episodes",
            "0",
        ];
        let mut full = args.to_vec();
        full.extend(["--threads", threads, "--force", "--out", out]);
        quadseek(&full)
    };
    let o = run("5000");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`train.threads`: must be between 1 and 1024, got 5000"),
        "{}",
        stderr(&o)
    );
    let o = run("0");
    assert!(o.status.success(), "{}", stderr(&o));
    let config = read_json(&dir.join("run").join("config.json"));
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    assert_eq!(config["train"]["threads"], cores as u64);
}

#[test]
fn a_config_file_sets_parameters_and_flags_override_it() {
    let dir = scratch("config");
    let config = write(
        &dir,
        "sim.toml",
        "width = 600.0\nheight = 500.0\nobstacles = 12\n",
    );
    let out = dir.join("level.json");
    let out = out.to_str().unwrap();
    let o = quadseek(&[
        "level",
        "gen",
        "--config",
        &config,
        "--obstacles",
        "3",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let level = Level::load(Path::new(out), 32.0).unwrap();
    assert_eq!(
        (level.width(), level.height(), level.obstacles().len()),
        (600.0, 500.0, 3)
    );

    // Resized, the world keeps the file's density (12 × 32² px over 600 × 500: 4.1 %), not
    // the default cell's (6 %): 1,200 × 500 holds 24 obstacles.
    let o = quadseek(&[
        "level", "gen", "--config", &config, "--width", "1200", "--out", out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let level = Level::load(Path::new(out), 32.0).unwrap();
    assert_eq!((level.width(), level.obstacles().len()), (1200.0, 24));

    let bad = write(&dir, "bad.toml", "width = 600.0\nrays = 0\n");
    let o = quadseek(&["level", "gen", "--config", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("rays"), "{}", stderr(&o));
    let bench = quadseek(&["bench", "sim", "--steps", "0"]);
    assert_eq!(bench.status.code(), Some(2));
}

#[test]
fn no_subcommand_and_no_display_is_a_clear_error() {
    let o = Command::new(env!("CARGO_BIN_EXE_quadseek"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("no display"), "{err}");
    assert!(err.contains("quadseek render"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn help_lists_the_subcommands() {
    let o = quadseek(&["--help"]);
    assert!(o.status.success());
    // The subcommands are the first words of the lines under `Commands:`.
    let help = stdout(&o);
    let listed: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for command in [
        "bench",
        "level",
        "train",
        "ued",
        "curve",
        "eval",
        "experiment",
        "render",
        "screenshots",
    ] {
        assert!(listed.contains(&command), "{command} in {listed:?}");
    }
}

#[test]
fn render_draws_levels_policies_and_the_panel_offscreen() {
    let dir = scratch("render");
    let world = dir.join("world.png");
    let o = quadseek(&[
        "render",
        "--env",
        "1.1",
        "--seed",
        "3",
        "--size",
        "320x256",
        "--path",
        "--out",
        world.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("adapter: "), "names the adapter");
    assert_eq!(png_size(&world), (320, 256));

    let policy = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies/ppo_grid");
    let level = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/levels/zigzag.json");
    let app = dir.join("app.png");
    let o = quadseek(&[
        "render",
        "--level",
        level.to_str().unwrap(),
        "--policy",
        policy.to_str().unwrap(),
        "--steps",
        "40",
        "--with-panel",
        "--size",
        "1024x640",
        "--out",
        app.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&app), (1024, 640));
}

#[test]
fn render_rejects_bad_input_by_name() {
    let dir = scratch("render-bad");
    let out = dir.join("x.png");
    let out = out.to_str().unwrap();
    let bad = write(&dir, "bad.json", "{ \"width\": 10 }");
    for (args, needle) in [
        (vec!["render", "--size", "12x", "--out", out], "size"),
        (
            vec!["render", "--level", bad.as_str(), "--out", out],
            "bad.json",
        ),
        (
            vec!["render", "--policy", "/no/such/run", "--out", out],
            "/no/such/run",
        ),
        (
            vec!["render", "--adapter", "metal", "--out", out],
            "adapter",
        ),
    ] {
        let o = quadseek(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
    assert!(!Path::new(out).exists(), "no image on failure");
}

#[test]
fn shipped_levels_load_and_are_feasible() {
    for (folder, levels) in [("assets/levels", 17), ("assets/levels_held_out", 8)] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
        let mut count = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "json") {
                continue; // the suite's README
            }
            let level = Level::load(&path, 32.0).unwrap();
            assert!(feasible(&level), "{}", path.display());
            count += 1;
        }
        assert_eq!(count, levels, "{folder}");
    }
}

#[test]
fn train_writes_a_run_and_resumes_it() {
    let dir = scratch("train");
    let out = dir.join("run");
    let out = out.to_str().unwrap();
    let o = quadseek(&[
        "train",
        "--algo",
        "a2c",
        "--env",
        "1.1",
        "--env-steps",
        "3000",
        "--eval-episodes",
        "5",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("greedy_success_factor: "),
        "{}",
        stdout(&o)
    );
    for file in [
        "config.json",
        "policy.safetensors",
        "checkpoint.safetensors",
        "metrics.csv",
        "learning_curve.png",
    ] {
        let len = std::fs::metadata(Path::new(out).join(file)).unwrap().len();
        assert!(len > 0, "{file} is empty");
    }
    let header = std::fs::read_to_string(Path::new(out).join("metrics.csv")).unwrap();
    assert!(header.starts_with(
        "update,env_steps,episodes,mean_return,mean_discounted_return,success_factor,\
         policy_loss,value_loss,entropy,steps_per_s"
    ));
    let resumed = dir.join("resumed");
    let o = quadseek(&[
        "train",
        "--resume",
        out,
        "--out",
        resumed.to_str().unwrap(),
        "--env-steps",
        "6000",
        "--eval-episodes",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("6144 env steps"), "{}", stdout(&o));

    let o = quadseek(&["train", "--resume", "/nonexistent/run"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/nonexistent/run does not exist, so there is no run there"),
        "{}",
        stderr(&o)
    );
    let o = quadseek(&["train", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("config.json"), "{}", stderr(&o));
    let o = quadseek(&["train", "--out", out, "--hidden", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("hidden"), "{}", stderr(&o));
}

#[test]
fn eval_writes_grid_and_suite_results() {
    let dir = scratch("eval");
    let run = dir.join("run");
    let run = run.to_str().unwrap();
    let o = quadseek(&[
        "train",
        "--env",
        "1.1",
        "--env-steps",
        "2000",
        "--eval-episodes",
        "0",
        "--out",
        run,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    let grid = dir.join("grid");
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--grid",
        "thesis",
        "--levels-per-cell",
        "3",
        "--save-trajectories",
        "2",
        "--out",
        grid.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(grid.join("results.json")).unwrap()).unwrap();
    let cells = results["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 9);
    let cell = &cells[5];
    assert_eq!(cell["env"], "2.3");
    assert_eq!(
        (cell["width"].as_f64(), cell["height"].as_f64()),
        (Some(400.0), Some(320.0))
    );
    assert_eq!(
        cell["density"].as_f64().map(|d| (d * 1000.0).round()),
        Some(75.0)
    );
    assert_eq!(cell["episodes"], 3);
    let sf = cell["success_factor"].as_f64().unwrap();
    let ci = cell["ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= sf && sf <= ci[1].as_f64().unwrap());
    assert!(results["mean_success_factor"].is_number());
    for file in [
        "heatmap.png",
        "boxplot.png",
        "summary.md",
        "trajectories/0001.json",
    ] {
        assert!(
            std::fs::metadata(grid.join(file)).unwrap().len() > 0,
            "{file}"
        );
    }

    let suite = dir.join("suite");
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--levels",
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/levels"),
        "--episodes",
        "2",
        "--mode",
        "sample",
        "--out",
        suite.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(suite.join("results.json")).unwrap())
            .unwrap();
    let levels = results["levels"].as_array().unwrap();
    assert!(
        levels.iter().any(|l| l["file"] == "u_trap.json"),
        "{results}"
    );
    assert!(
        levels
            .iter()
            .all(|l| l["episodes"] == 2 && l["steps"].is_number())
    );

    let compare = dir.join("compare");
    let o = quadseek(&[
        "eval",
        "--compare",
        grid.to_str().unwrap(),
        grid.to_str().unwrap(),
        "--out",
        compare.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(compare.join("heatmaps.png").exists());

    let o = quadseek(&["eval", "--policy", "/nonexistent/run", "--out", run]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/run"), "{}", stderr(&o));
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--levels",
        "/nonexistent/levels",
        "--out",
        run,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/levels"), "{}", stderr(&o));
}

/// `policy` (`oracle` or `planner`) flown on the suite and on the grid at 5 levels a cell,
/// under `dir`: the two results.
fn suite_and_grid(policy: &str, dir: &Path) -> (serde_json::Value, serde_json::Value) {
    let suite = dir.join("suite");
    let levels = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/levels");
    let o = quadseek(&[
        "eval",
        "--policy",
        policy,
        "--levels",
        levels,
        "--out",
        suite.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grid = dir.join("grid");
    let grid_arg = grid.to_str().unwrap();
    let o = quadseek(&[
        "eval",
        "--policy",
        policy,
        "--levels-per-cell",
        "5",
        "--out",
        grid_arg,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (
        read_json(&suite.join("results.json")),
        read_json(&grid.join("results.json")),
    )
}

#[test]
fn the_oracle_flies_every_suite_level_and_the_grid() {
    let dir = scratch("oracle");
    let (results, grid) = suite_and_grid("oracle", &dir);
    assert_eq!(results["policy"], "oracle");
    assert_eq!(results["mean_success_factor"], 1.0, "{results}");
    assert_eq!(grid["mean_success_factor"], 1.0, "{grid}");
    // A held-out family's grid: the oracle still flies all of it.
    let traps = dir.join("traps");
    let o = quadseek(&[
        "eval",
        "--policy",
        "oracle",
        "--family",
        "traps",
        "--levels-per-cell",
        "3",
        "--out",
        traps.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results = read_json(&traps.join("results.json"));
    assert_eq!(results["grid"], "thesis/traps");
    assert_eq!(results["mean_success_factor"], 1.0, "{results}");
}

/// The planner knows only what its lidar returned: it flies the whole suite, the U-trap
/// included, and falls short of the oracle on the grid, where it meets obstacles late.
#[test]
fn the_planner_flies_on_what_it_has_sensed_and_is_reported_as_itself() {
    let dir = scratch("planner");
    let (results, grid) = suite_and_grid("planner", &dir);
    assert_eq!(results["policy"], "planner");
    assert_eq!(results["mean_success_factor"], 1.0, "{results}");
    let mean = grid["mean_success_factor"].as_f64();
    assert!((0.8..1.0).contains(&mean.unwrap()), "{mean:?}");
}

#[test]
fn structured_levels_are_generated_feasible_and_bad_knobs_are_named() {
    let dir = scratch("structured");
    for family in ["walls", "rooms", "traps", "maze"] {
        let file = dir.join(format!("{family}.json"));
        let o = quadseek(&[
            "level",
            "gen",
            "--family",
            family,
            "--env",
            "3.2",
            "--feasible",
            "--out",
            file.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{family}: {}", stderr(&o));
        let level = Level::load(&file, 32.0).unwrap();
        assert!(
            level.obstacles().iter().any(|o| o.w != o.h),
            "{family}: walls"
        );
        let o = quadseek(&["level", "check", file.to_str().unwrap()]);
        assert_eq!(stdout(&o).trim(), "feasible", "{family}");
    }
    let o = quadseek(&["level", "gen", "--family", "maze", "--door", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`door`"), "{}", stderr(&o));
    let o = quadseek(&["ued", "--families", "squares,caves", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("caves"), "{}", stderr(&o));
    // The family is the generator's: training flies it, a curriculum designs its own.
    let run = dir.join("rooms-run");
    let o = quadseek(&[
        "train",
        "--family",
        "rooms",
        "--env",
        "1.1",
        "--envs",
        "4",
        "--rollout-steps",
        "32",
        "--env-steps",
        "256",
        "--eval-episodes",
        "0",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let config = read_json(&run.join("config.json"));
    let generator = &config["sim"]["generator"];
    assert_eq!(generator["structure"]["family"], "rooms", "{config}");
    assert_eq!(generator["obstacles"], 0, "the rooms' walls and no squares");
    let o = quadseek(&[
        "ued",
        "--method",
        "dr",
        "--family",
        "maze",
        "--out",
        dir.join("u").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--families"), "{}", stderr(&o));
}

#[test]
fn experiment_thesis_trains_evaluates_and_reports() {
    let dir = scratch("experiment");
    let out = dir.join("thesis");
    let args = [
        "experiment",
        "thesis",
        "--out",
        out.to_str().unwrap(),
        "--scale",
        "0.001",
        "--levels-per-cell",
        "2",
    ];
    let o = quadseek(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "| 50k | 2.2 |",
        "| 35k | 3.3 |",
        "64.7 %",
        "not reported",
        "heatmaps.png",
        "| normal 2.2 50k | 15k |",
        "normal-2.2-50k |",
        "heatmaps_ued.png",
        "| – | oracle (the ceiling) | – | – | 100.0 % |",
    ] {
        assert!(report.contains(needle), "{needle} missing from\n{report}");
    }
    for agent in [
        "normal-1.1-35k",
        "normal-2.2-50k",
        "normal-3.3-50k",
        "ued-1.1-15k-antagonist-35k",
        "ued-3.3-35k-antagonist-35k",
    ] {
        assert!(
            out.join("agents")
                .join(agent)
                .join("policy.safetensors")
                .exists()
        );
        assert!(out.join("eval").join(agent).join("results.json").exists());
    }
    for png in ["heatmaps.png", "heatmaps_ued.png", "boxplot.png"] {
        assert!(
            std::fs::metadata(out.join(png)).unwrap().len() > 1000,
            "{png}"
        );
    }
    // Run again, resumed: every agent already reached its budget, so nothing is retrained
    // and the report comes out the same.
    let before = std::fs::read(out.join("agents/normal-2.2-35k/metrics.csv")).unwrap();
    let o = quadseek(&[&args[..], &["--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(out.join("agents/normal-2.2-35k/metrics.csv")).unwrap(),
        before
    );
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).unwrap(),
        report
    );

    let o = quadseek(&[
        "experiment",
        "thesis",
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "--scale",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scale"), "{}", stderr(&o));
}

/// What `experiment ued` on every method leaves in `out`: each method in the report, its
/// run, evaluations and selected checkpoint, the oracle beside them, the figures.
fn assert_every_method_reported(out: &Path) {
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| u_trap |"),
        "the per-level suite table\n{report}"
    );
    for method in ["thesis", "dr", "paired", "plr", "accel", "sfl"] {
        assert!(
            report.contains(&format!("| {method} |")),
            "{method} missing from\n{report}"
        );
        let run = out.join("runs").join(format!("{method}-s0"));
        assert!(run.join("policy.safetensors").exists(), "{method}");
        assert!(run.join("metrics.csv").exists(), "{method}");
        assert!(
            out.join("eval")
                .join(format!("{method}-s0"))
                .join("results.json")
                .exists()
        );
        assert!(
            out.join("suite")
                .join(format!("{method}-s0"))
                .join("results.json")
                .exists()
        );
        let held_out = out.join("held_out").join(format!("{method}-s0"));
        assert!(held_out.join("results.json").exists(), "{method}");
        assert!(run.join("selected/policy.safetensors").exists(), "{method}");
        assert!(
            out.join("eval")
                .join(format!("{method}-s0-selected"))
                .join("results.json")
                .exists()
        );
    }
    assert!(report.contains("## Selected checkpoints"), "{report}");
    assert!(
        report.contains("| oracle (the ceiling) | 100.0 % | – | – | 100.0 % |")
            && report.contains(" oracle (one episode) |"),
        "the ceiling beside the methods\n{report}"
    );
    // The held-out levels apart, the oracle and the planner beside.
    assert!(
        report.contains("## The held-out levels, level by level")
            && report.contains("| slalom |")
            && report.contains(" planner (one episode) |"),
        "the held-out levels\n{report}"
    );
    for png in [
        "heatmaps.png",
        "boxplot.png",
        "difficulty_density.png",
        "test_success.png",
    ] {
        assert!(
            std::fs::metadata(out.join(png)).unwrap().len() > 1000,
            "{png}"
        );
    }
}

/// The feedforward DR run of `out` and the recurrent one of `apart` copied into `gathered`,
/// as a Ray driver gathers runs trained apart.
fn gather_dr_runs(out: &Path, apart: &Path, gathered: &Path) {
    for folder in ["runs", "eval", "suite"] {
        for run in [
            "dr-s0",
            "dr-gru8-s0",
            "dr-s0-selected",
            "dr-gru8-s0-selected",
        ] {
            let from = if run.starts_with("dr-gru8") {
                apart
            } else {
                out
            };
            let source = from.join(folder).join(run);
            if source.exists() {
                std::fs::create_dir_all(gathered.join(folder)).unwrap();
                let copied = std::process::Command::new("cp")
                    .arg("-a")
                    .arg(&source)
                    .arg(gathered.join(folder))
                    .status()
                    .unwrap();
                assert!(copied.success());
            }
        }
    }
}

#[test]
fn experiment_ued_compares_every_method() {
    let dir = scratch("experiment-ued");
    let out = dir.join("ued");
    let tiny_in = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "experiment",
            "ued",
            "--out",
            out.to_str().unwrap(),
            "--scale",
            "0.0005",
            "--seeds",
            "1",
            "--levels-per-cell",
            "2",
            "--validation-levels",
            "3",
            "--levels",
            concat!(env!("CARGO_MANIFEST_DIR"), "/assets/levels"),
            "--held-out-levels",
            concat!(env!("CARGO_MANIFEST_DIR"), "/assets/levels_held_out"),
        ];
        args.extend_from_slice(extra);
        quadseek(&args)
    };
    let tiny = |extra: &[&str]| tiny_in(&out, extra);
    let o = tiny(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_every_method_reported(&out);
    // A subset resumed reuses the finished runs and reports only its own methods.
    let o = tiny(&[
        "--resume",
        "--methods",
        "sfl,dr,sfl",
        "--suite-sampled",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let subset = std::fs::read_to_string(out.join("report.md")).unwrap();
    // Once each: a row of the main and the selected table, a column of the four
    // level-by-level tables (the suite's three and the held-out levels').
    assert_eq!(subset.matches("| sfl |").count(), 6, "{subset}");
    assert!(subset.contains("| dr |"));
    assert!(!subset.contains("| paired |"), "{subset}");
    assert!(subset.contains("suite, sampled ×2") && subset.contains("(sampled actions)"));
    let sampled = out.join("suite_sampled/sfl-s0/results.json");
    let sampled = std::fs::read_to_string(sampled).unwrap();
    assert!(sampled.contains("\"episodes\": 2"), "{sampled}");
    // A recurrent protagonist beside the feedforward one.
    let both_agents = [
        "--resume",
        "--methods",
        "dr",
        "--agents",
        "feedforward,gru:8",
    ];
    let o = tiny(&both_agents);
    assert!(o.status.success(), "{}", stderr(&o));
    let both = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        both.contains("| dr |") && both.contains("| dr (gru:8) |") && both.contains("side by side"),
        "{both}"
    );
    let recurrent = out.join("runs/dr-gru8-s0/protagonist/config.json");
    let recurrent = std::fs::read_to_string(recurrent).unwrap();
    assert!(recurrent.contains("\"gru\""), "{recurrent}");
    // One run trained apart (as a Ray task does), its folders gathered beside another
    // run's, then reported with --resume: nothing is trained or flown again.
    let apart = dir.join("apart");
    let o = tiny_in(
        &apart,
        &[
            "--methods",
            "dr",
            "--agents",
            "feedforward,gru:8",
            "--only",
            "dr-gru8-s0",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let alone = std::fs::read_to_string(apart.join("report.md")).unwrap();
    assert!(
        alone.contains("| dr (gru:8) |") && !alone.contains("| dr |"),
        "{alone}"
    );
    assert!(!apart.join("runs/dr-s0").exists(), "--only trains one run");
    let gathered = dir.join("gathered");
    gather_dr_runs(&out, &apart, &gathered);
    let evaluated = gathered.join("eval/dr-gru8-s0/results.json");
    let modified = std::fs::metadata(&evaluated).unwrap().modified().unwrap();
    let o = tiny_in(&gathered, &both_agents);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(gathered.join("report.md")).unwrap();
    assert!(
        report.contains("| dr |") && report.contains("| dr (gru:8) |"),
        "{report}"
    );
    assert_eq!(
        std::fs::metadata(&evaluated).unwrap().modified().unwrap(),
        modified,
        "a finished run's evaluation is read back, not flown again"
    );
    // Another reward: the protagonist and the thesis method's antagonist train with it,
    // and the report says so.
    let slack = dir.join("slack");
    let o = tiny_in(
        &slack,
        &["--methods", "dr,thesis", "--reward", "geodesic_slack"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(slack.join("report.md")).unwrap();
    assert!(report.contains("the `geodesic_slack` reward"), "{report}");
    for config in ["thesis-s0/protagonist", "thesis-s0-antagonist"] {
        let config = slack.join("runs").join(config).join("config.json");
        let config = std::fs::read_to_string(config).unwrap();
        assert!(config.contains("\"geodesic_slack\""), "{config}");
    }
    assert!(
        !subset.contains("trains with the"),
        "the default reward goes unsaid"
    );
    let o = quadseek(&["experiment", "ued", "--out", "x", "--reward", "euclid"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("euclid"), "{}", stderr(&o));
    let o = tiny(&["--resume", "--only", "dr-s7"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--only") && stderr(&o).contains("dr-s0"),
        "{}",
        stderr(&o)
    );
    let o = quadseek(&["experiment", "ued", "--out", "x", "--agents", "lstm:8"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("feedforward"), "{}", stderr(&o));
    let o = quadseek(&["experiment", "ued", "--out", "x", "--methods", "sfl,bogus"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bogus"), "{}", stderr(&o));
    let o = quadseek(&[
        "experiment",
        "ued",
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "--levels",
        "/nonexistent",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent"), "{}", stderr(&o));
}

#[test]
fn ued_cli_runs_and_resumes() {
    let dir = scratch("ued");
    let out = dir.join("plr");
    let out = out.to_str().unwrap();
    let o = quadseek(&[
        "ued",
        "--method",
        "plr",
        "--env-steps",
        "40000",
        "--envs",
        "8",
        "--buffer-size",
        "8",
        "--lr",
        "0.0005",
        "--exploratory-updates",
        "fresh",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("plr: "), "{}", stdout(&o));
    // The agent's flags and the PLR variant reach the run's config.
    let config = std::fs::read_to_string(Path::new(out).join("ued.json")).unwrap();
    assert!(config.contains("\"learning_rate\": 0.0005"), "{config}");
    assert!(config.contains("\"capacity\": 8"), "{config}");
    assert!(
        config.contains("\"exploratory_updates\": \"fresh\""),
        "{config}"
    );
    let o = quadseek(&["ued", "--resume", out, "--env-steps", "80000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = std::fs::read_to_string(Path::new(out).join("metrics.csv")).unwrap();
    let last = rows.lines().last().unwrap();
    let steps: u64 = last.split(',').nth(1).unwrap().parse().unwrap();
    assert!(steps >= 80_000, "{last}");
    let o = quadseek(&["ued", "--method", "thesis", "--out", out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--antagonist"), "{}", stderr(&o));
    let o = quadseek(&["ued", "--method", "bogus", "--out", out]);
    assert_eq!(o.status.code(), Some(2));
    let o = quadseek(&["ued", "--method", "accel", "--min-fill", "2", "--out", out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("plr.min_fill"), "{}", stderr(&o));
    let o = quadseek(&["ued", "--method", "sfl", "--keep", "0", "--out", out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("sfl.keep"), "{}", stderr(&o));
    let o = quadseek(&[
        "ued",
        "--method",
        "plr",
        "--exploratory-updates",
        "sometimes",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("none, fresh or all"), "{}", stderr(&o));
    let o = quadseek(&[
        "ued",
        "--method",
        "accel",
        "--accel-start",
        "empty",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--accel-start"), "{}", stderr(&o));
    assert!(stderr(&o).contains("calm or drawn"), "{}", stderr(&o));
    // A buffer scaled to the budget needs a step budget.
    let o = quadseek(&[
        "ued",
        "--method",
        "plr",
        "--buffer-size",
        "scaled",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--env-steps"), "{}", stderr(&o));
    let o = quadseek(&[
        "ued",
        "--method",
        "plr",
        "--buffer-size",
        "lots",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`scaled`"), "{}", stderr(&o));
}

#[test]
fn ppo_trains_continuous_set_points_and_eval_flies_them() {
    let dir = scratch("continuous");
    let run = dir.join("run");
    let run = run.to_str().unwrap();
    let train = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "train",
            "--env",
            "1.1",
            "--dynamics",
            "quadrotor",
            "--actions",
            "continuous",
            "--env-steps",
            "3000",
            "--eval-episodes",
            "0",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        quadseek(&args)
    };
    let o = train(run, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let config = read_json(&dir.join("run").join("config.json"));
    assert_eq!(config["action_count"], 3, "three set-points");
    let o = quadseek(&["train", "--resume", run, "--env-steps", "6000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grid = dir.join("grid");
    let extra = ["--save-trajectories", "1", "--conditions", "gusty"];
    let o = eval_grid_once(run, &grid, &extra);
    assert!(o.status.success(), "{}", stderr(&o));
    let trajectory = read_json(&grid.join("trajectories").join("0000.json"));
    let steps = trajectory["steps"].as_array().unwrap();
    let set_points = steps[1]["action"]
        .as_array()
        .expect("set-points as an array");
    assert_eq!(set_points.len(), 3);
    // A discrete policy does not fly a continuous env, and DQN refuses set-points.
    let extra = ["--dynamics", "quadrotor", "--actions", "continuous"];
    let o = eval_grid_once("assets/policies/ppo_grid", &dir.join("mismatch"), &extra);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("was trained on observations"),
        "{}",
        stderr(&o)
    );
    let o = train(dir.join("dqn").to_str().unwrap(), &["--algo", "dqn"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("train.algorithm"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--algo ppo"), "{}", stderr(&o));
}

#[test]
fn eval_flies_a_quadrotor_policy_under_named_conditions() {
    let dir = scratch("eval-conditions");
    let run = dir.join("run");
    let run = run.to_str().unwrap();
    let o = quadseek(&[
        "train",
        "--env",
        "1.1",
        "--dynamics",
        "quadrotor",
        "--env-steps",
        "2000",
        "--eval-episodes",
        "0",
        "--dr-wind-mean",
        "1.5",
        "--dr-lidar-noise",
        "3",
        "--out",
        run,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let config = read_json(&dir.join("run").join("config.json"));
    assert_eq!(config["sim"]["motion"]["dynamics"], "quadrotor");
    assert_eq!(
        config["sim"]["randomised"]["dr_wind_mean"], 1.5,
        "trained across winds"
    );
    assert_eq!(config["observation_size"], 16, "13 + velocity and yaw rate");
    let grid = dir.join("gale");
    let o = eval_grid_once(run, &grid, &["--conditions", "gale"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_json(&grid.join("results.json"))["conditions"], "gale");
    let summary = std::fs::read_to_string(grid.join("summary.md")).unwrap();
    assert!(summary.contains("conditions `gale`"), "{summary}");
    // The held-out conditions grid: the grid under each named condition, then compared.
    let conditions = dir.join("conditions");
    let o = eval_grid_once(run, &conditions, &["--conditions-grid"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names = [
        "calm", "breeze", "gale", "gusty", "noisy", "latent", "moving",
    ];
    let table = std::fs::read_to_string(conditions.join("summary.md")).unwrap();
    for name in names {
        let results = read_json(&conditions.join(name).join("results.json"));
        assert_eq!(results["conditions"], name);
        assert!(table.contains(&format!("| {name} |")), "{name}: {table}");
        assert!(stdout(&o).contains(&format!("{name}: ")), "{}", stdout(&o));
    }
    let o = eval_grid_once(
        "assets/policies/ppo_grid",
        &dir.join("point-grid"),
        &["--conditions-grid"],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("under `breeze`"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--dynamics quadrotor"),
        "{}",
        stderr(&o)
    );
    // The worst case: sampled levels and conditions, the tails picked and scored apart.
    let worst = dir.join("cvar");
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--cvar",
        "30",
        "--out",
        worst.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cvar = read_json(&worst.join("cvar.json"));
    assert_eq!(cvar["levels"], 30);
    assert_eq!(cvar["tails"][0]["alpha"], 0.1);
    assert_eq!(cvar["tails"][0]["levels"], 3);
    assert!(stdout(&o).contains("cvar 1%: "), "{}", stdout(&o));
    assert!(worst.join("score").join("results.json").exists());
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--cvar",
        "0",
        "--out",
        dir.join("no-levels").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--cvar"), "{}", stderr(&o));
    assert!(
        !dir.join("no-levels").exists(),
        "refused before any folder is made"
    );
    // A name it does not know, and a wind for the kinematic point, are clear errors.
    let o = quadseek(&[
        "eval",
        "--policy",
        run,
        "--grid",
        "thesis",
        "--conditions",
        "hurricane",
        "--out",
        dir.join("bad").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("calm, breeze, gale"), "{}", stderr(&o));
    let o = quadseek(&[
        "eval",
        "--policy",
        "assets/policies/ppo_grid",
        "--grid",
        "thesis",
        "--conditions",
        "gale",
        "--out",
        dir.join("point").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--dynamics quadrotor"),
        "{}",
        stderr(&o)
    );
}
