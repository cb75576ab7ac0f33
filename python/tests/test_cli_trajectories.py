"""The Python envs fly the command line's trajectories bit for bit: `quadseek eval` records
the oracle's episodes (level, actions, poses, rewards), and quadseek.Env and
quadseek.VectorEnv replay the same actions on the same levels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import quadseek
from conftest import LEVELS, run_binary


def recorded(out: Path, *levels: str) -> list[dict]:
    o = run_binary("eval", "--policy", "oracle", *levels, "--save-trajectories", "40", "--out", str(out))
    assert o.returncode == 0, o.stderr
    files = sorted((out / "trajectories").glob("*.json"))
    assert files, "the CLI recorded trajectories"
    return [json.loads(f.read_text()) for f in files]


def replay(make_env, trajectory: dict, tmp: Path) -> None:
    level = tmp / "level.json"
    level.write_text(json.dumps(trajectory["level"]))
    env = make_env(level)
    env.reset(seed=0)
    steps = trajectory["steps"]
    for i, step in enumerate(steps[1:], start=1):
        reward, outcome, drone = env.step_one(step["action"])
        assert np.float32(reward) == np.float32(step["reward"]), (trajectory["name"], i)
        assert drone == tuple(np.float32([step["x"], step["y"], step["angle_deg"], step["speed"]])), (
            trajectory["name"],
            i,
        )
    assert outcome == trajectory["outcome"], trajectory["name"]


class Single:
    def __init__(self, level: Path) -> None:
        self.env = quadseek.Env(level=level)

    def reset(self, seed: int) -> None:
        self.env.reset(seed=seed)

    def step_one(self, action: int):
        _, reward, _, _, info = self.env.step(action)
        return reward, info["outcome"], tuple(np.float32(info["drone"]))


class Vector:
    def __init__(self, level: Path) -> None:
        self.env = quadseek.VectorEnv(1, level=level)
        self.single = quadseek.Env(level=level)

    def reset(self, seed: int) -> None:
        self.env.reset(seed=seed)
        self.single.reset(seed=seed)

    def step_one(self, action: int):
        _, rewards, terminated, truncated, infos = self.env.step([action])
        # The pose comes from the single env, checked against the vector env's observation.
        obs, _, _, _, info = self.single.step(action)
        if terminated[0] or truncated[0]:
            np.testing.assert_array_equal(infos["final_obs"][0], obs)
            outcome = infos["final_info"]["outcome"][0]
        else:
            np.testing.assert_array_equal(self.env._obs[0], obs)
            outcome = "running"
        return rewards[0], outcome, tuple(np.float32(info["drone"]))


def test_suite_and_grid_trajectories_replay_bit_for_bit(tmp_path: Path) -> None:
    suite = recorded(tmp_path / "suite", "--levels", str(LEVELS))
    grid = recorded(tmp_path / "grid", "--levels-per-cell", "2")
    assert len(suite) == len(list(LEVELS.glob("*.json"))) and len(grid) == 18
    outcomes = {t["outcome"] for t in suite + grid}
    assert "reached_target" in outcomes
    for trajectory in suite + grid:
        replay(Single, trajectory, tmp_path)
        replay(Vector, trajectory, tmp_path)
