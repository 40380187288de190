#!/usr/bin/env python3
"""Thread CPU time per stage of the SIL loop (µs per cycle), for docs/performance.md.

    scripts/profile_stages.py [--loop-only] -- ground-sim run arguments (e.g. --scenario final_approach_short ...)

Wraps the loop's stage functions (class attributes, so every instance is timed) with
``time.thread_time_ns`` accumulators, runs ``ground-sim run`` in this process and prints, per stage, the
inclusive thread CPU per cycle. The first ``SKIP`` calls of each stage are not counted (compiled code loads
then). A measuring tool, not part of the product: the wrappers add ~0.3 µs per call to what they time.
A stage that does not exist in a tree is skipped (so the same script profiles main and a branch).
``--loop-only``: no stage wrappers, only the loop's thread CPU (for A/B runs of two trees; run the script
with each tree's own ``.venv/bin/python``).
"""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable
from typing import Any

SKIP = 200
STAGES: list[tuple[str, str, str]] = [
    # (label, module, attribute "Class.method")
    ("loop: uplink (sensors + sensor/eph frames encode)", "ground_sim.world", "World.uplink_frames"),
    ("  of which sensors (measure)", "ground_sim.world", "World.measure"),
    ("Icd.encode (all frames incl. tick)", "ground_sim.icd", "Icd.encode"),
    ("loop: link send (canlog + ctypes + C cycle)", "ground_sim.canlog", "LoggedSilLink.send"),
    ("  of which SilLink.send (ctypes + C)", "ground_sim.link", "SilLink.send"),
    ("loop: collect (recv + check/decode + absorb)", "ground_sim.runner", "Runner._collect_lockstep"),
    ("  Icd.check", "ground_sim.icd", "Icd.check"),
    ("loop: record (telemetry row + write)", "ground_sim.runner", "Runner._record"),
    ("  World.telemetry_row", "ground_sim.world", "World.telemetry_row"),
    ("  TelemetryWriter.write", "ground_sim.rundir", "TelemetryWriter.write"),
    ("loop: world.step (truth + snapshot + judge)", "ground_sim.world", "World.step"),
    ("  Truth.step", "ground_sim.vehicle.truth", "Truth.step"),
    ("    ThrusterSet.command", "ground_sim.vehicle.thrusters", "ThrusterSet.command"),
    ("    Truth._segment", "ground_sim.vehicle.truth", "Truth._segment"),
    ("  Truth.snapshot", "ground_sim.vehicle.truth", "Truth.snapshot"),
    ("  Judge.update", "ground_sim.judge", "Judge.update"),
    ("  DeltaVAccount.deliver", "ground_sim.dv_account", "DeltaVAccount.deliver"),
    ("loop: note_status + note_command", "ground_sim.world", "World.note_command"),
]
ACC: dict[str, list[int]] = {}


def _wrap(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    acc = ACC.setdefault(label, [0, 0])   # ns, calls

    @functools.wraps(fn)
    def timed(*a: Any, **k: Any) -> Any:
        t0 = time.thread_time_ns()
        try:
            return fn(*a, **k)
        finally:
            acc[1] += 1
            if acc[1] > SKIP:
                acc[0] += time.thread_time_ns() - t0
    return timed


def main() -> int:
    import importlib

    args = sys.argv[1:]
    loop_only = bool(args) and args[0] == "--loop-only"
    if loop_only:
        args = args[1:]
    for label, mod, attr in ([] if loop_only else STAGES):
        try:
            cls_name, meth = attr.split(".")
            cls = getattr(importlib.import_module(mod), cls_name)
            setattr(cls, meth, _wrap(label, getattr(cls, meth)))
        except (ImportError, AttributeError):
            print(f"(no {attr} here)", file=sys.stderr)
    from ground_sim.runner import Runner
    run = Runner.run
    cycles: list[int] = []
    cpu: list[int] = []

    def run_timed(self: Runner) -> Any:
        t0 = time.thread_time_ns()
        r = run(self)
        cpu.append(time.thread_time_ns() - t0)
        cycles.append(r.cycles)
        return r
    Runner.run = run_timed  # type: ignore[method-assign]
    from ground_sim.cli import main as cli_main
    if args and args[0] == "--":
        args = args[1:]
    try:
        cli_main(["run", *args])
    except SystemExit:
        pass
    n = max(1, cycles[0] - SKIP) if cycles else 1
    print(f"\nloop: {cycles[0] if cycles else 0} cycles, thread CPU {cpu[0] / 1e3 / max(1, cycles[0]):.1f} µs/cycle "
          f"({max(1, cycles[0]) / (cpu[0] / 1e9):.0f} cycles per CPU s)" if cycles else "no loop ran")
    for label, _, _ in STAGES:
        if label in ACC:
            ns, calls = ACC[label]
            print(f"{label:52s} {ns / 1e3 / n:8.1f} µs/cycle  ({calls / max(1, cycles[0] if cycles else 1):.2f} calls/cycle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
