//! The question the hard tests ask (issue "UED over conditions"): does a curriculum beat
//! domain randomisation where UED is expected to show? Each method's seed mean minus DR's
//! (the same agent) on the worst case and on the conditions grid's hardest conditions,
//! with Welch's 95 % interval across seeds.

use std::fmt::Write as _;

use super::hard_tests::{HardTests, tail_success};
use super::stats::{mean, welch_difference};
use super::{Arm, UedExperiment};
use crate::ued::Method;
use crate::worst_case::CVAR_TAILS;

/// The conditions of the grid compared one by one: the hardest, by the mean over every run.
const HARDEST_CONDITIONS: usize = 3;

/// A run's value in one column (none where the run did not fly it).
type Value = Box<dyn Fn(&HardTests) -> Option<f64>>;

/// One column of the comparison: its heading and each run's value.
struct Measure {
    heading: String,
    of: Value,
}

/// The named conditions of the grid, hardest first: by the mean success over every run
/// that flew them.
fn hardest_conditions(runs: &[(Arm, &HardTests)]) -> Vec<String> {
    let Some((_, first)) = runs.first() else {
        return Vec::new();
    };
    let mut conditions: Vec<(String, f64)> = first
        .conditions
        .iter()
        .map(|(condition, _)| {
            let values: Vec<f64> = runs
                .iter()
                .filter_map(|(_, h)| h.under(condition))
                .collect();
            (condition.clone(), mean(&values))
        })
        .collect();
    conditions.sort_by(|a, b| a.1.total_cmp(&b.1));
    conditions.into_iter().map(|(c, _)| c).collect()
}

/// The columns: the worst case's mean and tails where it was flown, the hardest
/// conditions one by one and together where the conditions grid was.
fn measures(experiment: &UedExperiment, hardest: &[String]) -> Vec<Measure> {
    let mut measures = Vec::new();
    if experiment.cvar_levels > 0 {
        for (i, alpha) in CVAR_TAILS.iter().enumerate() {
            measures.push(Measure {
                heading: format!("CVaR {} %", alpha * 100.0),
                of: Box::new(move |h| h.cvar.as_ref().map(|c| tail_success(c, i))),
            });
        }
        measures.push(Measure {
            heading: "sampled mean".into(),
            of: Box::new(|h| h.cvar.as_ref().map(|c| c.mean)),
        });
    }
    for condition in hardest {
        let condition = condition.clone();
        measures.push(Measure {
            heading: format!("`{condition}`"),
            of: Box::new(move |h| h.under(&condition)),
        });
    }
    if hardest.len() > 1 {
        let together = hardest.to_vec();
        measures.push(Measure {
            heading: format!("the {} together", together.len()),
            of: Box::new(move |h| {
                let values: Option<Vec<f64>> = together.iter().map(|c| h.under(c)).collect();
                values.map(|v| mean(&v))
            }),
        });
    }
    measures
}

/// "+3.2 ± 5.1" points, in bold where the interval leaves out 0.
fn difference_cell(ours: &[f64], dr: &[f64]) -> String {
    match welch_difference(ours, dr) {
        (difference, Some(half)) => {
            let cell = format!("{:+.1} ± {:.1}", difference * 100.0, half * 100.0);
            if difference.abs() > half {
                format!("**{cell}**")
            } else {
                cell
            }
        }
        (difference, None) => format!("{:+.1}", difference * 100.0),
    }
}

/// The report's section comparing every method with DR on the hard tests of `runs` (each
/// run's arm and results); empty where the experiment flew neither or has no DR arm.
pub(super) fn versus_dr_section(experiment: &UedExperiment, runs: &[(Arm, &HardTests)]) -> String {
    let hardest: Vec<String> = hardest_conditions(runs)
        .into_iter()
        .take(HARDEST_CONDITIONS)
        .collect();
    let measures = measures(experiment, &hardest);
    let arms = experiment.reported_arms();
    let dr_of = |arm: Arm| Arm {
        method: Method::Dr,
        ..arm
    };
    let compared: Vec<Arm> = arms
        .iter()
        .copied()
        .filter(|a| a.method != Method::Dr && arms.contains(&dr_of(*a)))
        .collect();
    if measures.is_empty() || compared.is_empty() {
        return String::new();
    }
    let values = |arm: Arm, measure: &Measure| -> Vec<f64> {
        runs.iter()
            .filter(|(a, _)| *a == arm)
            .filter_map(|(_, h)| (measure.of)(h))
            .collect()
    };
    let mut s = String::from(
        "\n## Against DR on the hard tests\n\nEach method's seed mean minus DR's (the same agent), in points, with Welch's 95 % interval across seeds; in bold where the interval leaves out 0.",
    );
    if !hardest.is_empty() {
        let _ = write!(
            s,
            " The hardest conditions are those with the lowest mean over every run: {}.",
            hardest
                .iter()
                .map(|c| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let headings: Vec<&str> = measures.iter().map(|m| m.heading.as_str()).collect();
    let _ = write!(
        s,
        "\n\n| method − DR | seeds | {} |\n| --- | ---: |{}\n",
        headings.join(" | "),
        " ---: |".repeat(headings.len())
    );
    for arm in compared {
        let seeds = runs.iter().filter(|(a, _)| *a == arm).count();
        let _ = write!(s, "| {arm} | {seeds} |");
        for measure in &measures {
            let cell = difference_cell(&values(arm, measure), &values(dr_of(arm), measure));
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::tiny;
    use super::*;
    use crate::worst_case::{CvarResults, CvarTail};

    /// A run's hard tests: CVaR 10 % `cvar`, and `gale` and `calm` as given (`latent`
    /// between).
    fn run(cvar: f64, gale: f64, calm: f64) -> HardTests {
        let tail = |alpha| CvarTail {
            alpha,
            levels: 10,
            picked_success: 0.0,
            success: cvar,
            ci95: [0.0, 1.0],
        };
        HardTests {
            cvar: Some(CvarResults {
                policy: String::new(),
                levels: 100,
                level_seed: 0,
                episodes_per_level: 1,
                pick_seed: 0,
                score_seed: 1,
                mean: 0.5,
                mean_ci95: [0.4, 0.6],
                tails: CVAR_TAILS.iter().map(|&a| tail(a)).collect(),
            }),
            conditions: vec![
                ("calm".into(), calm),
                ("gale".into(), gale),
                ("latent".into(), (gale + calm) / 2.0),
            ],
        }
    }

    #[test]
    fn each_method_is_set_against_dr_with_welchs_interval() {
        let dir = std::path::PathBuf::from("unused");
        let experiment = UedExperiment {
            methods: vec![Method::Dr, Method::Sfl, Method::Plr],
            seeds: 3,
            cvar_levels: 100,
            conditions_grid: true,
            ..tiny(&dir)
        };
        let arm = |method| Arm {
            method,
            recurrent: None,
        };
        let dr = [run(0.1, 0.2, 0.9), run(0.2, 0.3, 0.9), run(0.3, 0.2, 0.8)];
        // SFL leads by 40 points on CVaR 10 %, with the same spread; PLR is DR's equal.
        let sfl = [run(0.5, 0.2, 0.9), run(0.6, 0.3, 0.9), run(0.7, 0.2, 0.8)];
        let plr = dr.clone();
        let runs: Vec<(Arm, &HardTests)> =
            [(Method::Dr, &dr), (Method::Sfl, &sfl), (Method::Plr, &plr)]
                .into_iter()
                .flat_map(|(m, hard)| hard.iter().map(move |h| (arm(m), h)))
                .collect();
        let section = versus_dr_section(&experiment, &runs);
        assert!(
            section.contains("lowest mean over every run: `gale`, `latent`, `calm`."),
            "{section}"
        );
        // t(4) = 2.776445 × √(2 × 0.01 / 3) = 22.7 points.
        assert!(
            section.contains("| sfl | 3 | **+40.0 ± 22.7** |"),
            "{section}"
        );
        assert!(section.contains("| plr | 3 | +0.0 ± 22.7 |"), "{section}");
        assert!(!section.contains("| dr |"), "DR is not set against itself");
        assert!(section.contains("| `gale` | `latent` | `calm` | the 3 together |"));
        // Without DR, or without hard tests, nothing to say.
        let no_dr = UedExperiment {
            methods: vec![Method::Sfl, Method::Plr],
            ..experiment.clone()
        };
        assert_eq!(versus_dr_section(&no_dr, &runs), "");
        let none = UedExperiment {
            cvar_levels: 0,
            conditions_grid: false,
            ..experiment
        };
        let empty = HardTests::default();
        let bare: Vec<(Arm, &HardTests)> = runs.iter().map(|&(a, _)| (a, &empty)).collect();
        assert_eq!(versus_dr_section(&none, &bare), "");
    }
}
