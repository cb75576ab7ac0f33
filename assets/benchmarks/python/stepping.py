"""Python-driven stepping against the Rust loop, in one process, rounds alternated:

    python assets/benchmarks/python/stepping.py [--rounds 5]

- `bench sim`: `quadseek bench sim --envs 256` run in-process (random actions drawn in Rust);
- `VectorEnv`: `quadseek.VectorEnv(256)` stepped from Python with random numpy actions,
  drawn 1,024 steps at a time (as a rollout's actions arrive in a batch);
- `VectorEnv, per-step draw`: the same with one `rng.integers` call a step (that call
  alone costs about a quarter of a 256-env step);
- `VectorEnv, drawn beforehand`: every action of the round drawn before the clock starts,
  so the loop times the binding alone;
- `SyncVectorEnv`: `gymnasium.vector.SyncVectorEnv` over 256 `quadseek/Seek-v0` envs.

Prints each round's steps/s, then the medians, their ratios and the median of each round's
own ratio (the two loops of a round run back to back, so load that drifts between rounds
cancels out; BENCHMARKS.md records them).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import tempfile
import time

import gymnasium
import numpy as np

import quadseek


def bench_sim(envs: int, steps: int) -> float:
    """`quadseek bench sim`'s steps/s, read from what it prints to file descriptor 1."""
    with tempfile.TemporaryFile(mode="w+") as captured:
        saved = os.dup(1)
        os.dup2(captured.fileno(), 1)
        try:
            quadseek.cli(["bench", "sim", "--envs", str(envs), "--steps", str(steps)])
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        captured.seek(0)
        return float(re.search(r"steps_per_s: ([0-9.]+)", captured.read()).group(1))


def vector_env(envs: int, steps: int, draw: str) -> float:
    vec = quadseek.VectorEnv(envs, env="2.2", seed=0)
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    batch = 1024
    drawn = rng.integers(0, 12, size=(steps // envs, envs)) if draw == "beforehand" else None
    start = time.perf_counter()
    for t in range(steps // envs):
        if drawn is not None:
            vec.step(drawn[t])
            continue
        if draw == "per step":
            vec.step(rng.integers(0, 12, size=envs))
            continue
        if t % batch == 0:
            actions = rng.integers(0, 12, size=(batch, envs))
        vec.step(actions[t % batch])
    return (steps // envs) * envs / (time.perf_counter() - start)


def sync_vector_env(envs: int, steps: int) -> float:
    vec = gymnasium.vector.SyncVectorEnv(
        [lambda: gymnasium.make("quadseek/Seek-v0", env="2.2") for _ in range(envs)],
        autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP,
    )
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // envs):
        vec.step(rng.integers(0, 12, size=envs))
    return (steps // envs) * envs / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--steps", type=int, default=2_000_000, help="per round of the fast loops")
    p.add_argument("--sync-steps", type=int, default=50_000, help="per round of SyncVectorEnv")
    args = p.parse_args()
    rates: dict[str, list[float]] = {
        "bench sim": [],
        "VectorEnv": [],
        "VectorEnv, per-step draw": [],
        "VectorEnv, drawn beforehand": [],
        "SyncVectorEnv": [],
    }
    for round in range(args.rounds):
        rates["bench sim"].append(bench_sim(args.envs, args.steps))
        rates["VectorEnv"].append(vector_env(args.envs, args.steps, "batched"))
        rates["VectorEnv, per-step draw"].append(vector_env(args.envs, args.steps, "per step"))
        rates["VectorEnv, drawn beforehand"].append(vector_env(args.envs, args.steps, "beforehand"))
        rates["SyncVectorEnv"].append(sync_vector_env(args.envs, args.sync_steps))
        print(f"round {round}: " + ", ".join(f"{k} {v[-1]:,.0f}" for k, v in rates.items()), flush=True)
    medians = {k: statistics.median(v) for k, v in rates.items()}
    for k, v in medians.items():
        print(f"median {k}: {v:,.0f} steps/s")
    print(f"VectorEnv / bench sim: {medians['VectorEnv'] / medians['bench sim']:.2f}")
    for variant in ("VectorEnv, per-step draw", "VectorEnv, drawn beforehand"):
        print(f"{variant} / bench sim: {medians[variant] / medians['bench sim']:.2f}")
    print(f"VectorEnv / SyncVectorEnv: {medians['VectorEnv'] / medians['SyncVectorEnv']:.1f}")
    paired = [v / b for v, b in zip(rates["VectorEnv"], rates["bench sim"])]
    print(f"median of the rounds' VectorEnv / bench sim: {statistics.median(paired):.2f}")


if __name__ == "__main__":
    main()
