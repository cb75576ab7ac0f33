"""``quadseek.VectorEnv``: ``num_envs`` environments stepped together in Rust, as a
:class:`gymnasium.vector.VectorEnv`.

A step hands the actions to Rust, which steps every environment with the GIL released and
writes observations, rewards, terminations and truncations straight into this object's
numpy arrays: ``step`` returns those same arrays every time (copy what you keep). An
episode that ends is reset in the same step (Gymnasium's ``SAME_STEP`` autoreset): its
row holds the next episode's first observation, and the rows of ``infos["final_obs"]``
and of ``infos["final_info"]``'s arrays (``outcome``, ``episode_steps``,
``episode_return``) that ``infos["_final_obs"]`` marks hold the ended one's. Those are
this object's arrays too, rewritten by the next step; other rows hold stale values.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from quadseek import _native
from quadseek._setup import (
    SetupAttributes,
    action_space,
    config_json,
    observation_space,
    params_doc,
)


class VectorEnv(SetupAttributes, gymnasium.vector.VectorEnv):
    """``num_envs`` environments of one setup (the arguments of :class:`quadseek.Env`, and
    the same keyword parameters); environment ``i`` is seeded with
    ``quadseek.derive_seed(seed, i)``, as the trainer seeds its own, so runs with
    neighbouring seeds share no levels."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        env: str = "2.2",
        config: dict[str, Any] | None = None,
        level: str | os.PathLike[str] | None = None,
        seed: int = 0,
        **params: Any,
    ) -> None:
        self._env = _native.VecEnv(num_envs, env, config_json(config), params, level, seed)
        self._setup = self._env.setup
        self._continuous = self._setup.continuous
        self.num_envs = num_envs
        self.single_observation_space = observation_space(self._setup)
        self.single_action_space = action_space(self._setup)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        size = self._setup.observation_size
        self._obs = np.zeros((num_envs, size), dtype=np.float32)
        self._final_obs = np.zeros((num_envs, size), dtype=np.float32)
        self._rewards = np.zeros(num_envs, dtype=np.float32)
        self._terminations = np.zeros(num_envs, dtype=np.bool_)
        self._truncations = np.zeros(num_envs, dtype=np.bool_)
        self._outcomes = np.zeros(num_envs, dtype=np.uint8)
        self._episode_steps = np.zeros(num_envs, dtype=np.uint32)
        self._episode_returns = np.zeros(num_envs, dtype=np.float32)
        self._ended = np.zeros(num_envs, dtype=np.bool_)
        self._env.bind(
            self._obs,
            self._rewards,
            self._terminations,
            self._truncations,
            self._final_obs,
            self._outcomes,
            self._episode_steps,
            self._episode_returns,
            self._ended,
        )
        self._outcome_names = np.full(num_envs, _native.OUTCOMES[0], dtype=object)
        # The infos of a step where episodes end: the same dict of the same arrays.
        self._final_infos = {
            "final_obs": self._final_obs,
            "_final_obs": self._ended,
            "final_info": {
                "outcome": self._outcome_names,
                "_outcome": self._ended,
                "episode_steps": self._episode_steps,
                "_episode_steps": self._ended,
                "episode_return": self._episode_returns,
                "_episode_return": self._ended,
            },
            "_final_info": self._ended,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise _native.QuadseekError(
                "seed must be one int: environment i is reseeded with derive_seed(seed, i)"
            )
        super().reset(seed=None if seed is None else int(seed))
        self._env.reset_into(self._obs, None if seed is None else int(seed))
        return self._obs, {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._continuous:
            if not (isinstance(actions, np.ndarray) and actions.dtype == np.float32
                    and actions.ndim == 2 and actions.flags.c_contiguous):
                actions = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
            ended = self._env.step_continuous(actions)
        else:
            if not (isinstance(actions, np.ndarray) and actions.dtype == np.int64
                    and actions.ndim == 1 and actions.flags.c_contiguous):
                actions = np.ascontiguousarray(actions, dtype=np.int64).reshape(-1)
            ended = self._env.step(actions)
        infos: dict[str, Any] = {}
        if ended:
            # A loop over the few rows that ended: twice as fast as fancy indexing.
            for i in np.flatnonzero(self._ended).tolist():
                self._outcome_names[i] = _native.OUTCOMES[self._outcomes[i]]
            infos = self._final_infos
        return self._obs, self._rewards, self._terminations, self._truncations, infos


VectorEnv.__doc__ = (VectorEnv.__doc__ or "") + params_doc()
