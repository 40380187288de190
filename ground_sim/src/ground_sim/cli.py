"""The ``ground-sim`` console script.

Each subcommand lives in its own module under ``ground_sim.commands`` and
exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the handler. Modules are listed here once.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
from collections.abc import Sequence

from ground_sim import __version__

# Subcommand modules; each registers its own parser and options.
SUBCOMMANDS: tuple[str, ...] = (
    "propagate",
    "tables",
    "run",
    "scenarios",
    "report",
    "icd",
    "campaign",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ground-sim",
        description="HERACLES/Gateway rendezvous ground simulator, HIL/SIL driver and table generators.",
    )
    parser.add_argument("--version", action="version", version=f"ground-sim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"ground_sim.commands.{name}")  # registers one or more
        except ModuleNotFoundError as exc:
            if exc.name != f"ground_sim.commands.{name}":
                raise
            continue  # subcommand not part of this build
        module.register(sub)
    return parser


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # SIGTERM ends a run like Ctrl-C: children stopped, the unfinished run directory kept with failure.txt.
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("ground-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
