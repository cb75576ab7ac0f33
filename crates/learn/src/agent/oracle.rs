//! The ceiling: a privileged policy that sees the whole level, plans on the feasibility
//! lattice (the geodesic [`DistanceField`] from the target) and flies the plan with the
//! environment's own actions. No learned agent can be asked to beat its success factor.
//!
//! For the kinematic point, at each step it tries every action, and every action after
//! that, on its own copy of the drone (the simulator's kinematics and contact test, so the
//! copy moves exactly as the environment's drone does) and takes the first action of the
//! pair that ends nearest the target along the field without a collision. It reads no
//! observation: it keeps the pose by flying its copy with the actions it chose, which is
//! why it needs [`Policy::begin_episode`] before each episode. The quadrotor is flown by
//! [`super::tracking`], which also reads the drone's true state before each step. Moving
//! obstacles are left out of the field and met where they will be at each contact test
//! of a plan, foreseen along their paths before each step ([`Policy::before_step`]).
//!
//! [`Oracle::planner`] is the same pilot without the privilege: the classical planner a
//! roboticist would fly. It plans on the map the drone fuses from its own lidar
//! ([`quadseek_sim::map`]), unknown cells free, and replans as the map changes; it knows
//! the world's size and the target, as the target sensor gives it, and nothing of the
//! obstacles it has not seen.

use super::flight_cost::Cost;
use super::oracle_flight::Flight;
use super::policy::{ActionMode, Policy};
use super::tracking::Tracker;
use glam::Vec2;
use quadseek_sim::map::MapSensor;
use quadseek_sim::{Action, Actions, Command, Env, Kinematics, SimConfig};

pub struct Oracle {
    commands: &'static [Command],
    kinematics: Kinematics,
    /// The quadrotor's pilot, when the env flies one.
    tracker: Option<Tracker>,
    actions: Actions,
    action_width: usize,
    object_size: f32,
    observation_size: usize,
    /// Per observation row, from its last [`Policy::begin_episode`].
    flights: Vec<Option<Flight>>,
    /// Whether it plans on the fused map only ([`Oracle::planner`]).
    sensed: bool,
}

impl Oracle {
    /// The oracle for environments of `config` (its actions, dynamics and sizes).
    pub fn new(config: &SimConfig) -> Oracle {
        Oracle {
            commands: config.rules().action_set.commands(),
            kinematics: config.motion().kinematics,
            tracker: config.quadrotor().map(|q| Tracker::new(q, config.rules())),
            actions: config.rules().actions,
            action_width: config.action_width(),
            object_size: config.object_size(),
            observation_size: config.observation_size(),
            flights: Vec::new(),
            sensed: false,
        }
    }

    /// The planner for environments of `config`: the oracle's pilot on the map the drone
    /// fuses from its own lidar.
    pub fn planner(config: &SimConfig) -> Oracle {
        Oracle {
            sensed: true,
            ..Oracle::new(config)
        }
    }

    /// The action of row `row` from where its drone is (the first of the kind for a row
    /// that was never told its episode); its copy of the drone flies it, as the
    /// environment is about to.
    /// The map the planner has fused this episode, and its plan (the planner's first row).
    pub fn map(&self) -> Option<&MapSensor> {
        self.flights.first()?.as_ref()?.map()
    }

    fn choose(&mut self, row: usize) -> Action {
        let Some(Some(flight)) = self.flights.get_mut(row) else {
            return Action::zero(self.actions);
        };
        if let Some(tracker) = &mut self.tracker {
            let action = tracker.choose(flight, self.object_size);
            tracker.predict(flight, action);
            return action;
        }
        let index = choose_kinematic(flight, self.commands, &self.kinematics, self.object_size);
        flight
            .drone
            .apply(self.commands[index as usize], &self.kinematics);
        Action::Index(index)
    }
}

/// The kinematic point's action from `flight`'s drone: the first of the best pair.
fn choose_kinematic(flight: &mut Flight, commands: &[Command], k: &Kinematics, size: f32) -> u32 {
    let mut best = (f32::INFINITY, 0u32);
    for (action, &first) in commands.iter().enumerate() {
        let mut after = flight.drone;
        after.apply(first, k);
        let score = match flight.cost(&after, size, 1) {
            Cost::Flies(d) => commands.iter().fold(d, |score, &second| {
                let mut next = after;
                next.apply(second, k);
                score.min(flight.cost(&next, size, 2).rank(true))
            }),
            cost => cost.rank(false),
        };
        if score < best.0 {
            best = (score, action as u32);
        }
    }
    best.1
}

impl Policy for Oracle {
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_count(&self) -> usize {
        self.action_width
    }

    fn begin_episode(&mut self, row: usize, env: &Env) {
        if self.flights.len() <= row {
            self.flights.resize_with(row + 1, || None);
        }
        let drone = *env.drone();
        match &mut self.flights[row] {
            // A fixed level is indexed and flooded once.
            Some(flight) if flight.is_on(env) => {
                flight.drone = drone;
                flight.wind = Vec2::ZERO;
                flight.predicted = None;
                flight.queued.clear();
            }
            slot if self.sensed => *slot = Some(Flight::sensed(env, self.object_size)),
            slot => *slot = Some(Flight::new(env, self.object_size)),
        }
    }

    /// The quadrotor's true state, which wind and kicks move away from the prediction
    /// (the kinematic copy already is the drone), and where the moving obstacles will be
    /// over the plan's horizon.
    fn before_step(&mut self, row: usize, env: &Env) {
        let Some(Some(flight)) = self.flights.get_mut(row) else {
            return;
        };
        let horizon = match &self.tracker {
            Some(tracker) => {
                tracker.observe(flight, env);
                tracker.horizon(flight)
            }
            // The kinematic plan: two steps of one contact test each.
            None => 2,
        };
        flight.foresee(env, horizon);
    }

    /// All on the chosen action (the oracle does not sample), or the chosen set-points.
    fn probabilities(&mut self, _obs: &[f32], out: &mut [f32]) {
        out.fill(0.0);
        let Some(Some(flight)) = self.flights.first() else {
            return;
        };
        let (drone, predicted) = (flight.drone, flight.predicted);
        let action = self.choose(0);
        if let Some(Some(flight)) = self.flights.get_mut(0) {
            (flight.drone, flight.predicted) = (drone, predicted);
        }
        match action {
            Action::Index(index) => {
                if let Some(p) = out.get_mut(index as usize) {
                    *p = 1.0;
                }
            }
            Action::SetPoints(set_points) => {
                for (o, v) in out.iter_mut().zip(set_points) {
                    *o = v;
                }
            }
        }
    }

    /// The same plan in either mode.
    fn act(&mut self, _obs: &[f32], _mode: ActionMode, actions: &mut [Action]) {
        for (row, action) in actions.iter_mut().enumerate() {
            *action = self.choose(row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::{Level, Outcome};

    /// The oracle's outcome on a level of `assets/levels` under `config`, its steps, and
    /// its wind estimate at the end. In calm air its copy of the drone flies as the env's
    /// does, step for step.
    fn fly_in(config: &SimConfig, name: &str) -> (Outcome, u32, glam::Vec2) {
        fly_as(Oracle::new(config), config, name)
    }

    fn fly_as(mut oracle: Oracle, config: &SimConfig, name: &str) -> (Outcome, u32, glam::Vec2) {
        let path = format!(
            "{}/../../assets/levels/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let level = Level::load(std::path::Path::new(&path), 32.0).unwrap();
        let mut env = Env::from_level(config.clone(), level).unwrap();
        let calm = config.conditions() == &quadseek_sim::ConditionsConfig::default();
        oracle.begin_episode(0, &env);
        let mut action = [Action::zero(config.rules().actions)];
        loop {
            oracle.before_step(0, &env);
            oracle.act(env.observation(), ActionMode::Greedy, &mut action);
            let info = env.step_action(action[0]).unwrap().info;
            if info.outcome.done() {
                let wind = oracle.flights[0].as_ref().unwrap().wind;
                return (info.outcome, info.episode_steps, wind);
            }
            if calm {
                let copy = oracle.flights[0].as_ref().unwrap().drone;
                assert_eq!(
                    copy.position,
                    env.drone().position,
                    "{name}: the copy flies as the drone does"
                );
            }
        }
    }

    fn fly(name: &str) -> Outcome {
        fly_in(&SimConfig::default(), name).0
    }

    /// The planner, at the defaults, reaches the target of each of these levels.
    fn assert_the_planner_flies(names: &[&str]) {
        let config = SimConfig::default();
        for name in names {
            let (outcome, steps, _) = fly_as(Oracle::planner(&config), &config, name);
            assert_eq!(
                outcome,
                Outcome::ReachedTarget,
                "{name} after {steps} steps"
            );
        }
    }

    /// The planner knows only what its lidar has returned, and still gets out of the dead
    /// ends and round the walls it meets: it replans as the map fills.
    #[test]
    fn the_planner_flies_out_of_a_dead_end_on_what_it_has_seen() {
        assert_the_planner_flies(&["u_trap", "zigzag", "behind_wall"]);
    }

    /// The map holds where the lidar's rays met the 16 px pillars, so the gaps between
    /// them read open; the guard keeps the drone from backing or clipping into what its
    /// rays had not met (`dense_small` and `start_reversed` crashed without it).
    #[test]
    fn the_planner_threads_pillars_and_flies_only_where_it_has_looked() {
        assert_the_planner_flies(&["pillars", "dense_small", "start_reversed"]);
    }

    #[test]
    fn the_oracle_flies_out_of_a_dead_end() {
        for name in ["u_trap", "zigzag", "dense_small", "behind_wall"] {
            assert_eq!(fly(name), Outcome::ReachedTarget, "{name}");
        }
    }

    /// Both oracles meet the moving obstacles where they will be: the patrol crosses the
    /// way and the door slides shut, which planning on the level at its start flew into.
    #[test]
    fn the_oracle_flies_past_moving_obstacles() {
        let quadrotor = |actions| {
            SimConfig::default()
                .edited(|d| {
                    d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
                    d.rules.actions = actions;
                })
                .unwrap()
        };
        let configs = [
            SimConfig::default(),
            quadrotor(Actions::Discrete),
            quadrotor(Actions::Continuous),
        ];
        for config in &configs {
            for name in ["moving/patrol", "moving/sliding_door"] {
                let (outcome, ..) = fly_in(config, name);
                assert_eq!(
                    outcome,
                    Outcome::ReachedTarget,
                    "{name}, {:?}",
                    config.motion()
                );
            }
        }
    }

    /// The quadrotor's oracle, with either kind of action, in calm air and with its
    /// commands landing late.
    #[test]
    fn the_oracle_flies_the_quadrotor_in_calm_air_and_with_late_commands() {
        use quadseek_sim::config::Conditions;
        for actions in [Actions::Discrete, Actions::Continuous] {
            let calm = quadrotor_config(actions);
            let latent = Conditions::named("latent").unwrap().over(&calm).unwrap();
            for config in [&calm, &latent] {
                for name in ["u_trap", "zigzag", "doorway", "behind_wall"] {
                    let (outcome, steps, _) = fly_in(config, name);
                    assert_eq!(
                        outcome,
                        Outcome::ReachedTarget,
                        "{actions:?} {name} after {steps} steps"
                    );
                }
            }
        }
    }

    /// In a steady breeze the pilot's observer learns the wind it was not told, and the
    /// oracle flies through it. Gusts are not asserted: it meets them only as they come,
    /// with no margin, so a gusty flight may end in a wall; the grid's success factor
    /// measures those (BENCHMARKS.md).
    #[test]
    fn the_quadrotor_oracle_learns_a_steady_wind_and_flies_in_it() {
        use quadseek_sim::config::Conditions;
        for actions in [Actions::Discrete, Actions::Continuous] {
            let calm = quadrotor_config(actions);
            let breeze = Conditions::named("breeze").unwrap().over(&calm).unwrap();
            let steady = breeze
                .edited(|d| d.conditions.wind_turbulence = 0.0)
                .unwrap();
            let wind = glam::Vec2::new(steady.conditions().wind_mean_x, 0.0);
            for name in ["u_trap", "zigzag", "doorway", "behind_wall"] {
                let (outcome, steps, estimate) = fly_in(&steady, name);
                assert_eq!(outcome, Outcome::ReachedTarget, "{actions:?} {name}");
                assert!(steps >= 15, "{actions:?} {name}: {steps} steps to learn in");
                assert!(
                    (estimate - wind).length() < 0.01,
                    "{actions:?} {name}: the estimate {estimate} of the wind {wind}"
                );
            }
        }
    }

    fn quadrotor_config(actions: Actions) -> SimConfig {
        SimConfig::default()
            .edited(|d| {
                d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
                d.rules.actions = actions;
                d.rules.max_steps = Some(400);
            })
            .unwrap()
    }
}
