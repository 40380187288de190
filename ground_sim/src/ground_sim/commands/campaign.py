"""``ground-sim campaign``: a Monte Carlo campaign of dispersed SIL runs on Dask."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ground_sim.validate import ConfigError


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("campaign", help="run a Monte Carlo campaign (dispersed SIL runs on Dask)",
                       description="Run every missing run of a campaign spec into DIR/runs/NNNNN, then write "
                                   "DIR/results.parquet, results.csv, campaign.json and report/index.html.")
    p.add_argument("spec", help="packaged campaign name (ground_sim/campaigns/) or a spec YAML path")
    p.add_argument("--out", required=True, type=Path, help="campaign directory (a rerun skips complete runs)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster worker processes, one thread each (default: the number of cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="an existing Dask scheduler, e.g. tcp://HOST:8786 (workers must see --out)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from ground_sim import campaign

    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    try:
        if workers <= 0:
            raise ConfigError("--workers", f"expected an integer >= 1, got {workers}")
        if args.scheduler is not None and args.workers is not None:
            raise ConfigError("--workers", "applies to the LocalCluster only, not with --scheduler")
        plan = campaign.prepare(args.spec, args.out)
        return campaign.run(plan, workers, args.scheduler, progress=not args.no_progress)
    except ConfigError as exc:
        print(f"ground-sim campaign: {exc}", file=sys.stderr)
        return 2
