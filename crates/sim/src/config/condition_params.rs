//! The conditions' parameters, and the bounds of their domain randomisation (each episode
//! draws the condition uniformly from 0 to its bound, and the airframe's mass, drag, lags and
//! action latency within a spread of its own); `PARAMS` lists them after `param_list.rs`'s.

use super::MAX_LATENCY;
use super::params::{CountField, Kind, Lower, Param, Section};
use super::randomised::MAX_AIRFRAME_SPREAD;
use crate::level::MAX_OBSTACLE_SPEED;

pub(super) const CONDITION_PARAMS: [Param; 33] = [
    float!(
        "wind_mean_x",
        Conditions,
        "Wind x",
        " m/s",
        Lower::AtLeast(-100.0),
        100.0,
        "Mean wind along x (right), in m/s (needs --dynamics quadrotor)",
        |d| d.conditions.wind_mean_x
    ),
    float!(
        "wind_mean_y",
        Conditions,
        "Wind y",
        " m/s",
        Lower::AtLeast(-100.0),
        100.0,
        "Mean wind along y (down on screen), in m/s (needs --dynamics quadrotor)",
        |d| d.conditions.wind_mean_y
    ),
    float!(
        "wind_turbulence",
        Conditions,
        "Turbulence",
        " m/s",
        Lower::AtLeast(0.0),
        100.0,
        "σ of each axis of the Ornstein–Uhlenbeck gust around the mean wind, in m/s",
        |d| d.conditions.wind_turbulence
    ),
    float!(
        "wind_correlation",
        Conditions,
        "Gust time",
        " s",
        Lower::Above(0.0),
        1000.0,
        "Correlation time of the gusts, in seconds",
        |d| d.conditions.wind_correlation
    ),
    float!(
        "kick_probability",
        Conditions,
        "Kick chance",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Chance per physics step of an external force kick (Aerial Gym's disturbances)",
        |d| d.conditions.kick_probability
    ),
    float!(
        "kick_force",
        Conditions,
        "Kick force",
        " N",
        Lower::AtLeast(0.0),
        1000.0,
        "A kick's largest force in newtons: uniform in size up to it, uniform in direction",
        |d| d.conditions.kick_force
    ),
    float!(
        "lidar_noise",
        Conditions,
        "Lidar noise",
        "×",
        Lower::AtLeast(0.0),
        100.0,
        "Scale of the lidar's range noise σ(r) = a·r² + b·r + c (0: exact; 1: Aerial Gym's lidar)",
        |d| d.conditions.lidar_noise
    ),
    float!(
        "lidar_noise_a",
        Conditions,
        "Noise a",
        " 1/m",
        Lower::AtLeast(-10.0),
        10.0,
        "σ(r)'s r² coefficient (Aerial Gym: 3.8e-4)",
        |d| d.conditions.lidar_noise_a
    ),
    float!(
        "lidar_noise_b",
        Conditions,
        "Noise b",
        "",
        Lower::AtLeast(-10.0),
        10.0,
        "σ(r)'s r coefficient (Aerial Gym: -3.4e-3)",
        |d| d.conditions.lidar_noise_b
    ),
    float!(
        "lidar_noise_c",
        Conditions,
        "Noise c",
        " m",
        Lower::AtLeast(-10.0),
        10.0,
        "σ(r)'s constant, in metres (Aerial Gym: 1.55e-2)",
        |d| d.conditions.lidar_noise_c
    ),
    float!(
        "lidar_dropout",
        Conditions,
        "Dropouts",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Chance per lidar reading of a dropout: it reads its full range",
        |d| d.conditions.lidar_dropout
    ),
    float!(
        "lidar_spurious",
        Conditions,
        "Spurious returns",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Chance per lidar reading of a spurious return: a uniform reading short of the true one",
        |d| d.conditions.lidar_spurious
    ),
    float!(
        "position_noise",
        Conditions,
        "Position noise",
        " m",
        Lower::AtLeast(0.0),
        100.0,
        "σ of the noise on the drone's own position as the target sensor sees it, in metres",
        |d| d.conditions.position_noise
    ),
    float!(
        "heading_noise_deg",
        Conditions,
        "Heading noise",
        "°",
        Lower::AtLeast(0.0),
        180.0,
        "σ of the noise on the drone's own heading as the target sensor sees it, in degrees",
        |d| d.conditions.heading_noise_deg
    ),
    count!(
        "observation_latency",
        Conditions,
        "Obs. latency",
        0,
        MAX_LATENCY as u64,
        "Control steps between sensing the world and the policy reading it",
        |d| d.conditions.observation_latency
    ),
    float!(
        "obstacle_motion",
        Conditions,
        "Moving obstacles",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Chance of each still obstacle to move back and forth on a random path, drawn at every reset",
        |d| d.conditions.obstacle_motion
    ),
    float!(
        "obstacle_speed",
        Conditions,
        "Obstacle speed",
        " m/s",
        Lower::AtLeast(0.0),
        MAX_OBSTACLE_SPEED,
        "The speed of the paths obstacle_motion draws, in m/s",
        |d| d.conditions.obstacle_speed
    ),
    float!(
        "dr_wind_mean",
        Randomised,
        "Wind up to",
        " m/s",
        Lower::AtLeast(0.0),
        100.0,
        "Domain randomisation: each episode's mean wind has a size uniform up to this, in m/s, and a uniform direction (0: the configured wind)",
        |d| d.randomised.dr_wind_mean
    ),
    float!(
        "dr_wind_turbulence",
        Randomised,
        "Turbulence up to",
        " m/s",
        Lower::AtLeast(0.0),
        100.0,
        "Domain randomisation: each episode's gust σ is uniform up to this, in m/s (0: wind_turbulence)",
        |d| d.randomised.dr_wind_turbulence
    ),
    float!(
        "dr_kick_probability",
        Randomised,
        "Kick chance up to",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Domain randomisation: each episode's kick chance per physics step is uniform up to this (0: kick_probability)",
        |d| d.randomised.dr_kick_probability
    ),
    float!(
        "dr_kick_force",
        Randomised,
        "Kick force up to",
        " N",
        Lower::AtLeast(0.0),
        1000.0,
        "Domain randomisation: each episode's largest kick force is uniform up to this, in newtons (0: kick_force)",
        |d| d.randomised.dr_kick_force
    ),
    float!(
        "dr_lidar_noise",
        Randomised,
        "Lidar noise up to",
        "×",
        Lower::AtLeast(0.0),
        100.0,
        "Domain randomisation: each episode's lidar noise scale is uniform up to this (0: lidar_noise)",
        |d| d.randomised.dr_lidar_noise
    ),
    float!(
        "dr_lidar_dropout",
        Randomised,
        "Dropouts up to",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Domain randomisation: each episode's dropout chance per lidar reading is uniform up to this (0: lidar_dropout)",
        |d| d.randomised.dr_lidar_dropout
    ),
    float!(
        "dr_lidar_spurious",
        Randomised,
        "Spurious up to",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Domain randomisation: each episode's spurious-return chance per lidar reading is uniform up to this (0: lidar_spurious)",
        |d| d.randomised.dr_lidar_spurious
    ),
    float!(
        "dr_position_noise",
        Randomised,
        "Position noise up to",
        " m",
        Lower::AtLeast(0.0),
        100.0,
        "Domain randomisation: each episode's position noise σ is uniform up to this, in metres (0: position_noise)",
        |d| d.randomised.dr_position_noise
    ),
    float!(
        "dr_heading_noise_deg",
        Randomised,
        "Heading noise up to",
        "°",
        Lower::AtLeast(0.0),
        180.0,
        "Domain randomisation: each episode's heading noise σ is uniform up to this, in degrees (0: heading_noise_deg)",
        |d| d.randomised.dr_heading_noise_deg
    ),
    float!(
        "dr_obstacle_motion",
        Randomised,
        "Moving share up to",
        "",
        Lower::AtLeast(0.0),
        1.0,
        "Domain randomisation: each episode's chance of each still obstacle to move is uniform up to this (0: obstacle_motion)",
        |d| d.randomised.dr_obstacle_motion
    ),
    float!(
        "dr_obstacle_speed",
        Randomised,
        "Obstacle speed up to",
        " m/s",
        Lower::AtLeast(0.0),
        MAX_OBSTACLE_SPEED,
        "Domain randomisation: each episode's obstacle path speed is uniform in (0, this], in m/s (0: obstacle_speed)",
        |d| d.randomised.dr_obstacle_speed
    ),
    count!(
        "dr_observation_latency",
        Randomised,
        "Obs. latency up to",
        0,
        MAX_LATENCY as u64,
        "Domain randomisation: each episode's observation latency is uniform from 0 to this many control steps (0: observation_latency)",
        |d| d.randomised.dr_observation_latency
    ),
    count!(
        "dr_action_latency",
        Randomised,
        "Action latency up to",
        0,
        MAX_LATENCY as u64,
        "Domain randomisation: each episode's action latency is uniform from 0 to this many control steps (0: action_latency; needs --dynamics quadrotor)",
        |d| d.randomised.dr_action_latency
    ),
    float!(
        "dr_mass",
        Randomised,
        "Mass spread",
        "",
        Lower::AtLeast(0.0),
        MAX_AIRFRAME_SPREAD,
        "Domain randomisation: each episode's mass is the airframe's times a factor uniform in [1 - this, 1 + this] (needs --dynamics quadrotor)",
        |d| d.randomised.dr_mass
    ),
    float!(
        "dr_drag",
        Randomised,
        "Drag spread",
        "",
        Lower::AtLeast(0.0),
        MAX_AIRFRAME_SPREAD,
        "Domain randomisation: each episode's linear and quadratic drag are the airframe's times one factor uniform in [1 - this, 1 + this] (needs --dynamics quadrotor)",
        |d| d.randomised.dr_drag
    ),
    float!(
        "dr_lag",
        Randomised,
        "Lag spread",
        "",
        Lower::AtLeast(0.0),
        MAX_AIRFRAME_SPREAD,
        "Domain randomisation: each episode's acceleration and yaw-rate lags are the airframe's times one factor uniform in [1 - this, 1 + this] (needs --dynamics quadrotor)",
        |d| d.randomised.dr_lag
    ),
];
