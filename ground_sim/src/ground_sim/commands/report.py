"""``ground-sim report RUN_DIR``: re-render a run's plots and index.html."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ground_sim import report


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("report", help="re-render the report of a run directory")
    p.add_argument("run_dir", type=Path)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    if not (args.run_dir / "telemetry.csv").exists():
        print(f"ground-sim report: {args.run_dir}: no telemetry.csv (not a run directory)", file=sys.stderr)
        return 2
    print(report.render(args.run_dir))
    return 0
