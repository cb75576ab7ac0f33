//! Keyboard flight: held keys become the action of the env's action set that matches them,
//! or the set-points they point at when the env takes continuous actions.
//!
//! Keys name motions (forward, lateral, rotation, speed), not action indices, so the same
//! mapping flies every action set: the chosen action is the one doing the most of what is
//! held and nothing that is not.

use egui::{InputState, Key};

use quadseek_sim::config::RulesConfig;
use quadseek_sim::{Action, ActionSet, Actions, action::Command};

/// The mapping as the panel shows it: keys, then what they do.
pub const KEY_HELP: [(&str, &str); 11] = [
    ("W / Up", "forward"),
    ("S / Down", "backward"),
    ("A / Left", "move left"),
    ("D / Right", "move right"),
    ("Q / E", "rotate left / right"),
    ("+ or Shift", "speed up"),
    ("- or Ctrl", "slow down"),
    ("R", "reset (new layout if re-placing)"),
    ("Space", "pause / resume the policy"),
    ("N", "single step"),
    ("Tab", "edit the level / fly it"),
];

/// The motion the held keys ask for.
pub fn held_command(input: &InputState) -> Command {
    let axis = |plus: &[Key], minus: &[Key]| {
        // A tap pressed and released within one frame still counts.
        let down = |keys: &[Key]| {
            keys.iter()
                .any(|k| input.key_down(*k) || input.key_pressed(*k))
        };
        i8::from(down(plus)) - i8::from(down(minus))
    };
    let shift = i8::from(input.modifiers.shift);
    let ctrl = i8::from(input.modifiers.ctrl || input.modifiers.command);
    Command {
        forward: axis(&[Key::W, Key::ArrowUp], &[Key::S, Key::ArrowDown]),
        lateral: axis(&[Key::A, Key::ArrowLeft], &[Key::D, Key::ArrowRight]),
        rotate: axis(&[Key::Q], &[Key::E]),
        accelerate: (axis(&[Key::Plus, Key::Equals], &[Key::Minus]) + shift - ctrl).clamp(-1, 1),
    }
}

/// The action the held keys ask for under `rules`; `None` when nothing is held or no
/// action fits.
pub fn action_for(rules: &RulesConfig, wanted: Command) -> Option<Action> {
    match rules.actions {
        Actions::Discrete => index_for(rules.action_set, wanted).map(Action::Index),
        Actions::Continuous => set_points_for(wanted).map(Action::SetPoints),
    }
}

/// Full set-points along the held motions (half of them while slowing down, as the
/// discrete map's decelerate does); `None` when no motion is held.
fn set_points_for(wanted: Command) -> Option<[f32; 3]> {
    let scale = if wanted.accelerate < 0 { 0.5 } else { 1.0 };
    let set_points = [wanted.forward, wanted.lateral, wanted.rotate].map(|v| scale * f32::from(v));
    set_points.iter().any(|&v| v != 0.0).then_some(set_points)
}

/// The action of `set` that best matches `wanted`: the most components in common and none
/// against it. `None` when nothing is held or no action fits.
fn index_for(set: ActionSet, wanted: Command) -> Option<u32> {
    let parts = |c: &Command| [c.forward, c.lateral, c.rotate, c.accelerate];
    let want = parts(&wanted);
    let mut best: Option<(usize, u32)> = None;
    for (index, command) in set.commands().iter().enumerate() {
        let have = parts(command);
        let against = have.iter().zip(&want).any(|(h, w)| *h != 0 && h != w);
        let shared = have
            .iter()
            .zip(&want)
            .filter(|(h, w)| **h != 0 && h == w)
            .count();
        if !against && shared > 0 && best.is_none_or(|(s, _)| shared > s) {
            best = Some((shared, index as u32));
        }
    }
    best.map(|(_, index)| index)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(forward: i8, lateral: i8, rotate: i8, accelerate: i8) -> Command {
        Command {
            forward,
            lateral,
            rotate,
            accelerate,
        }
    }

    #[test]
    fn keys_pick_the_matching_thesis_action() {
        let set = ActionSet::Thesis12;
        let name = |c| index_for(set, c).and_then(|a| set.action_name(a as usize));
        assert_eq!(name(command(1, 0, 0, 0)), Some("forward"));
        assert_eq!(name(command(-1, 0, 0, 0)), Some("backward"));
        assert_eq!(name(command(0, 1, 0, 0)), Some("left"));
        assert_eq!(name(command(0, -1, 0, 0)), Some("right"));
        assert_eq!(name(command(0, 0, 1, 0)), Some("rotate ccw"));
        assert_eq!(name(command(0, 0, -1, 0)), Some("rotate cw"));
        assert_eq!(name(command(1, 0, 0, 1)), Some("forward + accelerate"));
        assert_eq!(name(command(1, 0, -1, 0)), Some("forward + rotate cw"));
        assert_eq!(name(command(0, 0, 0, 0)), None);
        // No action moves forward and sideways at once: the first full match wins.
        assert_eq!(name(command(1, 1, 0, 0)), Some("left"));
    }

    #[test]
    fn smaller_sets_drop_what_they_cannot_do() {
        // Move4 cannot rotate or change speed.
        assert_eq!(index_for(ActionSet::Move4, command(0, 0, 1, 0)), None);
        let forward_and_faster = index_for(ActionSet::Move4, command(1, 0, 0, 1)).unwrap();
        assert_eq!(
            ActionSet::Move4.action_name(forward_and_faster as usize),
            Some("forward")
        );
    }

    #[test]
    fn keys_point_continuous_set_points() {
        assert_eq!(set_points_for(command(1, -1, 0, 0)), Some([1.0, -1.0, 0.0]));
        assert_eq!(set_points_for(command(0, 0, 1, -1)), Some([0.0, 0.0, 0.5]));
        assert_eq!(set_points_for(command(0, 0, 0, 1)), None);
    }
}
