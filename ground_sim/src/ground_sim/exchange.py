"""One lockstep SIL cycle's frames in one compiled call (``ground_sim/native/gx_exchange.h``).

In SIL the ground's Python encoded ~10 frames, handed them one by one to the in-process flight through
ctypes, and checked and decoded ~15 answers, each a few Python calls: about half of a hold cycle. The
compiled exchange does the same work in C, with the same bytes and verdicts, from tables this module
fills at start-up from the codec ``ground_sim.icd`` builds from the DBC (layout, scale, offset,
saturation bounds, CRC table and registers): nothing of the ICD is written down twice. What comes back
is, per accepted flight frame, the same signal dictionary ``Icd.check`` returns, so the runner absorbs
both paths' frames with the same code.

``ground-sim run --exchange python`` keeps the frame-by-frame path (and faults, HIL and real time use
it always); ``tests/python/test_exchange.py`` checks that both give the same telemetry, bus log and
frame counts.
"""

from __future__ import annotations

import ctypes
import struct
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ground_sim.codec import CRC_TABLE, PROTECTION, MessageCodec, SignalLayout
from ground_sim.icd import FLIGHT_TO_GROUND, Icd
from ground_sim.link import SilLink

#: gx_result_t and the table sizes of gx_exchange.h (gx_limits checks these at load)
GX_STATUS_OK, GX_NO_STATUS, GX_NONFINITE, GX_BAD_REQUEST, GX_OUT_OVERFLOW = range(5)
GX_MAX_SIGNALS, GX_MAX_MESSAGES, GX_MAX_SEND = 512, 64, 64
GX_IDENTITY, GX_LINEAR = 0, 1
LIBRARY_NAME = "libgx_exchange.so"

UplinkGroup = tuple[tuple[str, tuple[str, ...]], ...]
#: runner.absorber: (message name, signal -> index in the decoded values, values -> signal dict)
AbsorberFactory = Callable[[str, dict[str, int], Callable[[list[float]], dict[str, Any]]], Any]


class _Counts(ctypes.Structure):
    """gx_counts_t."""

    _fields_ = [(name, ctypes.c_uint32) for name in
                ("tx", "rx", "unknown_id", "dlc", "crc", "counter", "counter_repeated", "counter_wrong_sequence")]


def _load(library: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(library))
    vp, u32, dbl = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_double
    lib.gx_sizeof.restype = ctypes.c_size_t
    lib.gx_sizeof.argtypes = []
    lib.gx_init.restype = ctypes.c_int
    lib.gx_init.argtypes = [vp, vp, vp, vp, vp, u32]
    lib.gx_add_signal.restype = ctypes.c_int
    lib.gx_add_signal.argtypes = [vp, u32, u32, u32, u32, dbl, dbl, dbl, dbl]
    lib.gx_add_message.restype = ctypes.c_int
    lib.gx_add_message.argtypes = [vp, u32, u32, u32, u32]
    lib.gx_set_status.restype = ctypes.c_int
    lib.gx_set_status.argtypes = [vp, u32, u32, u32]
    lib.gx_exchange.restype = ctypes.c_int
    lib.gx_exchange.argtypes = [vp, u32, vp, ctypes.c_size_t, vp, vp, vp, ctypes.c_char_p, ctypes.c_size_t, vp]
    lib.gx_receive.restype = ctypes.c_int
    lib.gx_receive.argtypes = [vp, vp, vp, vp]
    lib.gx_counts.restype = None
    lib.gx_counts.argtypes = [vp, ctypes.POINTER(_Counts)]
    lib.gx_lost.restype = u32
    lib.gx_lost.argtypes = [vp, u32]
    lib.gx_log.restype = vp
    lib.gx_log.argtypes = [vp]
    lib.gx_limits.restype = None
    lib.gx_limits.argtypes = [ctypes.POINTER(ctypes.c_uint32)] * 3
    got = [ctypes.c_uint32() for _ in range(3)]
    lib.gx_limits(*(ctypes.byref(x) for x in got))
    if [x.value for x in got] != [GX_MAX_SIGNALS, GX_MAX_MESSAGES, GX_MAX_SEND]:
        raise RuntimeError(f"{library}: table sizes {[x.value for x in got]} are not this module's")
    return lib


def _builder(names: tuple[str, ...], ints: tuple[bool, ...], first: int) -> Callable[[list[float]], dict[str, Any]]:
    """The signal dictionary of one message from the decoded values (its signals at ``first``, ``first`` + 1,
    ...), with ``unpack``'s types: an identity or integer conversion gives an int, a linear one a float.
    One generated dict display (names and indices as literals), like the codec's unpackers."""
    items = ", ".join(f"{n!r}: {'int(' if i else '('}v[{first + j}])" for j, (n, i) in enumerate(zip(names, ints)))
    namespace: dict[str, Any] = {}
    exec(compile(f"def build(v):\n    return {{{items}}}\n", "<exchange signals>", "exec"), namespace)  # noqa: S102
    return namespace["build"]  # type: ignore[no-any-return]


class CompiledExchange:
    """The ground side of lockstep SIL cycles through the compiled exchange (one per run).

    ``sil``: the in-process flight (its node and entry points are called from C); its ``tx``/``rx``
    and the ``icd``'s receive counts are brought up to date by ``settle``. ``uplink``: every group
    of messages the ground may send, each signal in the order the world supplies its value.
    """

    def __init__(self, library: Path, icd: Icd, sil: SilLink, uplink: Sequence[UplinkGroup],
                 absorber: AbsorberFactory) -> None:
        self._lib = lib = _load(library)
        self._icd, self._sil = icd, sil
        self._gx = ctypes.create_string_buffer(int(lib.gx_sizeof()))
        gx = self._addr = ctypes.addressof(self._gx)
        crc = (ctypes.c_uint8 * 256)(*CRC_TABLE)
        node, receive, cycle = sil.entry_points()
        if lib.gx_init(gx, ctypes.addressof(crc), node, receive, cycle, icd.max_delta) != 0:
            raise RuntimeError(f"{library}: gx_init refused its arguments")
        codec = icd.codec
        self._next_signal = 0
        self._up_index: dict[str, int] = {}
        order: dict[str, tuple[str, ...]] = {}
        for group in uplink:
            for name, signals in group:
                if name not in self._up_index:
                    self._up_index[name] = self._add(codec.by_name[name], signals)
                    order[name] = tuple(signals)
                elif order[name] != tuple(signals):   # one message, one value order
                    raise ValueError(f"compiled exchange: {name} given as {order[name]} and as {tuple(signals)}")
        # every flight->ground message, its signals in unpack's order, with what the caller does with it
        self._down: list[tuple[int, int, Any]] = []   # (message index, frame ID, absorber or None)
        self._decoders: dict[int, tuple[int, Callable[[list[float]], dict[str, Any]]]] = {}  # ID -> (index, dict)
        status = None
        for mc in codec.by_id.values():
            if mc.frame_id not in FLIGHT_TO_GROUND:
                continue
            first = self._next_signal
            m = self._add(mc, mc.payload)
            ints = tuple(s.kind != "linear" for s in self._payload_layout(mc, mc.payload))
            index = {name: first + i for i, name in enumerate(mc.payload)}
            build = _builder(mc.payload, ints, first)
            self._decoders[mc.frame_id] = (m, build)
            self._down.append((m, mc.frame_id, absorber(mc.name, index, build)))
            if mc.name == "GNC_STATUS":
                bits = next(sig.length for sig in mc.signals if sig.name == "cycle")
                status = (m, index["cycle"], bits)
        if status is None or lib.gx_set_status(gx, *status) != 0:
            raise RuntimeError("compiled exchange: the ICD's GNC_STATUS has no usable cycle signal")
        self._n_signals = self._next_signal
        self._up = (ctypes.c_double * (GX_MAX_SEND * 8))()
        self._up_addr = ctypes.addressof(self._up)
        self._up_bytes = memoryview(self._up).cast("B")
        self._values = np.zeros(GX_MAX_SIGNALS)
        self._values_addr = self._values.ctypes.data
        self._got = np.zeros(GX_MAX_MESSAGES, dtype=np.uint8)
        self._got_addr = self._got.ctypes.data
        self._taken = tuple((m, fn) for m, _, fn in self._down if fn is not None)
        self._log_len = ctypes.c_size_t(0)
        self._log_len_ref = ctypes.addressof(self._log_len)
        self._log_addr = int(lib.gx_log(gx))
        self._send: dict[tuple[int, ...], tuple[int, int, int]] = {}
        self._send_arrays: list[Any] = []    # keeps the index arrays of _send alive
        self._packers: dict[int, Callable[..., None]] = {}
        self._call = lib.gx_exchange
        self._canlog = getattr(sil, "canlog", None)
        self._settled = _Counts()

    @staticmethod
    def _payload_layout(mc: MessageCodec, signals: Sequence[str]) -> list[SignalLayout]:
        by = {s.name: s for s in mc.signals}
        if set(signals) != set(mc.payload) or len(signals) != len(mc.payload):
            raise ValueError(f"compiled exchange: {mc.name} has signals {sorted(mc.payload)}, "
                             f"the world supplies {sorted(signals)}")
        return [by[n] for n in signals]

    def _add(self, mc: MessageCodec, signals: Sequence[str]) -> int:
        """Registers one message with its signals in ``signals`` order; returns its index."""
        lib, gx = self._lib, self._addr
        by = {s.name: s for s in mc.signals}
        # where Icd.check and Codec put them (bits 52..55, byte 7)
        if by["crc"].start != 56 or by["crc"].length != 8 or by["counter"].start != 52 or by["counter"].length != 4:
            raise ValueError(f"compiled exchange: {mc.name}'s counter/CRC are not where the ICD puts them")
        for s in self._payload_layout(mc, signals):
            assert s.name not in PROTECTION
            i = mc.payload.index(s.name)
            kind = GX_IDENTITY if s.kind == "identity" else GX_LINEAR
            if lib.gx_add_signal(gx, s.start, s.length, int(s.signed), kind, float(s.scale), float(s.offset),
                                 float(mc.lows[i]), float(mc.highs[i])) < 0:
                raise ValueError(f"compiled exchange: signal {mc.name}.{s.name} refused")
            self._next_signal += 1
        m = int(lib.gx_add_message(gx, mc.frame_id, len(signals), mc.crc_register, by["counter"].start))
        if m < 0:
            raise ValueError(f"compiled exchange: message {mc.name} refused (unbounded uplink signal?)")
        return m

    def _send_list(self, uplink: list[tuple[UplinkGroup, list[float]]]) -> tuple[int, int, int]:
        """(address of the message indices, their count, the values they take) of this uplink's groups."""
        key = tuple(id(group) for group, _ in uplink)
        hit = self._send.get(key)
        if hit is None:
            idx = [self._up_index[name] for group, _ in uplink for name, _ in group]
            if len(idx) > GX_MAX_SEND:
                raise ValueError(f"compiled exchange: {len(idx)} frames in one cycle, at most {GX_MAX_SEND}")
            arr = (ctypes.c_uint16 * len(idx))(*idx)
            n_values = sum(len(signals) for group, _ in uplink for _, signals in group)
            self._send_arrays.append(arr)
            hit = self._send[key] = (ctypes.addressof(arr), len(idx), n_values)
        return hit

    def cycle(self, k: int, uplink: list[tuple[UplinkGroup, list[float]]]) -> tuple[bool, list[float], list[Any]]:
        """Sends the uplink of cycle k (the tick last) and takes the flight's answer: (our status came,
        the decoded values, the absorbers of the flight frames accepted in the cycle, in ICD order)."""
        values: list[float] = []
        for _, v in uplink:
            values += v
        n = len(values)
        send, count, expected = self._send_list(uplink)
        if n != expected or n > len(self._up):   # (the Python path's encode_group refuses it likewise)
            raise ValueError(f"compiled exchange: {n} values for {expected} signals")
        pack = self._packers.get(n)
        if pack is None:
            pack = self._packers[n] = struct.Struct(f"={n}d").pack_into
        pack(self._up_bytes, 0, *values)
        canlog = self._canlog
        head = canlog.head(time.time()).encode("ascii") if canlog is not None else b""
        rc = self._call(self._addr, k, send, count, self._up_addr, self._values_addr, self._got_addr,
                        head, len(head), self._log_len_ref)
        if canlog is not None and self._log_len.value:
            text = ctypes.string_at(self._log_addr, self._log_len.value).decode("ascii")
            canlog.add_text(text, text.count("\n"))
        if rc == GX_NONFINITE:
            from ground_sim.world import encode_group
            for group, vals in uplink:   # the Python encoder names the field (Icd.encode's error)
                encode_group(Icd(self._icd.path), group, vals)
            raise AssertionError("compiled exchange refused values the Python encoder takes")
        if rc not in (GX_STATUS_OK, GX_NO_STATUS):
            raise RuntimeError(f"compiled exchange: gx_exchange returned {rc}")
        got = self._got.tobytes()
        return rc == GX_STATUS_OK, self._values[:self._n_signals].tolist(), [fn for m, fn in self._taken if got[m]]

    def receive(self, frame_id: int, data: bytes) -> dict[str, Any] | None:
        """One flight frame through the compiled receiver alone (``Icd.check``'s contract: the signals, or
        None if ignored or rejected, counted)."""
        frame = (ctypes.c_uint8 * 16)()
        struct.pack_into("=IB8s", frame, 0, frame_id, len(data) & 0xFF, bytes(data[:8]))
        self._got[:] = 0
        if not self._lib.gx_receive(self._addr, ctypes.addressof(frame), self._values_addr, self._got_addr):
            return None
        _, build = self._decoders[frame_id]
        return build(self._values.tolist())

    def counts(self) -> dict[str, int]:
        """What the compiled side has counted since the start (gx_counts_t)."""
        now = _Counts()
        self._lib.gx_counts(self._addr, ctypes.byref(now))
        return {f: int(getattr(now, f)) for f, _ in _Counts._fields_}

    def settle(self) -> None:
        """Adds what the compiled side counted since the last call to the link's and the ICD's counts."""
        now = _Counts()
        self._lib.gx_counts(self._addr, ctypes.byref(now))
        d = {f: getattr(now, f) - getattr(self._settled, f) for f, _ in _Counts._fields_}
        self._settled = now
        sil, icd = self._sil, self._icd
        sil.tx += d["tx"]
        sil.rx += d["rx"]
        for kind in ("unknown_id", "dlc", "crc", "counter"):
            setattr(icd.rejects, kind, getattr(icd.rejects, kind) + d[kind])
        icd.counter_repeated += d["counter_repeated"]
        icd.counter_wrong_sequence += d["counter_wrong_sequence"]
        for m, fid, _ in self._down:
            lost = int(self._lib.gx_lost(self._addr, m))
            if lost:
                icd.lost[fid] = lost   # the compiled receiver has counted this ID's losses since the start
