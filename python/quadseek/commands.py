"""The command line from Python: ``train(**flags)``, ``evaluate(...)``,
``experiment_ued(**flags)`` and ``cli([...])``, each run in-process by the same Rust code as
the ``quadseek`` binary, with the GIL released."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from quadseek import _native


def flags_to_args(flags: dict[str, Any]) -> list[str]:
    """Keyword flags as command-line arguments: ``env_steps=1000`` is ``--env-steps=1000``,
    ``True`` a bare flag, ``False`` and ``None`` left out, a list comma-separated."""
    args: list[str] = []
    for key, value in flags.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif isinstance(value, (list, tuple)):
            args.append(f"{flag}={','.join(str(v) for v in value)}")
        else:
            # `--flag=value`, so that a negative number is not read as a flag.
            text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
            args.append(f"{flag}={text}")
    return args


def cli(args: Sequence[str]) -> int:
    """Runs ``quadseek ARGS…`` and returns its exit code (errors raise ``QuadseekError``)."""
    return _native.run([os.fspath(a) if isinstance(a, os.PathLike) else str(a) for a in args])


def train(
    *, on_update: Callable[[dict[str, Any]], Any] | None = None, **flags: Any
) -> dict[str, Any] | None:
    """``quadseek train`` with these flags (``out=``, ``algo=``, ``env_steps=``, ``resume=``,
    …); ``on_update`` gets every update's metrics row (the columns of ``metrics.csv``) as a
    dict, and an exception it raises stops the run, checkpointed, and is raised here.
    Returns the last row, or ``None`` when the budget was already spent."""
    last: dict[str, Any] | None = None

    def observe(row_json: str) -> None:
        nonlocal last
        last = json.loads(row_json)
        if on_update is not None:
            on_update(last)

    _native.run(["train", *flags_to_args(flags)], observe)
    return last


def evaluate(
    policy: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    **flags: Any,
) -> dict[str, Any]:
    """``quadseek eval --policy POLICY`` (a run folder, ``"oracle"`` or ``"planner"``) on the
    thesis grid or, with ``levels=``, on level files; returns the dict of its
    ``results.json``. Without ``out`` the results folder is a temporary one, removed
    afterwards."""
    if out is not None:
        return _evaluate_into(policy, Path(out), flags)
    with tempfile.TemporaryDirectory(prefix="quadseek-eval-") as tmp:
        return _evaluate_into(policy, Path(tmp) / "eval", flags)


def _evaluate_into(policy: str | os.PathLike[str], out: Path, flags: dict[str, Any]) -> dict[str, Any]:
    cli(["eval", "--policy", os.fspath(policy), "--out", os.fspath(out), *flags_to_args(flags)])
    return json.loads((out / "results.json").read_text())


def experiment_ued(**flags: Any) -> Path:
    """``quadseek experiment ued`` with these flags; returns the path of its ``report.md``."""
    cli(["experiment", "ued", *flags_to_args(flags)])
    return Path(flags["out"]) / "report.md"
