"""The compiled SIL exchange (ground_sim.exchange, ground_sim/native/gx_exchange.c) against the Python path
(and, in the whole runs, the compiled telemetry lines, ground_sim.row_format).

Byte identity of what it sends (against ``Icd.encode``: random values, values beyond the DBC bounds, exact
half steps of the resolution, every uplink message), verdict and value identity of what it receives
(against ``Icd.check``: random payloads, bad CRC, DLC, counter and IDs), and whole runs: the same
telemetry bytes, bus log and summary as ``--exchange python``.
"""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from ground_sim.canlog import LoggedSilLink
from ground_sim.codec import Codec, MessageCodec
from ground_sim.exchange import LIBRARY_NAME, CompiledExchange
from ground_sim.icd import FLIGHT_TO_GROUND, Icd, load_database, repo_root
from ground_sim.world import COMMAND_MESSAGES, EPHEMERIS_MESSAGES, SENSOR_MESSAGES, TICK_MESSAGES, encode_group

ROOT = repo_root()
LIB = ROOT / "build" / "host" / "lib"
GROUPS = (SENSOR_MESSAGES, EPHEMERIS_MESSAGES, COMMAND_MESSAGES, TICK_MESSAGES)


@pytest.fixture(autouse=True, scope="module")
def _built() -> None:
    """Every SIL run uses these libraries: missing ones are a build failure (make flight), not a skip."""
    for name in (LIBRARY_NAME, "libgnc_sil.so"):
        assert (LIB / name).is_file(), f"{LIB / name} is not built (make flight)"


@pytest.fixture(scope="module")
def sil(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LoggedSilLink]:
    """One in-process flight for the module (a process's arena holds a few nodes only, gnc/node.h)."""
    link = LoggedSilLink(LIB / "libgnc_sil.so", "init", 0.5, tmp_path_factory.mktemp("exchange") / "can.log")
    yield link
    link.close()


def _exchange(sil: LoggedSilLink) -> tuple[CompiledExchange, Icd]:
    icd = Icd()
    return CompiledExchange(LIB / LIBRARY_NAME, icd, sil, GROUPS, lambda name, index, whole: None), icd


def _log_since(sil: LoggedSilLink, offset: int) -> str:
    sil.canlog.flush()
    with open(sil.canlog.path, encoding="ascii") as f:
        f.seek(offset)
        return f.read()


def _value(mc: MessageCodec, name: str, rng: random.Random) -> float:
    """A value of one signal: inside the bounds, beyond them, on an exact half step, or a bound."""
    i = mc.payload.index(name)
    lo, hi = mc.lows[i], mc.highs[i]
    sig = next(s for s in mc.signals if s.name == name)
    pick = rng.random()
    if pick < 0.15:
        return rng.choice((lo, hi))
    if pick < 0.3:   # beyond the range: saturated
        return rng.choice((lo - abs(hi - lo) * rng.random() - 1.0, hi + abs(hi - lo) * rng.random() + 1.0))
    if pick < 0.5:   # an exact half step: round half to even decides
        n = rng.randint(int(math.ceil((lo - float(sig.offset)) / float(sig.scale))),
                        int(math.floor((hi - float(sig.offset)) / float(sig.scale))) - 1)
        return (n + 0.5) * float(sig.scale) + float(sig.offset)
    return rng.uniform(lo, hi)


def _sent_lines(text: str) -> list[tuple[int, bytes]]:
    out = []
    for line in text.splitlines():
        fid, data = line.split()[-1].split("#")
        out.append((int(fid, 16), bytes.fromhex(data)))
    return out


def test_sends_the_bytes_icd_encode_sends(sil: LoggedSilLink) -> None:
    ex, _ = _exchange(sil)
    start = len(_log_since(sil, 0))
    ref = Icd()
    codec = Codec(load_database())
    rng = random.Random(20261224)
    sent: list[tuple[int, bytes]] = []
    expected: list[tuple[int, bytes]] = []
    for k in range(300):
        uplink = []
        for group in GROUPS:
            values = [_value(codec.by_name[name], sig, rng) for name, signals in group for sig in signals]
            uplink.append((group, values))
            expected += encode_group(ref, group, values)
        before = sil.canlog.frames
        ex.cycle(k, uplink)
        assert sil.canlog.frames > before
    lines = _sent_lines(_log_since(sil, start))
    sent = [(fid, data) for fid, data in lines if fid < 0x200]
    assert len(sent) == len(expected) == 300 * sum(len(g) for g in GROUPS)
    assert sent == expected


def test_refuses_a_non_finite_value_naming_it_and_sends_nothing(sil: LoggedSilLink) -> None:
    ex, _ = _exchange(sil)
    start = len(_log_since(sil, 0))
    values = [0.0] * sum(len(s) for _, s in SENSOR_MESSAGES)
    values[4] = math.nan   # SNS_POS_Z.valid_pos (after SNS_POS_XY's two signals, pos_z and suite)
    with pytest.raises(ValueError, match=r"SNS_POS_Z\.valid_pos: non-finite value nan"):
        ex.cycle(0, [(SENSOR_MESSAGES, values), (TICK_MESSAGES, [0.0, 0.0])])
    assert ex.counts()["tx"] == 0
    assert _log_since(sil, start) == ""


def _payload(mc: MessageCodec, counter: int, rng: random.Random) -> bytes:
    x = rng.getrandbits(56) & ~(0xF << 52) | (counter << 52)
    return Codec.finish(mc, x)


def test_receives_what_icd_check_receives(sil: LoggedSilLink) -> None:
    """Random payloads of every flight message, with their counters advancing by 1..3, repeated, jumping
    beyond the window; and frames with a bad CRC, a short DLC, an unknown ID or another block's ID."""
    ex, icd = _exchange(sil)
    ref = Icd()
    codec = Codec(load_database())
    down = [mc for mc in codec.by_id.values() if mc.frame_id in FLIGHT_TO_GROUND]
    rng = random.Random(7)
    counters = {mc.frame_id: 0 for mc in down}
    verdicts = {"accepted": 0, "rejected": 0}
    for _ in range(6000):
        mc = rng.choice(down)
        fid = mc.frame_id
        counters[fid] = (counters[fid] + rng.choice((1, 1, 1, 2, 3, 0, 9))) % 16
        data = _payload(mc, counters[fid], rng)
        pick = rng.random()
        if pick < 0.05:
            data = data[:7] + bytes([data[7] ^ 0x5A])
        elif pick < 0.08:
            data = data[:rng.randint(0, 7)]
        elif pick < 0.10:
            fid = rng.choice((0x2F0, 0x2FF, 0x150, 0x7FF))
        want = ref.check(fid, data)
        got = ex.receive(fid, data)
        assert got == want, (hex(fid), data.hex())
        if want is not None:
            assert [type(v) for v in got.values()] == [type(v) for v in want.values()]
        verdicts["accepted" if want is not None else "rejected"] += 1
    assert min(verdicts.values()) > 500
    ex.settle()
    assert icd.rejects.as_dict() == ref.rejects.as_dict()
    assert (icd.counter_repeated, icd.counter_wrong_sequence) == (ref.counter_repeated, ref.counter_wrong_sequence)
    assert icd.lost == ref.lost and sum(ref.lost.values()) > 0


def _run(tmp_path: Path, scenario: str, exchange: str, *extra: str) -> Path:
    out = tmp_path / f"{scenario}-{exchange}"
    proc = subprocess.run([sys.executable, "-m", "ground_sim.cli", "run", "--scenario", scenario, "--mode", "sil",
                           "--no-report", "--out", str(out), "--exchange", exchange, *extra],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode in (0, 1) and (out / "summary.json").is_file(), proc.stderr  # 1: not berthed (cut short)
    return out


def _timing_free(summary: dict[str, object]) -> dict[str, object]:
    # (what differs by design: the wall times, which path ran, and what the SIL cycle time spans)
    s = {k: v for k, v in summary.items()
         if k not in ("wall_time_s", "loop_wall_s", "exchange", "telemetry_format", "gnc", "gnc_cycle_time_source")}
    return json.loads(json.dumps(s))


@pytest.mark.parametrize("scenario, extra", [("final_approach_short", ()), ("heracles_full", ("--duration", "600"))])
def test_whole_run_equals_the_python_path(tmp_path: Path, scenario: str, extra: tuple[str, ...]) -> None:
    """The same telemetry bytes, bus log lines (without their wall-clock stamps) and summary."""
    a, b = _run(tmp_path, scenario, "compiled", *extra), _run(tmp_path, scenario, "python", *extra)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert (sa["exchange"], sb["exchange"]) == ("compiled", "python")
    assert (sa["telemetry_format"], sb["telemetry_format"]) == ("compiled", "python")
    assert sa["telemetry_sha256"] == sb["telemetry_sha256"]
    assert _timing_free(sa) == _timing_free(sb)
    la, lb = ([line.split(" ", 1)[1] for line in (d / "can.log").read_text().splitlines()] for d in (a, b))
    assert la == lb and len(la) == sa["frames"]["tx"] + sa["frames"]["rx"]
    for name in ("timing.csv", "telemetry.npy", "timing.npy"):   # (the compiled telemetry lines too)
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
