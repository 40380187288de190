"""The compiled-speed codec writes and reads exactly cantools' bytes and values, for every frame of the ICD."""

from __future__ import annotations

import math
import random

import pytest

from ground_sim.codec import Codec, crc8
from ground_sim.icd import Icd, load_database

FRAMES_PER_MESSAGE = 400


def _random_value(rng: random.Random, sig) -> float:
    lo, hi = float(sig.minimum), float(sig.maximum)
    pick = rng.random()
    if pick < 0.05:
        return lo
    if pick < 0.10:
        return hi
    if pick < 0.15 and sig.scale not in (1, 1.0):
        # exactly half-way between two raw steps: the rounding rule must match (half to even)
        k = rng.randint(int(lo / sig.scale), int(hi / sig.scale) - 1)
        return (k + 0.5) * sig.scale + sig.offset
    if sig.conversion.is_float is False and sig.scale == 1:
        return float(rng.randint(int(lo), int(hi)))
    return rng.uniform(lo, hi)


def test_bytes_and_values_equal_cantools_on_random_values_of_every_signal() -> None:
    db = load_database()
    codec = Codec(db)
    rng = random.Random(20240613)
    assert set(codec.by_name) == {m.name for m in db.messages}
    checked = 0
    for msg in db.messages:
        mc = codec.by_name[msg.name]
        for _ in range(FRAMES_PER_MESSAGE):
            values = {s.name: _random_value(rng, s) for s in msg.signals if s.name not in ("counter", "crc")}
            counter = rng.randint(0, 15)
            ref = bytearray(msg.encode({**values, "counter": counter, "crc": 0}, scaling=True, padding=False,
                                       strict=True))
            ref[7] = crc8(msg.frame_id, bytes(ref))
            got = codec.encode(msg.name, values, counter)
            assert got == bytes(ref), (msg.name, values)
            # the fused encoder (saturation, pack, CRC in one function) writes the same bytes; values beyond
            # the DBC range come out as the saturated value
            assert mc.encode(values, counter) == bytes(ref), (msg.name, values)
            if mc.payload:
                i = rng.randrange(len(mc.payload))
                name = mc.payload[i]
                beyond = {**values, name: values[name] + (1e6 if rng.random() < 0.5 else -1e6)}
                clamped = {**values, name: min(max(beyond[name], mc.lows[i]), mc.highs[i])}
                assert mc.encode(beyond, counter) == codec.encode(msg.name, clamped, counter)
            # decode arbitrary payloads too, not only ones we produced
            data = bytes(rng.getrandbits(8) for _ in range(8)) if rng.random() < 0.5 else got
            assert mc.crc_ok(int.from_bytes(data, "little")) == (crc8(msg.frame_id, data) == data[7])
            want = msg.decode(data, decode_choices=False, scaling=True)
            mine = codec.decode(msg.frame_id, data)
            assert set(mine) == set(want) - {"counter", "crc"}
            for k, v in mine.items():
                assert type(v) is type(want[k]) and (v == want[k] or (math.isnan(v) and math.isnan(want[k]))), \
                    (msg.name, k, v, want[k])
            checked += 1
    assert checked == FRAMES_PER_MESSAGE * len(db.messages)


def test_crc_table_matches_the_bitwise_definition() -> None:
    from crccheck.crc import Crc8SaeJ1850
    rng = random.Random(7)
    for _ in range(2000):
        fid = rng.randint(0, 0x7FF)
        data = bytes(rng.getrandbits(8) for _ in range(8))
        want = int(Crc8SaeJ1850.calc(bytes(((fid >> 8) & 0xFF, fid & 0xFF)) + data[:7]))
        assert crc8(fid, data) == want


def test_icd_round_trip_rejects_a_flipped_bit() -> None:
    tx, rx = Icd(), Icd()
    fid, data = tx.encode("GNC_TLM_TORQUE", {"torque_x": 0.1, "torque_y": -0.2, "torque_z": 0.3})
    sig = rx.check(fid, data)
    assert sig is not None and abs(sig["torque_x"] - 0.1) < 1e-3
    fid, data = tx.encode("GNC_TLM_TORQUE", {"torque_x": 0.1, "torque_y": -0.2, "torque_z": 0.3})
    bad = bytes([data[0] ^ 0x04]) + data[1:]
    assert rx.check(fid, bad) is None and rx.rejects.crc == 1


def test_unsupported_layout_is_refused_with_a_clear_error() -> None:
    import cantools
    db = cantools.database.load_string(
        'VERSION ""\nBU_: A\nBO_ 1 M: 8 A\n SG_ s : 7|8@0+ (1,0) [0|255] "" A\n SG_ counter : 52|4@1+ (1,0) [0|15] "" A\n'
        ' SG_ crc : 56|8@1+ (1,0) [0|255] "" A\n', database_format="dbc")
    with pytest.raises(ValueError, match="little-endian"):
        Codec(db)
