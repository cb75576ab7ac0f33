"""Levels, policies, evaluation, training and the command line from Python."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import quadseek
from conftest import LEVELS, SMALL_PPO


def test_levels_load_and_check_like_the_cli(tmp_path: Path) -> None:
    level = quadseek.load_level(LEVELS / "u_trap.json")
    assert level.feasible() and level.check() == "feasible"
    assert level.shortest_path()[-1] == pytest.approx(level.target, abs=32)
    boxed = {
        "width": 400, "height": 320,
        "drone": {"x": 50, "y": 160, "angle_deg": 0}, "target": {"x": 300, "y": 160},
        "obstacles": [
            {"x": 250, "y": 160, "w": 16, "h": 136}, {"x": 350, "y": 160, "w": 16, "h": 136},
            {"x": 300, "y": 100, "w": 116, "h": 16}, {"x": 300, "y": 220, "w": 116, "h": 16},
        ],
    }
    path = tmp_path / "boxed.json"
    quadseek.Level.from_json(json.dumps(boxed)).save(str(path))
    loaded = quadseek.load_level(path)
    assert loaded.check() == "infeasible" and not loaded.feasible()
    assert loaded.shortest_path() is None and len(loaded.obstacles) == 4
    boxed["obstacles"][3]["y"] = 400
    with pytest.raises(quadseek.QuadseekError, match=r"obstacles\[3\]"):
        quadseek.Level.from_json(json.dumps(boxed))


def test_training_calls_back_every_update_and_a_raise_stops_it(tmp_path: Path) -> None:
    rows = []
    last = quadseek.train(out=tmp_path / "run", on_update=rows.append, **SMALL_PPO)
    assert len(rows) == 2048 // (4 * 32) and rows[-1] == last
    assert last["env_steps"] == 2048 and "success_factor" in last
    assert (tmp_path / "run" / "policy.safetensors").exists()

    class Enough(Exception):
        pass

    def stop(row: dict) -> None:
        if row["update"] == 3:
            raise Enough

    with pytest.raises(Enough):
        quadseek.train(out=tmp_path / "stopped", on_update=stop, **SMALL_PPO)
    metrics = (tmp_path / "stopped" / "metrics.csv").read_text().splitlines()
    assert len(metrics) == 1 + 3, "stopped after the third update, checkpointed"
    resumed = quadseek.train(resume=tmp_path / "stopped", env_steps=2048)
    assert resumed["env_steps"] == 2048


def test_training_flags_errors_are_the_clis(tmp_path: Path) -> None:
    with pytest.raises(quadseek.QuadseekError, match="--algo"):
        quadseek.train(out=tmp_path / "x", algo="sarsa")
    with pytest.raises(quadseek.QuadseekError, match="train.recurrent"):
        quadseek.train(out=tmp_path / "y", algo="dqn", recurrent="gru:8", env_steps=100)
    assert quadseek.cli(["level", "check", str(LEVELS / "u_trap.json")]) == 0


def test_a_loaded_policy_acts_on_one_observation_or_a_batch(trained_run: Path) -> None:
    policy = quadseek.load_policy(trained_run)
    env = quadseek.Env(env="1.1")
    obs, _ = env.reset(seed=0)
    action = policy.act(obs)
    assert isinstance(action, int) and 0 <= action < 12
    batch = np.stack([obs, obs, obs])
    actions = policy.act(batch, greedy=True)
    assert actions.dtype == np.int64 and (actions == action).all()
    assert not policy.recurrent and policy.config["train"]["algorithm"] == "ppo"
    with pytest.raises(quadseek.QuadseekError, match="entries"):
        policy.act(np.zeros(5, dtype=np.float32))
    with pytest.raises(quadseek.QuadseekError):
        quadseek.load_policy(trained_run.parent / "missing")


def test_a_continuous_policy_gives_set_points_the_env_takes(continuous_run: Path) -> None:
    policy = quadseek.load_policy(continuous_run)
    assert policy.continuous and policy.action_count == 3
    env = quadseek.Env(env="1.1", dynamics="quadrotor", actions="continuous")
    obs, _ = env.reset(seed=0)
    action = policy.act(obs)
    assert action.shape == (3,) and action.dtype == np.float32
    batch = policy.act(np.stack([obs, obs]), greedy=True)
    assert batch.shape == (2, 3)
    np.testing.assert_array_equal(batch[0], action)
    sampled = policy.act(np.stack([obs, obs]), greedy=False)
    assert not np.array_equal(sampled[0], sampled[1]), "each row draws its own set-points"
    env.step(action)
    with pytest.raises(quadseek.QuadseekError, match="train.algorithm"):
        quadseek.train(out=continuous_run.parent / "dqn", algo="dqn", dynamics="quadrotor",
                       actions="continuous", env_steps=100)


def test_a_recurrent_policy_remembers_per_row_until_its_episode_begins(recurrent_run: Path) -> None:
    policy = quadseek.load_policy(recurrent_run)
    assert policy.recurrent
    env = quadseek.Env(env="1.1")
    flight = [env.reset(seed=0)[0]] + [env.step(i % 12)[0] for i in range(40)]
    other = [np.clip(o[::-1].copy(), 0, 1) for o in flight]
    fresh = [policy.act(np.stack([o, o]))[1] for o in flight]
    # Row 1 flies other observations, then starts an episode and flies the first again:
    # its actions repeat, whatever row 0 remembers meanwhile.
    for o in other:
        policy.act(np.stack([o, o]))
    policy.begin_episode([1])
    again = [policy.act(np.stack([other[0], o]))[1] for o in flight]
    assert again == fresh


def test_evaluate_returns_results_json(trained_run: Path, tmp_path: Path) -> None:
    results = quadseek.evaluate(trained_run, out=tmp_path / "eval", levels_per_cell=2)
    assert results == json.loads((tmp_path / "eval" / "results.json").read_text())
    assert len(results["cells"]) == 9 and 0.0 <= results["mean_success_factor"] <= 1.0
    suite = quadseek.evaluate("oracle", levels=LEVELS)
    assert suite["mean_success_factor"] == 1.0 and len(suite["levels"]) >= 17
    # The classical baseline, on the map it fuses from its own lidar.
    planner = quadseek.evaluate("planner", levels=LEVELS)
    assert planner["policy"] == "planner" and planner["mean_success_factor"] >= 0.9
