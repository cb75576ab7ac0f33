"""``python -m quadseek.ray experiment-ued``: the runs of ``quadseek experiment ued`` (one
per method, agent and seed) as Ray tasks on whatever cluster ``ray.init(address=…)``
reaches. No filesystem is shared: each task trains and evaluates its run in a temporary
folder on its node and returns the run's files, which the driver writes into ``--out``;
then ``quadseek experiment ued --resume`` on the driver finds every run finished and
evaluated and writes the same ``report.md`` as one ``experiment ued`` would. A task lost
with its node is retried elsewhere (``--retries``)."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import quadseek
from quadseek import _native
from quadseek.ray._cluster import claim_out, connect, write_atomic

# The folders of an experiment that hold a run's files, each in a subfolder named for the
# run (or for the run and a suffix: `-selected`, `-antagonist`).
RUN_FOLDERS = ("runs", "eval", "suite", "suite_sampled", "held_out", "cvar", "conditions")


def add_parser(commands: Any) -> None:
    p = commands.add_parser(
        "experiment-ued",
        help="quadseek experiment ued, one Ray task per run",
        description=__doc__,
        epilog="Every other flag is quadseek experiment ued's (--scale, --methods, --agents, "
        "--levels-per-cell, --suite-sampled, --dynamics, --design-conditions, --cvar, "
        "--conditions-grid, …), given to every task and to the report.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,
    )
    p.add_argument("--out", type=Path, required=True, help="the experiment folder (new or empty)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per method and agent")
    p.add_argument("--address", help="the cluster to join (auto: the one ray start made here)")
    p.add_argument("--resume", action="store_true", help="keep the runs --out already holds")
    p.add_argument("--retries", type=int, default=3, help="tries of a task whose node died")
    p.add_argument("--cpus-per-run", type=int, default=1, help="CPUs each task asks Ray for")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, rest: list[str]) -> int:
    import ray

    experiment = ["--seeds", str(args.seeds), *rest]
    if "--threads" not in rest:
        experiment += ["--threads", str(args.cpus_per_run)]
    out = args.out.resolve()
    # The flags are checked (and the runs named) before anything starts.
    names = _native.ued_run_names(["--out", str(out), *experiment])
    claim_out(out, args.resume)
    todo = [n for n in names if not (out / "eval" / n / "results.json").exists()]
    connect(args.address)
    task = ray.remote(train_run).options(num_cpus=args.cpus_per_run, max_retries=args.retries)
    pending = {task.remote(experiment, name): name for name in todo}
    print(f"{len(todo)} of {len(names)} runs to train on {len(ray.nodes())} nodes", flush=True)
    while pending:
        [ready], _ = ray.wait(list(pending), num_returns=1)
        name = pending.pop(ready)
        result = ray.get(ready)
        for relative, data in result["files"].items():
            write_atomic(out / relative, data)
        print(f"{name}: done on node {result['node']} ({len(pending)} to go)", flush=True)
    quadseek.cli(["experiment", "ued", "--out", str(out), "--resume", *experiment])
    return 0


def train_run(experiment: list[str], name: str) -> dict[str, Any]:
    """A Ray task: trains and evaluates run ``name`` of the experiment in a temporary
    folder, and returns its files (relative path → bytes) and the node that ran it."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    print(f"{name}: started on node {node}", flush=True)
    with tempfile.TemporaryDirectory(prefix="quadseek-ray-") as tmp:
        out = Path(tmp) / "experiment"
        quadseek.cli(["experiment", "ued", "--out", str(out), *experiment, "--only", name])
        files = {}
        for folder in RUN_FOLDERS:
            base = out / folder
            if not base.is_dir():
                continue
            for run_dir in base.iterdir():
                if run_dir.name == name or run_dir.name.startswith(name + "-"):
                    for path in run_dir.rglob("*"):
                        if path.is_file() and not path.name.startswith(".quadseek"):
                            files[str(path.relative_to(out))] = path.read_bytes()
    return {"node": node, "files": files}
