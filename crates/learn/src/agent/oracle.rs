//! The ceiling: a privileged policy that sees the whole level, plans on the feasibility
//! lattice (the geodesic [`DistanceField`] from the target) and flies the plan with the
//! environment's own actions. No learned agent can be asked to beat its success factor.
//!
//! At each step it tries every action, and every action after that, on its own copy of the
//! drone (the simulator's kinematics and contact test, so the copy moves exactly as the
//! environment's drone does) and takes the first action of the pair that ends nearest the
//! target along the field without a collision. It reads no observation: it keeps the pose
//! by flying its copy with the actions it chose, which is why it needs
//! [`Policy::begin_episode`] before each episode.

use super::policy::{ActionMode, Policy};
use quadseek_sim::env::contact;
use quadseek_sim::level::{DistanceField, Feasibility};
use quadseek_sim::world::{Nearby, World};
use quadseek_sim::{Command, Drone, Env, Kinematics, Level, Outcome, SimConfig};

/// One row's episode: the level, indexed and flooded, and the drone's pose.
struct Flight {
    level: Level,
    world: World,
    nearby: Nearby,
    field: DistanceField,
    drone: Drone,
}

impl Flight {
    fn new(level: &Level, drone: Drone, object_size: f32) -> Flight {
        let mut world = World::default();
        world.index_level(level, object_size);
        Flight {
            level: level.clone(),
            world,
            nearby: Nearby::default(),
            field: DistanceField::new(level, &Feasibility::for_object_size(object_size)),
            drone,
        }
    }

    /// How good ending a step at `drone` is: lower is better, a collision worst.
    fn cost(&mut self, drone: &Drone, object_size: f32) -> Cost {
        let p = drone.position;
        self.world.gather(p, object_size, &mut self.nearby);
        match contact(&self.level, &self.nearby, p, object_size) {
            Outcome::Collided => Cost::Collides,
            Outcome::ReachedTarget => Cost::Reaches,
            // Cut off from the target (or too close to a wall for the lattice): better
            // than a crash, worse than anywhere on the plan.
            _ => Cost::Flies(self.field.distance(p).unwrap_or(f32::MAX)),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cost {
    Reaches,
    Flies(f32),
    Collides,
}

impl Cost {
    /// Lower is better; reaching the target a step later ranks below reaching it now.
    fn rank(self, later: bool) -> f32 {
        match self {
            Cost::Reaches if later => f32::MIN,
            Cost::Reaches => f32::NEG_INFINITY,
            Cost::Flies(d) => d,
            Cost::Collides => f32::INFINITY,
        }
    }
}

pub struct Oracle {
    commands: &'static [Command],
    kinematics: Kinematics,
    object_size: f32,
    observation_size: usize,
    /// Per observation row, from its last [`Policy::begin_episode`].
    flights: Vec<Option<Flight>>,
}

impl Oracle {
    /// The oracle for environments of `config` (its actions, kinematics and sizes).
    pub fn new(config: &SimConfig) -> Oracle {
        Oracle {
            commands: config.rules().action_set.commands(),
            kinematics: config.motion().kinematics,
            object_size: config.object_size(),
            observation_size: config.observation_size(),
            flights: Vec::new(),
        }
    }

    /// The action of row `row` from where its drone is, or 0 for a row that was never
    /// told its episode.
    fn choose(&mut self, row: usize) -> u32 {
        let (commands, k, size) = (self.commands, self.kinematics, self.object_size);
        let Some(Some(flight)) = self.flights.get_mut(row) else {
            return 0;
        };
        let mut best = (f32::INFINITY, 0u32);
        for (action, &first) in commands.iter().enumerate() {
            let mut after = flight.drone;
            after.apply(first, &k);
            let score = match flight.cost(&after, size) {
                Cost::Flies(d) => commands.iter().fold(d, |score, &second| {
                    let mut next = after;
                    next.apply(second, &k);
                    score.min(flight.cost(&next, size).rank(true))
                }),
                cost => cost.rank(false),
            };
            if score < best.0 {
                best = (score, action as u32);
            }
        }
        best.1
    }
}

impl Policy for Oracle {
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_count(&self) -> usize {
        self.commands.len()
    }

    fn begin_episode(&mut self, row: usize, env: &Env) {
        if self.flights.len() <= row {
            self.flights.resize_with(row + 1, || None);
        }
        let drone = *env.drone();
        match &mut self.flights[row] {
            // A fixed level is indexed and flooded once.
            Some(flight) if flight.level == *env.level() => flight.drone = drone,
            slot => *slot = Some(Flight::new(env.level(), drone, self.object_size)),
        }
    }

    /// All on the chosen action: the oracle does not sample.
    fn probabilities(&mut self, _obs: &[f32], out: &mut [f32]) {
        out.fill(0.0);
        let action = self.choose(0) as usize;
        if let Some(p) = out.get_mut(action) {
            *p = 1.0;
        }
    }

    /// The same plan in either mode. Each row's copy of the drone flies the chosen action,
    /// as the environment is about to.
    fn act(&mut self, _obs: &[f32], _mode: ActionMode, actions: &mut [u32]) {
        for (row, action) in actions.iter_mut().enumerate() {
            *action = self.choose(row);
            if let Some(Some(flight)) = self.flights.get_mut(row) {
                flight
                    .drone
                    .apply(self.commands[*action as usize], &self.kinematics);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The oracle's outcome on a level of `assets/levels`.
    fn fly(name: &str) -> (Outcome, u32) {
        let path = format!(
            "{}/../../assets/levels/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let level = Level::load(std::path::Path::new(&path), 32.0).unwrap();
        let config = SimConfig::default();
        let mut env = Env::from_level(config.clone(), level).unwrap();
        let mut oracle = Oracle::new(&config);
        oracle.begin_episode(0, &env);
        let mut action = [0];
        loop {
            oracle.act(env.observation(), ActionMode::Greedy, &mut action);
            let info = env.step(action[0]).unwrap().info;
            assert_eq!(
                oracle.flights[0].as_ref().unwrap().drone,
                *env.drone(),
                "the copy flies as the drone does"
            );
            if info.outcome.done() {
                return (info.outcome, info.episode_steps);
            }
        }
    }

    #[test]
    fn the_oracle_flies_out_of_a_dead_end() {
        for name in ["u_trap", "zigzag", "dense_small", "behind_wall"] {
            assert_eq!(fly(name).0, Outcome::ReachedTarget, "{name}");
        }
    }
}
