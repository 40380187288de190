"""The interface control document at run time: encode and check frames (layout from cantools' database).

The DBC file ``icd/gnc_icd.dbc`` defines every frame once. This module adds
the end-to-end protection that the DBC describes but cantools does not apply:

* bits 52..55 of every frame are a 4-bit rolling ``counter`` (+1 mod 16 per
  frame of that ID; the first frame of an ID synchronises the receiver). The
  receiver accepts a counter delta of 1..``max_delta`` (the DBC's network
  attribute ``E2EMaxDeltaCounter``), counting delta - 1 lost frames; delta 0 (a
  repeat) is rejected; a delta beyond the window is rejected and the frame's
  counter becomes the reference (the next frame in the window is accepted);
* byte 7 is ``crc``: CRC-8/SAE-J1850 over the ID as two big-endian bytes
  followed by payload bytes 0..6.

The flight receiver (``flight_sw/src/io``) implements the same rules; the
receive checks run in the same order: unknown ID, DLC, CRC, counter. The bits are
packed by ``ground_sim.codec`` (derived from the same cantools database at start-up,
byte-identical to ``Message.encode``/``decode``; an encode with saturation and
counter 1.9 µs, a check and decode 1.5 µs, against 25 µs for a cantools encode; timeit, load ~2).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import cantools
import cantools.database

from ground_sim.codec import Codec, MessageCodec, crc8  # noqa: F401  (re-exported)

#: Frame-ID blocks of the two directions (ICD).
GROUND_TO_FLIGHT = range(0x100, 0x200)
FLIGHT_TO_GROUND = range(0x200, 0x300)
REJECT_KINDS = ("crc", "counter", "dlc", "stale", "unknown_id")
#: DBC network attribute: the largest accepted counter delta (both receivers use it).
MAX_DELTA_ATTRIBUTE = "E2EMaxDeltaCounter"
COUNTER_MODULUS = 16  # the 4-bit rolling counter


def repo_root() -> Path:
    """The checkout this (editable) package runs from."""
    return Path(__file__).resolve().parents[3]


def build_dir() -> Path:
    """The host build of this checkout (``make flight``): the flight library and program, the simulator's
    compiled parts."""
    return repo_root() / "build" / "host"


def default_dbc_path() -> Path:
    return Path(os.environ.get("GNC_ICD_DBC", repo_root() / "icd" / "gnc_icd.dbc"))


def e2e_max_delta(db: cantools.database.can.Database) -> int:
    """The E2E counter window of the ICD (attribute ``E2EMaxDeltaCounter``); ValueError if absent."""
    dbc = db.dbc
    attr = dbc.attributes.get(MAX_DELTA_ATTRIBUTE) if dbc is not None else None
    if attr is None:
        raise ValueError(f"ICD: network attribute {MAX_DELTA_ATTRIBUTE} missing")
    value = int(attr.value)
    # Below half the 4-bit counter's range, so that an old frame is never taken for a newer one.
    lo, hi = 1, min(COUNTER_MODULUS // 2 - 1, int(attr.definition.maximum))
    if not lo <= value <= hi:
        raise ValueError(f"ICD: {MAX_DELTA_ATTRIBUTE} = {value}, expected {lo}..{hi}")
    return value


def counter_verdict(last: int | None, counter: int, max_delta: int) -> tuple[str, int]:
    """The E2E counter rule: (verdict, frames lost) for ``counter`` after reference ``last``.

    verdict is ``ok`` (accepted), ``repeated`` or ``wrong_sequence`` (rejected). After ``ok``
    and after ``wrong_sequence`` the reference becomes ``counter``; after ``repeated`` it stays.
    """
    if last is None:
        return "ok", 0
    delta = (counter - last) % COUNTER_MODULUS
    if delta == 0:
        return "repeated", 0
    if delta > max_delta:
        return "wrong_sequence", 0
    return "ok", delta - 1


@functools.cache
def load_database(path: str | None = None) -> cantools.database.can.Database:
    """The DBC as a cantools database (strict), loaded once per path."""
    db = cantools.database.load_file(str(path or default_dbc_path()), strict=True)
    assert isinstance(db, cantools.database.can.Database)
    return db


def choices(message: str, signal: str, dbc: str | None = None) -> dict[str, int]:
    """The value table (``VAL_``) of one signal: name -> value, as the DBC defines it."""
    sig = load_database(dbc).get_message_by_name(message).get_signal_by_name(signal)
    if not sig.choices:
        raise KeyError(f"{message}.{signal} has no value table in the ICD")
    return {str(name): int(value) for value, name in sig.choices.items()}


def signal_bits(message: str, signal: str, dbc: str | None = None) -> int:
    """The width in bits of one signal, as the DBC defines it."""
    return int(load_database(dbc).get_message_by_name(message).get_signal_by_name(signal).length)


def thruster_count(dbc: str | None = None) -> int:
    """How many thrusters the ICD commands: the ``t_on_<j>`` signals of the GNC_THR_* frames."""
    db = load_database(dbc)
    return sum(1 for m in db.messages if m.name.startswith("GNC_THR_") for s in m.signals if s.name.startswith("t_on_"))


#: The interface's enumerations, read from the DBC value tables (the flight's C enums are checked against
#: the same tables at compile time). Names are the DBC's: ``MODES["SAFE"]``.
MODES: dict[str, int] = choices("GNC_STATUS", "mode")
REASONS: dict[str, int] = choices("GNC_STATUS", "reason")
SOLVER_STATUS: dict[str, int] = choices("GNC_STATUS", "solver")
ATTITUDE_REFERENCES: dict[str, int] = choices("GNC_STATUS", "att_ref")
COMMANDS: dict[str, int] = choices("GND_CMD", "command")
SUITES: dict[str, int] = choices("SNS_POS_Z", "suite")
THRUSTER_COUNT: int = thruster_count()


def name_of(table: Mapping[str, int], value: int) -> str:
    """The DBC name of `value` in a value table, or ``"?<value>"`` for a value the ICD does not define."""
    for name, v in table.items():
        if v == value:
            return name
    return f"?{value}"


@functools.cache
def load_codec(path: str | None = None) -> Codec:
    """The packers/unpackers of a DBC, generated once per path."""
    return Codec(load_database(path))


@dataclass
class RejectCounts:
    """Frames dropped by a receiver, by kind."""

    crc: int = 0
    counter: int = 0
    dlc: int = 0
    stale: int = 0
    unknown_id: int = 0

    def as_dict(self) -> dict[str, int]:
        return {k: int(getattr(self, k)) for k in REJECT_KINDS}

    def total(self) -> int:
        return sum(self.as_dict().values())


class Icd:
    """Encoder/decoder for the project's DBC with counter and CRC handling.

    One instance per sender/receiver: it keeps the transmit counters and the
    receive counter state of each frame ID.
    """

    def __init__(self, dbc_path: str | os.PathLike[str] | None = None) -> None:
        self.path = Path(dbc_path) if dbc_path is not None else default_dbc_path()
        self.db = load_database(str(self.path))
        self._codec = load_codec(str(self.path))
        self._tx_counter: dict[int, int] = {}
        self._rx_counter: dict[int, int] = {}
        self.rejects = RejectCounts()
        self.max_delta = e2e_max_delta(self.db)
        #: Frames lost before an accepted frame (inside the counter window), per frame ID.
        self.lost: dict[int, int] = {}
        self.counter_repeated = 0
        self.counter_wrong_sequence = 0

    @property
    def codec(self) -> Codec:
        """The packers/unpackers of this ICD (``ground_sim.codec``), shared by every Icd of the same DBC."""
        return self._codec

    # -- transmit ---------------------------------------------------------------------------
    def frame_id(self, name: str) -> int:
        return int(self.db.get_message_by_name(name).frame_id)

    def encode(self, name: str, values: Mapping[str, float]) -> tuple[int, bytes]:
        """Encode one frame: saturate physical values to the DBC ranges, add counter and CRC.

        Raises ValueError on a missing signal or a non-finite value (never sent).
        """
        try:
            mc = self._codec.by_name[name]
        except KeyError:
            raise ValueError(f"{name}: not a message of the ICD") from None
        fid = mc.frame_id
        ctr = (self._tx_counter.get(fid, -1) + 1) & 0xF
        try:
            data = mc.encode(values, ctr)     # saturation, pack and CRC in one generated function
        except KeyError:
            data = None
        if data is None:
            self._refuse(mc, values)
        self._tx_counter[fid] = ctr
        return fid, data

    @staticmethod
    def _refuse(mc: MessageCodec, values: Mapping[str, float]) -> NoReturn:
        """The error of a frame ``mc.encode`` did not encode: the first missing or non-finite signal."""
        for sig in mc.payload:
            if sig not in values:
                raise ValueError(f"{mc.name}.{sig}: value missing")
            v = float(values[sig])
            if not math.isfinite(v):
                raise ValueError(f"{mc.name}.{sig}: non-finite value {v!r}")
        raise AssertionError(f"{mc.name}: encoder refused finite values")

    # -- receive ----------------------------------------------------------------------------
    def check(self, frame_id: int, data: bytes, *, block: range = FLIGHT_TO_GROUND) -> dict[str, Any] | None:
        """Validate and decode a received frame; return its signals, or None (counted) if rejected.

        Frames outside ``block`` are not ours and are ignored without counting.
        """
        if frame_id not in block:
            return None
        try:
            mc = self._codec.by_id[frame_id]
        except KeyError:
            self.rejects.unknown_id += 1
            return None
        if len(data) != 8:
            self.rejects.dlc += 1
            return None
        x = int.from_bytes(data, "little")
        if not mc.crc_ok(x):
            self.rejects.crc += 1
            return None
        ctr = (x >> 52) & 0xF
        last = self._rx_counter.get(frame_id)
        if last is not None and 0 < (ctr - last) % COUNTER_MODULUS <= self.max_delta:
            # the next frame in the window: counter_verdict's "ok", inline (every frame of a healthy link)
            self._rx_counter[frame_id] = ctr
            if (lost := (ctr - last) % COUNTER_MODULUS - 1):
                self.lost[frame_id] = self.lost.get(frame_id, 0) + lost
            return mc.unpack(x)
        verdict, lost = counter_verdict(last, ctr, self.max_delta)
        if verdict == "repeated":
            self.rejects.counter += 1
            self.counter_repeated += 1
            return None
        self._rx_counter[frame_id] = ctr
        if verdict == "wrong_sequence":
            self.rejects.counter += 1
            self.counter_wrong_sequence += 1
            return None
        if lost:
            self.lost[frame_id] = self.lost.get(frame_id, 0) + lost
        return mc.unpack(x)

    def name_of(self, frame_id: int) -> str:
        return self._codec.by_id[frame_id].name

    def lost_by_name(self) -> dict[str, int]:
        """Frames lost inside the counter window so far, by frame name (only frames with losses)."""
        return {self.name_of(fid): n for fid, n in sorted(self.lost.items())}


@dataclass
class BusLoad:
    """Nominal bus load of the periodic frames (worst-case bit stuffing)."""

    bits_per_second: float
    frames_per_second: float
    bitrate: float = 1_000_000.0
    per_message: dict[str, float] = field(default_factory=dict)

    @property
    def fraction(self) -> float:
        return self.bits_per_second / self.bitrate


def frame_bits_worst_case(dlc: int = 8) -> int:
    """Bits on the wire of a classical 11-bit-ID data frame, worst-case stuffing.

    34 + 8*dlc bits are subject to stuffing (SOF .. CRC), at most one stuff bit per
    4 after the first; plus CRC delimiter, ACK slot and delimiter, EOF (7) and the
    intermission (3) = 13 unstuffed bits.
    """
    stuffed = 34 + 8 * dlc
    return stuffed + (stuffed - 1) // 4 + 13


def bus_load(icd: Icd, bitrate: float = 1_000_000.0) -> BusLoad:
    per: dict[str, float] = {}
    bits = 0.0
    fps = 0.0
    for msg in icd.db.messages:
        if not msg.cycle_time:
            continue
        rate = 1000.0 / float(msg.cycle_time)
        b = frame_bits_worst_case(int(msg.length)) * rate
        per[str(msg.name)] = b
        bits += b
        fps += rate
    return BusLoad(bits_per_second=bits, frames_per_second=fps, bitrate=bitrate, per_message=per)
