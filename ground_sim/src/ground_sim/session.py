"""One run end to end: pick the transport, start the flight side, loop, write the run directory.

HIL transport: a native vcan0 when this host has one (``hil-vcan``: the flight process and
``candump -L`` run next to the simulator, on the same bus). Otherwise (``hil-vm``) the flight
process and vcan0 are inside the QEMU micro-VM (``hil/vm/run.sh``) and the simulator stays here,
native: the guest's CAN bridge (hil/vm/can_bridge.c) carries the frames over virtio-serial in the
socketcand protocol, python-can's ``socketcand`` interface is the host end, and the bridge writes
the bus log. The simulator is the same code on the same host in SIL and in both HIL transports,
so a lockstep HIL run gives the SIL run's telemetry bit for bit.
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ground_sim.alloc_experiment import ALLOCATION_LABELS, LpAllocator
from ground_sim.flight_process import CanDump, FlightProcess, FlightProcessError, VmFlight
from ground_sim.icd import Icd, repo_root
from ground_sim.link import Link, SilLink, SocketCanLink
from ground_sim.rundir import RunDir
from ground_sim.runner import Runner, gnc_stats, write_summary
from ground_sim.scenario import Scenario


@dataclass(frozen=True)
class RunRequest:
    scenario: Scenario
    mode: str                 # "sil" or "hil"
    out: Path
    realtime: bool = False
    channel: str = "vcan0"
    progress: bool = True
    report: bool = True       # render report/
    status_timeout_s: float = 5.0
    flight_bin: Path | None = None
    sil_lib: Path | None = None
    alloc: str = "flight"     # "flight": the flight's LUT on-times; "optimal": the ground LP experiment (SIL)


def build_dir() -> Path:
    return repo_root() / "build" / "host"


def native_vcan(channel: str) -> tuple[bool, str]:
    """Whether this host can run HIL on a native SocketCAN interface (hil/vm/have-native-vcan.sh)."""
    script = repo_root() / "hil" / "vm" / "have-native-vcan.sh"
    proc = subprocess.run([str(script), channel], capture_output=True, text=True)
    return proc.returncode == 0, proc.stderr.strip()


def execute(req: RunRequest) -> tuple[int, Path]:
    """Run one scenario; returns (exit status, final run directory)."""
    sc = req.scenario
    rd = RunDir(req.out)
    flight: FlightProcess | None = None
    candump: CanDump | None = None
    link: Link
    extra: dict[str, Any] = {}
    wall0 = time.monotonic()
    if req.alloc not in ALLOCATION_LABELS:
        raise ValueError(f"alloc must be one of {', '.join(ALLOCATION_LABELS)}, got {req.alloc!r}")
    if req.alloc != "flight" and (req.mode != "sil" or req.realtime):
        raise ValueError("--alloc optimal is a SIL experiment (lockstep, --mode sil)")
    allocator: LpAllocator | None = None
    extra["allocation"] = ALLOCATION_LABELS[req.alloc]
    extra["control_period_s"] = sc.control_period_s
    if req.mode == "sil":
        lib = req.sil_lib or build_dir() / "lib" / "libgnc_sil.so"
        sil = SilLink(lib, sc.start_mode, sc.control_period_s)
        link = sil
        mode = "sil"
        extra["transport"] = "in-process shared library (no bus)"
        extra["flight_period_s"] = sil.period_s
        if req.alloc == "optimal":
            from ground_sim.tables.thruster_lut import layout_from_vehicle
            allocator = LpAllocator(layout_from_vehicle(str(sc.vehicle_path())), sil.period_s, sil.min_on_s)
    else:
        binary = req.flight_bin or build_dir() / "bin" / "gnc_flight"
        native, why = native_vcan(req.channel)
        if native:
            mode = "hil-vcan"
            candump = CanDump(req.channel, rd.file("can.log"))
            try:
                flight = FlightProcess(binary, req.channel, realtime=req.realtime, period_s=sc.control_period_s,
                                       log_path=rd.file("flight.log"), start_mode=sc.start_mode)
            except FlightProcessError:
                candump.stop()
                raise
            link = SocketCanLink(req.channel, mode)
            extra["transport"] = f"SocketCAN {req.channel}"
        else:
            mode = "hil-vm"
            print(f"ground-sim: no native {req.channel} on this host ({why}); the flight runs in the micro-VM",
                  file=sys.stderr)
            t_boot = time.monotonic()
            flight = VmFlight(binary, req.channel, realtime=req.realtime, period_s=sc.control_period_s,
                              log_path=rd.file("flight.log"), can_log=rd.file("can.log"), start_mode=sc.start_mode,
                              batch_end_id=Icd().frame_id("GND_TICK"))
            extra["vm_boot_s"] = round(time.monotonic() - t_boot, 3)
            try:
                link = SocketCanLink(req.channel, mode, socketcand=flight.endpoint)
            except BaseException:
                flight.kill()
                raise
            extra["transport"] = (f"SocketCAN {req.channel} in the micro-VM; python-can socketcand on "
                                  f"{flight.endpoint[0]}:{flight.endpoint[1]} to the guest's CAN bridge")
    try:
        runner = Runner(sc, link, rd, lockstep=not req.realtime, status_timeout_s=req.status_timeout_s,
                        progress=req.progress, measure_sil_time=(req.mode == "sil"), allocator=allocator)
        if isinstance(flight, VmFlight):
            ready = flight.wait_ready()
            if req.realtime:
                _align_to_flight_clock(ready, sc.control_period_s)
        loop0 = time.monotonic()
        result = runner.run()
        extra["loop_wall_s"] = round(time.monotonic() - loop0, 3)
        if isinstance(flight, VmFlight):
            link.close()  # the bridge stops the flight when the host's bus closes
        flight_summary: dict[str, Any] = {}
        if flight is not None:
            died = not flight.alive()
            flight_summary = flight.stop()
            if died and not isinstance(flight, VmFlight) and result.outcome in ("completed",):
                result.outcome, result.reason = "failed", f"flight process died (status {flight_summary.get('exit_status')})"
            if isinstance(flight, VmFlight) and flight_summary.get("exit_status") != 0 and \
                    result.outcome in ("completed",):
                result.outcome, result.reason = "failed", f"flight side failed (status {flight_summary.get('exit_status')})"
    except BaseException:
        if isinstance(flight, VmFlight):  # any failure here ends the VM
            link.close()
            flight.kill()
        raise
    if candump is not None:
        candump.stop()
    link.close()
    tel_sha, _ = runner.close()
    rejects = dict(runner.icd.rejects.as_dict())
    frames = {"tx": link.tx, "rx": link.rx, "rejected": rejects}
    if flight_summary.get("rejects"):
        frames["flight_rejected"] = flight_summary["rejects"]
    elif result.flight_rejects:
        frames["flight_rejected"] = {k.removeprefix("rej_"): int(v) for k, v in result.flight_rejects.items()}
    if flight_summary:
        extra["flight_process"] = flight_summary
        if "period_s" in flight_summary:
            extra["flight_period_s"] = flight_summary["period_s"]
    if allocator is not None:
        extra["allocation_experiment"] = allocator.summary(runner.world.vehicle.mass_kg)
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
    extra["late_status"] = result.late_status
    final = write_summary(rd, sc, mode, not req.realtime, result, runner.world, tel_sha,
                          time.monotonic() - wall0, frames, gnc, extra)
    print(f"run directory: {final}")
    if req.report:
        render_report(final)
    outcome = _read_outcome(final)
    return (0 if outcome in ("berthed", "completed") else 1), final


def _align_to_flight_clock(ready_at: float, period_s: float) -> None:
    """Real time over the VM: start the ground's periods half a period off the flight's timer.

    gnc_flight arms its timer (first expiry one period later) just before it prints "ready", and the
    flight starts only once the host's bus is open, so the ground can place its sends in the middle of
    the flight's periods: each flight cycle then sees exactly one tick, with half a period of margin
    for the latency of either side.
    """
    start = ready_at + 0.5 * period_s
    now = time.monotonic()
    while start < now + 0.002:
        start += period_s
    time.sleep(start - now)


def render_report(run_dir: Path) -> None:
    from ground_sim import report  # matplotlib: only once the run is over

    print(f"report: {report.render(run_dir)}")


def _read_outcome(path: Path) -> str:
    import json
    return str(json.loads((path / "summary.json").read_text())["outcome"])
