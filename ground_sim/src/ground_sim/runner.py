"""The closed loop: truth -> sensors -> frames -> flight code -> thruster frames -> truth.

Lockstep (default): for cycle k the ground sends the sensor frames, then the
tick (k, t_k); the flight code runs exactly one cycle and answers with its
thruster, telemetry and status frames (status last, echoing k); the ground
waits for that status (timeout: counted, reported; three in a row end the run
as ``failed``), applies the on-times over [t_k, t_k + T] and integrates.

Real time (HIL only): the ground paces itself to the wall clock (period k
starts at t0 + k T) and the flight process runs on its own timer, phase-locked
to the ticks (gnc_flight: its cycle runs a tenth of a period after each tick).
Period k's command is applied over period k, as in lockstep, when its status
(echoing k) comes within the period; a status that does not is late (counted)
and the period runs with no command (valves closed), never with a stale one.
Without a tick (a ground pause) the flight's own-timed cycle counts: its status
echoes the last tick's cycle and its GNC_VALVE the periods since (``untimed``);
a status echoing k wins over it.
"""

from __future__ import annotations

import copy
import math
import statistics
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ground_sim.counters import WrappedCounters
from ground_sim.exchange import CompiledExchange
from ground_sim.faults import FaultInjector, ValveLog
from ground_sim.icd import FLIGHT_TO_GROUND, MODES, REASONS, THRUSTER_COUNT, Icd, name_of, signal_bits
from ground_sim.link import Frame, Link, SilLink
from ground_sim.progress import Progress
from ground_sim.row_format import RowFormatter
from ground_sim.rundir import RunDir, TelemetryWriter
from ground_sim.scenario import Scenario
from ground_sim.world import (COMMAND_MESSAGES, EPHEMERIS_MESSAGES, SENSOR_MESSAGES, TICK_MESSAGES, UplinkGroup, World,
                              encode_group)

THRUSTERS = THRUSTER_COUNT
MAX_CONSECUTIVE_TIMEOUTS = 3
CYCLE_MOD = 1 << signal_bits("GNC_STATUS", "cycle")   # the cycle field (GND_TICK's is as wide: ICD)
UNTIMED_MAX = 255              # GNC_VALVE.untimed saturates here

TELEMETRY_COLUMNS: tuple[str, ...] = (
    ("cycle", "t_s", "mode", "solver", "reason", "sdre_iter")
    + ("rho_x_m", "rho_y_m", "rho_z_m", "v_x_mps", "v_y_mps", "v_z_mps", "range_m")
    + ("q_cl_w", "q_cl_x", "q_cl_y", "q_cl_z", "w_x_rps", "w_y_rps", "w_z_rps")
    + ("att_err_deg", "rel_att_deg")
    + ("torque_cmd_x_nm", "torque_cmd_y_nm", "torque_cmd_z_nm", "force_cmd_x_n", "force_cmd_y_n", "force_cmd_z_n")
    + tuple(f"t_on_{j}_s" for j in range(THRUSTERS))
    + ("dv_cum_mps",)
    + ("hp_index", "nav_status", "nav_x_m", "nav_y_m", "nav_z_m", "nav_vx_mps", "nav_vy_mps", "nav_vz_mps",
       "nav_sig_pos_m", "nav_sig_vel_mps", "suite")
    + ("att_ref", "tgt_att")
)
MODE_SAFE, MODE_BERTHED = MODES["SAFE"], MODES["BERTHED"]
NAV_FIELDS = {"GNC_TLM_NAV_XY": ("nav_x", "nav_y"), "GNC_TLM_NAV_Z": ("nav_z", "hp_index", "nav_status"),
              "GNC_TLM_NAV_VEL": ("nav_vx", "nav_vy", "nav_vz"), "GNC_TLM_NAV_SIG": ("sig_pos", "sig_vel")}


@dataclass
class CycleOutput:
    """What the flight code produced in one cycle (decoded)."""

    on_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(THRUSTERS))
    status: dict[str, Any] | None = None
    torque: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    force: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    timing: dict[str, Any] | None = None
    flight_rejects: dict[str, Any] | None = None
    nav: dict[str, float] = field(default_factory=dict)
    valve: dict[str, Any] | None = None   # GNC_VALVE: the FDIR's latch-valve command and counters


#: (cycle output, the frame's signals): a dict (``Icd.check``) or the compiled exchange's decoded values
Absorber = Callable[[CycleOutput, Any], None]
_VECTORS = {"GNC_TLM_TORQUE": ("torque", ("torque_x", "torque_y", "torque_z")),
            "GNC_TLM_FORCE": ("force", ("force_x", "force_y", "force_z"))}
_WHOLE = {"GNC_STATUS": "status", "GNC_TLM_TIMING": "timing", "GNC_TLM_RX": "flight_rejects", "GNC_VALVE": "valve"}


def absorber(name: str, index: Mapping[str, int] | None = None,
             whole: Callable[[Any], dict[str, Any]] | None = None) -> Absorber | None:
    """How a decoded flight frame of message ``name`` goes into the cycle's output (None: not used).

    The frame's signals come as ``Icd.check``'s dictionary (``index`` None), or as the compiled exchange's
    decoded values: signal ``key`` at ``index[key]``, ``whole(values)`` the dictionary. Built once per frame
    ID (the runner's and the exchange's tables), so the per-frame work is one call with its keys fixed.
    """
    at: Callable[[str], Any] = (lambda key: key) if index is None else index.__getitem__
    as_dict: Callable[[Any], dict[str, Any]] = whole if whole is not None else (lambda sig: sig)
    if name.startswith("GNC_THR_"):
        base = 4 * "ABCD".index(name[-1])
        slots = tuple((base + j, at(f"t_on_{base + j}")) for j in range(4))

        def thr(out: CycleOutput, sig: Any) -> None:
            on = out.on_times
            for j, key in slots:
                on[j] = float(sig[key])
        return thr
    if name in NAV_FIELDS:
        nav_slots = tuple((key, at(key)) for key in NAV_FIELDS[name])

        def nav(out: CycleOutput, sig: Any) -> None:
            for key, i in nav_slots:
                out.nav[key] = float(sig[i])
        return nav
    if name in _VECTORS:
        attr, keys = _VECTORS[name]
        kx, ky, kz = (at(key) for key in keys)

        def vec(out: CycleOutput, sig: Any) -> None:
            setattr(out, attr, np.array([sig[kx], sig[ky], sig[kz]], dtype=float))
        return vec
    if name in _WHOLE:
        attr_whole = _WHOLE[name]

        def keep(out: CycleOutput, sig: Any) -> None:
            setattr(out, attr_whole, as_dict(sig))
        return keep
    return None


@dataclass
class LoopResult:
    cycles: int = 0
    outcome: str = "completed"
    reason: str = ""
    timeouts: int = 0
    late_status: int = 0
    cycle_us: list[float] = field(default_factory=list)
    sdre_iters: list[int] = field(default_factory=list)
    deadline_misses: int = 0
    flight_rejects: dict[str, Any] = field(default_factory=dict)
    last_status: dict[str, Any] = field(default_factory=dict)


class Actuation(Protocol):
    """A strategy that replaces the on-times the flight commanded before the world applies them.

    The product flies the flight's own on-times (no strategy); a study (for instance the per-cycle optimal
    allocation of ``gnc_studies``) injects one to answer a what-if question. Lockstep SIL only: the ground
    then owns what the thrusters do, which no real bus would allow.
    """

    label: str  # summary.json "allocation"

    def start(self, run_dir: RunDir, period_s: float, min_on_s: float) -> None: ...

    def on_times(self, k: int, out: CycleOutput) -> NDArray[np.float64]: ...

    def finish(self, mass_kg: float) -> dict[str, Any]: ...


class Runner:
    """Runs one scenario over one link and writes the run directory."""

    def __init__(self, scenario: Scenario, link: Link, run_dir: RunDir, *, lockstep: bool = True,
                 status_timeout_s: float = 5.0, progress: bool = True, measure_sil_time: bool = False,
                 actuation: Actuation | None = None, exchange: Path | None = None,
                 row_format: Path | None = None) -> None:
        if actuation is not None and not (lockstep and isinstance(link, SilLink)):
            raise ValueError("an actuation strategy runs in lockstep SIL only")
        self.sc = scenario
        self.link = link
        self.rd = run_dir
        self.lockstep = lockstep
        self.timeout = status_timeout_s
        self.icd = Icd()
        self.world = World(scenario)
        self.progress = Progress(scenario.cycles, scenario.control_period_s, enabled=progress)
        self.measure_sil_time = measure_sil_time
        self.faults = link if isinstance(link, FaultInjector) else None   # a scenario with faults: the wrapped link
        # ``row_format``: the library that formats the lines (the same bytes as Python's)
        formatter = RowFormatter(row_format) if row_format is not None else None
        self.telemetry = TelemetryWriter(run_dir.file("telemetry.csv"),
                                         TELEMETRY_COLUMNS + (FaultInjector.COLUMNS if self.faults else ()),
                                         binary=run_dir.file("telemetry.npy"),  # the report reads the .npy
                                         formatter=formatter)
        self.timing = TelemetryWriter(run_dir.file("timing.csv"), ("cycle", "cycle_time_us", "deadline_misses"),
                                      binary=run_dir.file("timing.npy"), formatter=formatter)
        self.result = LoopResult()
        self.actuation = actuation
        self.flight_reject_totals = WrappedCounters()  # GNC_TLM_RX counts are 10 bits: unwrap them
        self.valves = ValveLog()
        self._absorbers: dict[int, Absorber | None] = {}   # frame ID -> absorber (built at first sight)
        # the in-process flight (no fault injector between): its frames are collected in one drain
        self._sil = link if isinstance(link, SilLink) else None
        # lockstep SIL without a fault injector: the cycle's frames through the compiled exchange
        # (``exchange``: its library), else frame by frame in Python
        self._exchange: CompiledExchange | None = None
        if exchange is not None and self._sil is not None and lockstep:
            self._exchange = CompiledExchange(exchange, self.icd, self._sil,
                                              (SENSOR_MESSAGES, EPHEMERIS_MESSAGES, COMMAND_MESSAGES, TICK_MESSAGES),
                                              absorber)
        #: "compiled" or "python": how this run's SIL frames were exchanged and its telemetry lines formatted
        self.exchange = "compiled" if self._exchange is not None else "python"
        self.telemetry_format = "compiled" if row_format is not None else "python"
        if not lockstep:
            self._warm_up()

    def _warm_up(self) -> None:
        """Real time: run one cycle of the ground on a copy of the world before the clock starts.

        A run's first cycle costs more than the others (the compiled kernels' library loads, lazily
        imported modules come in; when the kernels were numba's, a cold cache cost 9.5 s in the first
        period, which then sent 22 periods in one burst): pay it before the flight's clock runs. The
        copy (and its own codec, so no E2E counter moves) leaves the run untouched.
        """
        w = copy.deepcopy(self.world)
        w.uplink_frames(Icd(), 0)
        w.telemetry_row(0, {}, np.zeros(3), np.zeros(3), np.zeros(THRUSTERS), {})
        w.step(np.zeros(THRUSTERS), self.sc.control_period_s)

    # -- one cycle ---------------------------------------------------------------------------
    def _collect_lockstep(self, k: int) -> CycleOutput | None:
        out = self._partial = CycleOutput()   # kept: what came before a status lost to a fault
        sil = self._sil
        if sil is not None:
            # in-process flight: its whole output is there already; what follows our status stays queued
            frames = sil.drain()
            for i, frame in enumerate(frames):
                if self._take(out, frame) and out.status is not None and int(out.status["cycle"]) == k % CYCLE_MOD:
                    sil.unread(frames[i + 1:])
                    return out
                if out.status is not None:
                    out.status = None  # a status of an older cycle: keep waiting for ours
            return None
        end = time.monotonic() + self.timeout
        while (left := end - time.monotonic()) > 0:
            frame = self.link.recv(left)
            if frame is None:
                break
            if self._take(out, frame) and out.status is not None and int(out.status["cycle"]) == k % CYCLE_MOD:
                return out
            if out.status is not None:
                out.status = None  # a status of an older cycle: keep waiting for ours
        return None

    def _collect_realtime(self, k: int, deadline: float, tick_withheld: bool) -> CycleOutput | None:
        """Real time: period k's frames, up to its status, received before ``deadline`` (None: late).

        Frames before a status of another period (a late one) belong to that period and are dropped
        with it. Period k's status echoes k. A cycle the flight ran on its own time (no tick since
        cycle c, ``untimed`` u periods; with its GNC_VALVE lost or u saturated: any, if the ground
        withheld this tick itself) counts when c + u = k and no status echoing k comes: at once if the
        ground withheld the tick, else at the deadline (a late tick: the flight ran its own cycle just
        before the tick and then the tick's, whose command, made with this period's inputs, wins).
        """
        own: CycleOutput | None = None
        out = self._partial = CycleOutput()
        while (left := deadline - time.monotonic()) > 0:
            frame = self.link.recv(left)
            if frame is None:
                if self.faults is not None and self.faults.status_lost:
                    return None  # the status was lost on the bus (injected): nothing more this period
                continue
            if not self._take(out, frame) or out.status is None:
                continue
            c = int(out.status["cycle"])
            if c == k % CYCLE_MOD:
                return out
            u = int(out.valve["untimed"]) if out.valve is not None else None
            placed = u is not None and 0 < u < UNTIMED_MAX and (c + u) % CYCLE_MOD == k % CYCLE_MOD
            if own is None and (placed or (tick_withheld and (u is None or u == UNTIMED_MAX))):
                if tick_withheld:
                    return out
                own = out
            out = self._partial = CycleOutput()  # another cycle's status: what follows is a new cycle
        return own

    def _exchange_cycle(self, k: int, ex: CompiledExchange, uplink: list[tuple[UplinkGroup, list[float]]]
                        ) -> CycleOutput | None:
        """Lockstep SIL through the compiled exchange: cycle k's frames (the tick last) out, the flight's
        answer in (None: no status of cycle k)."""
        ours, values, received = ex.cycle(k, uplink)
        out = self._partial = CycleOutput()
        for fn in received:
            fn(out, values)
        return out if ours else None

    def _absorb(self, out: CycleOutput, fid: int, sig: dict[str, Any]) -> None:
        fn = self._absorbers.get(fid)
        if fn is None and fid not in self._absorbers:
            fn = self._absorbers[fid] = absorber(self.icd.name_of(fid))
        if fn is not None:
            fn(out, sig)

    def _take(self, out: CycleOutput, frame: Frame) -> bool:
        fid, data = frame
        sig = self.icd.check(fid, data, block=FLIGHT_TO_GROUND)
        if sig is None:
            return False
        self._absorb(out, fid, sig)
        return True

    def _record(self, k: int, out: CycleOutput) -> None:
        st = out.status or {}
        row = self.world.telemetry_row(k, st, out.torque, out.force, out.on_times, out.nav)
        thr = self.world.truth.thrusters
        if out.valve is not None:  # the latch valves follow the flight's last GNC_VALVE (a lost one: as they were)
            thr.set_isolated(int(out.valve["iso_mask"]))
        self.valves.note(self.world.t, out.valve)
        if self.faults is not None:
            row.extend(self.faults.columns(thr.isolated, self.world.truth.impulse_ns))
        self.telemetry.write(row)
        if out.timing is not None:
            cyc_us = float(out.timing["cycle_time"]) * 1e6
            self.timing.write((k, cyc_us, int(out.timing["deadline_misses"])))
            self.result.deadline_misses = int(out.timing["deadline_misses"])
        if st:
            self.result.sdre_iters.append(int(st["sdre_iter"]))
            self.result.last_status = st
        if out.flight_rejects is not None:
            self.result.flight_rejects = out.flight_rejects
            self.flight_reject_totals.update(out.flight_rejects)

    def run(self) -> LoopResult:
        r = self.result
        period = self.sc.control_period_s
        consecutive = 0
        t0_wall = time.monotonic()
        try:
            for k in range(self.sc.cycles):
                if self.faults is not None:
                    self.faults.begin_cycle(k, self.world.t, self.world.truth.thrusters)
                if self._exchange is not None:
                    uplink = self.world.uplink(k)
                    uplink.append(self._tick(k))
                    t_call = time.perf_counter()
                    out = self._exchange_cycle(k, self._exchange, uplink)
                elif self.lockstep:
                    frames = self._uplink_frames(k)
                    t_call = time.perf_counter()
                    self.link.send(frames)
                    # No tick reached the flight (an injected fault): no cycle, nothing to wait for.
                    withheld = self.faults is not None and self.faults.tick_withheld
                    out = CycleOutput() if withheld else self._collect_lockstep(k)
                if self.lockstep:
                    if out is None and self.faults is not None and self.faults.status_lost:
                        out = self._partial  # the flight ran; only its status was lost (injected)
                    if self.measure_sil_time:
                        r.cycle_us.append((time.perf_counter() - t_call) * 1e6)
                    if out is None:
                        r.timeouts += 1
                        consecutive += 1
                        out = CycleOutput()  # no command: thrusters off for this period
                        if consecutive >= MAX_CONSECUTIVE_TIMEOUTS:
                            r.outcome, r.reason = "failed", f"no status from the flight code for {consecutive} cycles"
                            break
                    else:
                        consecutive = 0
                        if self.actuation is not None and out.status is not None:
                            out.on_times = self.actuation.on_times(k, out)
                else:
                    frames = self._uplink_frames(k)
                    start, deadline = t0_wall + k * period, t0_wall + (k + 1) * period
                    if (ahead := start - time.monotonic()) > 0.002:
                        time.sleep(ahead - 0.002)
                    while time.monotonic() < start:
                        time.sleep(0.0005)
                    self.link.send(frames)
                    withheld = self.faults is not None and self.faults.tick_withheld
                    got = self._collect_realtime(k, deadline, withheld)
                    if got is None and self.faults is not None and self.faults.status_lost:
                        got = self._partial  # the flight ran; only its status was lost (injected)
                    if got is None:
                        r.late_status += 1
                        got = CycleOutput()  # no command in time: the valves stay closed this period
                    out = got
                self._record(k, out)
                r.cycles = k + 1  # one telemetry row per counted cycle, even if interrupted below
                self.world.note_status(out.status)
                if out.status is not None and int(out.status["mode"]) == MODE_BERTHED:
                    r.reason = "flight reports BERTHED (contact)"
                    break  # contact: the flight has berthed; judge the state at this instant
                self.world.note_command(out.status, out.force, out.torque, out.on_times)
                on_times = out.on_times if self.faults is None else self.faults.actuate(out.on_times, period)
                event = self.world.step(on_times, period)
                self.progress.update(k + 1)
                if event:
                    r.outcome, r.reason = "failed", event
                    break
            if not self.lockstep:
                # the last period lasts its period too (its command was taken early): the loop's wall
                # time is the simulated time
                while (left := t0_wall + r.cycles * period - time.monotonic()) > 0:
                    time.sleep(left)
        except KeyboardInterrupt:
            r.outcome, r.reason = "failed", "interrupted"
        except (RuntimeError, ValueError, FloatingPointError, OSError) as exc:
            # The run cannot go on (integration failure, bus error, ...): finish it as failed with the
            # reason, keeping the telemetry and the bus log up to here.
            traceback.print_exc()
            r.outcome, r.reason = "failed", f"{type(exc).__name__}: {exc}"
        finally:
            self.progress.close(r.cycles)
            if self._exchange is not None:
                self._exchange.settle()   # the compiled side's frame counts into the link's and the ICD's
        return r

    def _uplink_frames(self, k: int) -> list[Frame]:
        """Cycle k's ground frames encoded one by one, the tick last (the path without the exchange)."""
        frames = self.world.uplink_frames(self.icd, k)
        frames.extend(encode_group(self.icd, *self._tick(k)))
        return frames

    def _tick(self, k: int) -> tuple[UplinkGroup, list[float]]:
        """GND_TICK of cycle k: its cycle counter and the simulated time, sent last."""
        return TICK_MESSAGES, [float(k % CYCLE_MOD), self.world.t]

    def close(self) -> tuple[str, str]:
        return self.telemetry.close(), self.timing.close()


def percentile(xs: list[float], q: float) -> float:
    if not xs:
        return float("nan")
    s = sorted(xs)
    i = min(len(s) - 1, max(0, int(math.ceil(q / 100.0 * len(s))) - 1))
    return float(s[i])


def gnc_stats(cycle_us: list[float], iters: list[int]) -> dict[str, float | None]:
    def f(x: float) -> float | None:
        return None if math.isnan(x) else round(x, 3)
    return {
        "cycle_us_p50": f(statistics.median(cycle_us)) if cycle_us else None,
        "cycle_us_p99": f(percentile(cycle_us, 99.0)),
        "cycle_us_max": f(max(cycle_us)) if cycle_us else None,
        "sdre_iter_mean": round(statistics.fmean(iters), 3) if iters else 0.0,
        "sdre_iter_max": max(iters) if iters else 0,
    }


def write_summary(rd: RunDir, sc: Scenario, mode: str, lockstep: bool, result: LoopResult, world: World,
                  telemetry_sha: str, wall_s: float, frames: dict[str, Any], gnc: dict[str, Any],
                  extra: dict[str, Any]) -> Path:
    outcome = result.outcome
    final = world.final_errors()
    judged = world.truth_judge.summary()
    judged["min_range_m"] = min(judged["min_range_m"], world.min_range_m)
    if outcome == "completed":
        flight_mode = int(result.last_status.get("mode", -1)) if result.last_status else -1
        if flight_mode == MODE_SAFE:
            outcome = "aborted"
            result.reason = f"flight in SAFE, reason {name_of(REASONS, int(result.last_status['reason']))}"
        else:
            outcome = world.judge(final)
    summary: dict[str, Any] = {
        "scenario": sc.name,
        "mode": mode,
        "lockstep": lockstep,
        "seed": sc.seed,
        "cycles": result.cycles,
        "sim_time_s": round(world.t, 6),
        "wall_time_s": round(wall_s, 3),
        "outcome": outcome,
        "reason": result.reason,
        "final": final,
        "delta_v_mps": world.delta_v_mps,
        "delta_v": world.dv.summary(),
        "min_range_m": world.min_range_m,
        "cone_violations": world.cone_violations,
        **judged,
        "hold_point_arrivals": world.hold_point_arrivals,
        "frames": frames,
        "deadline_misses": result.deadline_misses,
        "gnc": gnc,
        "telemetry_sha256": telemetry_sha,
    }
    if world.truth_judge.collision:
        summary["outcome"] = "collision"  # wins over every other outcome
    summary.update(extra)
    return rd.finish(summary)
