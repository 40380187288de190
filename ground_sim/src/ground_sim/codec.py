"""The ICD's frames packed and unpacked at the cost of a few integer operations, byte-identical to cantools.

cantools interprets the DBC on every call (signal objects, conversions, bitstruct formats): with ~10
frames sent and ~14 received per SIL cycle that was about a third of the cycle. This module reads the same ``cantools`` database once, at start-up,
and derives from each message's signals (start bit, length, sign, scale, offset) one specialised
Python function that packs a frame into a 64-bit integer, one that unpacks it, one that saturates, packs
and adds the CRC in one call (``MessageCodec.encode``, what ``Icd.encode`` uses) and one that checks the
CRC of a frame given as an integer (``crc_ok``). There is no second
description of the interface: every number below comes from the DBC through cantools' own objects, and
``tests/python/test_codec.py`` checks byte identity with ``Message.encode``/``decode`` on random values
of every signal of every frame.

Only what the ICD uses is supported (8-byte little-endian integer signals, linear conversions); anything
else in the DBC is refused at start-up with a one-line error rather than packed differently from cantools.

The CRC is CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xor-out 0xFF) over [id_hi, id_lo, data[0..6]], by table;
the register after the two ID bytes is precomputed per frame ID, and the generated functions take the
frame's bytes two at a time (``CRC_TABLE2``, derived from the one-byte table).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import cantools.database

_POLY = 0x1D
_FRAME_BYTES = 8
#: Signals the ICD layer owns (end-to-end protection), not the caller.
PROTECTION = ("counter", "crc")


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        c = byte
        for _ in range(8):
            c = ((c << 1) ^ _POLY) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        table.append(c)
    return tuple(table)


CRC_TABLE: tuple[int, ...] = _crc_table()
#: Two bytes per lookup: CRC_TABLE2[w ^ c] is the register after the bytes w & 0xFF then w >> 8 (a
#: little-endian 16-bit word of the frame) from register c (c < 256 xors into the first byte only).
CRC_TABLE2: tuple[int, ...] = tuple(CRC_TABLE[CRC_TABLE[i & 0xFF] ^ (i >> 8)] for i in range(1 << 16))


def crc8_register(frame_id: int) -> int:
    """The CRC register after the two big-endian ID bytes (init 0xFF)."""
    c = CRC_TABLE[0xFF ^ ((frame_id >> 8) & 0xFF)]
    return CRC_TABLE[c ^ (frame_id & 0xFF)]


def crc8(frame_id: int, data: bytes | bytearray) -> int:
    """CRC-8/SAE-J1850 over [id_hi, id_lo, data[0..6]]."""
    t = CRC_TABLE
    c = crc8_register(frame_id)
    for b in data[:7]:
        c = t[c ^ b]
    return c ^ 0xFF


Packer = Callable[..., int]
Encoder = Callable[[Mapping[str, Any], int], "bytes | None"]
CrcCheck = Callable[[int], bool]
_CONVERSIONS = {"IdentityConversion": "identity", "LinearIntegerConversion": "integer",
                "LinearConversion": "linear"}
Unpacker = Callable[[int], dict[str, Any]]


@dataclass(frozen=True)
class SignalLayout:
    """One signal as cantools describes it (the fields the packers are generated from)."""

    name: str
    start: int
    length: int
    signed: bool
    scale: float | int
    offset: float | int
    minimum: float | None
    maximum: float | None
    kind: str               # "identity", "integer" or "linear": cantools' conversion classes


@dataclass(frozen=True)
class MessageCodec:
    """One message: its layout, the generated packer/unpacker and the CRC register of its ID."""

    name: str
    frame_id: int
    signals: tuple[SignalLayout, ...]
    payload: tuple[str, ...]          # signal names the caller supplies (all but counter and crc)
    lows: tuple[float, ...]           # saturation bounds of the payload signals (DBC minimum/maximum)
    highs: tuple[float, ...]
    pack: Packer                      # pack(v0, v1, ..., counter) -> 64-bit frame without CRC (payload order)
    unpack: Unpacker                  # unpack(frame as int) -> {signal: physical value}, no counter/crc
    crc_register: int
    # encode(values, counter) -> the 8 bytes with saturation and CRC; None when a value is not finite
    # (KeyError when one is missing): the caller then names the field (Icd.encode)
    encode: Encoder
    crc_ok: CrcCheck                  # crc_ok(frame as int): byte 7 is the CRC of the ID and bytes 0..6


def _layout(msg: Any) -> tuple[SignalLayout, ...]:
    if int(msg.length) != _FRAME_BYTES:
        raise ValueError(f"ICD message {msg.name}: length {msg.length}, the codec packs 8-byte frames only")
    out = []
    for sig in msg.signals:
        if sig.byte_order != "little_endian" or sig.is_float or sig.is_multiplexer or sig.multiplexer_ids:
            raise ValueError(f"ICD signal {msg.name}.{sig.name}: only little-endian, non-multiplexed integer "
                             "signals are supported by the codec")
        conv = sig.conversion
        # A value table (NamedSignalConversion) wraps the numeric conversion it applies without choices.
        conv = getattr(conv, "_conversion", conv) if type(conv).__name__ == "NamedSignalConversion" else conv
        kind = type(conv).__name__
        if kind not in _CONVERSIONS:
            raise ValueError(f"ICD signal {msg.name}.{sig.name}: conversion {kind} not supported by the codec")
        scale, offset = (1, 0) if kind == "IdentityConversion" else (conv.scale, conv.offset)
        out.append(SignalLayout(str(sig.name), int(sig.start), int(sig.length), bool(sig.is_signed),
                                scale, offset, sig.minimum, sig.maximum, _CONVERSIONS[kind]))
    return tuple(out)


def _int_raw(value: float, offset: int, scale: int) -> int:
    raw = value - offset
    quotient, remainder = divmod(raw, scale)
    return round(quotient if remainder == 0 else raw / scale)


def _crc_lines(register: int) -> list[str]:
    """The CRC register over bytes 0..6 of ``x``, unrolled: three two-byte lookups and one single."""
    return [f"    c = _T2[(x & 0xFFFF) ^ {register:#x}]",
            "    c = _T2[((x >> 16) & 0xFFFF) ^ c]",
            "    c = _T2[((x >> 32) & 0xFFFF) ^ c]",
            "    c = _T[c ^ ((x >> 48) & 0xFF)]"]


def _generate(name: str, layout: tuple[SignalLayout, ...], payload: tuple[str, ...], lows: tuple[float, ...],
              highs: tuple[float, ...], register: int) -> tuple[Packer, Unpacker, Encoder, CrcCheck]:
    """Source of the functions of one message, compiled once (constants folded in as literals).

    Encode follows cantools' ``numeric_scaled_to_raw``: round((value - offset) / scale) (Python's round,
    half to even), round(value) for an identity conversion; two's complement into ``length`` bits at
    ``start``. Decode follows ``raw_to_scaled``: raw (sign-extended) * scale + offset, or the raw integer.
    ``encode`` is ``Icd.encode``'s saturation (``min(max(v, lo), hi)`` of the float) and ``pack`` and
    ``finish`` in one function.
    """
    args = [f"v{i}" for i in range(len(payload))]
    index = {n: i for i, n in enumerate(payload)}
    terms = []
    for s in layout:
        mask = (1 << s.length) - 1
        if s.name == "counter":
            src = "counter"
        elif s.name == "crc":
            continue          # zero while packing; the CRC byte is set afterwards
        else:
            src = args[index[s.name]]
        if s.kind == "identity":
            raw = f"round({src})"
        elif s.kind == "integer":   # cantools divides only when the offset value is not a multiple of scale
            raw = f"_int_raw({src}, {s.offset!r}, {s.scale!r})"
        else:
            raw = f"round(({src} - {s.offset!r}) / {s.scale!r})"
        terms.append(f"(({raw} & {mask:#x}) << {s.start})")
    packed = " | ".join(terms) if terms else "0"
    lines = [f"def pack_{name}({', '.join(args + ['counter'])}):",
             f"    return {packed}",
             "", f"def unpack_{name}(x):"]
    fields = []
    for s in layout:
        if s.name in PROTECTION:
            continue
        mask = (1 << s.length) - 1
        raw = f"((x >> {s.start}) & {mask:#x})"
        if s.signed:
            half = 1 << (s.length - 1)
            raw = f"((({raw}) ^ {half:#x}) - {half:#x})"
        value = raw if s.kind == "identity" else f"{raw} * {s.scale!r} + {s.offset!r}"
        fields.append(f"{s.name!r}: {value}")
    lines.append("    return {" + ", ".join(fields) + "}")
    # bounds as literals (repr round-trips a float exactly); an infinite bound leaves a finite value alone
    lines += ["", f"def encode_{name}(values, counter):"]
    lines += [f"    {a} = float(values[{n!r}])" for a, n in zip(args, payload)]
    if args:
        lines.append(f"    if not ({' and '.join(f'_isfinite({a})' for a in args)}):")
        lines.append("        return None")
    for a, lo, hi in zip(args, lows, highs):
        lo_s, hi_s = ("_NEG_INF" if lo == -math.inf else repr(lo)), ("_INF" if hi == math.inf else repr(hi))
        lines.append(f"    {a} = min(max({a}, {lo_s}), {hi_s})")
    lines.append(f"    x = {packed}")
    lines += _crc_lines(register)
    lines.append("    return (x | ((c ^ 0xFF) << 56)).to_bytes(8, 'little')")
    lines += ["", f"def crc_ok_{name}(x):"] + _crc_lines(register) + ["    return (x >> 56) == (c ^ 0xFF)"]
    namespace: dict[str, Any] = {"_int_raw": _int_raw, "_T": CRC_TABLE, "_T2": CRC_TABLE2,
                                 "_isfinite": math.isfinite, "_INF": math.inf, "_NEG_INF": -math.inf}
    exec(compile("\n".join(lines) + "\n", f"<icd codec {name}>", "exec"), namespace)  # noqa: S102
    return (namespace[f"pack_{name}"], namespace[f"unpack_{name}"], namespace[f"encode_{name}"],
            namespace[f"crc_ok_{name}"])


class Codec:
    """All messages of one DBC (a cantools database), by name and by frame ID."""

    def __init__(self, db: cantools.database.can.Database) -> None:
        self.by_name: dict[str, MessageCodec] = {}
        self.by_id: dict[int, MessageCodec] = {}
        for msg in db.messages:
            layout = _layout(msg)
            names = {s.name for s in layout}
            if not set(PROTECTION) <= names:
                raise ValueError(f"ICD message {msg.name}: lacks the counter/crc signals")
            payload = tuple(s.name for s in layout if s.name not in PROTECTION)
            by = {s.name: s for s in layout}
            lows = tuple(float("-inf") if by[n].minimum is None else by[n].minimum for n in payload)
            highs = tuple(float("inf") if by[n].maximum is None else by[n].maximum for n in payload)
            register = crc8_register(int(msg.frame_id))
            pack, unpack, encode, crc_ok = _generate(str(msg.name), layout, payload, lows, highs, register)
            mc = MessageCodec(
                name=str(msg.name), frame_id=int(msg.frame_id), signals=layout, payload=payload,
                lows=lows, highs=highs, pack=pack, unpack=unpack, crc_register=register, encode=encode,
                crc_ok=crc_ok)
            self.by_name[mc.name] = mc
            self.by_id[mc.frame_id] = mc

    @staticmethod
    def finish(mc: MessageCodec, frame: int) -> bytes:
        """The 8 bytes of a packed frame with its CRC in byte 7."""
        t = CRC_TABLE
        c = mc.crc_register
        for i in range(0, 56, 8):
            c = t[c ^ ((frame >> i) & 0xFF)]
        return (frame | ((c ^ 0xFF) << 56)).to_bytes(_FRAME_BYTES, "little")

    @staticmethod
    def crc_ok(mc: MessageCodec, data: bytes) -> bool:
        t = CRC_TABLE
        c = mc.crc_register
        for b in data[:7]:
            c = t[c ^ b]
        return data[7] == c ^ 0xFF

    def encode(self, name: str, values: Mapping[str, float], counter: int) -> bytes:
        """Pack already-saturated physical values and a counter; CRC included (the Icd layer checks)."""
        mc = self.by_name[name]
        return self.finish(mc, mc.pack(*(values[n] for n in mc.payload), counter))

    def decode(self, frame_id: int, data: bytes) -> dict[str, Any]:
        return self.by_id[frame_id].unpack(int.from_bytes(data, "little"))
