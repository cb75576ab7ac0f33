//! Reward functions, one for each [`Reward`]. The step code only builds a
//! [`RewardContext`] and calls [`RewardFunction::reward`]; adding a function means a
//! [`Reward`] variant, implementing the trait and one arm of [`for_config`].

use glam::Vec2;

use super::config::{Reward, STUCK_RADIUS, STUCK_WINDOW, SimConfig};
use super::level::{DistanceField, Feasibility, Level};

/// How a step ended the episode, if it did.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    #[default]
    Running,
    /// Terminated: the drone's box overlaps the target's and nothing else.
    ReachedTarget,
    /// Terminated: the drone's box overlaps an obstacle or leaves the world.
    Collided,
    /// Truncated: the step limit was reached.
    TimedOut,
}

impl Outcome {
    pub fn terminated(self) -> bool {
        matches!(self, Outcome::ReachedTarget | Outcome::Collided)
    }

    pub fn truncated(self) -> bool {
        self == Outcome::TimedOut
    }

    pub fn done(self) -> bool {
        self != Outcome::Running
    }
}

/// What a reward function may look at after a step.
#[derive(Clone, Copy, Debug)]
pub struct RewardContext<'a> {
    pub outcome: Outcome,
    /// Distance from the drone to the target before and after the step, in pixels.
    pub previous_distance: f32,
    pub distance: f32,
    /// Normalised lidar readings after the step.
    pub lidar: &'a [f32],
    /// The drone's centre before and after the step.
    pub previous_position: Vec2,
    pub position: Vec2,
    /// The spread of the drone's recent positions ([`PositionWindow::spread`]), which the
    /// environment keeps for every reward and observation.
    pub spread: Option<f32>,
    /// Steps the episode had left after this one before its time limit.
    pub steps_left: u32,
}

/// The reward of one step, split into the thesis's terms so the app can show each.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RewardTerms {
    pub finish: f32,
    pub closer: f32,
    pub laser: f32,
    pub stuck: f32,
    /// The charge per step of `geodesic_slack` and `geodesic_clock`.
    pub slack: f32,
}

impl RewardTerms {
    pub fn total(&self) -> f32 {
        self.finish + self.closer + self.laser + self.stuck + self.slack
    }
}

pub trait RewardFunction: Send + Sync + std::fmt::Debug {
    /// Called at every reset (and restore) with the level about to be flown.
    fn reset(&mut self, _level: &Level) {}
    fn reward(&mut self, ctx: &RewardContext<'_>) -> RewardTerms;
    /// The function's memory within an episode, for checkpoints (empty if stateless).
    fn state(&self) -> Vec<f32> {
        Vec::new()
    }
    /// Restores what [`RewardFunction::state`] returned.
    fn restore(&mut self, _state: &[f32]) {}
}

/// The reward function of `config.rules().reward`.
pub fn for_config(config: &SimConfig) -> Box<dyn RewardFunction> {
    let geodesic = |form| Box::new(GeodesicReward::new(form, config));
    match config.rules().reward {
        Reward::Thesis => Box::new(ThesisReward),
        Reward::Progress => Box::new(ProgressReward),
        Reward::Sparse => Box::new(SparseReward),
        Reward::Geodesic => geodesic(GeodesicForm::Thesis),
        Reward::GeodesicProgress => geodesic(GeodesicForm::Progress),
        Reward::GeodesicSlack => geodesic(GeodesicForm::Slack),
        Reward::GeodesicClock => geodesic(GeodesicForm::Clock),
    }
}

/// ±50 for reaching the target or colliding (eq. 4.1).
fn finish(outcome: Outcome) -> f32 {
    match outcome {
        Outcome::ReachedTarget => 50.0,
        Outcome::Collided => -50.0,
        Outcome::Running | Outcome::TimedOut => 0.0,
    }
}

/// Eq. 4.2: 0.2 × the distance gained when closing in, 0.8 × the distance lost when
/// moving away, so detours cost but do not dominate.
fn closer(previous: f32, current: f32) -> f32 {
    let gained = previous - current;
    if gained > 0.0 {
        0.2 * gained
    } else {
        0.8 * gained
    }
}

/// The thesis's final reward (eqs. 4.1–4.4).
///
/// Terminal steps get only the finish term (eq. 4.4). A truncated step is not a real end of
/// the task, so it is rewarded like any running step and bootstrapping stays unbiased.
/// The stuck penalty (eq. 4.3) fires while the spread of the last [`STUCK_WINDOW`]
/// positions is under [`STUCK_RADIUS`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ThesisReward;

/// The last [`STUCK_WINDOW`] positions of the drone: the stuck test of eq. 4.3 (the
/// positions' mean absolute deviation from their mean under [`STUCK_RADIUS`] px on both
/// axes), and what the `lidar_stuck` observation reads.
#[derive(Clone, Debug)]
pub struct PositionWindow {
    xs: [f32; STUCK_WINDOW],
    ys: [f32; STUCK_WINDOW],
    filled: usize,
    next: usize,
}

impl Default for PositionWindow {
    fn default() -> Self {
        PositionWindow {
            xs: [0.0; STUCK_WINDOW],
            ys: [0.0; STUCK_WINDOW],
            filled: 0,
            next: 0,
        }
    }
}

/// Mean absolute deviation from the mean. Summed in eight independent lanes: the compiler
/// may not reorder a single float sum, but it packs eight element-wise ones into SIMD.
fn mean_abs_deviation(v: &[f32; STUCK_WINDOW]) -> f32 {
    fn lane_sum(v: &[f32; STUCK_WINDOW], f: impl Fn(f32) -> f32) -> f32 {
        let mut lanes = [0.0f32; 8];
        for chunk in v.chunks_exact(8) {
            for (lane, &x) in lanes.iter_mut().zip(chunk) {
                *lane += f(x);
            }
        }
        lanes.iter().sum()
    }
    let n = STUCK_WINDOW as f32;
    let mean = lane_sum(v, |x| x) / n;
    lane_sum(v, |x| (x - mean).abs()) / n
}

impl PositionWindow {
    /// Starts over with only `start` in the window.
    pub fn reset(&mut self, start: Vec2) {
        self.filled = 0;
        self.next = 0;
        self.push(start);
    }

    pub fn push(&mut self, p: Vec2) {
        self.xs[self.next] = p.x;
        self.ys[self.next] = p.y;
        self.next = (self.next + 1) % STUCK_WINDOW;
        self.filled = (self.filled + 1).min(STUCK_WINDOW);
    }

    /// The larger of the positions' mean absolute deviations on x and y, in px, once the
    /// window is full.
    pub fn spread(&self) -> Option<f32> {
        (self.filled == STUCK_WINDOW)
            .then(|| mean_abs_deviation(&self.xs).max(mean_abs_deviation(&self.ys)))
    }

    /// The window as plain numbers, for checkpoints.
    pub fn state(&self) -> Vec<f32> {
        let mut state = Vec::with_capacity(2 * STUCK_WINDOW + 2);
        state.extend_from_slice(&self.xs);
        state.extend_from_slice(&self.ys);
        state.extend([self.filled as f32, self.next as f32]);
        state
    }

    /// Restores what [`PositionWindow::state`] returned; false (and unchanged) if `state`
    /// is not such a list.
    pub fn restore(&mut self, state: &[f32]) -> bool {
        if state.len() != 2 * STUCK_WINDOW + 2 {
            return false;
        }
        self.xs.copy_from_slice(&state[..STUCK_WINDOW]);
        self.ys
            .copy_from_slice(&state[STUCK_WINDOW..2 * STUCK_WINDOW]);
        self.filled = (state[2 * STUCK_WINDOW] as usize).min(STUCK_WINDOW);
        self.next = state[2 * STUCK_WINDOW + 1] as usize % STUCK_WINDOW;
        true
    }
}

/// Eq. 4.3's test on a [`PositionWindow::spread`].
fn is_stuck(spread: Option<f32>) -> bool {
    spread.is_some_and(|s| s < STUCK_RADIUS)
}

impl RewardFunction for ThesisReward {
    fn reward(&mut self, ctx: &RewardContext<'_>) -> RewardTerms {
        if ctx.outcome.terminated() {
            return RewardTerms {
                finish: finish(ctx.outcome),
                ..RewardTerms::default()
            };
        }
        let min_laser = ctx.lidar.iter().copied().fold(1.0f32, f32::min);
        RewardTerms {
            finish: 0.0,
            closer: closer(ctx.previous_distance, ctx.distance),
            laser: 6.0 * (min_laser - 1.0),
            stuck: if is_stuck(ctx.spread) { -10.0 } else { 0.0 },
            slack: 0.0,
        }
    }
}

/// The finish and progress terms only: no lidar or stuck shaping.
#[derive(Clone, Copy, Debug)]
pub struct ProgressReward;

impl RewardFunction for ProgressReward {
    fn reward(&mut self, ctx: &RewardContext<'_>) -> RewardTerms {
        RewardTerms {
            finish: finish(ctx.outcome),
            closer: if ctx.outcome.terminated() {
                0.0
            } else {
                closer(ctx.previous_distance, ctx.distance)
            },
            ..RewardTerms::default()
        }
    }
}

/// ±50 at the end and nothing else, the hardest exploration problem.
#[derive(Clone, Copy, Debug)]
pub struct SparseReward;

impl RewardFunction for SparseReward {
    fn reward(&mut self, ctx: &RewardContext<'_>) -> RewardTerms {
        RewardTerms {
            finish: finish(ctx.outcome),
            ..RewardTerms::default()
        }
    }
}

/// The thesis reward with its Euclidean progress term replaced by potential-based shaping
/// `γ·Φ(s′) − Φ(s)`, Φ = −[`GEODESIC_SCALE`] × the geodesic distance to the target (a
/// [`DistanceField`] flooded once per level), and Φ = 0 once the episode has terminated.
/// Ng, Harada & Russell (1999): shaping of this form leaves the optimal policies as they
/// are, so flying round a wall is never punished for the ground it gives up. γ is
/// [`SimConfig::shaping_discount`], the agent's own discount. Where the field has no value
/// (the drone cut off from the target), the step is not shaped.
///
/// `geodesic_progress` and `geodesic_slack` build on [`ProgressReward`] instead (see
/// [`GeodesicForm`]).
#[derive(Debug)]
pub struct GeodesicReward {
    form: GeodesicForm,
    discount: f32,
    params: Feasibility,
    /// The level `field` was flooded for: a fixed level is flooded once, not per episode.
    flooded: Option<Level>,
    field: Option<DistanceField>,
}

/// What the geodesic distance is added to, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeodesicForm {
    /// `geodesic`: the potential-based shaping on the thesis reward.
    Thesis,
    /// `geodesic_progress`: the potential-based shaping on [`ProgressReward`], without the
    /// thesis's lidar and stuck terms, which on levels made of walls charge every step near
    /// one, so that crashing at once pays best (BENCHMARKS.md, "Agents that remember").
    Progress,
    /// `geodesic_slack`: Habitat's `DistanceToGoalReward` on [`ProgressReward`]: the
    /// geodesic distance gained at every step, undiscounted, the crash step's included, and
    /// [`SLACK`] charged per step. It drops two traits of the potential form, at the price
    /// of its guarantee: Φ = 0 at the end hands a crash back the distance still to fly, so
    /// every crash returns the same, and each step of hovering earns (1 − γ)·|Φ|, so agents
    /// learned to dawdle into the time limit (BENCHMARKS.md, "A reward that does not pay
    /// for dawdling").
    Slack,
    /// `geodesic_clock`: `geodesic_slack`, with a crash also charged the slack of every
    /// step it cut off before the time limit. Under `geodesic_slack` a crash costs 50 and
    /// flying out the clock 0.25 a step, so wherever success is rare (a dead end in the
    /// way) crashing at once pays best: trained on cups alone, agents learned to crash
    /// in 9 steps (BENCHMARKS.md, "A dead end in the way"). Here only reaching the
    /// target stops the clock, and a crash always costs 50 more than hovering.
    Clock,
}

/// Reward per px of geodesic progress: the thesis's for Euclidean progress (eq. 4.2).
pub const GEODESIC_SCALE: f32 = 0.2;

/// `geodesic_slack`'s charge per step, 1.25 px of progress at [`GEODESIC_SCALE`]. Chosen on
/// the suite: with 0.1 agents flew its hard levels 2 % of the time with sampled actions,
/// with 0.25 and 0.5 a third of the time (BENCHMARKS.md, "A reward that does not pay for
/// dawdling").
pub const SLACK: f32 = 0.25;

impl GeodesicReward {
    pub fn new(form: GeodesicForm, config: &SimConfig) -> GeodesicReward {
        GeodesicReward {
            form,
            discount: config.rules().shaping_discount,
            params: Feasibility::for_object_size(config.object_size()),
            flooded: None,
            field: None,
        }
    }

    /// `γ·Φ(after) − Φ(before)`, with Φ(after) = 0 when `terminated`; for
    /// [`GeodesicForm::Slack`] `Φ(after) − Φ(before)` whatever the outcome.
    fn shaping(&self, before: Vec2, after: Vec2, terminated: bool) -> f32 {
        let Some(field) = &self.field else {
            return 0.0;
        };
        let potential = |p: Vec2| field.distance(p).map(|d| -GEODESIC_SCALE * d);
        let (discount, after) = match self.form {
            GeodesicForm::Slack | GeodesicForm::Clock => (1.0, potential(after)),
            _ if terminated => (self.discount, Some(0.0)),
            _ => (self.discount, potential(after)),
        };
        match (potential(before), after) {
            (Some(before), Some(after)) => discount * after - before,
            _ => 0.0,
        }
    }
}

impl RewardFunction for GeodesicReward {
    fn reset(&mut self, level: &Level) {
        if self.flooded.as_ref() != Some(level) {
            self.field = Some(DistanceField::new(level, &self.params));
            match &mut self.flooded {
                Some(flooded) => flooded.clone_from(level),
                None => self.flooded = Some(level.clone()),
            }
        }
    }

    fn reward(&mut self, ctx: &RewardContext<'_>) -> RewardTerms {
        let terminated = ctx.outcome.terminated();
        let closer = self.shaping(ctx.previous_position, ctx.position, terminated);
        let rest = if self.form == GeodesicForm::Thesis {
            ThesisReward.reward(ctx)
        } else {
            ProgressReward.reward(ctx)
        };
        let slack = match (self.form, ctx.outcome) {
            (GeodesicForm::Clock, Outcome::Collided) => -SLACK * (1 + ctx.steps_left) as f32,
            (GeodesicForm::Slack | GeodesicForm::Clock, _) => -SLACK,
            _ => 0.0,
        };
        RewardTerms {
            closer,
            slack,
            ..rest
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx(outcome: Outcome, prev: f32, now: f32, lidar: &[f32], p: Vec2) -> RewardContext<'_> {
        RewardContext {
            outcome,
            previous_distance: prev,
            distance: now,
            lidar,
            previous_position: p,
            position: p,
            spread: None,
            steps_left: 100,
        }
    }

    #[test]
    fn thesis_terms_match_the_equations() {
        let mut r = ThesisReward;
        let lidar = [1.0, 0.5, 0.75];
        let t = r.reward(&ctx(Outcome::Running, 100.0, 96.0, &lidar, Vec2::X));
        assert!((t.closer - 0.8).abs() < 1e-6, "0.2 × 4 px closer");
        assert!((t.laser + 3.0).abs() < 1e-6, "6 × (0.5 - 1)");
        assert_eq!(t.stuck, 0.0);
        let t = r.reward(&ctx(Outcome::Running, 96.0, 100.0, &lidar, Vec2::X));
        assert!((t.closer + 3.2).abs() < 1e-6, "0.8 × 4 px further");
        let win = r.reward(&ctx(Outcome::ReachedTarget, 40.0, 30.0, &lidar, Vec2::X));
        assert_eq!(win.total(), 50.0);
        let crash = r.reward(&ctx(Outcome::Collided, 40.0, 30.0, &lidar, Vec2::X));
        assert_eq!(crash.total(), -50.0);
    }

    #[test]
    fn hovering_is_stuck_and_flying_straight_is_not() {
        let mut r = ThesisReward;
        let mut window = PositionWindow::default();
        let lidar = [1.0];
        let mut fly = |window: &mut PositionWindow, p: Vec2| {
            window.push(p);
            r.reward(&RewardContext {
                spread: window.spread(),
                ..ctx(Outcome::Running, 10.0, 10.0, &lidar, p)
            })
        };
        window.reset(Vec2::ZERO);
        let mut last = RewardTerms::default();
        for i in 1..STUCK_WINDOW {
            last = fly(&mut window, Vec2::new((i % 2) as f32 * 3.0, 0.0));
            assert_eq!(last.stuck == 0.0, i + 1 < STUCK_WINDOW, "step {i}");
        }
        assert_eq!(last.stuck, -10.0);
        window.reset(Vec2::ZERO);
        for i in 1..3 * STUCK_WINDOW {
            last = fly(&mut window, Vec2::splat(i as f32 * 2.0_f32.sqrt()));
        }
        assert_eq!(last.stuck, 0.0, "2 px/step diagonal flight");
        let mut copy = PositionWindow::default();
        assert!(copy.restore(&window.state()));
        assert_eq!(copy.spread(), window.spread());
        assert!(!copy.restore(&[1.0, 2.0]), "not a window");
    }

    #[test]
    fn every_name_builds_and_unknown_names_are_errors() {
        use crate::config::Choice;
        for &reward in Reward::ALL {
            assert_eq!(reward.name().parse::<Reward>(), Ok(reward));
            let config = SimConfig::default()
                .edited(|d| d.rules.reward = reward)
                .unwrap();
            for_config(&config);
        }
        let err = "nope".parse::<Reward>().unwrap_err();
        assert!(err.starts_with("reward:"), "{err}");
    }

    fn walled() -> Level {
        crate::level::walled_test_level(60.0)
    }

    #[test]
    fn geodesic_shaping_pays_for_going_round_and_telescopes() {
        let level = walled();
        let config = SimConfig::default()
            .edited(|d| {
                d.rules.reward = Reward::Geodesic;
                d.rules.shaping_discount = 1.0;
            })
            .unwrap();
        let mut r = GeodesicReward::new(GeodesicForm::Thesis, &config);
        r.reset(&level);
        let lidar = [1.0];
        let step = |r: &mut GeodesicReward, from: Vec2, to: Vec2, outcome| {
            r.reward(&RewardContext {
                previous_position: from,
                position: to,
                ..ctx(outcome, 0.0, 0.0, &lidar, to)
            })
        };
        // Climbing towards the wall's top moves away from the target in a straight line but
        // closer round the wall: the thesis term would punish it, this one pays.
        let (a, b) = (Vec2::new(120.0, 160.0), Vec2::new(118.0, 152.0));
        assert!(b.distance(level.target_position()) > a.distance(level.target_position()));
        assert!(step(&mut r, a, b, Outcome::Running).closer > 0.0);
        assert!(step(&mut r, b, a, Outcome::Running).closer < 0.0);
        // With γ = 1 the shaping of a whole episode telescopes to −Φ(start), whatever the
        // path: here a detour, then a crash.
        let path = [
            level.drone_position(),
            Vec2::new(80.0, 100.0),
            Vec2::new(140.0, 40.0),
            Vec2::new(150.0, 80.0),
        ];
        let mut total = 0.0;
        for (k, w) in path.windows(2).enumerate() {
            let outcome = if k + 2 == path.len() {
                Outcome::Collided
            } else {
                Outcome::Running
            };
            total += step(&mut r, w[0], w[1], outcome).closer;
        }
        let field = DistanceField::new(&level, &Feasibility::default());
        let start = field.distance(level.drone_position()).unwrap();
        assert!((total - GEODESIC_SCALE * start).abs() < 1e-3, "{total}");
    }

    #[test]
    fn geodesic_keeps_the_thesis_terms_and_floods_a_fixed_level_once() {
        let level = walled();
        let mut r = GeodesicReward::new(GeodesicForm::Thesis, &SimConfig::default());
        r.reset(&level);
        let field = r.field.as_ref().map(|f| f as *const DistanceField);
        r.reset(&level);
        assert_eq!(r.field.as_ref().map(|f| f as *const DistanceField), field);
        let lidar = [0.5];
        let p = Vec2::new(100.0, 160.0);
        let terms = r.reward(&ctx(Outcome::Running, 0.0, 0.0, &lidar, p));
        assert_eq!(
            terms.laser,
            ThesisReward
                .reward(&ctx(Outcome::Running, 0.0, 0.0, &lidar, p))
                .laser
        );
        // Hovering earns (1 − γ)·GEODESIC_SCALE·distance, which the last step's Φ = 0 takes
        // back: every episode's discounted shaping sums to −Φ(start).
        let d = DistanceField::new(&level, &Feasibility::default())
            .distance(p)
            .unwrap();
        let hover = terms.closer;
        assert!((hover - 0.01 * GEODESIC_SCALE * d).abs() < 1e-3, "{hover}");
        let win = r.reward(&ctx(Outcome::ReachedTarget, 0.0, 0.0, &lidar, p));
        assert_eq!(win.finish, 50.0);
        assert_eq!((win.laser, win.stuck), (0.0, 0.0));

        // `geodesic_progress`: the same shaping, no lidar term beside a wall.
        let config = SimConfig::default()
            .edited(|d| d.rules.reward = Reward::GeodesicProgress)
            .unwrap();
        let mut plain = for_config(&config);
        plain.reset(&level);
        let near = plain.reward(&ctx(Outcome::Running, 0.0, 0.0, &lidar, p));
        assert!(terms.laser < 0.0);
        assert_eq!((near.laser, near.stuck), (0.0, 0.0));
        assert_eq!(near.closer, terms.closer);
        let crash = plain.reward(&ctx(Outcome::Collided, 0.0, 0.0, &lidar, p));
        assert_eq!(crash.finish, -50.0);
    }

    #[test]
    fn geodesic_slack_charges_time_and_keeps_a_crash_s_distance() {
        let level = walled();
        let config = SimConfig::default()
            .edited(|d| d.rules.reward = Reward::GeodesicSlack)
            .unwrap();
        let mut r = for_config(&config);
        r.reset(&level);
        let field = DistanceField::new(&level, &Feasibility::default());
        let d = |p: Vec2| field.distance(p).unwrap();
        let lidar = [0.5];
        let mut step = |from: Vec2, to: Vec2, outcome| {
            r.reward(&RewardContext {
                previous_position: from,
                position: to,
                ..ctx(outcome, 0.0, 0.0, &lidar, to)
            })
        };
        // Hovering earns nothing and costs the slack, whatever γ and the distance.
        let p = Vec2::new(100.0, 160.0);
        let hover = step(p, p, Outcome::Running);
        assert_eq!((hover.closer, hover.slack, hover.laser), (0.0, -SLACK, 0.0));
        // Going round the wall pays as `geodesic`'s shaping does.
        let (a, b) = (Vec2::new(120.0, 160.0), Vec2::new(118.0, 152.0));
        let round = step(a, b, Outcome::Running);
        assert!((round.closer - GEODESIC_SCALE * (d(a) - d(b))).abs() < 1e-4);
        assert!(round.closer > 0.0);
        // A crash is paid only the ground it gained: crashing early, far from the target,
        // returns less than crashing late, near it (`geodesic` returns both the same).
        let start = level.drone_position();
        let (far, near) = (Vec2::new(80.0, 100.0), Vec2::new(150.0, 80.0));
        let early = step(start, far, Outcome::Collided);
        let late = step(start, near, Outcome::Collided);
        assert!((early.closer - GEODESIC_SCALE * (d(start) - d(far))).abs() < 1e-4);
        assert!(late.total() > early.total(), "{late:?} {early:?}");
        assert_eq!(early.finish, -50.0);
        assert_eq!(
            early.slack, -SLACK,
            "one step's slack, however much time was left"
        );
    }

    #[test]
    fn geodesic_clock_charges_a_crash_the_time_it_cut_off() {
        let config = SimConfig::default()
            .edited(|d| d.rules.reward = Reward::GeodesicClock)
            .unwrap();
        let level = crate::level::generate(&config, 0).unwrap();
        let mut r = for_config(&config);
        r.reset(&level);
        let lidar = [0.5];
        let p = level.drone_position();
        let mut step = |outcome, steps_left| {
            r.reward(&RewardContext {
                steps_left,
                ..ctx(outcome, 0.0, 0.0, &lidar, p)
            })
        };
        let hover = step(Outcome::Running, 99);
        assert_eq!((hover.closer, hover.slack), (0.0, -SLACK));
        // Crashing with 99 steps to go costs what hovering them out would, and 50 more.
        let crash = step(Outcome::Collided, 99);
        assert_eq!(crash.slack, -SLACK * 100.0);
        assert_eq!(crash.total(), 100.0 * hover.total() - 50.0);
        // Reaching the target stops the clock.
        let win = step(Outcome::ReachedTarget, 99);
        assert_eq!((win.slack, win.finish), (-SLACK, 50.0));
        assert_eq!(step(Outcome::TimedOut, 0).slack, -SLACK);
    }
}
