"""What both env classes take: the command line's simulation flags, a config dict, a level."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np
from gymnasium import spaces

from quadseek.commands import flags_to_args


def native_arguments(
    env: str, config: dict[str, Any] | None, level: str | os.PathLike[str] | None, flags: dict[str, Any]
) -> tuple[list[str], str | None, str | None]:
    """The native constructors' (flags, config JSON, level path)."""
    args = [f"--env={env}", *flags_to_args(flags)]
    config_json = None if config is None else json.dumps(config)
    return args, config_json, None if level is None else os.fspath(level)


def observation_space(bounds: list[tuple[float, float]]) -> spaces.Box:
    """The observation's Box, from each entry's least and greatest value."""
    low = np.array([b[0] for b in bounds], dtype=np.float32)
    high = np.array([b[1] for b in bounds], dtype=np.float32)
    return spaces.Box(low=low, high=high, dtype=np.float32)
