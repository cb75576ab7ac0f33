"""quadseek from Python: the 2D quadrotor target-seeking sandbox as Gymnasium envs, with its
levels, trained policies, evaluation, training and experiments.

>>> import gymnasium, quadseek
>>> env = gymnasium.make("quadseek/Seek-v0", env="2.2")
>>> obs, info = env.reset(seed=0)
>>> vec = quadseek.VectorEnv(256, env="2.2", seed=0)

Everything runs in Rust (the same code as the ``quadseek`` command line); long calls
release the GIL. Errors are :class:`QuadseekError` with the command line's message.
"""

import os as _os

# candle's kernels re-read /proc/cpuinfo on every product unless these are set, and one
# thread is faster for these small networks (the binary sets the same defaults).
for _var in ("RAYON_NUM_THREADS", "CANDLE_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

import gymnasium as _gymnasium

from quadseek._native import HAS_RENDERER, QuadseekError, derive_seed, sim_params
from quadseek.commands import cli, evaluate, experiment_ued, flags_to_args, train
from quadseek.env import Env
from quadseek.levels import Level, load_level
from quadseek.policies import Policy, load_policy
from quadseek.vector import VectorEnv

ENV_ID = "quadseek/Seek-v0"

if ENV_ID not in _gymnasium.registry:
    _gymnasium.register(
        id=ENV_ID,
        entry_point="quadseek.env:Env",
        vector_entry_point="quadseek.vector:VectorEnv",
    )

__all__ = [
    "ENV_ID",
    "HAS_RENDERER",
    "Env",
    "Level",
    "Policy",
    "QuadseekError",
    "VectorEnv",
    "cli",
    "derive_seed",
    "evaluate",
    "experiment_ued",
    "flags_to_args",
    "load_level",
    "load_policy",
    "sim_params",
    "train",
]
