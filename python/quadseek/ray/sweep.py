"""``python -m quadseek.ray sweep``: a Ray Tune search over ``quadseek train`` flags.

Each trial is one Rust training run on its node, reporting every update's metrics (the
columns of ``metrics.csv``). It trains in ``--chunks`` equal parts of ``--env-steps``
(resuming its own checkpoint, bit-identical to one run), and after each part flies the
thesis grid greedily and reports ``grid_success_factor``, on which ASHA (``--asha``) stops
the weaker trials at every rung. A trial is reproducible from its flags, so the sweep keeps
no weights: ``best.json`` holds the command that trains the best trial again, and
``trials.csv`` every trial's flags and results."""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import quadseek
from quadseek import QuadseekError, _native
from quadseek.ray._cluster import claim_out, connect, write_atomic

METRIC = "grid_success_factor"


def add_parser(commands: Any) -> None:
    p = commands.add_parser(
        "sweep",
        help="a Ray Tune search over quadseek train flags",
        description=__doc__,
        epilog="Every other flag is quadseek train's (--env, --algo, --envs, --seed, …), the "
        "same for every trial; --env-steps is each trial's whole budget. Searched flags "
        "are named as on the command line without the dashes (lr, gamma, entropy_coef).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,
    )
    p.add_argument("--out", type=Path, required=True, help="the sweep's folder (new or empty)")
    p.add_argument("--grid", action="append", default=[], metavar="FLAG=V1,V2,…",
                   help="every one of these values (repeat for more flags)")
    p.add_argument("--choice", action="append", default=[], metavar="FLAG=V1,V2,…",
                   help="one of these values, drawn per trial")
    p.add_argument("--uniform", action="append", default=[], metavar="FLAG=LOW:HIGH")
    p.add_argument("--loguniform", action="append", default=[], metavar="FLAG=LOW:HIGH")
    p.add_argument("--samples", type=int, default=1,
                   help="trials per grid point, each with its own draws (default 1)")
    p.add_argument("--chunks", type=int, default=4, help="evaluations per trial (default 4)")
    p.add_argument("--levels-per-cell", type=int, default=10,
                   help="grid levels per cell of each evaluation (default 10)")
    p.add_argument("--asha", action="store_true", help="stop weak trials early (ASHA)")
    p.add_argument("--reduction-factor", type=int, default=2, help="ASHA's (default 2)")
    p.add_argument("--search-seed", type=int, default=0, help="seeds the random draws")
    p.add_argument("--cpus-per-trial", type=int, default=1)
    p.add_argument("--address", help="the cluster to join (auto: the one ray start made here)")
    p.set_defaults(run=run)


def _assignment(text: str, option: str) -> tuple[str, str]:
    name, sep, values = text.partition("=")
    if not sep or not name or not values:
        raise QuadseekError(f"{option} {text!r}: expected FLAG=VALUES, such as lr=0.0003,0.001")
    return name.replace("-", "_"), values


def _number(text: str, option: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise QuadseekError(f"{option}: {text!r} is not a number") from None


def search_space(args: argparse.Namespace) -> dict[str, Any]:
    """The Tune search space of the --grid, --choice, --uniform and --loguniform flags."""
    from ray import tune

    space: dict[str, Any] = {}
    for text in args.grid:
        name, values = _assignment(text, "--grid")
        space[name] = tune.grid_search(values.split(","))
    for text in args.choice:
        name, values = _assignment(text, "--choice")
        space[name] = tune.choice(values.split(","))
    for option, draw in (("--uniform", tune.uniform), ("--loguniform", tune.loguniform)):
        for text in getattr(args, option[2:]):
            name, values = _assignment(text, option)
            low, sep, high = values.partition(":")
            if not sep:
                raise QuadseekError(f"{option} {text!r}: expected FLAG=LOW:HIGH")
            space[name] = draw(_number(low, option), _number(high, option))
    if not space:
        raise QuadseekError("nothing to search: give --grid, --choice, --uniform or --loguniform")
    return space


def _budget(rest: list[str]) -> tuple[int, list[str]]:
    """The --env-steps of the training flags, and the flags without it."""
    fixed, steps = [], None
    it = iter(rest)
    for arg in it:
        if arg == "--env-steps":
            steps = next(it, None)
        elif arg.startswith("--env-steps="):
            steps = arg.partition("=")[2]
        else:
            fixed.append(arg)
    if steps is None or not steps.isdigit() or int(steps) == 0:
        raise QuadseekError("--env-steps: every trial needs a budget in env steps, such as --env-steps 200000")
    return int(steps), fixed


def trial(config: dict[str, Any], fixed: list[str], total: int, chunks: int, levels_per_cell: int) -> None:
    """A Tune trial: ``quadseek train`` in ``chunks`` parts, reporting every update and,
    after each part, the grid's greedy success factor."""
    import ray
    from ray import tune

    node = ray.get_runtime_context().get_node_id()
    scratch = Path(tempfile.mkdtemp(prefix="quadseek-trial-"))
    run_dir = scratch / "run"
    flags = [*fixed, *quadseek.flags_to_args(config)]
    try:
        for chunk in range(1, chunks + 1):
            steps = total * chunk // chunks
            where = ["--out", str(run_dir), *flags] if chunk == 1 else ["--resume", str(run_dir)]
            args = ["train", *where, "--env-steps", str(steps), "--eval-episodes", "0"]
            _native.run(args, lambda row: tune.report({**json.loads(row), "chunk": chunk}))
            results = quadseek.evaluate(run_dir, levels_per_cell=levels_per_cell)
            tune.report(
                {"env_steps": steps, METRIC: results["mean_success_factor"], "chunk": chunk, "node": node}
            )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def run(args: argparse.Namespace, rest: list[str]) -> int:
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.basic_variant import BasicVariantGenerator

    total, fixed = _budget(rest)
    if args.chunks < 1 or total < args.chunks:
        raise QuadseekError("--chunks must be at least 1 and at most --env-steps")
    space = search_space(args)
    # The fixed flags are checked once, before any trial starts.
    _native.check_args(["train", *fixed, "--env-steps", str(total), "--out", "trial"])
    out = args.out.resolve()
    claim_out(out, resume=False)
    connect(args.address)
    # The per-update reports carry training metrics only; the grid's success factor comes
    # after each chunk, and ASHA (which skips results without it) decides on those.
    os.environ.setdefault("TUNE_DISABLE_STRICT_METRIC_CHECKING", "1")
    scheduler = None
    if args.asha:
        scheduler = ASHAScheduler(
            time_attr="env_steps",
            max_t=total,
            grace_period=max(1, total // args.chunks),
            reduction_factor=args.reduction_factor,
        )
    trainable = tune.with_resources(
        tune.with_parameters(trial, fixed=fixed, total=total, chunks=args.chunks,
                             levels_per_cell=args.levels_per_cell),
        {"cpu": args.cpus_per_trial},
    )
    tuner = tune.Tuner(
        trainable,
        param_space=space,
        tune_config=tune.TuneConfig(
            metric=METRIC,
            mode="max",
            scheduler=scheduler,
            num_samples=args.samples,
            search_alg=BasicVariantGenerator(random_state=args.search_seed),
        ),
        run_config=tune.RunConfig(name="tune", storage_path=str(out), verbose=1),
    )
    results = tuner.fit()
    rows = []
    for result in results:
        frame = result.metrics_dataframe
        graded = frame[frame[METRIC].notna()] if frame is not None and METRIC in frame else None
        last = graded.iloc[-1] if graded is not None and len(graded) else None
        rows.append({
            **{k: result.config[k] for k in sorted(space)},
            METRIC: None if last is None else float(last[METRIC]),
            "env_steps": None if last is None else int(last["env_steps"]),
            "node": None if last is None else last["node"],
            "error": "" if result.error is None else str(result.error).splitlines()[0],
        })
    write_atomic(out / "trials.csv", _csv(rows))
    finished = [r for r in rows if r[METRIC] is not None]
    if not finished:
        raise QuadseekError(f"no trial finished a chunk: see {out / 'tune'}")
    best = max(finished, key=lambda r: (r["env_steps"], r[METRIC]))
    flags = {k: best[k] for k in sorted(space)}
    command = ["quadseek", "train", *fixed, *quadseek.flags_to_args(flags), "--env-steps", str(total)]
    summary = {"flags": flags, METRIC: best[METRIC], "env_steps": best["env_steps"],
               "command": " ".join(command) + " --out best"}
    write_atomic(out / "best.json", (json.dumps(summary, indent=2) + "\n").encode())
    print(f"{len(rows)} trials; best {flags}: grid success factor {best[METRIC]:.3f}", flush=True)
    print(f"wrote {out / 'trials.csv'} and {out / 'best.json'}", flush=True)
    return 0


def _csv(rows: list[dict[str, Any]]) -> bytes:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return text.getvalue().encode()
