"""ICD at run time: encode/check round trips, saturation, CRC, reject kinds, bus load."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ground_sim.icd import GROUND_TO_FLIGHT, Icd, bus_load, crc8, frame_bits_worst_case, default_dbc_path


def test_crc8_is_sae_j1850() -> None:
    from crccheck.crc import Crc8SaeJ1850

    assert Crc8SaeJ1850.calc(b"123456789") == 0x4B  # the catalogue check value
    # Over ID and payload: the same payload under another ID gives another CRC.
    data = bytes(range(8))
    assert crc8(0x101, data) != crc8(0x102, data)


def test_round_trip_every_message_at_range_ends() -> None:
    tx, rx = Icd(), Icd()
    for msg in tx.db.messages:
        values = {s.name: (s.maximum if s.maximum is not None else 0.0) for s in msg.signals
                  if s.name not in ("counter", "crc")}
        fid, data = tx.encode(msg.name, values)
        assert len(data) == 8
        block = GROUND_TO_FLIGHT if fid < 0x200 else range(0x200, 0x300)
        got = rx.check(fid, data, block=block)
        assert got is not None, msg.name
        for k, want in values.items():
            assert got[k] == pytest.approx(want, abs=msg.get_signal_by_name(k).scale / 2 + 1e-12), (msg.name, k)
    assert rx.rejects.total() == 0


def test_encode_saturates_instead_of_wrapping() -> None:
    tx, rx = Icd(), Icd()
    fid, data = tx.encode("SNS_POS_XY", {"pos_x": 1e9, "pos_y": -1e9})
    got = rx.check(fid, data, block=GROUND_TO_FLIGHT)
    assert got is not None
    sig = tx.db.get_message_by_name("SNS_POS_XY").get_signal_by_name("pos_x")
    assert got["pos_x"] == pytest.approx(sig.maximum)
    assert got["pos_y"] == pytest.approx(sig.minimum)


def test_non_finite_values_are_refused() -> None:
    with pytest.raises(ValueError, match="SNS_VEL.vel_y"):
        Icd().encode("SNS_VEL", {"vel_x": 0.0, "vel_y": float("nan"), "vel_z": 0.0})


def test_each_reject_kind_is_counted_and_dropped() -> None:
    tx, rx = Icd(), Icd()
    fid, good = tx.encode("GNC_STATUS", {"cycle": 1, "mode": 7, "solver": 0, "reason": 0, "sdre_iter": 0,
                                         "rx_rejects": 0, "att_ref": 0, "tgt_att": 0})
    assert rx.check(fid, good) is not None
    assert rx.check(fid, good) is None            # repeated counter
    assert rx.rejects.counter == 1
    bad_crc = bytearray(tx.encode("GNC_STATUS", {"cycle": 2, "mode": 7, "solver": 0, "reason": 0,
                                                 "sdre_iter": 0, "rx_rejects": 0, "att_ref": 0, "tgt_att": 0})[1])
    bad_crc[0] ^= 0x01
    assert rx.check(fid, bytes(bad_crc)) is None
    assert rx.rejects.crc == 1
    assert rx.check(fid, good[:7]) is None         # wrong DLC
    assert rx.rejects.dlc == 1
    assert rx.check(0x2FE, good) is None           # in our block, not in the ICD
    assert rx.rejects.unknown_id == 1
    assert rx.check(0x7FF, good) is None           # not our block: ignored, not counted
    assert rx.rejects.total() == 4


def test_bus_load_at_nominal_rate() -> None:
    load = bus_load(Icd())
    assert frame_bits_worst_case(8) == 135
    periodic = [m for m in Icd().db.messages if m.cycle_time]
    assert load.frames_per_second == pytest.approx(sum(1000.0 / m.cycle_time for m in periodic))
    assert load.fraction < 0.05  # far below the 1 Mbit/s budget


def test_candump_log_decodes_with_cantools_cli(tmp_path: Path) -> None:
    tx = Icd()
    lines = []
    for k, (name, vals) in enumerate([("GND_TICK", {"cycle": 3, "sim_time": 1.5}),
                                      ("SNS_VEL", {"vel_x": 0.1, "vel_y": -0.2, "vel_z": 0.0})]):
        fid, data = tx.encode(name, vals)
        lines.append(f"({1700000000 + k:.6f}) vcan0 {fid:03X}#{data.hex().upper()}")
    log = tmp_path / "can.log"
    log.write_text("\n".join(lines) + "\n")
    out = subprocess.run([str(Path(sys.executable).with_name("cantools")), "decode", str(default_dbc_path())],
                         stdin=log.open(), capture_output=True, text=True, check=True).stdout
    assert "GND_TICK(" in out and "sim_time: 1.5 s" in out
    assert "SNS_VEL(" in out and "vel_y: -0.2 m/s" in out
