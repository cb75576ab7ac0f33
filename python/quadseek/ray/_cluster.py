"""What the sweep and the fan-out share: connecting to the cluster, claiming the output
folder, writing files atomically."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from quadseek import QuadseekError


def connect(address: str | None) -> None:
    """Joins the cluster at ``address`` (``auto``: the one ``ray start`` made on this
    machine; none: a local one just for this run)."""
    import ray

    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=True)


def claim_out(out: Path, resume: bool) -> None:
    """``out`` is created, or is empty, or (with ``resume``) is continued: a user's results
    are never overwritten."""
    if out.exists() and any(out.iterdir()) and not resume:
        raise QuadseekError(
            f"{out} is not empty: choose another --out, or continue it with --resume"
        )
    out.mkdir(parents=True, exist_ok=True)


def write_atomic(path: Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` through a temporary file renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
