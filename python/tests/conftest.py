"""Shared fixtures: the repository's paths, the quadseek binary, a small trained run."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

import quadseek

REPO = Path(__file__).resolve().parents[2]
LEVELS = REPO / "assets" / "levels"
HELD_OUT = REPO / "assets" / "levels_held_out"


def quadseek_binary() -> Path:
    """The command line `cargo test` built (`QUADSEEK_BIN` overrides it)."""
    if "QUADSEEK_BIN" in os.environ:
        return Path(os.environ["QUADSEEK_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        if (target / profile / "quadseek").exists():
            return target / profile / "quadseek"
    raise RuntimeError("no quadseek binary: run `cargo build` (or set QUADSEEK_BIN)")


def run_binary(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(quadseek_binary()), *args], capture_output=True, text=True, check=False)


SMALL_PPO = {"algo": "ppo", "env": "1.1", "envs": 4, "rollout_steps": 32, "env_steps": 2048,
             "eval_episodes": 0}


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny PPO run's folder."""
    out = tmp_path_factory.mktemp("runs") / "ppo"
    quadseek.train(out=out, **SMALL_PPO)
    return out


@pytest.fixture(scope="session")
def recurrent_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny recurrent PPO run's folder."""
    out = tmp_path_factory.mktemp("runs") / "gru"
    quadseek.train(out=out, recurrent="gru:8", minibatches=2, **SMALL_PPO)
    return out


@pytest.fixture(scope="session")
def continuous_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny PPO run of the quadrotor's continuous set-points."""
    out = tmp_path_factory.mktemp("runs") / "continuous"
    quadseek.train(out=out, dynamics="quadrotor", actions="continuous", **SMALL_PPO)
    return out
