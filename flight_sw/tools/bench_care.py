#!/usr/bin/env python3
"""Benchmark: cold and warm solves of the flight CARE solver (build/host/bin/care) against scipy, one run.

Problems, all n = 12: the flight SDRE's own matrices (care --sdre-problem) and seeded random
well-scaled 12-state, 6-input problems. For each, ROUNDS rounds alternate scipy and the tool; each
round times REPEAT solves of each. scipy.linalg.solve_continuous_are runs single-threaded
(OPENBLAS_NUM_THREADS=1, its fastest setting on a shared machine). Reported: per-solve median and
mean, wall clock and CPU time (CPU time is immune to preemption on a loaded machine), medians over
rounds, and the scipy/flight ratios. Not a test: it prints a table and a JSON line.

    .venv/bin/python flight_sw/tools/bench_care.py [--repeat 300] [--rounds 3] [--random 2]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads OpenBLAS
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sl  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CARE = ROOT / "build" / "host" / "bin" / "care"


def random_problem(seed: int, n: int = 12, m: int = 6) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((n, n))
    s = rng.standard_normal((m, m))
    return {"A": a.tolist(), "B": b.tolist(), "Q": (c.T @ c / n + 1e-3 * np.eye(n)).tolist(),
            "R": (s @ s.T + 0.5 * np.eye(m)).tolist()}


def scipy_times(p: dict[str, Any], repeat: int) -> dict[str, float]:
    a, b, q, r = (np.array(p[k]) for k in ("A", "B", "Q", "R"))
    wall, cpu = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        sl.solve_continuous_are(a, b, q, r)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"median": statistics.median(wall) * 1e6, "mean": statistics.mean(wall) * 1e6,
            "cpu_median": statistics.median(cpu) * 1e6, "cpu_mean": statistics.mean(cpu) * 1e6}


def care_times(path: Path, repeat: int) -> dict[str, float]:
    out = json.loads(subprocess.run([str(CARE), "--json", str(path), "--repeat", str(repeat)],
                                    capture_output=True, text=True, check=True).stdout)
    if out["status"] != "converged" or out["repeat_failures"] != 0:
        raise RuntimeError(f"care did not converge: {out['status']}")
    return {"median": out["solve_us_cold_median"], "mean": out["solve_us_cold"],
            "cpu_median": out["solve_us_cold_cpu_median"], "cpu_mean": out["solve_us_cold_cpu"],
            "warm_median": out["solve_us_warm_median"], "iterations_cold": out["iterations_cold_mean"],
            "sign_steps": float(out["sign_steps"])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--random", type=int, default=2, help="number of seeded random 12-state problems")
    args = ap.parse_args()
    subprocess.run(["make", "-s", "build/host/bin/care"], cwd=ROOT, check=True)
    problems = {"sdre": json.loads(subprocess.run([str(CARE), "--sdre-problem"], capture_output=True, text=True,
                                                  check=True).stdout)}
    for seed in range(args.random):
        problems[f"random{seed}"] = random_problem(seed)
    summary: dict[str, Any] = {"load_average": os.getloadavg()}
    print(f"cold CARE solves, n = 12, {args.rounds} rounds x {args.repeat}, load average "
          f"{summary['load_average'][0]:.1f}; us per solve (medians over rounds)")
    print(f"{'problem':9s} {'':6s} {'median':>9s} {'mean':>9s} {'cpu med':>9s} {'cpu mean':>9s}")
    with tempfile.TemporaryDirectory() as d:
        for name, p in problems.items():
            path = Path(d) / f"{name}.json"
            path.write_text(json.dumps(p))
            sc_rounds, fl_rounds = [], []
            for _ in range(args.rounds):
                sc_rounds.append(scipy_times(p, args.repeat))
                fl_rounds.append(care_times(path, args.repeat))
            sc = {k: statistics.median(r[k] for r in sc_rounds) for k in sc_rounds[0]}
            fl = {k: statistics.median(r[k] for r in fl_rounds) for k in fl_rounds[0]}
            ratio = {k: sc[k] / fl[k] for k in ("median", "mean", "cpu_median", "cpu_mean")}
            for label, row in (("scipy", sc), ("flight", fl), ("ratio", ratio)):
                fmt = "{:9.2f}" if label == "ratio" else "{:9.1f}"
                print(f"{name:9s} {label:6s} " + " ".join(fmt.format(row[k]) for k in
                                                       ("median", "mean", "cpu_median", "cpu_mean")))
            print(f"{name:9s} flight: {fl['sign_steps']:.0f} sign steps, {fl['iterations_cold']:.1f} Newton steps "
                  f"cold; warm (1e-4 perturbation) median {fl['warm_median']:.1f} us")
            summary[name] = {"scipy": sc, "flight": fl, "ratio": ratio}
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
