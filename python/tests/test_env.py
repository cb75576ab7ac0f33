"""quadseek.Env as Gymnasium sees it, and its errors."""

from __future__ import annotations

import json
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadseek
from conftest import LEVELS


def test_passes_gymnasiums_env_checker_without_a_warning() -> None:
    for env in (quadseek.Env(env="2.2"), quadseek.Env(level=LEVELS / "u_trap.json"),
                quadseek.Env(env="1.3", state="position")):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env, skip_render_check=True)


def test_spaces_and_the_registered_id() -> None:
    env = gymnasium.make("quadseek/Seek-v0", env="3.3", rays=16)
    assert env.action_space == gymnasium.spaces.Discrete(12)
    space = env.observation_space
    assert space.shape == (16 + 4,) and space.dtype == np.float32
    assert env.unwrapped.observation_names[-1] == "spread"
    obs, info = env.reset(seed=3)
    assert space.contains(obs) and info == {}
    obs, reward, terminated, truncated, info = env.step(2)
    assert isinstance(reward, float) and not truncated
    assert info["outcome"] in quadseek._native.OUTCOMES and info["episode_steps"] == 1
    assert len(info["drone"]) == 4


def test_a_config_dict_sets_the_simulation() -> None:
    env = quadseek.Env(config={"width": 300.0, "height": 300.0, "obstacles": 3, "rays": 5})
    config = json.loads(env.config_json)
    assert (config["width"], config["rays"], config["obstacles"]) == (300.0, 5, 3)
    assert env.observation_space.shape == (9,)
    level = json.loads(env.level_json)
    assert len(level["obstacles"]) == 3


def test_seeded_resets_repeat() -> None:
    env = quadseek.Env(env="2.2")
    first, _ = env.reset(seed=11)
    for _ in range(20):
        env.step(2)
    again, _ = env.reset(seed=11)
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: quadseek.Env(reward="bogus"), "bogus"),
        (lambda: quadseek.Env(width=-5), "width"),
        (lambda: quadseek.Env(config={"rays": "many"}), "rays"),
        (lambda: quadseek.Env(config={"lidar_range": -1.0}), "lidar_range"),
        (lambda: quadseek.Env(env="9.9"), "9.9"),
        (lambda: quadseek.Env(level="/nonexistent.json"), "/nonexistent.json"),
        (lambda: quadseek.Env(render_mode="human"), "rgb_array"),
    ],
)
def test_bad_input_is_a_clear_error(make, needle: str) -> None:
    with pytest.raises(quadseek.QuadseekError, match=None) as error:
        make()
    assert needle in str(error.value)


def test_a_bad_level_names_its_field(tmp_path) -> None:
    level = json.loads((LEVELS / "u_trap.json").read_text())
    level["obstacles"][0]["w"] = -3
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(level))
    with pytest.raises(quadseek.QuadseekError, match=r"obstacles\[0\]\.w"):
        quadseek.Env(level=path)


def test_an_action_out_of_range_is_refused() -> None:
    env = quadseek.Env()
    env.reset(seed=0)
    for action in (12, -1):
        with pytest.raises(quadseek.QuadseekError, match=f"action = {action} is not an action"):
            env.step(action)


def test_rgb_array_frames_or_a_clear_error() -> None:
    if not quadseek.HAS_RENDERER:
        with pytest.raises(quadseek.QuadseekError, match="--features render"):
            quadseek.Env(render_mode="rgb_array")
        return
    env = quadseek.Env(render_mode="rgb_array", render_size=(200, 160))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (160, 200, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3, "the world is drawn"
