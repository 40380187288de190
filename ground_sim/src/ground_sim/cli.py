"""The ``ground-sim`` console script.

Each subcommand lives in its own module under ``ground_sim.commands`` and
exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the handler. Modules are listed here once.

Only the module of the command given is imported (``ground-sim run`` does
not pay for the table generators' and the report's imports, ~2 s of every
campaign run); the top-level help imports them all to list them.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
from collections.abc import Sequence

from ground_sim import __version__

# Command name -> the module that registers it (a module may register several).
SUBCOMMANDS: dict[str, str] = {
    "propagate": "propagate",
    "tables": "tables",
    "run": "run",
    "scenarios": "scenarios",
    "scenario-schema": "scenarios",
    "report": "report",
    "icd": "icd",
    "campaign": "campaign",
}


def _modules_for(argv: Sequence[str]) -> list[str]:
    """The modules to import: the given command's alone, or all of them (help, no or unknown command)."""
    command = next((a for a in argv if not a.startswith("-")), None)
    if command in SUBCOMMANDS:
        return [SUBCOMMANDS[command]]
    return list(dict.fromkeys(SUBCOMMANDS.values()))


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ground-sim",
        description="HERACLES/Gateway rendezvous ground simulator, HIL/SIL driver and table generators.",
    )
    parser.add_argument("--version", action="version", version=f"ground-sim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in _modules_for(sys.argv[1:] if argv is None else argv):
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
    parser = build_parser(argv)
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
