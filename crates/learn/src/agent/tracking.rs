//! The oracle's pilot for the quadrotor (`--dynamics quadrotor`): the same plan as the
//! kinematic oracle's (the geodesic field from the target), tracked by a receding-horizon
//! search on the airframe's model ([`AirframeModel`]).
//!
//! Each control step it tries every candidate action for one step, then every candidate
//! held for 0 to [`LOOKAHEAD_STEPS`] more, then the brake until the drone stops, and takes
//! the first action of the plan that ends nearest the target along the field and can still
//! stop without a collision. Among moving obstacles a stopped drone must also not be hit
//! while the brake's steps run out. The candidates are the action set's commands, or for
//! continuous actions full acceleration towards [`DIRECTIONS`] headings and coasting.
//!
//! It knows the model, not the wind: it is told the drone's true state before each step
//! ([`super::Policy::before_step`]), and what its prediction missed is the wind, which it
//! learns as a disturbance observer does: each step's miss of the velocity, read through
//! the drag's slope as a wind, moves a steady-wind estimate by [`OBSERVER_GAIN`] of it,
//! and the search predicts in that wind. Gusts are met as they come; kicks stay surprises. What it cannot fly is a wind the
//! airframe cannot hold against: above the
//! top airspeed ([`quadseek_sim::Quadrotor::terminal_airspeed`], 2 m/s by default: full
//! `max_accel` then only balances the drag), the drone drifts downwind whatever it asks.

use std::f32::consts::TAU;

use glam::Vec2;

use super::flight_cost::Cost;
use super::oracle_flight::Flight;
use quadseek_sim::action::DECELERATE;
use quadseek_sim::config::RulesConfig;
use quadseek_sim::env::{AirframeModel, Setpoint};
use quadseek_sim::{Action, Actions, Command, Drone, Env, Quadrotor};

/// Control steps a candidate is held after the first, before the brake.
const LOOKAHEAD_STEPS: u32 = 3;
/// Control steps the brake gets to stop the drone.
const BRAKE_STEPS: u32 = 10;
/// Headings of full acceleration among the continuous candidates.
const DIRECTIONS: usize = 16;
/// Below this ground speed (m/s) a braking drone counts as stopped.
const STOPPED: f32 = 0.05;
/// The share of a step's miss that the wind estimate takes in.
const OBSERVER_GAIN: f32 = 0.5;

pub(super) struct Tracker {
    model: AirframeModel,
    /// The env's action set, or `None` for continuous set-points.
    commands: Option<&'static [Command]>,
    /// The candidate actions, reused.
    candidates: Vec<Action>,
}

impl Tracker {
    pub(super) fn new(q: &Quadrotor, rules: &RulesConfig) -> Tracker {
        Tracker {
            model: AirframeModel::new(q),
            commands: match rules.actions {
                Actions::Discrete => Some(rules.action_set.commands()),
                Actions::Continuous => None,
            },
            candidates: Vec::new(),
        }
    }

    /// The action to take from `flight`'s drone: the first of the best plan, or the brake
    /// when every plan ends in a collision.
    pub(super) fn choose(&mut self, flight: &mut Flight, object_size: f32) -> Action {
        let mut candidates = std::mem::take(&mut self.candidates);
        let action = self.best_of(&mut candidates, flight, object_size);
        self.candidates = candidates;
        action
    }

    fn best_of(&self, candidates: &mut Vec<Action>, flight: &mut Flight, size: f32) -> Action {
        // Under action latency this step's action lands after the queued ones: plan from
        // where they will have flown the drone.
        let (mut start, mut start_tests) = (flight.drone, 0);
        for k in 0..flight.queued.len() {
            let queued = flight.queued[k];
            self.hold(flight, &mut start, &mut start_tests, 1, size, |_| queued);
        }
        self.fill_candidates(&start, candidates);
        let wind = flight.wind;
        let repeat = |action| move |drone: &Drone| self.setpoint(drone, action, wind);
        let mut best = (f32::INFINITY, None);
        for &action in candidates.iter() {
            let (mut after, mut after_tests) = (start, start_tests);
            let first = self.hold(
                flight,
                &mut after,
                &mut after_tests,
                1,
                size,
                repeat(action),
            );
            let score = match first {
                Cost::Flies(_) => {
                    // Braking at once is the plan of every `next` held for 0 steps.
                    let brake_now = self.stopped_rank(flight, after, after_tests, size);
                    candidates.iter().fold(brake_now, |score, &next| {
                        score.min(self.best_hold(flight, after, after_tests, size, repeat(next)))
                    })
                }
                cost => cost.rank(false),
            };
            if score < best.0 {
                best = (score, Some(action));
            }
        }
        best.1
            .unwrap_or_else(|| self.closest_to_brake(&start, wind, candidates))
    }

    /// Advances `flight`'s drone by a control step as the model predicts it: of `action`,
    /// or under action latency of the oldest queued set-point, which lands now.
    pub(super) fn predict(&self, flight: &mut Flight, action: Action) {
        let u = match flight.queued.first() {
            Some(&queued) => queued,
            None => self.setpoint(&flight.drone, action, flight.wind),
        };
        for _ in 0..self.model.quadrotor().substeps() {
            self.model.physics_step(&mut flight.drone, u, flight.wind);
        }
        flight.predicted = Some(flight.drone);
    }

    /// Takes in the drone's true state and the set-points on their way in `env`, and what
    /// the last prediction missed.
    pub(super) fn observe(&self, flight: &mut Flight, env: &Env) {
        let now = *env.drone();
        flight.queued.clear();
        flight.queued.extend(env.queued_setpoints());
        if let Some(predicted) = flight.predicted.take() {
            // A wind error δw changes the drag by about slope·δw: the acceleration missed
            // over the step, over the slope at the airspeed flown, is the wind missed.
            let control_hz = self.model.quadrotor().control_hz as f32;
            let missed = (now.velocity - predicted.velocity) * control_hz;
            let slope = self.model.drag_slope((now.velocity - flight.wind).length());
            flight.wind += OBSERVER_GAIN * missed / slope;
        }
        flight.drone = now;
    }

    /// The contact tests a plan from `flight`'s drone looks ahead: the queued set-points',
    /// the candidate's, the lookahead's and the brake's.
    pub(super) fn horizon(&self, flight: &Flight) -> u32 {
        let steps = flight.queued.len() as u32 + 1 + LOOKAHEAD_STEPS + BRAKE_STEPS;
        steps * self.model.quadrotor().substeps()
    }

    /// What the env makes of `action` from `drone`, in the wind estimated.
    fn setpoint(&self, drone: &Drone, action: Action, wind: Vec2) -> Setpoint {
        let q = self.model.quadrotor();
        match (action, self.commands) {
            (Action::Index(i), Some(commands)) => {
                Setpoint::from_command(commands[i as usize], drone, q, wind)
            }
            (Action::SetPoints(unit), _) => Setpoint::from_unit(unit, q),
            (Action::Index(_), None) => Setpoint::default(),
        }
    }

    /// The set-point that stops `drone` within a control step (clipped), in the wind
    /// estimated.
    fn brake(&self, drone: &Drone, wind: Vec2) -> Setpoint {
        Setpoint::from_command(DECELERATE, drone, self.model.quadrotor(), wind)
    }

    /// The action whose set-point is nearest the brake: the last resort when every plan
    /// ends in a collision. Continuous set-points express the brake itself.
    fn closest_to_brake(&self, drone: &Drone, wind: Vec2, candidates: &[Action]) -> Action {
        let brake = self.brake(drone, wind);
        if self.commands.is_none() {
            let max = self.model.quadrotor().max_accel;
            return Action::SetPoints([brake.forward / max, brake.left / max, 0.0]);
        }
        let gap = |action: &Action| {
            let u = self.setpoint(drone, *action, wind);
            (u.forward - brake.forward).hypot(u.left - brake.left)
        };
        let nearest = candidates.iter().min_by(|a, b| gap(a).total_cmp(&gap(b)));
        nearest.copied().unwrap_or(Action::Index(0))
    }

    /// The candidate actions from `drone` into `out`.
    fn fill_candidates(&self, drone: &Drone, out: &mut Vec<Action>) {
        out.clear();
        match self.commands {
            Some(commands) => out.extend((0..commands.len() as u32).map(Action::Index)),
            None => {
                out.push(Action::SetPoints([0.0; 3]));
                for k in 0..DIRECTIONS {
                    let (sin, cos) = (TAU * k as f32 / DIRECTIONS as f32).sin_cos();
                    let towards = Vec2::new(cos, sin);
                    out.push(Action::SetPoints([
                        towards.dot(drone.forward()),
                        towards.dot(drone.left()),
                        0.0,
                    ]));
                }
            }
        }
    }

    /// Flies `drone` for `steps` control steps, each holding the set-point `order` gives
    /// at its start, testing contact after every physics step as the env does (`tests`
    /// counts them from now, for the moving obstacles); the cost where it ends (or where
    /// it hit something or reached the target).
    fn hold(
        &self,
        flight: &mut Flight,
        drone: &mut Drone,
        tests: &mut u32,
        steps: u32,
        object_size: f32,
        order: impl Fn(&Drone) -> Setpoint,
    ) -> Cost {
        let mut cost = flight.cost(drone, object_size, *tests);
        for _ in 0..steps {
            let u = order(drone);
            for _ in 0..self.model.quadrotor().substeps() {
                self.model.physics_step(drone, u, flight.wind);
                *tests += 1;
                cost = flight.cost(drone, object_size, *tests);
                if !matches!(cost, Cost::Flies(_)) {
                    return cost;
                }
            }
        }
        cost
    }

    /// The best rank of holding `order` from `drone` for 1 to [`LOOKAHEAD_STEPS`] control
    /// steps, then braking to a stop without a collision. Every length is a plan: the
    /// tail of the plan taken last step is among them, so a drone that could stop safely
    /// keeps a plan that does (with the full length alone, the next step's plans reached
    /// a step further and could all end in a wall).
    fn best_hold(
        &self,
        flight: &mut Flight,
        mut drone: Drone,
        mut tests: u32,
        size: f32,
        order: impl Fn(&Drone) -> Setpoint,
    ) -> f32 {
        let mut best = f32::INFINITY;
        for _ in 0..LOOKAHEAD_STEPS {
            match self.hold(flight, &mut drone, &mut tests, 1, size, &order) {
                Cost::Flies(_) => best = best.min(self.stopped_rank(flight, drone, tests, size)),
                cost => return best.min(cost.rank(true)),
            }
        }
        best
    }

    /// The rank of where `drone` is, if the brake stops it from there without a collision.
    fn stopped_rank(&self, flight: &mut Flight, drone: Drone, tests: u32, size: f32) -> f32 {
        if self.stops(flight, drone, tests, size) {
            flight.cost(&drone, size, tests).rank(true)
        } else {
            f32::INFINITY
        }
    }

    /// Whether the brake stops `drone`, `tests` contact tests from now, within
    /// [`BRAKE_STEPS`] without a collision (among moving obstacles, and not hit while it
    /// waits out the rest of them).
    fn stops(&self, flight: &mut Flight, mut drone: Drone, mut tests: u32, size: f32) -> bool {
        for _ in 0..BRAKE_STEPS {
            if drone.velocity.length() < STOPPED && !flight.has_movers() {
                return true;
            }
            let wind = flight.wind;
            let brake = |drone: &Drone| self.brake(drone, wind);
            if self.hold(flight, &mut drone, &mut tests, 1, size, brake) == Cost::Collides {
                return false;
            }
        }
        true
    }
}
