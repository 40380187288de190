"""Benchmark lockstep (or real-time) HIL with the flight in the micro-VM (figures for docs/hil-vm.md).

    .venv/bin/python hil/vm/bench_hil.py [--scenario attitude_slew] [--duration S] [--short S]
                                         [--repeat N] [--realtime] [--out FILE.json]

Each repeat runs the scenario through ``ground_sim.session.execute`` (the same path as
``ground-sim run --mode hil``) and records the loop's cycles per second (cycles / wall time of
the closed loop, boot excluded), the boot, the load average, and CPU seconds: this process's
(the simulator and python-can) and the VM's (QEMU, from the children's rusage once it has been
reaped). With ``--short`` every repeat also runs a short run first, and the per-cycle CPU of each
side is the difference of the two runs over the difference of their cycles, so boot and shutdown
drop out. On a shared machine wall-clock figures depend on the load; CPU per cycle much less.
Prints one line per run and the medians; ``--out`` keeps everything as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from ground_sim import scenario as scn
from ground_sim.session import RunRequest, execute


def _cpu(who: int) -> float:
    ru = resource.getrusage(who)
    return ru.ru_utime + ru.ru_stime


def one_run(name: str, duration: float | None, realtime: bool, work: Path) -> dict[str, Any]:
    sc = scn.load(name)
    if duration is not None:
        sc = scn.with_duration(sc, duration)
    load0 = os.getloadavg()[0]
    self0, child0 = _cpu(resource.RUSAGE_SELF), _cpu(resource.RUSAGE_CHILDREN)
    req = RunRequest(scenario=sc, mode="hil", out=work / f"run-{time.monotonic_ns()}", realtime=realtime,
                     progress=False, report=False)
    status, final = execute(req)
    s = json.loads((final / "summary.json").read_text())
    out = {
        "scenario": name, "status": status, "mode": s["mode"], "cycles": s["cycles"], "outcome": s["outcome"],
        "sim_time_s": s["sim_time_s"], "loop_wall_s": s.get("loop_wall_s"), "wall_time_s": s["wall_time_s"],
        "vm_boot_s": s.get("vm_boot_s"), "telemetry_sha256": s["telemetry_sha256"],
        "host_cpu_s": _cpu(resource.RUSAGE_SELF) - self0, "vm_cpu_s": _cpu(resource.RUSAGE_CHILDREN) - child0,
        "load_before": load0, "load_after": os.getloadavg()[0],
        "frames": s["frames"], "status_timeouts": s.get("status_timeouts"), "late_status": s.get("late_status"),
        "deadline_misses": s.get("deadline_misses"),
        "flight_missing_ticks": s.get("flight_process", {}).get("missing_ticks"),
        "flight_extra_ticks": s.get("flight_process", {}).get("extra_ticks"),
    }
    if out["loop_wall_s"]:
        out["cycles_per_s"] = out["cycles"] / out["loop_wall_s"]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="attitude_slew")
    ap.add_argument("--duration", type=float, default=None, help="scenario duration override [s]")
    ap.add_argument("--short", type=float, default=None, help="also a run of this duration, for CPU per cycle")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--realtime", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    runs: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="bench-hil-", dir=Path(__file__).resolve().parents[2] / "build") as tmp:
        for _ in range(args.repeat):
            pair: dict[str, Any] = {}
            if args.short is not None:
                pair["short"] = one_run(args.scenario, args.short, args.realtime, Path(tmp))
            pair["long"] = r = one_run(args.scenario, args.duration, args.realtime, Path(tmp))
            if "short" in pair:
                q = pair["short"]
                dc = r["cycles"] - q["cycles"]
                if dc > 0:
                    pair["vm_cpu_us_per_cycle"] = 1e6 * (r["vm_cpu_s"] - q["vm_cpu_s"]) / dc
                    pair["host_cpu_us_per_cycle"] = 1e6 * (r["host_cpu_s"] - q["host_cpu_s"]) / dc
            runs.append(pair)
            print(f"{r['scenario']}: {r['cycles']} cycles, {r.get('cycles_per_s', float('nan')):.1f} cycles/s "
                  f"(loop {r['loop_wall_s']} s, sim {r['sim_time_s']} s), boot {r['vm_boot_s']} s, "
                  f"{r['mode']}, {r['outcome']}, load {r['load_before']:.2f}->{r['load_after']:.2f}, "
                  f"sha {r['telemetry_sha256'][:16]}"
                  + (f"; CPU/cycle VM {pair['vm_cpu_us_per_cycle']:.0f} us, host {pair['host_cpu_us_per_cycle']:.0f} us"
                     if "vm_cpu_us_per_cycle" in pair else ""), flush=True)
    med = {"cycles_per_s": statistics.median(p["long"].get("cycles_per_s", 0.0) for p in runs)}
    for key in ("vm_cpu_us_per_cycle", "host_cpu_us_per_cycle"):
        vals = [p[key] for p in runs if key in p]
        if vals:
            med[key] = statistics.median(vals)
    print("median: " + ", ".join(f"{k} {v:.1f}" for k, v in med.items()))
    if args.out is not None:
        args.out.write_text(json.dumps({"runs": runs, "median": med}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
