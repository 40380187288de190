#!/usr/bin/env python3
"""Benchmark: the flight CARE solver (build/host/bin/care) against scipy, side by side, one run.

The problem is the flight SDRE's own 12-state matrices (care --sdre-problem). For each backend
(KLU, dense) and factor policy (reuse on, i.e. the flight default; reuse off, i.e. classic
Newton–Kleinman with a refactor every step) the tool is run ROUNDS times with --repeat N; the
figures are medians over rounds of the tool's per-solve medians. scipy.linalg.solve_continuous_are
is timed on the same matrices in the same run. Not a test: it prints a table and a JSON line.

    .venv/bin/python flight_sw/tools/bench_care.py [--repeat 500] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sl

ROOT = Path(__file__).resolve().parents[2]
CARE = ROOT / "build" / "host" / "bin" / "care"


def scipy_median_us(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sl.solve_continuous_are(a, b, q, r)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def care_run(path: Path, repeat: int, backend: str, reuse: bool) -> dict[str, float]:
    args = [str(CARE), "--json", str(path), "--repeat", str(repeat), "--backend", backend]
    if not reuse:
        args.append("--no-reuse")
    out = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    if out["status"] != "converged" or out["repeat_failures"] != 0:
        raise RuntimeError(f"care did not converge: {out['status']}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    subprocess.run(["make", "-s", "build/host/bin/care"], cwd=ROOT, check=True)
    problem = json.loads(subprocess.run([str(CARE), "--sdre-problem"], capture_output=True, text=True,
                                        check=True).stdout)
    a, b, q, r = (np.array(problem[k]) for k in ("A", "B", "Q", "R"))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "sdre.json"
        path.write_text(json.dumps(problem))
        rows = {}
        scipy_us = []
        for _ in range(args.rounds):
            scipy_us.append(scipy_median_us(a, b, q, r, args.repeat))
            for backend in ("klu", "dense"):
                for reuse in (True, False):
                    key = f"{backend}{'' if reuse else '-noreuse'}"
                    rows.setdefault(key, []).append(care_run(path, args.repeat, backend, reuse))
    sc = statistics.median(scipy_us)
    print(f"12-state SDRE CARE, {args.rounds} rounds x {args.repeat} solves, medians")
    print(f"scipy.linalg.solve_continuous_are: {sc:9.1f} us")
    summary: dict[str, object] = {"scipy_us": sc}
    for key, outs in rows.items():
        cold = statistics.median(o["solve_us_cold_median"] for o in outs)
        warm = statistics.median(o["solve_us_warm_median"] for o in outs)
        it_c = outs[0]["iterations_cold_mean"]
        it_w = statistics.median(o["iterations_warm_mean"] for o in outs)
        print(f"{key:14s} cold {cold:9.1f} us ({it_c:4.1f} it)  warm {warm:8.1f} us ({it_w:4.2f} it)"
              f"  scipy/warm {sc / warm:6.1f}x  scipy/cold {sc / cold:5.2f}x")
        summary[key] = {"cold_us": cold, "warm_us": warm, "iterations_cold": it_c, "iterations_warm": it_w,
                        "speedup_warm": sc / warm}
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
