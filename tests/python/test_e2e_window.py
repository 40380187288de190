"""The ground receiver's E2E counter window (ground_sim.icd): the same rule as the flight's
(flight_sw/include/gnc/e2e.h), with the window taken from the ICD's E2EMaxDeltaCounter attribute.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ground_sim.icd import GROUND_TO_FLIGHT, MAX_DELTA_ATTRIBUTE, Icd, counter_verdict, default_dbc_path


def _ticks(tx: Icd, n: int) -> list[tuple[int, bytes]]:
    return [tx.encode("GND_TICK", {"cycle": k, "sim_time": 0.5 * k}) for k in range(n)]


def _accepts(rx: Icd, frame: tuple[int, bytes]) -> bool:
    return rx.check(*frame, block=GROUND_TO_FLIGHT) is not None


def test_window_comes_from_the_dbc() -> None:
    icd = Icd()
    assert icd.max_delta == int(icd.db.dbc.attributes[MAX_DELTA_ATTRIBUTE].value)
    assert 1 <= icd.max_delta <= 7


def test_one_lost_frame_costs_exactly_one() -> None:
    tx, rx = Icd(), Icd()
    frames = _ticks(tx, 40)
    sent = [f for k, f in enumerate(frames) if k % 4 != 1]  # every fourth frame lost on the bus
    assert all(_accepts(rx, f) for f in sent)
    assert rx.rejects.total() == 0
    assert rx.lost == {0x100: 10} and rx.lost_by_name() == {"GND_TICK": 10}


def test_longest_gap_in_the_window_is_accepted_with_its_losses() -> None:
    tx, rx = Icd(), Icd()
    frames = _ticks(tx, 2 + rx.max_delta)
    assert _accepts(rx, frames[0])
    assert _accepts(rx, frames[rx.max_delta])  # max_delta - 1 lost
    assert rx.lost == {0x100: rx.max_delta - 1} and rx.rejects.counter == 0


def test_repeat_is_rejected_and_changes_nothing() -> None:
    tx, rx = Icd(), Icd()
    frames = _ticks(tx, 3)
    assert _accepts(rx, frames[0])
    assert not _accepts(rx, frames[0]) and not _accepts(rx, frames[0])
    assert rx.rejects.counter == 2 and rx.counter_repeated == 2
    assert _accepts(rx, frames[1]) and rx.lost == {}


def test_jump_beyond_the_window_is_rejected_then_resynchronised() -> None:
    tx, rx = Icd(), Icd()
    frames = _ticks(tx, rx.max_delta + 4)
    jump = rx.max_delta + 1  # delta max_delta + 1: max_delta frames lost
    assert _accepts(rx, frames[0])
    assert not _accepts(rx, frames[jump])
    assert rx.counter_wrong_sequence == 1 and rx.rejects.counter == 1
    assert _accepts(rx, frames[jump + 1])  # the rejected frame became the reference
    assert rx.lost == {}  # losses across a resynchronisation are not counted


def test_rule_table_for_every_delta() -> None:
    for max_delta in range(1, 8):
        for last in range(16):
            for delta in range(16):
                verdict, lost = counter_verdict(last, (last + delta) & 0xF, max_delta)
                if delta == 0:
                    assert (verdict, lost) == ("repeated", 0)
                elif delta <= max_delta:
                    assert (verdict, lost) == ("ok", delta - 1)
                else:
                    assert (verdict, lost) == ("wrong_sequence", 0)
    assert counter_verdict(None, 5, 3) == ("ok", 0)  # the first frame synchronises


def _dbc_with(tmp_path: Path, *replacements: tuple[str, str]) -> Path:
    text = default_dbc_path().read_text()
    for pattern, repl in replacements:
        text, n = re.subn(pattern, repl, text)
        assert n >= 1, pattern
    out = tmp_path / f"icd{len(list(tmp_path.glob('icd*.dbc')))}.dbc"  # a new path: the ICD loader caches by path
    out.write_text(text)
    return out


def test_changing_the_attribute_changes_the_ground_window(tmp_path: Path) -> None:
    rx = Icd(_dbc_with(tmp_path, (r'BA_ "E2EMaxDeltaCounter" \d+;', 'BA_ "E2EMaxDeltaCounter" 1;')))
    assert rx.max_delta == 1
    tx = Icd()
    frames = _ticks(tx, 4)
    assert _accepts(rx, frames[0]) and not _accepts(rx, frames[2]) and _accepts(rx, frames[3])


def test_missing_or_bad_attribute_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="E2EMaxDeltaCounter missing"):
        Icd(_dbc_with(tmp_path, (r'(BA_DEF_|BA_DEF_DEF_|BA_) "E2EMaxDeltaCounter"[^\n]*\n', "")))
    with pytest.raises(ValueError, match="E2EMaxDeltaCounter = 9, expected 1..7"):
        Icd(_dbc_with(tmp_path, (r'"E2EMaxDeltaCounter" INT 1 7;', '"E2EMaxDeltaCounter" INT 1 15;'),
                      (r'BA_ "E2EMaxDeltaCounter" \d+;', 'BA_ "E2EMaxDeltaCounter" 9;')))
