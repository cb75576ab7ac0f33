"""quadseek.VectorEnv: the Rust VecEnv writing into numpy arrays, Gymnasium's SAME_STEP
autoreset, the same trajectories as single envs, no allocation per step."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import quadseek
from quadseek import _native


def random_actions(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.integers(0, 12, size=n, dtype=np.int64)


def test_spaces_and_make_vec() -> None:
    vec = gymnasium.make_vec("quadseek/Seek-v0", num_envs=3, vectorization_mode="vector_entry_point",
                             env="1.2")
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert vec.single_action_space == gymnasium.spaces.Discrete(12)
    assert vec.action_space == gymnasium.spaces.MultiDiscrete([12, 12, 12])
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 13) and vec.observation_space.contains(obs)


@pytest.mark.parametrize("view, size", [("rays", 13 + 16 + 3), ("patch", 13 + 81 + 3)])
def test_the_map_states_observations_have_the_views_size(view: str, size: int) -> None:
    vec = quadseek.VectorEnv(2, state="lidar_map_waypoint", map_view=view, seed=1)
    single = quadseek.Env(state="lidar_map_waypoint", map_view=view)
    assert vec.single_observation_space.shape == single.observation_space.shape == (size,)
    obs, _ = vec.reset(seed=1)
    for _ in range(20):
        obs, *_ = vec.step(vec.action_space.sample())
        assert vec.observation_space.contains(obs)


def test_shares_the_single_envs_setup() -> None:
    vec = quadseek.VectorEnv(2, env="3.1", rays=7, reward="sparse")
    single = quadseek.Env(env="3.1", rays=7, reward="sparse")
    assert vec.config_json == single.config_json
    assert vec.observation_names == single.observation_names
    assert vec.single_observation_space == single.observation_space


def test_same_trajectories_as_single_envs_with_derived_seeds() -> None:
    n, seed = 4, 21
    vec = quadseek.VectorEnv(n, env="1.3", seed=seed)
    singles = [quadseek.Env(env="1.3", seed=quadseek.derive_seed(seed, i)) for i in range(n)]
    obs, _ = vec.reset()
    firsts = [env.reset()[0] for env in singles]
    np.testing.assert_array_equal(obs, np.stack(firsts))
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(600):
        actions = random_actions(rng, n)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            single_obs, reward, term, trunc, info = env.step(actions[i])
            assert rewards[i] == np.float32(reward) and (terminated[i], truncated[i]) == (term, trunc)
            if term or trunc:
                episodes += 1
                np.testing.assert_array_equal(infos["final_obs"][i], single_obs)
                assert infos["final_info"]["outcome"][i] == info["outcome"]
                assert infos["final_info"]["episode_steps"][i] == info["episode_steps"]
                single_obs, _ = env.reset()
            np.testing.assert_array_equal(obs[i], single_obs)
    assert episodes > 10, "autoreset was exercised"


def test_same_step_autoreset_reports_the_ended_episode() -> None:
    vec = quadseek.VectorEnv(8, env="1.1", seed=5)
    vec.reset()
    rng = np.random.default_rng(1)
    for _ in range(2000):
        obs, _, terminated, truncated, infos = vec.step(random_actions(rng, 8))
        done = terminated | truncated
        if done.any():
            break
    assert done.any()
    np.testing.assert_array_equal(infos["_final_obs"], done)
    np.testing.assert_array_equal(infos["final_info"]["_outcome"], done)
    for i in np.flatnonzero(done):
        assert infos["final_obs"][i].shape == obs[i].shape
        assert infos["final_info"]["outcome"][i] in ("reached_target", "collided", "timed_out")
        assert not np.array_equal(infos["final_obs"][i], obs[i]), "the row restarted"
    quiet = vec.step(np.zeros(8, dtype=np.int64))
    if not (quiet[2] | quiet[3]).any():
        assert quiet[4] == {}, "no infos on a step where no episode ends"


def test_continuous_set_points_step_as_the_single_envs_do() -> None:
    n, seed = 3, 8
    setup = {"env": "2.2", "dynamics": "quadrotor", "actions": "continuous", "wind_turbulence": 0.4}
    vec = quadseek.VectorEnv(n, seed=seed, **setup)
    assert vec.single_action_space == gymnasium.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert vec.action_space.shape == (n, 3)
    singles = [quadseek.Env(seed=quadseek.derive_seed(seed, i), **setup) for i in range(n)]
    obs, _ = vec.reset()
    np.testing.assert_array_equal(obs, np.stack([env.reset()[0] for env in singles]))
    rng = np.random.default_rng(3)
    ended = 0
    for _ in range(300):
        # Outside [-1, 1] too, as a Gaussian policy draws: the env clips.
        actions = rng.normal(0.3, 0.8, size=(n, 3)).astype(np.float32)
        obs, rewards, terminated, truncated, _ = vec.step(actions)
        for i, env in enumerate(singles):
            single_obs, reward, term, trunc, _ = env.step(actions[i])
            assert rewards[i] == np.float32(reward) and (terminated[i], truncated[i]) == (term, trunc)
            if term or trunc:
                ended += 1
                single_obs, _ = env.reset()
            np.testing.assert_array_equal(obs[i], single_obs)
    assert ended > 0, "autoreset was exercised"
    with pytest.raises(quadseek.QuadseekError, match="actions"):
        vec._env.step_continuous(np.zeros((n, 2), np.float32))


def test_step_writes_into_the_same_arrays_and_allocates_nothing_in_rust() -> None:
    vec = quadseek.VectorEnv(64, env="2.2", seed=0)
    obs, _ = vec.reset(seed=0)
    rng = np.random.default_rng(2)
    plans = [random_actions(rng, 64) for _ in range(3000)]
    arrays = vec.step(plans[0])[:4]
    for actions in plans[1:500]:  # warm-up: every buffer reaches its size
        vec.step(actions)
    before = _native.allocations()
    dones = 0
    for actions in plans[500:]:
        stepped = vec.step(actions)
        dones += int((stepped[2] | stepped[3]).sum())
    assert _native.allocations() - before == 0, "the Rust side allocated while stepping"
    assert dones > 100, "auto-resets were exercised"
    assert stepped[0] is obs and all(a is b for a, b in zip(stepped[:4], arrays))


def test_bad_actions_are_refused_with_their_index() -> None:
    vec = quadseek.VectorEnv(3)
    vec.reset(seed=0)
    with pytest.raises(quadseek.QuadseekError, match=r"actions\[1\] = 12 is not an action"):
        vec.step([0, 12, 0])
    with pytest.raises(quadseek.QuadseekError, match=r"actions\[2\] = -4"):
        vec.step([0, 1, -4])
    with pytest.raises(quadseek.QuadseekError, match="actions has 2 entries; this vector env needs 3"):
        vec.step([0, 1])
    with pytest.raises(quadseek.QuadseekError, match="num_envs"):
        quadseek.VectorEnv(0)


def test_the_native_step_refuses_aliased_or_read_only_buffers() -> None:
    vec = quadseek.VectorEnv(4, env="2.2")
    vec.reset(seed=0)
    aliased = vec._obs.reshape(-1).view(np.int64)[:4]
    with pytest.raises(quadseek.QuadseekError, match="actions shares memory"):
        vec._env.step(aliased)
    vec._rewards.setflags(write=False)
    with pytest.raises(quadseek.QuadseekError, match="rewards must be writeable"):
        vec.step([0, 0, 0, 0])
    fresh = _native.VecEnv(4, "2.2")
    with pytest.raises(quadseek.QuadseekError, match="bind"):
        fresh.step(np.zeros(4, dtype=np.int64))
    with pytest.raises(quadseek.QuadseekError, match="obs has"):
        fresh.bind(*(np.zeros(3, dtype=a.dtype) if a.ndim == 1 else np.zeros((3, 13), np.float32)
                     for a in (vec._obs, vec._rewards, vec._terminations, vec._truncations,
                               vec._final_obs, vec._outcomes, vec._episode_steps,
                               vec._episode_returns, vec._ended)))
