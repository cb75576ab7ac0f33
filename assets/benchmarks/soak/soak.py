#!/usr/bin/env python3
"""Kill quadseek at random moments, as a user's crashes and Ctrl-Cs would, resume it each
time, and check that the run ends bit for bit where an uninterrupted one does.

    python3 assets/benchmarks/soak/soak.py --bin target/release/quadseek --kills 50 --out DIR

Two runs are soaked: `train` (A2C at env 1.1) and `ued` (PLR⊥). Each is trained once
straight, then again from scratch with a kill (SIGKILL, or SIGINT, which checkpoints first)
at a random moment of every session until it finishes; the rows of `metrics.csv` (without
the wall-clock columns) and `policy.safetensors` are compared, then the two policies are
evaluated on a small grid and their `results.json` compared. Exits 1 on any difference.
"""

import argparse
import csv
import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

TIMING = {"steps_per_s", "elapsed_s", "wall_s"}

RUNS = {
    "train": {
        "start": ["train", "--algo", "a2c", "--env", "1.1", "--eval-episodes", "0"],
        "resume": ["train", "--eval-episodes", "0"],
        "steps": "3000000",
    },
    "ued": {
        "start": ["ued", "--method", "plr", "--envs", "16", "--buffer-size", "64"],
        "resume": ["ued"],
        "steps": "400000",
    },
}


def rows(run: Path):
    with open(run / "metrics.csv", newline="") as f:
        return [
            {k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)
        ]


def finished(run: Path, steps: int) -> bool:
    try:
        last = rows(run)[-1]
    except (FileNotFoundError, IndexError):
        return False
    return int(last["env_steps"]) >= steps


def soak(binary: str, name: str, spec: dict, out: Path, kills: int, rng: random.Random):
    steps = ["--env-steps", spec["steps"]]
    straight = out / f"{name}-straight"
    started = time.monotonic()
    subprocess.run([binary, *spec["start"], *steps, "--out", str(straight)], check=True,
                   stdout=subprocess.DEVNULL)
    whole = time.monotonic() - started
    started = time.monotonic()
    subprocess.run([binary, *spec["resume"], "--resume", str(straight), *steps], check=True,
                   stdout=subprocess.DEVNULL)
    startup = time.monotonic() - started  # resuming a finished run: loading, no training

    killed = out / f"{name}-killed"
    subprocess.run([binary, *spec["start"], "--env-steps", "1", "--out", str(killed)],
                   check=True, stdout=subprocess.DEVNULL)
    done = {"SIGKILL": 0, "SIGINT": 0}
    sessions = 0
    while not finished(killed, int(spec["steps"])):
        sessions += 1
        child = subprocess.Popen([binary, *spec["resume"], "--resume", str(killed), *steps],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        if sum(done.values()) < kills:
            # On average a session trains 1/kills of the run before it is killed.
            time.sleep(startup + rng.uniform(0.0, 2.0) * whole / kills)
            if child.poll() is None:
                how = rng.choice(["SIGKILL", "SIGINT"])
                child.send_signal(getattr(signal, how))
                done[how] += 1
        _, err = child.communicate()
        if child.returncode not in (0, 130, -9):
            sys.exit(f"{name}: session {sessions} failed ({child.returncode}): {err.decode()}")
    same_rows = rows(killed) == rows(straight)
    same_policy = (killed / "policy.safetensors").read_bytes() == \
        (straight / "policy.safetensors").read_bytes()
    results = []
    for run in (straight, killed):
        evaluation = out / f"{run.name}-eval"
        subprocess.run([binary, "eval", "--policy", str(run), "--levels-per-cell", "5",
                        "--out", str(evaluation)], check=True, stdout=subprocess.DEVNULL)
        results.append(json.loads((evaluation / "results.json").read_text())["cells"])
    return {
        "run": name,
        "sessions": sessions,
        "kills": done,
        "rows": len(rows(killed)),
        "same_rows": same_rows,
        "same_policy": same_policy,
        "same_eval": results[0] == results[1],
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin", required=True)
    parser.add_argument("--kills", type=int, default=50, help="kills per run")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=False)
    rng = random.Random(args.seed)
    reports = [soak(args.bin, name, spec, args.out, args.kills, rng)
               for name, spec in RUNS.items()]
    print(json.dumps(reports, indent=1))
    ok = all(r["same_rows"] and r["same_policy"] and r["same_eval"] for r in reports)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
