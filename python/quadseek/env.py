"""``quadseek.Env``: one environment as a :class:`gymnasium.Env` (``quadseek/Seek-v0``)."""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from quadseek import _native
from quadseek._setup import native_arguments, observation_space


class Env(gymnasium.Env):
    """The drone seeking its target on a level: random levels of a test-grid cell
    (``env="2.2"``), of a simulation ``config`` dict (the fields of a ``--config`` file),
    or one ``level`` file. Any simulation flag of ``quadseek train`` may follow as a keyword
    (``reward="progress"``, ``rays=16``, ``keep_obstacles=True``).

    Observations are the simulation's (lidar readings, speed, target readings; see
    ``observation_names``), actions the 12 of the thesis's action set (``Discrete(12)``).
    ``info`` holds the step's ``outcome`` (``running``, ``reached_target``, ``collided``,
    ``timed_out``), ``episode_steps``, ``episode_return`` and the ``drone``'s
    ``(x, y, angle_deg, speed)``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        env: str = "2.2",
        config: dict[str, Any] | None = None,
        level: str | os.PathLike[str] | None = None,
        seed: int = 0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 512),
        **flags: Any,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise _native.QuadseekError(
                f"render_mode={render_mode!r}: quadseek renders only 'rgb_array' frames"
            )
        if render_mode == "rgb_array" and not _native.HAS_RENDERER:
            raise _native.QuadseekError(
                "render_mode='rgb_array' needs the offscreen renderer, which this build of "
                "quadseek leaves out: reinstall with "
                "`MATURIN_PEP517_ARGS='--features render' pip install .`"
            )
        args, config_json, level_path = native_arguments(env, config, level, flags)
        self._env = _native.Env(args, config_json, level_path, seed)
        self.observation_space = observation_space(self._env.observation_bounds)
        self.action_space = spaces.Discrete(self._env.action_count)
        self.render_mode = render_mode
        self.render_size = render_size
        self.observation_names: list[str] = self._env.observation_names

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._env.reset(seed), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._env.step(int(action))
        return obs, float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        width, height = self.render_size
        return self._env.render(width, height)

    @property
    def level_json(self) -> str:
        """The current episode's level, as a level file's JSON."""
        return self._env.level_json()

    @property
    def config_json(self) -> str:
        """The simulation config, as JSON."""
        return self._env.config_json()
