//! Worst-case evaluation as the SFL paper does it (Rutherford et al. 2024, "No Regrets:
//! Investigating and Improving Regret Approximations for Curriculum Discovery"): a policy
//! flies a large set of levels sampled from the whole space (every family, each level with
//! conditions drawn from the span of the named conditions, [`Conditions::envelope`], its
//! action latency drawn every episode); its worst 10 % and 1 % of levels are picked on one
//! seed of episodes and scored on another, so that the tail is not the luck of the draw
//! that picked it. CVaR α is the success rate on the worst α of levels, reported with its
//! Wilson interval beside the mean.
//!
//! The levels' layouts are solvable (the A* check), as the SFL paper's are. Their conditions
//! stay within what the evaluation's named conditions reach, inside the space a curriculum
//! designs in (`RandomisedConditions::wide` reaches past it on every axis): drawn from the
//! wide space, half the levels had a wind the oracle itself could not fly against.
//! The two passes are suite evaluations, written to `OUT/pick` and `OUT/score`; the
//! tails go to `OUT/cvar.json` and `OUT/cvar.md`.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{LearnError, Result};
use crate::eval::report::{Results, SuiteResults};
use crate::eval::training::Training;
use crate::eval::{EvalLevels, NamedLevel, RunEval, evaluate_run, wilson_interval};
use crate::fsutil::{write_file, write_json};
use crate::ued::dr::random_level;
use crate::ued::params::{Families, ParamRanges};
use quadseek_sim::config::Conditions;
use quadseek_sim::level::{Family, Feasibility, feasible_with};
use quadseek_sim::{Choice, Dynamics, SimConfig, derive_seed, rng_from_seed};

/// The tails reported: the worst 10 % and the worst 1 % of levels.
pub const CVAR_TAILS: [f64; 2] = [0.1, 0.01];
/// The most levels one evaluation samples (README, "Limits").
pub const MAX_CVAR_LEVELS: usize = 100_000;
/// Layouts drawn per level kept, at most, before the sampling gives up.
const TRIES_PER_LEVEL: usize = 50;
pub const CVAR_FILE: &str = "cvar.json";
pub const CVAR_SUMMARY_FILE: &str = "cvar.md";
/// The folders of the two passes.
pub const PICK_DIR: &str = "pick";
pub const SCORE_DIR: &str = "score";
/// The stream of [`derive_seed`] the scoring pass's episodes are seeded from.
const SCORE_STREAM: u64 = 0x0073_636f_7265;

/// One tail: the worst `alpha` of levels as picked, and its success when scored again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CvarTail {
    pub alpha: f64,
    pub levels: usize,
    /// The success rate on these levels in the pass that picked them (biased low).
    pub picked_success: f64,
    /// CVaR α: the success rate on them in the scoring pass.
    pub success: f64,
    pub ci95: [f64; 2],
}

/// `cvar.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CvarResults {
    pub policy: String,
    pub levels: usize,
    pub level_seed: u64,
    pub episodes_per_level: u32,
    pub pick_seed: u64,
    pub score_seed: u64,
    /// The success rate over every level, in the picking pass.
    pub mean: f64,
    pub mean_ci95: [f64; 2],
    pub tails: Vec<CvarTail>,
}

impl CvarResults {
    /// CVaR at `alpha`, if it was reported.
    pub fn tail(&self, alpha: f64) -> Option<&CvarTail> {
        self.tails.iter().find(|t| (t.alpha - alpha).abs() < 1e-9)
    }
}

/// The whole space the levels are sampled from, for `dynamics`: every family, the default
/// sizes and densities, and conditions within the named ones' span with each level.
pub fn sampled_space(dynamics: Dynamics) -> ParamRanges {
    ParamRanges {
        families: Families::of(<Family as Choice>::ALL),
        conditions: Conditions::envelope(dynamics).without_airframe(),
        ..ParamRanges::default()
    }
}

/// The conditions the sampled set is flown under: the policy's randomised bounds dropped,
/// and the quadrotor's action latency drawn every episode up to the named ones' (the
/// kinematic point has none).
pub fn sampled_conditions(dynamics: Dynamics) -> Result<Conditions> {
    let envelope = Conditions::envelope(dynamics);
    let mut table = serde_json::Map::new();
    if envelope.dr_action_latency > 0 {
        table.insert(
            "dr_action_latency".into(),
            envelope.dr_action_latency.into(),
        );
    }
    Conditions::from_table("sampled", &table)
        .map_err(|(key, message)| LearnError::Usage(format!("{key}: {message}")))
}

/// `count` levels of [`sampled_space`] for `base`'s drone, each with a solvable layout,
/// drawn from `seed` and named `sampled-00001` on.
pub fn sample_levels(count: usize, seed: u64, base: &SimConfig) -> Result<Vec<NamedLevel>> {
    if count == 0 || count > MAX_CVAR_LEVELS {
        return Err(LearnError::Usage(format!(
            "cvar: the sampled set holds 1 to {MAX_CVAR_LEVELS} levels, got {count}"
        )));
    }
    let ranges = sampled_space(base.motion().dynamics);
    let check = Feasibility::for_object_size(base.object_size());
    let mut rng = rng_from_seed(seed);
    let mut levels = Vec::with_capacity(count);
    for _ in 0..count * TRIES_PER_LEVEL {
        let level = random_level(&ranges, base, &mut rng)?;
        if feasible_with(&level, &check) {
            levels.push(NamedLevel {
                name: format!("sampled-{:05}", levels.len() + 1),
                level,
            });
            if levels.len() == count {
                return Ok(levels);
            }
        }
    }
    Err(LearnError::Usage(format!(
        "cvar: only {} of {count} sampled layouts were solvable in {} draws",
        levels.len(),
        count * TRIES_PER_LEVEL
    )))
}

/// The picking pass's levels, worst first: by success rate, ties in the sample's (random)
/// order.
fn worst_first(results: &SuiteResults) -> Vec<usize> {
    let mut order: Vec<usize> = (0..results.levels.len()).collect();
    order.sort_by(|&a, &b| {
        let (a, b) = (&results.levels[a], &results.levels[b]);
        a.success_factor.total_cmp(&b.success_factor)
    });
    order
}

/// The worst-level count of tail `alpha` over `levels` levels: at least one.
fn tail_size(alpha: f64, levels: usize) -> usize {
    ((alpha * levels as f64).ceil() as usize).clamp(1, levels)
}

fn suite(results: Results) -> Result<SuiteResults> {
    match results {
        Results::Suite(r) => Ok(r),
        Results::Grid(_) => Err(LearnError::Usage(
            "cvar: a sampled set is flown as a suite".into(),
        )),
    }
}

/// Flies `eval`'s policy on `sampled` (from `level_seed`) twice, as the module says, and
/// writes the passes and the tails into `eval.out`. `eval.levels` is replaced; its
/// conditions should be [`sampled_conditions`].
pub fn evaluate_cvar(
    eval: &RunEval<'_>,
    sampled: &[NamedLevel],
    level_seed: u64,
    training: impl Fn(&crate::agent::RunConfig) -> Option<Training>,
) -> Result<CvarResults> {
    let pick_dir = eval.out.join(PICK_DIR);
    let pick = RunEval {
        levels: EvalLevels::Suite(sampled),
        out: &pick_dir,
        ..eval.clone()
    };
    let picked = suite(evaluate_run(&pick, &training)?.results)?;
    let order = worst_first(&picked);
    let widest = tail_size(CVAR_TAILS[0], sampled.len());
    let worst: Vec<NamedLevel> = order[..widest]
        .iter()
        .map(|&i| sampled[i].clone())
        .collect();
    let score_seed = derive_seed(eval.options.seed, SCORE_STREAM);
    let score_dir = eval.out.join(SCORE_DIR);
    let score = RunEval {
        levels: EvalLevels::Suite(&worst),
        options: eval.options.edited(|o| o.seed = score_seed)?,
        out: &score_dir,
        ..eval.clone()
    };
    let scored = suite(evaluate_run(&score, &training)?.results)?;
    let tally = |levels: &mut dyn Iterator<Item = (u32, u32)>| {
        levels.fold((0, 0), |(s, e), (ls, le)| (s + ls, e + le))
    };
    let tails = CVAR_TAILS
        .iter()
        .map(|&alpha| {
            let k = tail_size(alpha, sampled.len());
            let (picked_s, picked_e) = tally(
                &mut order[..k]
                    .iter()
                    .map(|&i| (picked.levels[i].successes, picked.levels[i].episodes)),
            );
            let (s, e) = tally(&mut scored.levels[..k].iter().map(|l| (l.successes, l.episodes)));
            CvarTail {
                alpha,
                levels: k,
                picked_success: f64::from(picked_s) / f64::from(picked_e.max(1)),
                success: f64::from(s) / f64::from(e.max(1)),
                ci95: wilson_interval(s, e),
            }
        })
        .collect();
    let (s, e) = tally(&mut picked.levels.iter().map(|l| (l.successes, l.episodes)));
    let results = CvarResults {
        policy: eval.name.clone(),
        levels: sampled.len(),
        level_seed,
        episodes_per_level: eval.options.episodes_per_level,
        pick_seed: eval.options.seed,
        score_seed,
        mean: f64::from(s) / f64::from(e.max(1)),
        mean_ci95: wilson_interval(s, e),
        tails,
    };
    write_json(&eval.out.join(CVAR_FILE), &results)?;
    write_file(
        &eval.out.join(CVAR_SUMMARY_FILE),
        summary(&results).as_bytes(),
    )?;
    Ok(results)
}

/// `cvar.md`.
fn summary(r: &CvarResults) -> String {
    let mut md = format!(
        "# Worst-case success of {}\n\n{} sampled levels (seed {}), {} episode(s) each; the worst picked on episode seed {}, scored on {}.\n\n| | levels | success | 95 % interval | as picked |\n| --- | ---: | ---: | --- | ---: |\n",
        r.policy, r.levels, r.level_seed, r.episodes_per_level, r.pick_seed, r.score_seed
    );
    let _ = writeln!(
        md,
        "| mean | {} | {:.1} % | [{:.1}, {:.1}] | |",
        r.levels,
        100.0 * r.mean,
        100.0 * r.mean_ci95[0],
        100.0 * r.mean_ci95[1]
    );
    for t in &r.tails {
        let _ = writeln!(
            md,
            "| CVaR {} % | {} | {:.1} % | [{:.1}, {:.1}] | {:.1} % |",
            100.0 * t.alpha,
            t.levels,
            100.0 * t.success,
            100.0 * t.ci95[0],
            100.0 * t.ci95[1],
            100.0 * t.picked_success
        );
    }
    md
}

/// Reads `cvar.json` from folder `dir`.
pub fn read_cvar(dir: &Path) -> Result<CvarResults> {
    crate::fsutil::read_json(&dir.join(CVAR_FILE))
}
