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
    # As users run it: the checker also makes the env again (from its spec) in every render
    # mode that its metadata advertises.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make("quadseek/Seek-v0").unwrapped)
        check_env(gymnasium.make("quadseek/Seek-v0", level=LEVELS / "u_trap.json").unwrapped)
        check_env(gymnasium.make("quadseek/Seek-v0", env="1.3", state="position").unwrapped)


def test_advertises_exactly_the_render_modes_it_has() -> None:
    modes = quadseek.Env.metadata["render_modes"]
    assert modes == (["rgb_array"] if quadseek.HAS_RENDERER else [])


@pytest.mark.skipif(not quadseek.HAS_RENDERER, reason="built without the `render` feature")
def test_envs_made_as_stable_baselines3s_make_vec_env_makes_them() -> None:
    # SB3's make_vec_env("quadseek/Seek-v0", n_envs=16) makes each env this way.
    envs = [gymnasium.make("quadseek/Seek-v0", render_mode="rgb_array") for _ in range(16)]
    for i, env in enumerate(envs):
        obs, _ = env.reset(seed=i)
        assert env.observation_space.contains(obs)
        env.step(env.action_space.sample())
    frame = envs[0].render()
    assert frame.shape == (512, 640, 3) and frame.dtype == np.uint8


def test_keyword_parameters_win_over_the_cell_and_the_config() -> None:
    env = quadseek.Env(env="1.1", keep_obstacles=True, reward="progress", rays=16, max_steps=None,
                       lidar_range=np.float32(150.0), obstacles=np.int64(4))
    config = json.loads(env.config_json)
    assert config["generator"]["replace_obstacles"] is False
    assert config["rules"]["reward"] == "progress"
    assert config["sensors"]["rays"] == 16 and config["sensors"]["lidar_range"] == 150.0
    assert config["generator"]["obstacles"] == 4 and config["generator"]["width"] == 250.0
    over_config = quadseek.Env(config={"rays": 5, "width": 300.0}, rays=7)
    assert json.loads(over_config.config_json)["sensors"]["rays"] == 7
    grid = quadseek.Env(env="grid", spawn=(100, 80, 90))
    assert json.loads(grid.config_json)["generator"]["width"] == 400.0


def test_sim_params_lists_every_keyword_with_its_default() -> None:
    params = quadseek.sim_params()
    assert {"width", "rays", "reward", "keep_obstacles", "max_steps"} <= params.keys()
    assert params["rays"]["kind"] == "int" and params["rays"]["min"] == 1
    assert params["keep_obstacles"] == {**params["keep_obstacles"], "kind": "bool",
                                        "default": False}
    assert "progress" in params["reward"]["choices"]
    assert params["max_steps"]["default"] is None and params["max_steps"]["none_means"]
    assert quadseek.sim_params("3.3")["width"]["default"] == 800.0
    assert params["width"]["default"] == 400.0
    for key in params:
        assert f"``{key}``" in quadseek.Env.__doc__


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
    generator = config["generator"]
    assert (generator["width"], config["sensors"]["rays"], generator["obstacles"]) == (300.0, 5, 3)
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
        (lambda: quadseek.Env(widht=300), "widht"),
        (lambda: quadseek.Env(env_steps=1000), "env_steps"),
        (lambda: quadseek.Env(rays=True), "rays"),
        (lambda: quadseek.Env(rays=2.5), "rays"),
        (lambda: quadseek.Env(width={}), "width"),
        (lambda: quadseek.VectorEnv(2, widht=300), "widht"),
        (lambda: quadseek.Env(config={"rays": "many"}), "rays"),
        (lambda: quadseek.Env(config={"lidar_range": -1.0}), "lidar_range"),
        (lambda: quadseek.Env(env="9.9"), "9.9"),
        (lambda: quadseek.Env(env="9.9"), "grid"),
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
        with pytest.raises(quadseek.QuadseekError, match="`render` feature"):
            quadseek.Env(render_mode="rgb_array")
        return
    env = quadseek.Env(render_mode="rgb_array", render_size=(200, 160))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (160, 200, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3, "the world is drawn"


@pytest.mark.parametrize("actions", ["discrete", "continuous"])
@pytest.mark.parametrize(
    "conditions",
    [{}, {"wind_mean_x": 0.5, "wind_turbulence": 0.3, "lidar_noise": 2.0, "observation_latency": 2}],
)
def test_the_quadrotor_passes_the_checker_with_either_kind_of_action(
    actions: str, conditions: dict[str, float]
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = gymnasium.make("quadseek/Seek-v0", dynamics="quadrotor", actions=actions, **conditions)
        env = made.unwrapped
        check_env(env)
    expected = (
        gymnasium.spaces.Box(-1.0, 1.0, (3,), np.float32)
        if actions == "continuous"
        else gymnasium.spaces.Discrete(12)
    )
    assert env.action_space == expected
    assert env.observation_names[-3:] == ["velocity fwd", "velocity lat", "yaw rate"]
    assert env.config["motion"]["dynamics"] == "quadrotor"
    assert env.config["rules"]["actions"] == actions


def test_info_holds_the_motion_and_the_wind_at_the_drone() -> None:
    env = quadseek.Env(dynamics="quadrotor", actions="continuous", wind_mean_x=1.0, seed=3)
    env.reset(seed=3)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0, 0.0], np.float32))
        if terminated or truncated:
            break
    motion = info["motion"]
    assert set(motion) == {"vx", "vy", "yaw_rate", "ax", "ay", "wind_x", "wind_y"}
    assert motion["wind_x"] == pytest.approx(1.0)
    assert motion["ax"] ** 2 + motion["ay"] ** 2 > 0.1, motion
    assert len(info["drone"]) == 4
    kinematic = quadseek.Env()
    kinematic.reset(seed=0)
    assert kinematic.step(2)[4]["motion"]["vx"] == 0.0
    with pytest.raises(quadseek.QuadseekError, match="quadrotor"):
        quadseek.Env(actions="continuous")


def test_randomised_conditions_draw_each_episode_its_own_wind() -> None:
    env = quadseek.Env(dynamics="quadrotor", dr_wind_mean=1.5, dr_lidar_noise=3.0, seed=5)
    assert env.config["randomised"]["dr_wind_mean"] == 1.5
    winds = set()
    for episode in range(8):
        env.reset(seed=100 + episode)
        info = env.step(0)[4]
        wind = (info["motion"]["wind_x"], info["motion"]["wind_y"])
        assert wind[0] ** 2 + wind[1] ** 2 <= 1.5**2 + 1e-6
        winds.add(wind)
    assert len(winds) == 8
    with pytest.raises(quadseek.QuadseekError, match="dr_wind_turbulence"):
        quadseek.Env(dr_wind_turbulence=0.5)
