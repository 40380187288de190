"""The per-cycle optimal allocation experiment: what the flight's look-up table costs in fuel.

The flight allocates its commanded body wrench with the look-up table (``flight_sw/src/alloc/alloc.c``).
For the "optimal" column of [B21] Table 5 this study replaces those on-times, every cycle, by the fuel-optimal
allocation LP (the L1 problem of [B21] eq 33) solved by HiGHS on the wrench the flight commanded (its
GNC_TLM_FORCE / GNC_TLM_TORQUE telemetry, 1 mN / 1 mN m resolution, docs/icd.md):

* the LP is :func:`ground_sim.tables.thruster_lut.optimal_allocation` (the same one the offline
  LUT-vs-optimal figure of docs/tables.md uses; a demand out of reach is scaled down uniformly);
* the duties become on-times exactly as the flight does it (:func:`quantise_carry` mirrors
  ``gnc_alloc_run_carry``): ticks of 0.125 ms rounded half away from zero, the flight's minimum
  on-time (read from the node, 10 ms), the per-thruster error feedback of sub-minimum pulses, and
  at most one period;
* the layout is the vehicle file's, the one the flight's tables are generated from.

It is injected into the product's runner as an actuation strategy (``ground_sim.runner.Actuation``,
lockstep SIL only). Only the distribution over the thrusters differs from the flight run; the demand, the
PWM and the minimum impulse bit are the same. The flight's navigation is not told: it propagates with the
force of its own commanded wrench, which the LP delivers within quantisation (the LP meets the wrench
exactly unless the demand is out of reach, counted as ``saturated_cycles``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim.rundir import RunDir, TelemetryWriter
from ground_sim.runner import CycleOutput
from ground_sim.tables.thruster_lut import ThrusterLayout, optimal_allocation

Arr = NDArray[np.float64]
TICK_S = 0.000125          # GNC_ALLOC_TICK_S, the ICD's on-time resolution
DUTY_FLOOR = 1e-9          # HiGHS leaves ~1e-12 on unused thrusters: those are not "asked for"
LABEL = "ground per-cycle LP (experiment)"


def quantise_carry(duty: Arr, period_s: float, min_on_s: float, owed_ticks: Arr) -> NDArray[np.int64]:
    """On-time ticks of `duty` with the flight's error feedback (``gnc_alloc_run_carry``); updates `owed_ticks`."""
    max_ticks = math.floor(period_s / TICK_S + 1e-9)
    min_ticks = math.ceil(min_on_s / TICK_S - 1e-9)
    ticks = np.zeros(duty.size, dtype=np.int64)
    for j, d in enumerate(duty):
        owed = float(owed_ticks[j])
        if not d > 0.0 or not math.isfinite(owed):
            owed_ticks[j] = 0.0  # not asked for this period: an old remainder must not fire
            continue
        want = (float(d) * period_s) / TICK_S + owed
        t = float(min(max_ticks, math.floor(want + 0.5)))  # C round(): half away from zero (want > -0.5)
        if t < min_ticks:
            t = 0.0
        ticks[j] = int(t)
        owed_ticks[j] = max(-0.5, min(want - t, max(min_ticks - 1e-9, 0.5)))
    return ticks


@dataclass
class LpCycle:
    """One cycle of the experiment: the LP duty, its on-times and how well it met the demand."""

    duty: Arr
    ticks: NDArray[np.int64]
    scale: float        # fraction of the demand the LP delivered (1 unless out of reach)
    residual: float     # max |F B duty - scale tau| [N, N m] (HiGHS tolerance)
    solve_s: float


@dataclass
class LpAllocator:
    """[B21] eq 33 every cycle on the flight's commanded wrench, quantised as the flight quantises."""

    layout: ThrusterLayout
    period_s: float
    min_on_s: float
    owed_ticks: Arr = field(init=False)
    cycles: int = field(default=0, init=False)
    saturated: int = field(default=0, init=False)
    max_residual: float = field(default=0.0, init=False)
    solve_s: list[float] = field(default_factory=list, init=False)
    lp_duty_sum: float = field(default=0.0, init=False)     # sum of LP on-time duties (fuel measure)
    lut_duty_sum: float = field(default=0.0, init=False)    # same for the flight's discarded on-times

    def __post_init__(self) -> None:
        self.owed_ticks = np.zeros(self.layout.count)

    def allocate(self, force_n: Arr, torque_nm: Arr) -> LpCycle:
        tau = np.concatenate([np.asarray(force_n, dtype=np.float64), np.asarray(torque_nm, dtype=np.float64)])
        t0 = time.perf_counter()
        alloc = optimal_allocation(self.layout, tau)
        dt = time.perf_counter() - t0
        duty = np.where(alloc.duty > DUTY_FLOOR, alloc.duty, 0.0)
        residual = float(np.max(np.abs(self.layout.wrench(duty) - alloc.scale * tau)))
        ticks = quantise_carry(duty, self.period_s, self.min_on_s, self.owed_ticks)
        self.cycles += 1
        self.saturated += int(alloc.scale < 1.0)
        if alloc.scale >= 1.0:
            self.max_residual = max(self.max_residual, residual)
        self.solve_s.append(dt)
        self.lp_duty_sum += float(np.sum(ticks)) * TICK_S / self.period_s
        return LpCycle(duty, ticks, float(alloc.scale), residual, dt)

    def note_flight_on_times(self, on_times_s: Arr) -> None:
        """The flight's own (LUT) on-times of the same cycle, for the side-by-side fuel figure."""
        self.lut_duty_sum += float(np.sum(on_times_s)) / self.period_s

    def summary(self, mass_kg: float) -> dict[str, float | int | str]:
        """Experiment figures for summary.json; delta-v as [B21] Table 5: sum duty F T / m."""
        k = self.layout.force_n * self.period_s / mass_kg
        solve = sorted(self.solve_s)
        return {
            "cycles": self.cycles,
            "saturated_cycles": self.saturated,
            "lp_max_residual_unsaturated": self.max_residual,
            "lp_solve_ms_p50": 1e3 * solve[len(solve) // 2] if solve else 0.0,
            "lp_solve_ms_max": 1e3 * solve[-1] if solve else 0.0,
            "commanded_dv_lp_mps": self.lp_duty_sum * k,
            "commanded_dv_flight_lut_same_demand_mps": self.lut_duty_sum * k,
            "min_on_s": self.min_on_s,
            "nav_feedback": "none: the navigation propagates with the force of the flight's commanded wrench",
        }


class LpActuation:
    """The experiment as a runner actuation strategy: LP on-times instead of the flight's, logged per cycle."""

    label = LABEL
    COLUMNS = ("cycle", "flight_lut_duty_sum", "lp_duty_sum", "lp_scale", "lp_residual", "lp_solve_us")

    def __init__(self, layout: ThrusterLayout) -> None:
        self.layout = layout
        self.allocator: LpAllocator | None = None
        self.log: TelemetryWriter | None = None

    def start(self, run_dir: RunDir, period_s: float, min_on_s: float) -> None:
        self.allocator = LpAllocator(self.layout, period_s, min_on_s)
        self.log = TelemetryWriter(run_dir.file("allocation.csv"), self.COLUMNS)

    def on_times(self, k: int, out: CycleOutput) -> Arr:
        assert self.allocator is not None and self.log is not None, "start() first"
        a = self.allocator
        lut_sum = float(np.sum(out.on_times)) / a.period_s
        a.note_flight_on_times(out.on_times)
        lp = a.allocate(out.force, out.torque)
        self.log.write((k, lut_sum, float(np.sum(lp.ticks)) * TICK_S / a.period_s, lp.scale, lp.residual,
                        round(lp.solve_s * 1e6, 1)))
        return lp.ticks.astype(np.float64) * TICK_S

    def finish(self, mass_kg: float) -> dict[str, Any]:
        assert self.allocator is not None and self.log is not None, "start() first"
        self.log.close()
        return dict(self.allocator.summary(mass_kg))


def main(argv: list[str] | None = None) -> int:
    """``gnc-studies run-optimal``: one lockstep SIL run with the per-cycle LP allocation."""
    import argparse
    import sys
    from pathlib import Path

    from ground_sim import scenario as scn
    from ground_sim.session import RunRequest, execute
    from ground_sim.tables.thruster_lut import layout_from_vehicle
    from ground_sim.validate import ConfigError

    ap = argparse.ArgumentParser(prog="gnc-studies run-optimal", description=main.__doc__)
    ap.add_argument("--scenario", required=True, help="packaged scenario name or a YAML path")
    ap.add_argument("--out", required=True, type=Path, help="run directory to write")
    ap.add_argument("--duration", type=float, default=None, help="override the scenario duration [s]")
    ap.add_argument("--no-report", action="store_true")
    args = ap.parse_args(argv)
    try:
        sc = scn.load(args.scenario)
        if args.duration is not None:
            sc = scn.with_duration(sc, args.duration)
    except ConfigError as exc:
        print(f"gnc-studies run-optimal: {exc}", file=sys.stderr)
        return 2
    actuation = LpActuation(layout_from_vehicle(str(sc.vehicle_path())))
    status, _ = execute(RunRequest(scenario=sc, mode="sil", out=args.out, progress=False,
                                   report=not args.no_report, actuation=actuation))
    return status
