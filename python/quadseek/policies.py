"""Trained policies: ``quadseek.load_policy(dir)`` and ``policy.act(obs, greedy=True)``."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from quadseek import _native


class Policy:
    """A run folder's policy (``config.json`` and ``policy.safetensors``). A recurrent one
    keeps a memory per observation row: call :meth:`begin_episode` for the rows whose
    episode starts (all of them after a reset)."""

    def __init__(self, native: _native.Policy) -> None:
        self._policy = native
        self.config: dict[str, Any] = json.loads(native.config_json())

    @property
    def observation_size(self) -> int:
        return self._policy.observation_size

    @property
    def action_count(self) -> int:
        return self._policy.action_count

    @property
    def recurrent(self) -> bool:
        return self._policy.recurrent

    @property
    def continuous(self) -> bool:
        """Whether it gives set-points (``actions="continuous"``) rather than indices."""
        return self.config["sim"]["rules"]["actions"] == "continuous"

    def act(self, obs: np.ndarray, greedy: bool = True) -> int | np.ndarray:
        """An action for one observation (an ``int``, or for continuous actions its three
        set-points), or one per row of a batch (``rows`` ints, or ``rows × 3`` set-points).
        Greedy continuous actions are the Gaussian's means, before the env's clip."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim == 1:
            action = self._policy.act(np.ascontiguousarray(obs[None, :]), greedy)[0]
            return action if self.continuous else int(action)
        if obs.ndim != 2:
            raise _native.QuadseekError(
                f"obs must be one observation or a batch of rows, got shape {obs.shape}"
            )
        return self._policy.act(np.ascontiguousarray(obs), greedy)

    def begin_episode(self, rows: int | list[int] | np.ndarray = 0) -> None:
        """The start of an episode in ``rows``: a recurrent policy forgets their memory."""
        rows = [int(rows)] if np.isscalar(rows) else [int(r) for r in np.asarray(rows).reshape(-1)]
        self._policy.begin_episode(rows)


def load_policy(dir: str | os.PathLike[str], seed: int = 0) -> Policy:
    """The policy of the run in ``dir`` (``seed`` seeds its sampled actions)."""
    return Policy(_native.Policy.load(os.fspath(dir), seed))
