"""What both env classes share: their native constructors' config argument, their spaces and
attributes read from the native ``Setup``, and the keyword parameters' help."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from gymnasium import spaces

from quadseek import _native


def config_json(config: dict[str, Any] | None) -> str | None:
    """The native constructors' ``config``: the dict as JSON (the fields of a config file)."""
    return None if config is None else json.dumps(config)


def observation_space(setup: _native.Setup) -> spaces.Box:
    """The observation's Box, from each entry's least and greatest value."""
    low = np.array([b[0] for b in setup.observation_bounds], dtype=np.float32)
    high = np.array([b[1] for b in setup.observation_bounds], dtype=np.float32)
    return spaces.Box(low=low, high=high, dtype=np.float32)


def action_space(setup: _native.Setup) -> spaces.Space[Any]:
    """One env's actions: an index of the action set, or the quadrotor's three set-points
    in ``[-1, 1]`` (``actions="continuous"``)."""
    if setup.continuous:
        return spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    return spaces.Discrete(setup.action_count)


class SetupAttributes:
    """The attributes of ``Env`` and ``VectorEnv`` that their setup fixes."""

    _setup: _native.Setup

    @property
    def observation_names(self) -> list[str]:
        """What each observation entry is (lidar readings, speed, target readings, …)."""
        return self._setup.observation_names

    @property
    def config_json(self) -> str:
        """The simulation config, as JSON."""
        return self._setup.config_json

    @property
    def config(self) -> dict[str, Any]:
        """The resolved simulation config as a dict: the ``sim`` of a run's ``config.json``
        (its parts ``generator``, ``sensors``, ``rules``, ``motion``, ``conditions``)."""
        return json.loads(self._setup.config_json)


def params_doc() -> str:
    """The keyword parameters' section of the env classes' docstrings, from
    :func:`quadseek.sim_params` (defaults in env ``2.2``)."""
    lines = ["", "    Keyword parameters (default in env 2.2; :func:`quadseek.sim_params`):", ""]
    for key, p in _native.sim_params().items():
        default = p["default"]
        if p["kind"] == "float" and p["unit"]:
            default = f"{default:g} {p['unit']}"
        elif default is None:
            default = f"None: {p['none_means']}"
        lines.append(f"    - ``{key}`` ({p['kind']}, {default!s}): {p['help']}")
    return "\n".join(lines) + "\n"
