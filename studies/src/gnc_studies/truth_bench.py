"""Truth-propagation throughput benchmark: HP3 -> HP4 leg at a 2 Hz control rate.

    gnc-studies truth-bench [--cycles N] [--ideal] [--repeat R]

Starts the chaser at HP3 (100 m on V-bar, [B21] §7) with the target at mean
anomaly 113° + the 60 h HP0->HP3 transfer, and steps the truth with a PWM
command every 0.5 s (a fixed, representative pattern: four thrusters with
different on-times each cycle, so every cycle has several breakpoints), taking a
snapshot after each step as the HIL driver does. Prints cycles per wall second
and per CPU second of this process (on a shared machine the CPU figure is the
steadier one), the median over R repeats. A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ground_sim.vehicle.config import load_vehicle_doc
from ground_sim.vehicle.truth import Truth, truth_config_from_mapping

PERIOD_S = 0.5


def run(cycles: int, ideal: bool) -> tuple[float, float, float]:
    """(wall s, CPU s, segments per cycle) for ``cycles`` control periods from a fresh Truth."""
    ma = 113.0 + 60.0 * 3600.0 / (6.562 * 86400.0) * 360.0
    cfg = truth_config_from_mapping(load_vehicle_doc(), {
        "target": {"mean_anomaly_deg": ma % 360.0},
        "chaser": {"rho_m": [-100.0, 0.0, 0.0]},
        "thrusters": {"ideal": ideal},
    })
    truth = Truth(cfg, seed=1)
    rng = np.random.default_rng(2)
    segs = 0
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(cycles):
        on = np.zeros(16)
        idx = rng.choice(16, size=4, replace=False)
        on[idx] = rng.uniform(0.012, 0.08, size=4)
        segs += truth.step(on, PERIOD_S).segments
        truth.snapshot()
    return time.perf_counter() - w0, time.process_time() - c0, segs / cycles


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=400)
    ap.add_argument("--ideal", action="store_true")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    runs = [run(args.cycles, args.ideal) for _ in range(max(args.repeat, 1))]
    wall = statistics.median(r[0] for r in runs)
    cpu = statistics.median(r[1] for r in runs)
    rate, cpu_rate = args.cycles / wall, args.cycles / cpu
    leg_cycles = 6 * 3600 / PERIOD_S
    print(f"cycles: {args.cycles}, wall: {wall:.2f} s, {rate:.1f} cycles/s, {cpu_rate:.1f} cycles/CPU-s, "
          f"{runs[0][2]:.1f} segments/cycle, ideal={args.ideal}, median of {len(runs)}")
    print(f"HP3->HP4 (6 h, {leg_cycles:.0f} cycles at 2 Hz): about {leg_cycles / rate / 60:.1f} min of truth "
          f"propagation, {rate * PERIOD_S:.1f}x real time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
