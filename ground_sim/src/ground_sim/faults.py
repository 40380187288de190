"""Fault injection on the ground's side of the link: the scenario's ``faults:`` list, typed and applied.

Every fault acts where the ground owns the system: on the frames it puts on the bus or takes from it (the
same bytes in SIL and HIL, so a fault is applied identically in both), on the thruster on-times and thrust
before the truth integrates them, and on the flight side only through what a test bench can do to a box
(re-initialise or restart it). Times are simulated seconds from the scenario start; a window is
``start_s <= t < end_s`` with t the time of the cycle (the tick's time); ``end_s`` omitted means to the
end of the run. Random faults draw from their own generator, derived from the scenario seed, in frame
order, so a run with faults is reproducible bit for bit and a run without faults draws nothing.

Fault types (``type:``)

* ``frame_loss`` {frames, probability, burst, window}: each selected frame, unless already lost in a
  burst, starts a loss with ``probability``; a loss drops ``burst`` consecutive frames of that ID.
* ``frame_delay`` {frames, cycles, window}: selected ground->flight frames are held and sent ``cycles``
  cycles later, first in that cycle's batch. Ticks and flight frames cannot be delayed (in lockstep a
  late tick or status is a missing one: use ``tick_stop`` or ``frame_loss``).
* ``frame_corrupt`` {frames, probability, bits, window}: a selected frame is hit with ``probability``;
  a hit flips ``bits`` distinct random bits of its 8 bytes (the receiver's CRC check then rejects it).
* ``sensor_outage`` {sensor, mode, window}: ``mode: invalid`` (default) clears the sensor's validity
  flag in SNS_POS_Z (isl/nac/wac: valid_pos and valid_vel, wac also valid_tgt_att; star_tracker:
  valid_att; gyro: valid_rate; dcam: the `valid` of SNS_DCAM_POS and SNS_DCAM_ATT); ``mode: absent``
  does not send the frames that carry it (isl/nac/wac: SNS_POS_XY and SNS_VEL, wac also SNS_TGT_ATT;
  star_tracker: SNS_ATT; gyro: SNS_RATE; dcam: SNS_DCAM_POS and SNS_DCAM_ATT). A relative sensor
  (isl, nac, wac) is out only while it is the active suite (SNS_POS_Z.suite).
* ``sensor_bias`` {sensor, bias, window}: adds ``bias`` to what the sensor reports: isl/nac/wac
  position [m, LVLH] while that suite is active; dcam position [m, LVLH]; star_tracker a rotation vector [deg, body axes]
  composed on the right of q_c/l; gyro [rad/s, body axes].
* ``thruster_stuck_on`` / ``thruster_stuck_off`` {thruster, window}: the valve is open (full period) or
  closed whatever the flight commands.
* ``thruster_degraded`` {thruster, factor, window}: the thruster delivers ``factor`` times its thrust.
* ``tick_stop`` {window}: the ground sends no GND_TICK. In lockstep the flight runs no cycle without a
  tick (it sends nothing) and each PWM command covers one period only, so the valves stay closed: the
  runner steps the world with zero on-times and does not count a status timeout. In real time (HIL)
  the flight keeps cycling on its own timer and what it commands is applied as usual.
* ``flight_restart`` {t_s}: at the first cycle with t >= t_s the flight is re-initialised before that
  cycle's frames (SIL: ``gnc_node_init`` again, in the scenario's start mode; HIL: gnc_flight stopped
  and started again). Its receiver and transmitter restart their E2E counters.
* ``ground_restart``: not supported (an error at load): the simulator cannot restart itself mid-run
  and keep its truth.

Frame selections (``frames:``): ``all`` (both directions), ``ground`` (every ground->flight frame),
``flight`` (every flight->ground frame), ``sensors`` (SNS_*), ``ticks`` (GND_TICK), ``commands``
(GND_CMD), ``ephemeris`` (GND_EPH_*), ``thrusters`` (GNC_THR_*), or a list of ICD frame IDs or names.
A lost or corrupted GNC_THR_* frame leaves its four thrusters off for that period (the valve drivers
never got it); a lost or corrupted GNC_STATUS ends that cycle's wait at once and the on-times received
before it are applied (not a status timeout: the loss is the injected fault, not a dead flight).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from ground_sim import icd
from ground_sim import quaternion as quat

if TYPE_CHECKING:
    from ground_sim.link import Link

Frame = tuple[int, bytes]
Arr = NDArray[np.float64]
#: The fault generator's spawn key under the scenario seed (the truth and the sensors use their own).
FAULT_STREAM = 0xFA
MAX_FAULTS = 32   # the telemetry's fault_mask has one bit per entry
SENSORS = ("isl", "nac", "wac", "star_tracker", "gyro")
FRAME_GROUPS = ("all", "ground", "flight", "sensors", "ticks", "commands", "ephemeris", "thrusters")

Time = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0)]
Prob = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=1.0)]
ThrusterIndex = Annotated[int, Strict(), Field(ge=0, le=icd.THRUSTER_COUNT - 1,
                                               description="thruster index as in the ICD (0-based)")]
BiasEl = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1.0e4, le=1.0e4)]


def _ids_of(name: str) -> frozenset[int]:
    db = icd.load_database()
    by = {str(m.name): int(m.frame_id) for m in db.messages}
    ground = frozenset(i for i in by.values() if i in icd.GROUND_TO_FLIGHT)
    flight = frozenset(i for i in by.values() if i in icd.FLIGHT_TO_GROUND)
    prefix = {"sensors": "SNS_", "ticks": "GND_TICK", "commands": "GND_CMD", "ephemeris": "GND_EPH_",
              "thrusters": "GNC_THR_"}
    if name == "all":
        return ground | flight
    if name == "ground":
        return ground
    if name == "flight":
        return flight
    return frozenset(i for n, i in by.items() if n.startswith(prefix[name]))


def _frame_id(x: int | str) -> int:
    db = icd.load_database()
    if isinstance(x, str):
        try:
            return int(db.get_message_by_name(x).frame_id)
        except KeyError:
            raise ValueError(f"frames: {x!r} is not a frame of the ICD") from None
    try:
        db.get_message_by_frame_id(x)
    except KeyError:
        raise ValueError(f"frames: {x:#x} is not a frame ID of the ICD") from None
    return x


Frames = Union[Literal["all", "ground", "flight", "sensors", "ticks", "commands", "ephemeris", "thrusters"],
               Annotated[list[Union[Annotated[int, Strict()], Annotated[str, Strict()]]], Field(min_length=1)]]


class _Fault(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    def window(self) -> tuple[float, float]:
        return 0.0, math.inf

    def active(self, t: float) -> bool:
        a, b = self.window()
        return a <= t + 1e-9 and t + 1e-9 < b


class _Windowed(_Fault):
    start_s: Time = Field(0.0, description="window start [s from the scenario start]")
    end_s: Time | None = Field(None, description="window end [s]; omitted: to the end of the run")

    def window(self) -> tuple[float, float]:
        return self.start_s, math.inf if self.end_s is None else self.end_s

    @model_validator(mode="after")
    def _order(self) -> _Windowed:
        if self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError(f"end_s: expected > start_s ({self.start_s:g} s), got {self.end_s:g}")
        return self


class _FrameFault(_Windowed):
    frames: Frames = Field("all", description="all | ground | flight | sensors | ticks | commands | ephemeris "
                                              "| thrusters, or a list of ICD frame IDs or names")

    @model_validator(mode="after")
    def _known(self) -> _FrameFault:
        if isinstance(self.frames, list):
            for x in self.frames:
                _frame_id(x)
        return self

    def ids(self) -> frozenset[int]:
        if isinstance(self.frames, str):
            return _ids_of(self.frames)
        return frozenset(_frame_id(x) for x in self.frames)


class FrameLoss(_FrameFault):
    type: Literal["frame_loss"]
    probability: Prob = Field(description="chance that a selected frame starts a loss")
    burst: Annotated[int, Strict(), Field(ge=1, le=10_000)] = Field(1, description="frames of one ID lost per loss")


class FrameDelay(_FrameFault):
    type: Literal["frame_delay"]
    cycles: Annotated[int, Strict(), Field(ge=1, le=1000)] = Field(description="delay [control cycles]")

    @model_validator(mode="after")
    def _uplink(self) -> FrameDelay:
        bad = self.ids() - (_ids_of("ground") - _ids_of("ticks"))
        if bad:
            raise ValueError("frames: only ground->flight frames other than GND_TICK can be delayed "
                             "(a late tick or status is a missing one in lockstep: use tick_stop or frame_loss)")
        return self


class FrameCorrupt(_FrameFault):
    type: Literal["frame_corrupt"]
    probability: Prob = Field(description="chance that a selected frame is corrupted")
    bits: Annotated[int, Strict(), Field(ge=1, le=64)] = Field(1, description="distinct bits flipped per hit")


class SensorOutage(_Windowed):
    type: Literal["sensor_outage"]
    sensor: Literal["isl", "nac", "wac", "dcam", "star_tracker", "gyro"]
    mode: Literal["invalid", "absent"] = "invalid"


class SensorBias(_Windowed):
    type: Literal["sensor_bias"]
    sensor: Literal["isl", "nac", "wac", "dcam", "star_tracker", "gyro"]
    bias: tuple[BiasEl, BiasEl, BiasEl] = Field(description="isl/nac/wac/dcam: m (LVLH); star_tracker: deg "
                                                            "(rotation vector, body); gyro: rad/s (body)")


class ThrusterStuckOn(_Windowed):
    type: Literal["thruster_stuck_on"]
    thruster: ThrusterIndex


class ThrusterStuckOff(_Windowed):
    type: Literal["thruster_stuck_off"]
    thruster: ThrusterIndex


class ThrusterDegraded(_Windowed):
    type: Literal["thruster_degraded"]
    thruster: ThrusterIndex
    factor: Prob = Field(description="fraction of the nominal thrust delivered")


class TickStop(_Windowed):
    type: Literal["tick_stop"]


class FlightRestart(_Fault):
    type: Literal["flight_restart"]
    t_s: Time = Field(description="re-initialise the flight at the first cycle with t >= t_s [s]")

    def window(self) -> tuple[float, float]:
        return self.t_s, math.inf


class GroundRestart(_Fault):
    type: Literal["ground_restart"]
    t_s: Time = 0.0

    @model_validator(mode="after")
    def _unsupported(self) -> GroundRestart:
        raise ValueError("type: ground_restart is not supported (the simulator cannot restart itself "
                         "mid-run and keep its truth)")


FaultSpec = Annotated[Union[FrameLoss, FrameDelay, FrameCorrupt, SensorOutage, SensorBias, ThrusterStuckOn,
                            ThrusterStuckOff, ThrusterDegraded, TickStop, FlightRestart, GroundRestart],
                      Field(discriminator="type")]
FAULT_TYPES: tuple[str, ...] = ("frame_loss", "frame_delay", "frame_corrupt", "sensor_outage", "sensor_bias",
                                "thruster_stuck_on", "thruster_stuck_off", "thruster_degraded", "tick_stop",
                                "flight_restart", "ground_restart")


def check_windows(faults: Sequence[_Fault], duration_s: float) -> None:
    """A window (or an event time) outside the run is an error naming the entry and the field."""
    for i, f in enumerate(faults):
        a, b = f.window()
        key = "t_s" if isinstance(f, FlightRestart) else "start_s"
        if a >= duration_s:
            raise ValueError(f"faults[{i}].{key}: at or after the end of the run ({a:g} >= {duration_s:g} s)")
        if isinstance(f, _Windowed) and f.end_s is not None and f.end_s > duration_s:
            raise ValueError(f"faults[{i}].end_s: after the end of the run ({f.end_s:g} > {duration_s:g} s)")


# -- applying them ------------------------------------------------------------------------------------
_SUITE_OF = {"isl": icd.SUITES.get("ISL", 1), "nac": icd.SUITES.get("NAC", 2), "wac": icd.SUITES.get("WAC", 3)}
# The validity flags that say a sensor is out (mode "invalid"), by the frame that carries them: SNS_POS_Z's
# for the suites and the star tracker and gyro; the docking camera's own `valid` in each of its frames.
_POS_Z = "SNS_POS_Z"
_FLAG: dict[str, dict[str, tuple[str, ...]]] = {
    "isl": {_POS_Z: ("valid_pos", "valid_vel")}, "nac": {_POS_Z: ("valid_pos", "valid_vel")},
    "wac": {_POS_Z: ("valid_pos", "valid_vel", "valid_tgt_att")}, "star_tracker": {_POS_Z: ("valid_att",)},
    "gyro": {_POS_Z: ("valid_rate",)}, "dcam": {"SNS_DCAM_POS": ("valid",), "SNS_DCAM_ATT": ("valid",)}}
_CARRIERS = {"isl": ("SNS_POS_XY", "SNS_VEL"), "nac": ("SNS_POS_XY", "SNS_VEL"),
             "wac": ("SNS_POS_XY", "SNS_VEL", "SNS_TGT_ATT"), "star_tracker": ("SNS_ATT",), "gyro": ("SNS_RATE",),
             "dcam": ("SNS_DCAM_POS", "SNS_DCAM_ATT")}


class FaultInjector:
    """Applies a scenario's faults: wraps the link (``send``/``recv``) and the on-times before the truth.

    The runner calls ``begin_cycle`` at the top of each cycle, sends and receives through this object,
    reads ``tick_withheld`` / ``status_lost`` to know what the bus could not carry, and passes the on-times
    through ``actuate`` before ``World.step``. ``summary()`` is the summary's ``faults`` (as applied, with
    counts); ``mask`` is the telemetry's ``fault_mask`` (bit i: entry i active this cycle).
    """

    def __init__(self, faults: Sequence[Any], link: Link, seed: int, *,
                 restart_flight: Callable[[], None] | None = None) -> None:
        self.faults = list(faults)
        self.link = link
        self.mode = link.mode
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FAULT_STREAM,)))
        self.db = icd.load_database()
        self._ids = [f.ids() if isinstance(f, _FrameFault) else frozenset() for f in self.faults]
        self._burst_left: list[dict[int, int]] = [{} for _ in self.faults]
        self._held: deque[tuple[int, int, Frame]] = deque()   # (release cycle, fault entry, frame)
        self._restart = restart_flight
        self._restarted = [False] * len(self.faults)
        self.counts: list[dict[str, Any]] = [{} for _ in self.faults]
        self.k = 0
        self.t = 0.0
        self.mask = 0
        self.tick_withheld = False
        self.status_lost = False
        self._end_wait = False
        self._pos_z = int(self.db.get_message_by_name("SNS_POS_Z").frame_id)
        self._tick = int(self.db.get_message_by_name("GND_TICK").frame_id)
        self._status = int(self.db.get_message_by_name("GNC_STATUS").frame_id)
        self._thr = _ids_of("thrusters")
        self._impulse_seen = np.zeros(icd.THRUSTER_COUNT)

    # Link protocol (counters are the wrapped link's).
    @property
    def tx(self) -> int:
        return self.link.tx

    @tx.setter
    def tx(self, n: int) -> None:
        self.link.tx = n

    @property
    def rx(self) -> int:
        return self.link.rx

    @rx.setter
    def rx(self, n: int) -> None:
        self.link.rx = n

    def close(self) -> None:
        self.link.close()

    def _count(self, i: int, key: str, n: int = 1) -> None:
        c = self.counts[i]
        c[key] = c.get(key, 0) + n

    # -- per cycle -------------------------------------------------------------------------------
    def begin_cycle(self, k: int, t: float, thrusters: Any) -> None:
        """Cycle k starts at time t: the active set, due restarts, the thrust factors of ``thrusters``."""
        self.k, self.t = k, t
        self.mask = sum(1 << i for i, f in enumerate(self.faults) if f.active(t))
        self.tick_withheld = self.status_lost = self._end_wait = False
        factor = np.ones(icd.THRUSTER_COUNT)
        for i, f in enumerate(self.faults):
            if isinstance(f, FlightRestart) and f.active(t) and not self._restarted[i]:
                self._restarted[i] = True
                if self._restart is not None:
                    self._restart()
                self.counts[i].update(restarts=1, at_s=round(t, 6))
            elif isinstance(f, ThrusterDegraded) and f.active(t):
                factor[f.thruster] *= f.factor
                self._count(i, "cycles")
        thrusters.thrust_factor = factor

    def actuate(self, on_times: Arr, period_s: float) -> Arr:
        """The on-times the valves really follow: stuck-on thrusters open all period, stuck-off closed."""
        out = np.array(on_times, dtype=float)
        for i, f in enumerate(self.faults):
            if isinstance(f, (ThrusterStuckOn, ThrusterStuckOff)) and f.active(self.t):
                forced = period_s if isinstance(f, ThrusterStuckOn) else 0.0
                self._count(i, "cycles")
                if out[f.thruster] != forced:
                    self._count(i, "cycles_overridden")
                out[f.thruster] = forced
        return out

    #: The telemetry columns a run with faults adds: the active entries (bit i: entry i), the latch valves
    #: closed this cycle (bit j: thruster j, as the flight commanded), and the thrusters that gave thrust
    #: in the truth over the previous period (bit j; a pulse's decay tail counts).
    COLUMNS: tuple[str, ...] = ("fault_mask", "iso_mask", "fired_mask")

    def columns(self, iso_mask: int, impulse_ns: Arr) -> list[int]:
        fired = np.asarray(impulse_ns, dtype=float) - self._impulse_seen
        self._impulse_seen = np.array(impulse_ns, dtype=float)
        return [self.mask, int(iso_mask), sum(1 << j for j in range(icd.THRUSTER_COUNT) if fired[j] > 0.0)]

    # -- frames ----------------------------------------------------------------------------------
    def _rewrite(self, frame: Frame, change: Callable[[dict[str, Any]], None]) -> Frame:
        """The frame with some physical values changed, its counter kept and its CRC recomputed."""
        fid, data = frame
        msg = self.db.get_message_by_frame_id(fid)
        values = dict(msg.decode(data, decode_choices=False, scaling=True))
        change(values)
        for sig in msg.signals:
            lo = sig.minimum if sig.minimum is not None else -math.inf
            hi = sig.maximum if sig.maximum is not None else math.inf
            values[sig.name] = min(max(float(values[sig.name]), lo), hi)
        out = bytearray(msg.encode(values, scaling=True, padding=False, strict=True))
        out[7] = icd.crc8(fid, bytes(out))
        return fid, bytes(out)

    def _sensor_faults(self, frames: list[Frame]) -> list[Frame]:
        """Outage and bias: what the sensors deliver to the bus, before the bus does anything to it."""
        suite = None
        for fid, data in frames:
            if fid == self._pos_z:
                suite = int(self.db.get_message_by_frame_id(fid).decode(data, decode_choices=False)["suite"])
        out: list[Frame] = []
        for frame in frames:
            name = self.db.get_message_by_frame_id(frame[0]).name
            keep = True
            for i, f in enumerate(self.faults):
                if not isinstance(f, (SensorOutage, SensorBias)) or not f.active(self.t):
                    continue
                if f.sensor in _SUITE_OF and suite != _SUITE_OF[f.sensor]:
                    continue  # a relative sensor that is not the active suite: nothing to lose
                if isinstance(f, SensorOutage):
                    if f.mode == "absent" and name in _CARRIERS[f.sensor]:
                        keep = False
                        self._count(i, "frames_withheld")
                    elif f.mode == "invalid" and name in (flags := _FLAG[f.sensor]):
                        frame = self._rewrite(frame, lambda v, ks=flags[name]: v.update({k: 0 for k in ks}))
                        if name == next(iter(flags)):  # one count per cycle, whatever the frames
                            self._count(i, "cycles_invalid")
                elif (edit := self._bias(f, name)) is not None:
                    frame = self._rewrite(frame, edit)
                    self._count(i, "frames_biased")
            if keep:
                out.append(frame)
        return out

    @staticmethod
    def _bias(f: SensorBias, name: str) -> Callable[[dict[str, Any]], None] | None:
        b = f.bias
        if f.sensor in _SUITE_OF and name == "SNS_POS_XY":
            return lambda v: v.update(pos_x=v["pos_x"] + b[0], pos_y=v["pos_y"] + b[1])
        if f.sensor in _SUITE_OF and name == "SNS_POS_Z":
            return lambda v: v.update(pos_z=v["pos_z"] + b[2])
        if f.sensor == "dcam" and name == "SNS_DCAM_POS":
            return lambda v: v.update(pos_x=v["pos_x"] + b[0], pos_y=v["pos_y"] + b[1], pos_z=v["pos_z"] + b[2])
        if f.sensor == "gyro" and name == "SNS_RATE":
            return lambda v: v.update(rate_x=v["rate_x"] + b[0], rate_y=v["rate_y"] + b[1], rate_z=v["rate_z"] + b[2])
        if f.sensor == "star_tracker" and name == "SNS_ATT":
            def att(v: dict[str, Any]) -> None:
                vec = np.array([v["q_x"], v["q_y"], v["q_z"]], dtype=float)
                q = np.concatenate(([math.sqrt(max(0.0, 1.0 - float(vec @ vec)))], vec))
                q = quat.canonical(quat.mul(q, quat.from_rotvec(np.radians(np.array(b, dtype=float)))))
                v.update(q_x=float(q[1]), q_y=float(q[2]), q_z=float(q[3]))
            return att
        return None

    def _bus(self, frame: Frame) -> Frame | None:
        """Loss and corruption of one frame on the bus (either direction); None if lost."""
        fid, data = frame
        for i, f in enumerate(self.faults):
            if not isinstance(f, (FrameLoss, FrameCorrupt)) or fid not in self._ids[i] or not f.active(self.t):
                continue
            if isinstance(f, FrameLoss):
                left = self._burst_left[i].get(fid, 0)
                if left > 0 or self.rng.random() < f.probability:
                    self._burst_left[i][fid] = (left if left > 0 else f.burst) - 1
                    self._count(i, "frames_lost")
                    return None
            elif self.rng.random() < f.probability:
                bits = self.rng.choice(64, size=f.bits, replace=False)
                buf = bytearray(data)
                for bit in bits:
                    buf[int(bit) // 8] ^= 1 << (int(bit) % 8)
                data = bytes(buf)
                self._count(i, "frames_corrupted")
        return fid, data

    def send(self, frames: Sequence[Frame]) -> None:
        batch = self._sensor_faults(list(frames))
        due = []
        while self._held and self._held[0][0] <= self.k:
            due.append(self._held.popleft()[2])
        out: list[Frame] = []
        tick_sent = False
        for frame in batch:
            fid = frame[0]
            if fid == self._tick and any(isinstance(f, TickStop) and f.active(self.t) for f in self.faults):
                for i, f in enumerate(self.faults):
                    if isinstance(f, TickStop) and f.active(self.t):
                        self._count(i, "ticks_withheld")
                continue
            hit = self._bus(frame)
            if hit is None:
                continue
            delay = next(((i, f) for i, f in enumerate(self.faults) if isinstance(f, FrameDelay)
                          and fid in self._ids[i] and f.active(self.t)), None)
            if delay is not None:
                self._held.append((self.k + delay[1].cycles, delay[0], hit))
                self._count(delay[0], "frames_delayed")
                continue
            tick_sent = tick_sent or (fid == self._tick and hit[1] == frame[1])
            out.append(hit)
        # A tick lost, corrupted or withheld: the flight runs no cycle (in lockstep it then sends nothing).
        self.tick_withheld = any(f[0] == self._tick for f in frames) and not tick_sent
        self.link.send(due + out)

    def recv(self, timeout_s: float) -> Frame | None:
        if self._end_wait:
            return None
        end = time.monotonic() + timeout_s
        while True:
            frame = self.link.recv(max(end - time.monotonic(), 0.0))
            if frame is None:
                return None
            hit = self._bus(frame)
            if frame[0] == self._status and (hit is None or hit[1] != frame[1]):
                # The status closes a cycle: nothing of this cycle follows it, so stop waiting.
                self.status_lost = True
                self._end_wait = True
            if hit is not None:
                return hit
            if self._end_wait or time.monotonic() >= end:
                return None

    # -- the record --------------------------------------------------------------------------------
    def summary(self, impulse_ns: Arr | None = None, isolated_periods: Any = None) -> list[dict[str, Any]]:
        """``summary.json`` ``faults``: each entry as given (defaults filled) and what it did; a thruster
        fault also reports its thruster's total impulse of the run (the truth's, N s) and the periods its
        latch valve cut a firing (``isolated_periods``: commanded or stuck on, closed upstream)."""
        out = []
        for i, f in enumerate(self.faults):
            entry = f.model_dump(mode="json", exclude_none=True)
            entry["applied"] = dict(self.counts[i])
            if impulse_ns is not None and isinstance(f, (ThrusterStuckOn, ThrusterStuckOff, ThrusterDegraded)):
                entry["applied"]["impulse_ns"] = float(impulse_ns[f.thruster])
                if isolated_periods is not None:
                    entry["applied"]["isolated_periods"] = int(isolated_periods[f.thruster])
            if isinstance(f, FrameDelay):
                entry["applied"]["frames_never_sent"] = sum(1 for h in self._held if h[1] == i)
            out.append(entry)
        return out


# -- what the flight's FDIR reported (GNC_VALVE), for the summary and the telemetry -------------------
FDIR_KINDS = {0: "none", 1: "stuck_on", 2: "stuck_off"}


class ValveLog:
    """The flight's GNC_VALVE of every cycle: its detections and latch-valve commands, as events.

    ``summary.json`` ``fdir``: ``detections`` (each rise of the detection counter: kind, thruster, time),
    ``isolations`` (each change of ``iso_mask``: the mask and the time), ``iso_mask`` at the end. The
    latch valves themselves are the thruster model's (``ThrusterSet.set_isolated``): a lost GNC_VALVE
    leaves them as they were (a latch valve holds its position without power).
    """

    def __init__(self) -> None:
        self.detections: list[dict[str, Any]] = []
        self.isolations: list[dict[str, Any]] = []
        self.iso_mask = 0
        self._count = 0
        self.stale_cycles_max = 0
        self.untimed_max = 0

    def note(self, t_s: float, valve: dict[str, Any] | None) -> None:
        if valve is None:
            return
        mask, count = int(valve["iso_mask"]), int(valve["detections"])
        if count > self._count:
            # 6-bit counter, saturating on board: a rise is one (or more) new detections; a fall is a
            # re-initialised flight (flight_restart), not a detection
            self.detections.append({"kind": FDIR_KINDS.get(int(valve["fdir_kind"]), str(valve["fdir_kind"])),
                                    "thruster": int(valve["fdir_thruster"]), "t_s": round(t_s, 6),
                                    "count": count})
        self._count = count
        if mask != self.iso_mask:
            self.isolations.append({"iso_mask": mask, "thrusters": [j for j in range(icd.THRUSTER_COUNT)
                                                                     if mask >> j & 1], "t_s": round(t_s, 6)})
            self.iso_mask = mask
        self.stale_cycles_max = max(self.stale_cycles_max, int(valve["stale_cycles"]))
        self.untimed_max = max(self.untimed_max, int(valve["untimed"]))

    def summary(self) -> dict[str, Any]:
        return {"detections": self.detections, "isolations": self.isolations, "iso_mask": self.iso_mask,
                "stale_cycles_max": self.stale_cycles_max, "untimed_max": self.untimed_max}
