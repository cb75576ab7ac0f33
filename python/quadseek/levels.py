"""Level files: ``quadseek.load_level(path)``, validated, with the A* feasibility check."""

from __future__ import annotations

import os

from quadseek._native import Level


def load_level(path: str | os.PathLike[str], object_size: float = 32.0) -> Level:
    """The level file at ``path``; a bad field is a ``QuadseekError`` naming it."""
    return Level.load(os.fspath(path), object_size)


__all__ = ["Level", "load_level"]
