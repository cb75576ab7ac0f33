//! The conditions a curriculum designs with each level: a point of the space that the run's
//! bounds span ([`RandomisedConditions::axes`]: wind, kicks, sensor noise, observation
//! latency, obstacle motion), drawn uniformly for the levels of DR, of PLR⊥'s and SFL's
//! fresh draws and of the thesis schedule, chosen by PAIRED's heads and stepped by ACCEL's
//! edits. The point is written into the level as its own conditions, so that PLR⊥'s and
//! SFL's buffers keep it with the layout, and an env flying the level flies them.

use rand::RngExt;

use crate::error::Result;
use quadseek_sim::{
    CONDITION_AXES, ConditionPoint, ConditionsConfig, Level, RandomisedConditions, SimConfig,
    SimRng,
};

/// σ of an ACCEL edit's step along one axis, as a share of its range: ten edits of one
/// axis wander about a third of it.
pub const EDIT_STEP: f32 = 0.1;

/// The calm end of every axis: the defaults' conditions (ACCEL's fresh levels).
pub const CALM: ConditionPoint = [0.0; CONDITION_AXES];

/// A uniform point of `space`.
pub fn sample_point(space: &RandomisedConditions, rng: &mut SimRng) -> ConditionPoint {
    let mut point = [0.0; CONDITION_AXES];
    for axis in space.axes() {
        point[axis.index()] = rng.random();
    }
    point
}

/// The conditions at `point` of `space`: the defaults with each designed axis set.
pub fn conditions_at(space: &RandomisedConditions, point: &ConditionPoint) -> ConditionsConfig {
    space.conditions_at(&ConditionsConfig::default(), point)
}

/// Where `level`'s own conditions lie in `space`; a level without any (one sent from the
/// workshop) lies where `base`'s conditions do.
pub fn point_of(
    level: &Level,
    space: &RandomisedConditions,
    base: &SimConfig,
) -> Result<ConditionPoint> {
    let flown = level.config_for(base)?;
    Ok(space.point_of(flown.conditions()))
}

/// ACCEL's step of the conditions: one designed axis, drawn uniformly, moves by a normal
/// step of [`EDIT_STEP`] of its range, stopping at its ends (the wind's direction wraps).
pub fn step_point(space: &RandomisedConditions, point: &mut ConditionPoint, rng: &mut SimRng) {
    let axes = space.axes().count();
    if axes == 0 {
        return;
    }
    let pick = rng.random_range(0..axes);
    let Some(axis) = space.axes().nth(pick) else {
        return;
    };
    let moved = point[axis.index()] + EDIT_STEP * quadseek_sim::standard_normal(rng);
    point[axis.index()] = if axis.wraps() {
        moved.rem_euclid(1.0)
    } else {
        moved.clamp(0.0, 1.0)
    };
}

/// `level` flown at `point` of `space`, its own conditions from now on.
pub fn design(level: Level, space: &RandomisedConditions, point: &ConditionPoint) -> Result<Level> {
    Ok(level.with_conditions(&conditions_at(space, point))?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::config::Dynamics;
    use quadseek_sim::rng_from_seed;

    fn quadrotor() -> SimConfig {
        SimConfig::default()
            .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
            .unwrap()
    }

    #[test]
    fn a_designed_level_carries_its_point_and_flies_it() {
        let space = RandomisedConditions::wide(Dynamics::Quadrotor).without_airframe();
        let base = quadrotor();
        let mut rng = rng_from_seed(4);
        let point = sample_point(&space, &mut rng);
        assert!(point.iter().any(|&u| u > 0.0));
        let level = design(quadseek_sim::level::open_test_level(), &space, &point).unwrap();
        let back = point_of(&level, &space, &base).unwrap();
        for (axis, (a, b)) in point.iter().zip(back).enumerate() {
            assert!((a - b).abs() < 0.2, "axis {axis}: {a} came back as {b}");
        }
        let flown = level.config_for(&base).unwrap();
        assert_eq!(*flown.conditions(), conditions_at(&space, &point));
        // Through the level's JSON, as a buffer writes it.
        let json = level.to_json();
        assert!(json.contains("\"conditions\""), "{json}");
        let again: Level = serde_json::from_str(&json).unwrap();
        assert_eq!(again.config_for(&base).unwrap(), flown);
    }

    #[test]
    fn an_edit_steps_one_axis_a_little_and_stays_in_the_space() {
        let space = RandomisedConditions::wide(Dynamics::Quadrotor).without_airframe();
        let mut rng = rng_from_seed(9);
        let mut point = sample_point(&space, &mut rng);
        for _ in 0..200 {
            let before = point;
            step_point(&space, &mut point, &mut rng);
            let moved: Vec<_> = (0..CONDITION_AXES)
                .filter(|&i| point[i] != before[i])
                .collect();
            assert!(moved.len() <= 1, "{moved:?}");
            assert!(point.iter().all(|u| (0.0..=1.0).contains(u)));
        }
        let none = RandomisedConditions::default();
        let mut still = [0.5; CONDITION_AXES];
        step_point(&none, &mut still, &mut rng);
        assert_eq!(still, [0.5; CONDITION_AXES]);
    }
}
