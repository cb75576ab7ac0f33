"""``quadseek.Env``: one environment as a :class:`gymnasium.Env` (``quadseek/Seek-v0``)."""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from quadseek import _native
from quadseek._setup import (
    SetupAttributes,
    action_space,
    config_json,
    observation_space,
    params_doc,
)


class Env(SetupAttributes, gymnasium.Env):
    """The drone seeking its target on a level: random levels of a test-grid cell
    (``env="2.2"``, or ``"grid"`` for a cell drawn every episode), of a simulation
    ``config`` dict (the fields of a ``--config`` file), or one ``level`` file. Any
    simulation parameter may follow as a keyword (``reward="progress"``, ``rays=16``,
    ``keep_obstacles=True``; listed below), winning over the cell's or the config's value.

    Observations are the simulation's (lidar readings, speed, target readings, and a
    quadrotor's velocity and yaw rate; see ``observation_names``), actions the 12 of the
    thesis's action set (``Discrete(12)``) or, with ``dynamics="quadrotor",
    actions="continuous"``, the quadrotor's set-points (``Box(-1, 1, (3,))``: forward and
    left acceleration ÷ ``max_accel``, yaw rate ÷ ``max_yaw_rate``). ``info`` holds the
    step's ``outcome`` (``running``, ``reached_target``, ``collided``, ``timed_out``),
    ``episode_steps``, ``episode_return``, the ``drone``'s ``(x, y, angle_deg, speed)`` and
    its ``motion``: ``vx``, ``vy`` (m/s), ``yaw_rate`` (rad/s), ``ax``, ``ay`` (m/s²) and the
    wind ``wind_x``, ``wind_y`` at the drone (zero for the kinematic point). ``config`` is the
    resolved simulation config as a dict.

    ``render_mode="rgb_array"`` draws frames with the app's offscreen renderer (a GPU, or
    Mesa's software rasterisers lavapipe or llvmpipe); a build without the ``render``
    feature advertises no render mode.
    """

    # Gymnasium's checker and Stable-Baselines3's make_vec_env make envs in every mode
    # advertised here, so a build without the renderer advertises none.
    metadata = {"render_modes": ["rgb_array"] if _native.HAS_RENDERER else [], "render_fps": 30}

    def __init__(
        self,
        env: str = "2.2",
        config: dict[str, Any] | None = None,
        level: str | os.PathLike[str] | None = None,
        seed: int = 0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 512),
        **params: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise _native.QuadseekError(
                f"render_mode={render_mode!r}: quadseek renders only 'rgb_array' frames"
            )
        if render_mode == "rgb_array" and not _native.HAS_RENDERER:
            raise _native.QuadseekError(
                "render_mode='rgb_array' needs the offscreen renderer, which this build of "
                "quadseek leaves out (built without the `render` feature): reinstall with "
                "the default features, `pip install .`, or pass render_mode=None"
            )
        self._env = _native.Env(env, config_json(config), params, level, seed)
        self._setup = self._env.setup
        self.observation_space = observation_space(self._setup)
        self._continuous = self._setup.continuous
        self.action_space: spaces.Space[Any] = action_space(self._setup)
        self.render_mode = render_mode
        self.render_size = render_size

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._env.reset(seed), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._continuous:
            values = np.asarray(action, dtype=np.float32).reshape(-1)
            obs, reward, terminated, truncated, info = self._env.step_continuous(values.tolist())
        else:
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


Env.__doc__ = (Env.__doc__ or "") + params_doc()
