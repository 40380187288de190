"""One run end to end: pick the transport, start the flight side, loop, write the run directory.

HIL transport: a native vcan0 when this host has one (``hil-vcan``: the flight process and
``candump -L`` run next to the simulator, on the same bus). Otherwise (``hil-vm``) the flight
process and vcan0 are inside the QEMU micro-VM (``hil/vm/run.sh``) and the simulator stays here,
native: the guest's CAN bridge (hil/vm/socketcand_bridge.c) carries the frames over virtio-serial in the
socketcand protocol, python-can's ``socketcand`` interface is the host end, and the bridge writes
the bus log. The simulator is the same code on the same host in SIL and in both HIL transports,
so a lockstep HIL run gives the SIL run's telemetry bit for bit.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ground_sim.canlog import LoggedSilLink
from ground_sim.exchange import LIBRARY_NAME as EXCHANGE_LIBRARY
from ground_sim.faults import FaultInjector
from ground_sim.flight_process import CanDump, ExternalFlight, FlightProcess, FlightProcessError, VmFlight, flight_args
from ground_sim.icd import Icd, build_dir, repo_root
from ground_sim.link import Link, SocketCanLink
from ground_sim.provenance import record_inputs
from ground_sim.row_format import LIBRARY_NAME as ROW_FORMAT_LIBRARY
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
    progress: bool = True
    report: bool = True       # render report/
    status_timeout_s: float = 5.0
    flight_bin: Path | None = None
    sil_lib: Path | None = None
    actuation: Actuation | None = None  # a study's strategy replacing the flight's on-times (lockstep SIL)
    force: bool = False       # replace `out` if it is a previous run directory of this tool
    flight: str = "local"     # HIL: "local" starts gnc_flight; "external": one is already on the bus
    exchange: str = "compiled"  # "compiled": SIL lockstep frames (ground_sim.exchange) and telemetry lines
    #                             (ground_sim.row_format) in the compiled parts; "python": all in Python
    exchange_lib: Path | None = None  # the compiled exchange's library (default: build/host/lib's)


def native_library(choice: str, name: str, lib: Path | None = None) -> Path | None:
    """A compiled part's library (build/host/lib/``name``, or ``lib``) for ``--exchange compiled``;
    None for ``--exchange python``."""
    if choice == "python":
        return None
    lib = lib or build_dir() / "lib" / name
    if not lib.is_file():
        raise FileNotFoundError(f"{lib}: the simulator's compiled parts are not built (make flight), "
                                "or run with --exchange python")
    return lib


def native_vcan(channel: str) -> tuple[bool, str]:
    """Whether this host can run HIL on a native SocketCAN interface (hil/vm/have-native-vcan.sh)."""
    script = repo_root() / "hil" / "vm" / "have-native-vcan.sh"
    proc = subprocess.run([str(script), channel], capture_output=True, text=True)
    return proc.returncode == 0, proc.stderr.strip()


class HilSide:
    """The flight side of a HIL run and the ground's link to it, on whichever transport this host has.

    Native vcan (``hil-vcan``): ``gnc_flight`` and ``candump -L`` here, python-can ``socketcan``.
    No CAN in this kernel (``hil-vm``): ``gnc_flight`` in the micro-VM behind the guest's CAN bridge
    (``VmFlight``), python-can ``socketcand``; the bridge writes ``can_log``. Start-up returns with
    the flight side up; ``open()`` then opens the link (in the VM the flight starts only now: build
    the ground first, so that in real time the flight's timer does not run ahead of the ground) and
    waits for the flight to be ready. ``stop()`` ends the flight side in order and returns the
    flight's summary; ``kill()`` ends it at once (any error on the host).
    """

    def __init__(self, binary: Path, channel: str, *, realtime: bool, period_s: float, start_mode: str,
                 log_path: Path, can_log: Path, external: bool = False, thrusters: str = "nonideal") -> None:
        native, why = native_vcan(channel)
        self.vm = not native
        self.external = external
        self.binary, self.channel, self.realtime = binary, channel, realtime
        self.period_s, self.start_mode, self.thrusters = period_s, start_mode, thrusters
        self.candump: CanDump | None = None
        self.flight: FlightProcess | ExternalFlight
        self.info: dict[str, Any] = {}
        if external:
            if not native:
                raise FlightProcessError(f"--flight external: no usable interface {channel} on this host ({why})")
            self.mode = "hil-external"
            self.candump = CanDump(channel, can_log)
            try:
                self.flight = ExternalFlight()
                self.link = SocketCanLink(channel, self.mode)
            except BaseException:
                self.kill()
                raise
            self.info["transport"] = f"SocketCAN {channel}; the flight computer is external (already on the bus)"
            self.info["flight_expected"] = " ".join(flight_args(Path("gnc_flight"), channel, realtime=realtime,
                                                                period_s=period_s, start_mode=start_mode,
                                                                thrusters=thrusters))
            return
        if native:
            self.mode = "hil-vcan"
            self.candump = CanDump(channel, can_log)
            try:
                self.flight = FlightProcess(binary, channel, realtime=realtime, period_s=period_s,
                                            log_path=log_path, start_mode=start_mode, thrusters=thrusters)
                self.link = SocketCanLink(channel, self.mode)
            except BaseException:
                self.kill()
                raise
            self.info["transport"] = f"SocketCAN {channel}"
            return
        self.mode = "hil-vm"
        print(f"ground-sim: no native {channel} on this host ({why}); the flight runs in the micro-VM",
              file=sys.stderr)
        t_boot = time.monotonic()
        vm = VmFlight(binary, channel, realtime=realtime, period_s=period_s, log_path=log_path, can_log=can_log,
                      start_mode=start_mode, batch_end_id=Icd().frame_id("GND_TICK"), thrusters=thrusters)
        self.flight = vm
        self.info["vm_boot_s"] = round(time.monotonic() - t_boot, 3)
        self.link = SocketCanLink(channel, self.mode, socketcand=vm.endpoint, connect=False)
        self.info["transport"] = (f"SocketCAN {channel} in the micro-VM; python-can socketcand on "
                                  f"{vm.endpoint[0]}:{vm.endpoint[1]} to the guest's CAN bridge")

    def open(self) -> float:
        """Open the link; until the flight is ready. Returns when it said so (time.monotonic())."""
        try:
            self.link.open()
            if isinstance(self.flight, VmFlight):
                return self.flight.wait_ready()
            return self.flight.ready_at
        except BaseException:
            self.kill()
            raise

    def restart(self, log_path: Path) -> None:
        """The flight_restart fault: gnc_flight stopped and started again (native vcan only)."""
        if self.external:
            raise RuntimeError("the flight_restart fault needs the local flight: an external flight computer "
                               "is not started by the ground")
        if self.vm:
            raise RuntimeError("the flight_restart fault needs a native vcan host: in the micro-VM the bridge "
                               "starts the flight once per run")
        self.flight.stop()
        self.flight = FlightProcess(self.binary, self.channel, realtime=self.realtime, period_s=self.period_s,
                                    log_path=log_path, start_mode=self.start_mode, thrusters=self.thrusters)

    def stop(self) -> dict[str, Any]:
        if self.vm:
            self.link.close()  # the bridge stops the flight when the host's bus closes
        summary = self.flight.stop()
        if self.candump is not None:
            self.candump.stop()
        self.link.close()
        return summary

    def kill(self) -> None:
        link = getattr(self, "link", None)
        if link is not None:
            link.close()
        flight = getattr(self, "flight", None)
        if flight is not None:
            flight.kill()
        if self.candump is not None:
            self.candump.stop()


def execute(req: RunRequest) -> tuple[int, Path]:
    """Run one scenario; returns (exit status, final run directory)."""
    sc = req.scenario
    if req.actuation is not None and (req.mode != "sil" or req.realtime):
        raise ValueError("an actuation strategy runs in lockstep SIL only (mode sil, no realtime)")
    rd = RunDir(req.out, force=req.force)
    if req.mode == "sil":
        flight_of_record = req.sil_lib or build_dir() / "lib" / "libgnc_sil.so"
    elif req.flight == "external":  # not ours to hash: named, and its SHA-256 recorded as unknown
        flight_of_record = Path(f"external flight computer on {req.channel}")
    else:
        flight_of_record = req.flight_bin or build_dir() / "bin" / "gnc_flight"
    record_inputs(rd, sc, flight_of_record)
    hil: HilSide | None = None
    link: Link
    extra: dict[str, Any] = {}
    wall0 = time.monotonic()
    extra["allocation"] = req.actuation.label if req.actuation is not None else "flight LUT"
    extra["control_period_s"] = sc.control_period_s
    # The flight is configured for the valves the simulated vehicle has (the scenario's ideal:).
    thrusters = "ideal" if sc.ideal else "nonideal"
    sil_link: LoggedSilLink | None = None
    if req.mode == "sil":
        lib = req.sil_lib or build_dir() / "lib" / "libgnc_sil.so"
        sil = sil_link = LoggedSilLink(lib, sc.start_mode, sc.control_period_s, rd.file("can.log"), thrusters=thrusters)
        link = sil
        mode = "sil"
        extra["transport"] = "in-process shared library (no bus)"
        extra["flight_period_s"] = sil.period_s
        extra["flight_thrusters"] = sil.thrusters   # what the node reports it runs with
        restart: Callable[[], None] = sil.restart
        if req.actuation is not None:
            req.actuation.start(rd, sil.period_s, sil.min_on_s)
    else:
        hil = HilSide(req.flight_bin or build_dir() / "bin" / "gnc_flight", req.channel, realtime=req.realtime,
                      period_s=sc.control_period_s, start_mode=sc.start_mode, log_path=rd.file("flight.log"),
                      can_log=rd.file("can.log"), external=req.flight == "external", thrusters=thrusters)
        extra["flight_thrusters"] = thrusters   # passed as --thrusters; the flight's summary echoes it
        link, mode = hil.link, hil.mode
        extra.update(hil.info)
        hil_side = hil

        def restart_hil() -> None:  # flight_restart fault: gnc_flight stopped and started again
            hil_side.restart(rd.file("flight-restarted.log"))
        restart = restart_hil
    flight_summary: dict[str, Any] = {}
    runner: Runner | None = None
    try:
        faults = sc.spec.faults if sc.spec is not None else []
        if faults:  # on the ground's side of the link: the same in SIL and HIL
            link = FaultInjector(faults, link, sc.seed, restart_flight=restart)
        runner = Runner(sc, link, rd, lockstep=not req.realtime, status_timeout_s=req.status_timeout_s,
                        progress=req.progress, measure_sil_time=(req.mode == "sil"), actuation=req.actuation,
                        # lockstep SIL without faults is the only run the exchange serves: only it needs the library
                        exchange=native_library(req.exchange, EXCHANGE_LIBRARY, req.exchange_lib)
                        if req.mode == "sil" and not req.realtime and not faults else None,
                        row_format=native_library(req.exchange, ROW_FORMAT_LIBRARY))
        extra["exchange"] = runner.exchange
        extra["telemetry_format"] = runner.telemetry_format
        if hil is not None:
            hil.open()  # real time: no alignment needed, the flight phase-locks its timer to the ticks
        loop0 = time.monotonic()
        result = runner.run()
        extra["loop_wall_s"] = round(time.monotonic() - loop0, 3)
        if result.reason == "interrupted":
            raise KeyboardInterrupt  # a signal is not an outcome: keep what was recorded, say why, no summary
        if hil is not None:
            died = not hil.flight.alive()
            flight_summary = hil.stop()
            status = flight_summary.get("exit_status")
            if not hil.external and (died or status != 0) and result.outcome in ("completed",):
                result.outcome, result.reason = "failed", f"flight process died (status {status})" if died else \
                    f"flight side ended with status {status}"
    except BaseException as exc:
        if hil is not None:  # any failure on this side ends the flight side (and the VM)
            hil.kill()
        if runner is not None:
            runner.close()  # flush the telemetry recorded so far
        _write_failure(rd, exc)
        raise
    assert runner is not None
    link.close()
    tel_sha, _ = runner.close()
    rejects = dict(runner.icd.rejects.as_dict())
    frames = {"tx": link.tx, "rx": link.rx, "rejected": rejects, "lost": runner.icd.lost_by_name()}
    if flight_summary.get("rejects"):
        frames["flight_rejected"] = flight_summary["rejects"]
    elif result.flight_rejects:
        frames["flight_rejected"] = {k.removeprefix("rej_"): v for k, v in runner.flight_reject_totals.totals().items()}
    if flight_summary:
        extra["flight_process"] = flight_summary
        if "period_s" in flight_summary:
            extra["flight_period_s"] = flight_summary["period_s"]
        if "thrusters" in flight_summary:
            extra["flight_thrusters"] = flight_summary["thrusters"]
    if req.actuation is not None:
        extra["allocation_experiment"] = req.actuation.finish(runner.world.vehicle.mass_kg)
    cycle_us = result.cycle_us
    if flight_summary.get("cycle_us"):
        extra["gnc_cycle_time_source"] = "flight process: CLOCK_MONOTONIC around each GNC cycle"
        gnc = gnc_stats([], result.sdre_iters)
        gnc.update({f"cycle_us_{k}": v for k, v in flight_summary["cycle_us"].items()
                    if k in ("p50", "p99", "max")})
    else:
        # SIL: wall time of the in-process call that feeds one cycle's frames and runs it, ctypes included
        # (the compiled exchange's call also encodes the ground's frames; the Python path encodes before it).
        extra["gnc_cycle_time_source"] = (
            "SIL: wall time of the compiled exchange (ground encode, in-process cycle, decode)"
            if runner.exchange == "compiled" else
            "SIL: wall time of the in-process frames + cycle call (ctypes included)")
        gnc = gnc_stats(cycle_us, result.sdre_iters)
    result.deadline_misses = int(flight_summary.get("deadline_misses", result.deadline_misses))
    extra["ground_commands_sent"] = runner.world.commands_sent
    extra["status_timeouts"] = result.timeouts
    extra["success"] = dataclasses.asdict(sc.success)
    extra["late_status"] = result.late_status
    thr = runner.world.truth.thrusters
    extra["faults"] = (link.summary(runner.world.truth.impulse_ns, thr.isolated_periods)
                       if isinstance(link, FaultInjector) else [])
    extra["fdir"] = runner.valves.summary()
    if sil_link is not None:
        # the FDIR's margins since the last (re-)initialisation: SIL can read them from the node
        extra["fdir"]["margins"] = sil_link.fdir_margins()
    final = write_summary(rd, sc, mode, not req.realtime, result, runner.world, tel_sha,
                          time.monotonic() - wall0, frames, gnc, extra)
    print(f"run directory: {final}")
    if req.report:
        render_report(final)
    outcome = _read_outcome(final)
    return (0 if outcome in ("berthed", "completed") else 1), final


def _write_failure(rd: RunDir, exc: BaseException) -> None:
    """``failure.txt`` in the unfinished run directory: why there is no summary."""
    why = "interrupted by a signal" if isinstance(exc, KeyboardInterrupt) else f"{type(exc).__name__}: {exc}"
    try:
        rd.write_text("failure.txt", f"run not finished: {why}\n"
                                     "no summary.json; telemetry.csv and can.log hold the run up to here\n")
    except OSError:
        pass  # the directory itself is gone or unwritable: nothing more to say


def render_report(run_dir: Path) -> None:
    from ground_sim import report  # matplotlib: only once the run is over

    print(f"report: {report.render(run_dir)}")


def _read_outcome(path: Path) -> str:
    import json
    return str(json.loads((path / "summary.json").read_text())["outcome"])
