"""One run end to end: pick the transport, start the flight side, loop, write the run directory.

HIL transport: a native vcan0 when this host has one (``hil-vcan``); otherwise
the whole run is re-executed inside the QEMU micro-VM (``hil/vm/run.sh``),
where vcan0 exists, and reports ``hil-vm``. The flight process and
``candump -L`` run next to the simulator, on the same bus.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ground_sim.canlog import LoggedSilLink
from ground_sim.faults import FaultInjector
from ground_sim.flight_process import CanDump, FlightProcess, FlightProcessError
from ground_sim.icd import repo_root
from ground_sim.link import Link, SocketCanLink
from ground_sim.provenance import record_inputs
from ground_sim.rundir import RunDir
from ground_sim.runner import Actuation, Runner, gnc_stats, write_summary
from ground_sim.scenario import Scenario


@dataclass(frozen=True)
class RunRequest:
    scenario: Scenario
    mode: str                 # "sil" or "hil"
    out: Path
    realtime: bool = False
    channel: str = "vcan0"
    inside_vm: bool = False
    progress: bool = True
    report: bool = True       # render report/ (skipped inside the VM: the host renders it, much faster)
    status_timeout_s: float = 5.0
    flight_bin: Path | None = None
    sil_lib: Path | None = None
    actuation: Actuation | None = None  # a study's strategy replacing the flight's on-times (lockstep SIL)
    force: bool = False       # replace `out` if it is a previous run directory of this tool


def build_dir() -> Path:
    return repo_root() / "build" / "host"


def native_vcan(channel: str) -> tuple[bool, str]:
    """Whether this host can run HIL on a native SocketCAN interface (hil/vm/have-native-vcan.sh)."""
    script = repo_root() / "hil" / "vm" / "have-native-vcan.sh"
    proc = subprocess.run([str(script), channel], capture_output=True, text=True)
    return proc.returncode == 0, proc.stderr.strip()


def run_in_vm(argv: list[str], out: Path) -> int:
    """Re-run this very command inside the micro-VM (same paths via 9p); render the report here after."""
    script = repo_root() / "hil" / "vm" / "run.sh"
    cmd = [str(script), "--", str(Path(sys.executable).with_name("ground-sim")), *argv, "--inside-vm"]
    print("ground-sim: no native vcan on this host; running inside the micro-VM", file=sys.stderr)
    status = subprocess.call(cmd, cwd=os.getcwd())
    if (out / "summary.json").exists() and status in (0, 1):
        render_report(out)
    return status


def execute(req: RunRequest) -> tuple[int, Path]:
    """Run one scenario; returns (exit status, final run directory)."""
    sc = req.scenario
    if req.actuation is not None and (req.mode != "sil" or req.realtime):
        raise ValueError("an actuation strategy runs in lockstep SIL only (mode sil, no realtime)")
    rd = RunDir(req.out, force=req.force)
    record_inputs(rd, sc, (req.sil_lib or build_dir() / "lib" / "libgnc_sil.so") if req.mode == "sil"
                  else (req.flight_bin or build_dir() / "bin" / "gnc_flight"))
    flight: FlightProcess | None = None
    candump: CanDump | None = None
    link: Link
    extra: dict[str, Any] = {}
    wall0 = time.monotonic()
    extra["allocation"] = req.actuation.label if req.actuation is not None else "flight LUT"
    extra["control_period_s"] = sc.control_period_s
    if req.mode == "sil":
        lib = req.sil_lib or build_dir() / "lib" / "libgnc_sil.so"
        sil = LoggedSilLink(lib, sc.start_mode, sc.control_period_s, rd.file("can.log"))
        link = sil
        mode = "sil"
        extra["transport"] = "in-process shared library (no bus)"
        extra["flight_period_s"] = sil.period_s
        restart: Callable[[], None] = sil.restart
        if req.actuation is not None:
            req.actuation.start(rd, sil.period_s, sil.min_on_s)
    else:
        mode = "hil-vm" if req.inside_vm else "hil-vcan"
        binary = req.flight_bin or build_dir() / "bin" / "gnc_flight"
        candump = CanDump(req.channel, rd.file("can.log"))
        try:
            flight = FlightProcess(binary, req.channel, realtime=req.realtime, period_s=sc.control_period_s,
                                   log_path=rd.file("flight.log"), start_mode=sc.start_mode)
        except FlightProcessError:
            candump.stop()
            raise
        link = SocketCanLink(req.channel, mode)
        extra["transport"] = f"SocketCAN {req.channel}"

        def restart_hil() -> None:  # flight_restart fault: gnc_flight stopped and started again
            nonlocal flight
            assert flight is not None
            flight.stop()
            flight = FlightProcess(binary, req.channel, realtime=req.realtime, period_s=sc.control_period_s,
                                   log_path=rd.file("flight-restarted.log"), start_mode=sc.start_mode)
        restart = restart_hil
    faults = sc.spec.faults if sc.spec is not None else []
    if faults:  # on the ground's side of the link: the same in SIL and HIL
        link = FaultInjector(faults, link, sc.seed, restart_flight=restart)
    runner = Runner(sc, link, rd, lockstep=not req.realtime, status_timeout_s=req.status_timeout_s,
                    progress=req.progress, measure_sil_time=(req.mode == "sil"), actuation=req.actuation)
    result = runner.run()
    flight_summary: dict[str, Any] = {}
    if flight is not None:
        died = not flight.alive()
        flight_summary = flight.stop()
        if died and result.outcome in ("completed",):
            result.outcome, result.reason = "failed", f"flight process died (status {flight_summary.get('exit_status')})"
    if candump is not None:
        candump.stop()
    link.close()
    tel_sha, _ = runner.close()
    rejects = dict(runner.icd.rejects.as_dict())
    frames = {"tx": link.tx, "rx": link.rx, "rejected": rejects, "lost": runner.icd.lost_by_name()}
    if flight_summary.get("rejects"):
        frames["flight_rejected"] = flight_summary["rejects"]
    elif result.flight_rejects:
        frames["flight_rejected"] = {k.removeprefix("rej_"): v for k, v in runner.flight_reject_totals.totals().items()}
        if runner.flight_reject_totals.saturated():
            frames["flight_rejected_at_least"] = [k.removeprefix("rej_") for k in runner.flight_reject_totals.saturated()]
    if flight_summary:
        extra["flight_process"] = flight_summary
        if "period_s" in flight_summary:
            extra["flight_period_s"] = flight_summary["period_s"]
    if req.actuation is not None:
        extra["allocation_experiment"] = req.actuation.finish(runner.world.vehicle.mass_kg)
    cycle_us = result.cycle_us
    if flight_summary.get("cycle_us"):
        extra["gnc_cycle_time_source"] = "flight process: CLOCK_MONOTONIC around each GNC cycle"
        gnc = gnc_stats([], result.sdre_iters)
        gnc.update({f"cycle_us_{k}": v for k, v in flight_summary["cycle_us"].items()
                    if k in ("p50", "p99", "max")})
    else:
        # SIL: wall time of the in-process call that feeds one cycle's frames and runs it, ctypes included.
        extra["gnc_cycle_time_source"] = "SIL: wall time of the in-process frames + cycle call (ctypes included)"
        gnc = gnc_stats(cycle_us, result.sdre_iters)
    result.deadline_misses = int(flight_summary.get("deadline_misses", result.deadline_misses))
    extra["ground_commands_sent"] = runner.world.commands_sent
    extra["status_timeouts"] = result.timeouts
    extra["success"] = dataclasses.asdict(sc.success)
    extra["late_status"] = result.late_status
    extra["faults"] = link.summary(runner.world.truth.impulse_ns) if isinstance(link, FaultInjector) else []
    final = write_summary(rd, sc, mode, not req.realtime, result, runner.world, tel_sha,
                          time.monotonic() - wall0, frames, gnc, extra)
    print(f"run directory: {final}")
    if req.report:
        render_report(final)
    outcome = _read_outcome(final)
    return (0 if outcome in ("berthed", "completed") else 1), final


def render_report(run_dir: Path) -> None:
    from ground_sim import report  # matplotlib: only once the run is over

    print(f"report: {report.render(run_dir)}")


def _read_outcome(path: Path) -> str:
    import json
    return str(json.loads((path / "summary.json").read_text())["outcome"])
