#!/usr/bin/env python3
"""Throughput and memory benchmark (``make bench``): SIL hold and final approach, HIL lockstep, the report.

    scripts/bench.py [--tree DIR] [--baseline DIR] [--hold-cycles N] [--repeat R] [--no-hil]

Runs ``ground-sim run --mode sil`` of each tree (its own ``.venv``) as a child process and reads, per run:
cycles and the run's wall time (``wall_time_s``: the world's set-up, the loop, the summary) from
``summary.json``, the loop alone (``Runner.run`` timed from outside, the same way in every tree), CPU time
from the child's rusage. Workloads:

* hold: ``heracles_full`` cut to ``--hold-cycles`` cycles (the far-range holds are the bulk of the full run);
* final approach: ``final_approach_short`` (whole scenario, berthing);
* HIL lockstep: ``attitude_slew`` with ``--mode hil`` (the flight process on the micro-VM's or the host's
  vcan0; the cycles/s include the bus round trip of every cycle);
* report: ``ground-sim report`` of each SIL run directory, timed apart from the run (wall and peak RSS);
* RSS: sampled every second against the telemetry rows written; the loop's peak and its slope after
  2000 cycles (least squares, kB per cycle: flat memory is ~0).

With ``--baseline`` the same workloads run for the other tree too, interleaved (A B A B ...) so that both see
the same machine load; the ratios are of medians. The load average is printed with the results. A benchmark,
not a test: it asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

PERIOD_S = 0.5


@dataclass
class Sample:
    cycles: int
    loop_s: float         # summary wall_time_s: set-up of the world, the loop and the summary (no process start-up)
    cpu_s: float          # child user + system, start-up (and the report) included
    maxrss_kb: int        # peak of the whole process (the report at the end included)
    loop_rss_kb: int      # peak while the loop ran (sampled)
    slope_kb: float       # RSS growth per cycle during the loop after warm-up (least squares on samples)
    sha: str
    report_s: float = float("nan")     # ``ground-sim report`` of the run directory, wall
    report_rss_kb: int = 0             # its peak RSS
    closed_s: float = float("nan")     # Runner.run's wall time, timed from outside: the cycles alone

    @property
    def rate(self) -> float:
        return self.cycles / self.loop_s

    @property
    def closed_rate(self) -> float:
        return self.cycles / self.closed_s


def _rss_kb(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def _rows(path: Path) -> int:
    try:
        with open(path, "rb") as f:
            return max(0, f.read().count(b"\n") - 1)
    except OSError:
        return 0


def _slope(points: list[tuple[int, int]]) -> float:
    if len(points) < 3:
        return float("nan")
    xs, ys = [float(p[0]) for p in points], [float(p[1]) for p in points]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else float("nan")


def _report(tree: Path, out: Path) -> tuple[float, int]:
    """Wall time and peak RSS of ``ground-sim report OUT`` (a child of its own: rusage is its alone)."""
    t0 = time.monotonic()
    proc = subprocess.Popen([str(tree / ".venv" / "bin" / "ground-sim"), "report", str(out)], cwd=tree,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.monotonic() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        return float("nan"), 0
    return wall, int(ru.ru_maxrss)


def _has_no_report(tree: Path) -> bool:
    """Older trees (the 9a66e93 baseline) render the report inside the run: no ``--no-report`` there."""
    helptext = subprocess.run([str(tree / ".venv" / "bin" / "ground-sim"), "run", "--help"], cwd=tree,
                              capture_output=True, text=True).stdout
    return "--no-report" in helptext


#: ``ground-sim run`` with ``Runner.run`` timed from outside (every tree has it; older trees write no
#: ``loop_wall_s``): the loop alone, measured the same way in every tree. argv: loop-time file, run args.
_TIMED_RUN = """
import sys, time
import ground_sim.runner as runner
from ground_sim.cli import main
run = runner.Runner.run
def timed(self):
    t0 = time.monotonic()
    try:
        return run(self)
    finally:
        with open(sys.argv[1], "w") as f:
            f.write(repr(time.monotonic() - t0))
runner.Runner.run = timed
sys.exit(main(sys.argv[2:]))
"""


def run(tree: Path, scenario: str, duration: float | None, out: Path, warmup: int = 2000,
        mode: str = "sil") -> Sample:
    loop_file = out.with_name(out.name + ".loop")
    cmd = [str(tree / ".venv" / "bin" / "python"), "-c", _TIMED_RUN, str(loop_file), "run", "--scenario", scenario,
           "--mode", mode, "--out", str(out), "--no-progress"] + (["--no-report"] if _has_no_report(tree) else [])
    if duration is not None:
        cmd += ["--duration", repr(duration)]
    err = out.with_name(out.name + ".stderr")
    with open(err, "wb") as ef:
        proc = subprocess.Popen(cmd, cwd=tree, stdout=subprocess.DEVNULL, stderr=ef)
        # sample RSS against the telemetry rows written so far (the loop phase: rows still growing)
        tel = out.with_name(out.name + ".partial") / "telemetry.csv"
        points: list[tuple[int, int]] = []
        loop_peak = 0
        while True:
            pid, status, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            rows, rss = _rows(tel), _rss_kb(proc.pid)
            if rows and (not points or rows > points[-1][0]):
                loop_peak = max(loop_peak, rss)
                if rows >= warmup:
                    points.append((rows, rss))
            time.sleep(1.0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    summary_path = out / "summary.json"
    if not summary_path.exists():
        sys.exit(f"bench: {' '.join(cmd)} wrote no summary (exit {proc.returncode}): "
                 f"{err.read_text(errors='replace')[-400:]}")
    s = json.loads(summary_path.read_text())
    report_s, report_rss = _report(tree, out) if mode == "sil" else (float("nan"), 0)
    shutil.rmtree(out, ignore_errors=True)
    try:
        closed = float(loop_file.read_text())
    except (OSError, ValueError):
        closed = float("nan")
    return Sample(int(s["cycles"]), float(s["wall_time_s"]), ru.ru_utime + ru.ru_stime, int(ru.ru_maxrss),
                  loop_peak, _slope(points), str(s["telemetry_sha256"]), report_s, report_rss, closed)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--baseline", type=Path, default=None, help="another checkout (built, with .venv)")
    ap.add_argument("--hold-cycles", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--no-hil", action="store_true", help="skip the HIL lockstep workload (boots the micro-VM)")
    args = ap.parse_args()
    trees = {"this": args.tree.resolve()}
    if args.baseline is not None:
        trees["baseline"] = args.baseline.resolve()
    workloads: dict[str, tuple[str, float | None, str]] = {
        "hold": ("heracles_full", args.hold_cycles * PERIOD_S, "sil"),
        "final_approach_short": ("final_approach_short", None, "sil"),
    }
    if not args.no_hil:
        workloads["hil_attitude_slew"] = ("attitude_slew", None, "hil")
    results: dict[tuple[str, str], list[Sample]] = {}
    load0 = os.getloadavg()
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="gnc-bench-") as tmp:
        for rep in range(args.repeat):
            for wname, (scenario, duration, mode) in workloads.items():
                for tname, tree in trees.items():
                    smp = run(tree, scenario, duration, Path(tmp) / f"{tname}-{wname}-{rep}", mode=mode)
                    results.setdefault((tname, wname), []).append(smp)
                    print(f"  {tname:8s} {wname:22s} {smp.cycles:6d} cycles  {smp.rate:8.1f} cycles/s  "
                          f"(loop alone {smp.closed_rate:8.1f})  cpu {smp.cpu_s:7.1f} s  rss loop {smp.loop_rss_kb / 1024:6.1f} MB, "
                          f"peak {smp.maxrss_kb / 1024:6.1f} MB; report {smp.report_s:5.1f} s "
                          f"{smp.report_rss_kb / 1024:6.1f} MB", flush=True)
    load1 = os.getloadavg()
    print(f"\nload average before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, after {load1[0]:.2f} {load1[1]:.2f} "
          f"{load1[2]:.2f}; {os.cpu_count()} CPUs; {time.monotonic() - t0:.0f} s in all")
    print(f"{'tree':8s} {'workload':22s} {'cycles/s':>9s} {'loop alone':>10s} {'cpu cycles/s':>12s} "
          f"{'loop RSS MB':>11s} {'kB/cycle':>9s} {'report s':>8s}  telemetry sha256")
    med: dict[tuple[str, str], float] = {}
    med_closed: dict[tuple[str, str], float] = {}
    for (tname, wname), smps in results.items():
        rate = statistics.median(s.rate for s in smps)
        cpu_rate = statistics.median(s.cycles / s.cpu_s for s in smps)
        med[(tname, wname)] = rate
        rss = statistics.median(s.loop_rss_kb for s in smps) / 1024
        slope = statistics.median(s.slope_kb for s in smps)
        rep_s = statistics.median(s.report_s for s in smps)
        closed = med_closed[(tname, wname)] = statistics.median(s.closed_rate for s in smps)
        print(f"{tname:8s} {wname:22s} {rate:9.1f} {closed:10.1f} {cpu_rate:12.1f} {rss:11.1f} {slope:9.3f} "
              f"{rep_s:8.1f}  {smps[0].sha[:16]}")
    print("(cycles/s: the summary's wall_time_s, the run from set-up of the world to the summary, as every tree "
          "writes it; loop alone: Runner.run's wall time, timed the same way in every tree; cpu "
          "cycles/s includes the process's start-up; kB/cycle: RSS slope during the loop after 2000 cycles; "
          "report: `ground-sim report` of the run directory, apart)")
    if "baseline" in trees:
        for wname in workloads:
            print(f"ratio this/baseline {wname}: {med[('this', wname)] / med[('baseline', wname)]:.2f}x "
                  f"(loop alone {med_closed[('this', wname)] / med_closed[('baseline', wname)]:.2f}x)")
        for wname in workloads:
            same = results[("this", wname)][0].sha == results[("baseline", wname)][0].sha
            print(f"telemetry hash {wname}: {'same' if same else 'DIFFERENT'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
