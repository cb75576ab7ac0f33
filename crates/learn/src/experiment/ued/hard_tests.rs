//! The tests where UED is expected to show (issue "UED over conditions"): the worst-case
//! evaluation on a large set of levels and conditions sampled from the whole space (the SFL
//! protocol, [`crate::worst_case`]), under `cvar/NAME/`, and the held-out conditions grid, the
//! grid under each named condition, under `conditions/NAME/CONDITION/`. Every protagonist
//! flies them, and the oracle and the planner beside them on the experiment's airframe.

use crate::error::Result;

use super::UedExperiment;
use super::flown::{evaluated, flight, options};
use crate::eval::levels::{GridCell, NamedLevel};
use crate::eval::{EvalLevels, PolicySource, RunEval, THESIS_GRID_SEED};
use crate::worst_case::{
    CVAR_TAILS, CvarResults, evaluate_cvar, read_cvar, sample_levels, sampled_conditions,
};
use quadseek_sim::SimConfig;
use quadseek_sim::config::Conditions;

/// What a policy did in the hard tests the experiment asks for.
#[derive(Clone, Debug, Default)]
pub(super) struct HardTests {
    pub cvar: Option<CvarResults>,
    /// Each named condition and the grid's mean success factor under it.
    pub conditions: Vec<(String, f64)>,
}

impl HardTests {
    /// The grid's mean success factor under the named condition, where it was flown.
    pub(super) fn under(&self, condition: &str) -> Option<f64> {
        self.conditions
            .iter()
            .find(|(c, _)| c == condition)
            .map(|(_, v)| *v)
    }
}

/// The scoring pass's success on the worst `CVAR_TAILS[i]` of the sampled levels.
pub(super) fn tail_success(r: &CvarResults, i: usize) -> f64 {
    r.tail(CVAR_TAILS[i]).map_or(0.0, |t| t.success)
}

/// The sampled set, drawn once from the grid's seed for the experiment's drone; empty
/// when it asks for none.
pub(super) fn sampled_levels(experiment: &UedExperiment) -> Result<Vec<NamedLevel>> {
    if experiment.cvar_levels == 0 {
        return Ok(Vec::new());
    }
    let base = flight(experiment)?.over(quadseek_sim::config::Base::Config(
        SimConfig::default().draft(),
    ))?;
    sample_levels(experiment.cvar_levels, THESIS_GRID_SEED, &base)
}

/// Flies `policy` (named `name`) on `sampled` and on the conditions grid of `grid`, as the
/// experiment asks. With `reuse`, results on disk that flew the same are read back.
pub(super) fn fly(
    experiment: &UedExperiment,
    name: &str,
    policy: PolicySource<'_>,
    (sampled, grid): (&[NamedLevel], &[GridCell]),
    reuse: bool,
) -> Result<HardTests> {
    let flight = flight(experiment)?;
    let params = match policy {
        PolicySource::Run(_) => None,
        PolicySource::Oracle | PolicySource::Planner => Some(&flight),
    };
    let mut hard = HardTests::default();
    if !sampled.is_empty() {
        let out = experiment.out.join("cvar").join(name);
        hard.cvar = match read_cvar(&out) {
            Ok(r) if reuse && r.levels == sampled.len() && r.policy == name => Some(r),
            _ => {
                let conditions = sampled_conditions(experiment.dynamics)?;
                let eval = RunEval {
                    policy,
                    name: name.to_owned(),
                    levels: EvalLevels::Suite(sampled),
                    options: options(experiment).build()?,
                    out: &out,
                    params,
                    conditions: Some(&conditions),
                };
                Some(evaluate_cvar(&eval, sampled, THESIS_GRID_SEED, |_| None)?)
            }
        };
    }
    if experiment.conditions_grid {
        for condition in Conditions::names() {
            let conditions = Conditions::named(condition)?;
            let out = experiment.out.join("conditions").join(name).join(condition);
            let eval = RunEval {
                policy,
                name: name.to_owned(),
                levels: EvalLevels::thesis(grid, experiment.levels_per_cell),
                options: options(experiment).build()?,
                out: &out,
                params,
                conditions: Some(&conditions),
            };
            let results = evaluated(&eval, |_| None, reuse)?;
            let mean = results
                .into_grid()
                .expect("a grid evaluation has grid results")
                .mean_success_factor;
            hard.conditions.push((condition.to_owned(), mean));
        }
    }
    Ok(hard)
}

#[cfg(test)]
mod tests {
    use super::super::{scratch, tiny};
    use super::*;
    use crate::eval::thesis_grid;
    use crate::worst_case::CVAR_TAILS;
    use quadseek_sim::Dynamics;

    /// The planner on the quadrotor, through both hard tests: the sampled set's tails and
    /// the grid under each named condition, read back when asked to reuse them.
    #[test]
    fn a_policy_flies_the_worst_case_and_the_conditions_grid_and_reads_them_back() {
        let dir = scratch("hard-tests");
        let experiment = UedExperiment {
            dynamics: Dynamics::Quadrotor,
            design_conditions: true,
            cvar_levels: 20,
            conditions_grid: true,
            ..tiny(&dir)
        };
        let sampled = sampled_levels(&experiment).unwrap();
        assert_eq!(sampled.len(), 20);
        let grid = thesis_grid(1, SimConfig::default().object_size(), THESIS_GRID_SEED).unwrap();
        let source = PolicySource::Planner;
        let hard = fly(&experiment, "planner", source, (&sampled, &grid), false).unwrap();
        let cvar = hard.cvar.as_ref().unwrap();
        assert_eq!(cvar.levels, 20);
        assert_eq!(cvar.tails.len(), CVAR_TAILS.len());
        let names: Vec<&str> = hard.conditions.iter().map(|(c, _)| c.as_str()).collect();
        assert_eq!(names, Conditions::names().collect::<Vec<_>>());
        assert!(dir.join("conditions/planner/gale/results.json").exists());
        assert!(dir.join("cvar/planner/cvar.json").exists());
        // Read back, not flown again: the same numbers.
        let again = fly(&experiment, "planner", source, (&sampled, &grid), true).unwrap();
        assert_eq!(again.cvar, hard.cvar);
        assert_eq!(again.conditions, hard.conditions);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
