//! Discrete actions in the drone's own frame.
//!
//! Every action is a [`Command`]: a sign for each of the four basic motions of section 3.2.1
//! (forward, lateral, rotation, acceleration). An [`ActionSet`] maps action indices to
//! commands, so the smaller sets of section 3.2.3 are just shorter tables.

use serde::{Deserialize, Serialize};

use crate::config::choice::{Choice, named_choice};

/// Signs of the four basic motions; each is -1, 0 or +1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Command {
    /// +1 forward, -1 backward.
    pub forward: i8,
    /// +1 to the drone's left, -1 to its right.
    pub lateral: i8,
    /// +1 counter-clockwise on screen (angle grows), -1 clockwise.
    pub rotate: i8,
    /// +1 speed up, -1 slow down.
    pub accelerate: i8,
}

const fn cmd(forward: i8, lateral: i8, rotate: i8, accelerate: i8) -> Command {
    Command {
        forward,
        lateral,
        rotate,
        accelerate,
    }
}

const RIGHT: Command = cmd(0, -1, 0, 0);
const LEFT: Command = cmd(0, 1, 0, 0);
const FORWARD: Command = cmd(1, 0, 0, 0);
const BACKWARD: Command = cmd(-1, 0, 0, 0);
const ACCELERATE: Command = cmd(0, 0, 0, 1);
/// Slow down: the quadrotor's brake ([`crate::env::Setpoint::from_command`]).
pub const DECELERATE: Command = cmd(0, 0, 0, -1);
const ROTATE_CW: Command = cmd(0, 0, -1, 0);
const ROTATE_CCW: Command = cmd(0, 0, 1, 0);

/// The 12 actions of section 4.2, in the thesis's order.
const THESIS_12: [Command; 12] = [
    RIGHT,
    LEFT,
    FORWARD,
    BACKWARD,
    ACCELERATE,
    DECELERATE,
    ROTATE_CW,
    ROTATE_CCW,
    cmd(1, 0, 0, 1),
    cmd(1, 0, 0, -1),
    cmd(1, 0, -1, 0),
    cmd(1, 0, 1, 0),
];

const BASIC_8: [Command; 8] = [
    RIGHT, LEFT, FORWARD, BACKWARD, ACCELERATE, DECELERATE, ROTATE_CW, ROTATE_CCW,
];

/// Human-readable names of the thesis's 12 actions (the app shows them beside the policy's
/// probabilities).
const THESIS_12_NAMES: [&str; 12] = [
    "right",
    "left",
    "forward",
    "backward",
    "accelerate",
    "decelerate",
    "rotate cw",
    "rotate ccw",
    "forward + accelerate",
    "forward + decelerate",
    "forward + rotate cw",
    "forward + rotate ccw",
];

/// Whether the policy picks one of the action set's commands or gives set-points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actions {
    /// An index into the action set.
    #[default]
    Discrete,
    /// The quadrotor's set-points as a point of [−1, 1]³: forward and left acceleration ÷
    /// `max_accel` (then clipped to its norm), yaw rate ÷ `max_yaw_rate`.
    Continuous,
}

impl Choice for Actions {
    const ALL: &'static [Self] = &[Actions::Discrete, Actions::Continuous];
    const WHAT: &'static str = "actions";

    fn name(self) -> &'static str {
        match self {
            Actions::Discrete => "discrete",
            Actions::Continuous => "continuous",
        }
    }
}
named_choice!(Actions);

/// The size of a continuous action.
pub const CONTINUOUS_ACTION_DIMS: usize = 3;

/// One action of either kind, as a policy gives it and [`crate::Env::step_action`] takes
/// it. In JSON (an evaluation's trajectories) an index is a number and set-points are an
/// array.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Action {
    /// An index into the action set (`--actions discrete`).
    Index(u32),
    /// A point of [−1, 1]³ (`--actions continuous`), clipped there by the env.
    SetPoints([f32; CONTINUOUS_ACTION_DIMS]),
}

impl Action {
    /// The placeholder an action buffer of `kind` starts with.
    pub fn zero(kind: Actions) -> Action {
        match kind {
            Actions::Discrete => Action::Index(0),
            Actions::Continuous => Action::SetPoints([0.0; CONTINUOUS_ACTION_DIMS]),
        }
    }
}

/// The action sets of sections 3.2.3 and 4.2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionSet {
    /// The thesis's final choice: the 8 basic motions and 4 forward combinations.
    #[default]
    Thesis12,
    /// Right, left, forward, backward, speed up/down, rotate clockwise/counter-clockwise.
    Basic8,
    /// Right, left, forward, backward, rotate clockwise/counter-clockwise (constant speed).
    Move6,
    /// Right, left, forward, backward (constant speed, constant heading).
    Move4,
}

impl Choice for ActionSet {
    const ALL: &'static [Self] = &[
        ActionSet::Thesis12,
        ActionSet::Basic8,
        ActionSet::Move6,
        ActionSet::Move4,
    ];
    const WHAT: &'static str = "action set";

    fn name(self) -> &'static str {
        match self {
            ActionSet::Thesis12 => "thesis12",
            ActionSet::Basic8 => "basic8",
            ActionSet::Move6 => "move6",
            ActionSet::Move4 => "move4",
        }
    }
}
named_choice!(ActionSet);

impl ActionSet {
    pub fn commands(self) -> &'static [Command] {
        match self {
            ActionSet::Thesis12 => &THESIS_12,
            ActionSet::Basic8 => &BASIC_8,
            ActionSet::Move6 => &[RIGHT, LEFT, FORWARD, BACKWARD, ROTATE_CW, ROTATE_CCW],
            ActionSet::Move4 => &[RIGHT, LEFT, FORWARD, BACKWARD],
        }
    }

    pub fn len(self) -> usize {
        self.commands().len()
    }

    pub fn is_empty(self) -> bool {
        self.commands().is_empty()
    }

    /// The name of action `index` (every set is a prefix-compatible subset of the
    /// thesis's names, matched by command).
    pub fn action_name(self, index: usize) -> Option<&'static str> {
        let command = self.commands().get(index)?;
        THESIS_12
            .iter()
            .position(|c| c == command)
            .map(|i| THESIS_12_NAMES[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_have_their_sizes_and_names() {
        let sizes: Vec<usize> = ActionSet::ALL.iter().map(|a| a.len()).collect();
        assert_eq!(sizes, [12, 8, 6, 4]);
        assert_eq!(ActionSet::Thesis12.action_name(2), Some("forward"));
        assert_eq!(ActionSet::Move6.action_name(5), Some("rotate ccw"));
        assert_eq!(ActionSet::Move4.action_name(4), None);
        for &set in ActionSet::ALL {
            assert_eq!(set.name().parse::<ActionSet>().unwrap(), set);
        }
    }
}
