"""``python -m quadseek.ray sweep|experiment-ued …`` (``--help`` on each)."""

from __future__ import annotations

import argparse
import sys

from quadseek import QuadseekError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        allow_abbrev=False,
        prog="python -m quadseek.ray",
        description="quadseek's sweeps and experiments spread over a Ray cluster.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    from quadseek.ray import fanout, sweep

    sweep.add_parser(commands)
    fanout.add_parser(commands)
    args, rest = parser.parse_known_args(argv)
    # What follows `--` (or any flag this parser does not know) is quadseek's own.
    rest = [a for a in rest if a != "--"]
    try:
        return args.run(args, rest)
    except QuadseekError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
