//! Playback as a model: whether the policy plays, how fast, and how many steps a frame of a
//! given length asks for, of the policy or of the held keys. No egui here: the panel reads
//! keys and buttons and calls these methods, and the tests call them directly.
//!
//! A call reports what went wrong as the text of the panel's notice ([`Complaint`]); when
//! several things did, the last one, as the notice would have shown it.

use std::time::{Duration, Instant};

use super::controls::action_for;
use super::sandbox::{Pilot, Sandbox};
use quadseek_sim::error::describe;
use quadseek_sim::{Action, Command};

/// Policy steps per second at 1× playback.
pub const BASE_STEPS_PER_S: f32 = 30.0;
/// Keyboard steps per second while a motion key is held.
pub const KEYBOARD_STEPS_PER_S: f32 = 15.0;
/// Time a frame may spend stepping at "max" speed.
pub const MAX_SPEED_FRAME_BUDGET: Duration = Duration::from_millis(8);
/// Policy steps between two looks at the clock at "max" speed.
const MAX_SPEED_BATCH: u32 = 64;

/// What went wrong, worded for the panel's notice.
pub type Complaint = String;

/// The policy steps one frame asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Due {
    /// This many.
    Steps(u32),
    /// As many as fit in this much time ("max" speed).
    For(Duration),
}

/// Play, pause and speed of the policy, and the timing of steps under held keys.
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    /// The policy steps by itself.
    pub playing: bool,
    /// Playback speed as a multiple of [`BASE_STEPS_PER_S`].
    pub speed: f32,
    /// As many steps as [`MAX_SPEED_FRAME_BUDGET`] allows, whatever `speed` says.
    pub max_speed: bool,
    /// The fraction of a step carried from one frame to the next (playback or held keys).
    step_budget: f32,
}

impl Default for Playback {
    fn default() -> Self {
        Playback {
            playing: false,
            speed: 1.0,
            max_speed: false,
            step_budget: 0.0,
        }
    }
}

impl Playback {
    /// Space: plays or pauses a loaded policy or the planner. `false`, and nothing
    /// changes, with the keyboard flying.
    pub fn toggle(&mut self, sandbox: &Sandbox) -> bool {
        if sandbox.pilot.flies_itself() {
            self.playing = !self.playing;
            true
        } else {
            false
        }
    }

    /// The policy steps a frame `dt` seconds after the last one asks for; `None` while
    /// paused. The fraction of a step left over is carried to the next frame.
    pub fn due(&mut self, dt: f32) -> Option<Due> {
        if !self.playing {
            return None;
        }
        if self.max_speed {
            return Some(Due::For(MAX_SPEED_FRAME_BUDGET));
        }
        self.step_budget += dt * BASE_STEPS_PER_S * self.speed;
        let steps = self.step_budget.floor();
        self.step_budget -= steps;
        Some(Due::Steps(steps as u32))
    }

    /// One frame of playback: the steps [`Playback::due`] asks for.
    pub fn play(&mut self, sandbox: &mut Sandbox, dt: f32) -> Result<(), Complaint> {
        match self.due(dt) {
            None => Ok(()),
            Some(Due::Steps(n)) => self.policy_steps(sandbox, n),
            Some(Due::For(budget)) => {
                let start = Instant::now();
                let mut result = Ok(());
                while start.elapsed() < budget && self.playing {
                    result = keep_last(result, self.policy_steps(sandbox, MAX_SPEED_BATCH));
                }
                result
            }
        }
    }

    /// Up to `n` policy steps. An episode that ends is followed by the next with
    /// `auto_reset`; otherwise playback stops at its end, as it does without a policy, with
    /// one that does not fit the env, or when a step fails.
    pub fn policy_steps(&mut self, sandbox: &mut Sandbox, n: u32) -> Result<(), Complaint> {
        let mut result = Ok(());
        for _ in 0..n {
            if sandbox.episode_over() {
                if !sandbox.auto_reset {
                    self.playing = false;
                    return result;
                }
                if let Err(e) = sandbox.reset() {
                    result = Err(describe(&e));
                }
            }
            match sandbox.policy_step() {
                Ok(Some(_)) => {}
                Ok(None) => {
                    self.playing = false;
                    if !sandbox.policy_fits() {
                        return Err(
                            "the policy does not fit this env's sensors or actions".to_owned()
                        );
                    }
                    return result;
                }
                Err(e) => {
                    self.playing = false;
                    return Err(e.to_string());
                }
            }
        }
        result
    }

    /// `N`: pauses, then one policy step, or one keyboard step with the held `command`.
    pub fn single_step(
        &mut self,
        sandbox: &mut Sandbox,
        command: Command,
    ) -> Result<(), Complaint> {
        self.playing = false;
        match sandbox.pilot {
            Pilot::Policy(_) | Pilot::Planner(_) => self.policy_steps(sandbox, 1),
            Pilot::Keyboard => match action_for(sandbox.env().config().rules(), command) {
                Some(action) => manual_step(sandbox, action),
                None => Ok(()),
            },
        }
    }

    /// Keyboard flight in a frame `dt` seconds long. `command` is what the held keys ask for
    /// and `tapped` whether a motion key went down this frame: a tap is one step at once,
    /// held keys step [`KEYBOARD_STEPS_PER_S`] times a second. The keys fly the drone
    /// whenever the policy is not playing.
    pub fn fly_keys(
        &mut self,
        sandbox: &mut Sandbox,
        command: Command,
        tapped: bool,
        dt: f32,
    ) -> Result<(), Complaint> {
        if self.playing {
            return Ok(());
        }
        let Some(action) = action_for(sandbox.env().config().rules(), command) else {
            self.step_budget = 0.0;
            return Ok(());
        };
        if tapped {
            self.step_budget = 0.0;
            return manual_step(sandbox, action);
        }
        self.step_budget += dt * KEYBOARD_STEPS_PER_S;
        let mut result = Ok(());
        while self.step_budget >= 1.0 {
            self.step_budget -= 1.0;
            result = keep_last(result, manual_step(sandbox, action));
        }
        result
    }
}

/// One keyboard step with `action`, after a reset if the episode had ended. Under the keys
/// an episode's end stays on screen: the next one starts with the next key.
fn manual_step(sandbox: &mut Sandbox, action: Action) -> Result<(), Complaint> {
    let mut result = Ok(());
    if sandbox.episode_over()
        && let Err(e) = sandbox.reset()
    {
        result = Err(describe(&e));
    }
    let auto_reset = std::mem::replace(&mut sandbox.auto_reset, false);
    if let Err(e) = sandbox.step(action) {
        result = Err(e.to_string());
    }
    sandbox.auto_reset = auto_reset;
    result
}

/// The later complaint of two, as the notice shows the last one.
fn keep_last(
    earlier: Result<(), Complaint>,
    later: Result<(), Complaint>,
) -> Result<(), Complaint> {
    match later {
        Err(e) => Err(e),
        Ok(()) => earlier,
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use glam::Vec2;

    use super::*;
    use quadseek_sim::SimConfig;
    use quadseek_sim::level::open_test_level;

    const FORWARD: Command = Command {
        forward: 1,
        lateral: 0,
        rotate: 0,
        accelerate: 0,
    };
    const NO_KEY: Command = Command {
        forward: 0,
        ..FORWARD
    };

    fn open_sandbox() -> Sandbox {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.load_level(open_test_level()).unwrap();
        sandbox
    }

    fn playing() -> Playback {
        Playback {
            playing: true,
            ..Playback::default()
        }
    }

    #[test]
    fn one_second_at_1x_asks_for_the_base_rate() {
        let mut playback = playing();
        assert_eq!(playback.due(1.0), Some(Due::Steps(BASE_STEPS_PER_S as u32)));
        // Fractions of a step carry over: 1.5 steps, then 1.5 more make 2.
        assert_eq!(playback.due(0.05), Some(Due::Steps(1)));
        assert_eq!(playback.due(0.05), Some(Due::Steps(2)));
        let mut fast = Playback {
            speed: 10.0,
            ..playing()
        };
        assert_eq!(
            fast.due(1.0),
            Some(Due::Steps(10 * BASE_STEPS_PER_S as u32))
        );
        assert_eq!(Playback::default().due(1.0), None, "paused");
        let mut max = Playback {
            max_speed: true,
            ..playing()
        };
        assert_eq!(max.due(1.0), Some(Due::For(MAX_SPEED_FRAME_BUDGET)));
    }

    #[test]
    fn max_speed_stops_at_the_frame_budget() {
        let mut sandbox = open_sandbox();
        let policy = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/policies/ppo_grid"
        ));
        sandbox.load_policy(policy).unwrap();
        let mut playback = Playback {
            max_speed: true,
            ..playing()
        };
        let start = Instant::now();
        playback.play(&mut sandbox, 1.0).unwrap();
        let took = start.elapsed();
        assert!(took >= MAX_SPEED_FRAME_BUDGET, "{took:?}");
        assert!(took < Duration::from_secs(5), "{took:?}");
        assert!(playback.playing, "auto_reset keeps it playing");
        assert!(sandbox.episodes > 0 || sandbox.trail.len() > 1);
    }

    #[test]
    fn held_keys_step_at_the_keyboard_rate_and_a_tap_steps_at_once() {
        let mut sandbox = open_sandbox();
        let mut playback = Playback::default();
        // 0.2 s of a held key: 3 steps.
        playback
            .fly_keys(
                &mut sandbox,
                FORWARD,
                false,
                3.0 / KEYBOARD_STEPS_PER_S + 1e-3,
            )
            .unwrap();
        assert_eq!(sandbox.trail.len(), 1 + 3);
        playback.fly_keys(&mut sandbox, FORWARD, true, 0.0).unwrap();
        assert_eq!(sandbox.trail.len(), 1 + 4);
        assert_eq!(sandbox.env().drone().position, Vec2::new(56.0, 100.0));
        // No key, no step, and the fraction is dropped.
        playback.fly_keys(&mut sandbox, NO_KEY, false, 1.0).unwrap();
        assert_eq!(sandbox.trail.len(), 1 + 4);
    }

    #[test]
    fn nothing_plays_without_a_policy() {
        let mut sandbox = open_sandbox();
        let mut playback = Playback::default();
        assert!(!playback.toggle(&sandbox));
        assert!(!playback.playing);
        // Forced on, playback stops at the first step it cannot take, quietly.
        let mut playback = playing();
        playback.play(&mut sandbox, 1.0).unwrap();
        assert!(!playback.playing);
        assert_eq!(sandbox.trail.len(), 1);
    }
}
