"""The ground side takes the interface's enumerations and counts from the DBC, not from constants of its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from ground_sim import icd

DBC = Path(__file__).resolve().parents[2] / "icd" / "gnc_icd.dbc"

PROBE = """
import json
from ground_sim import icd, runner, scenario, world, link
print(json.dumps({"safe": runner.MODE_SAFE, "berthed": runner.MODE_BERTHED, "final": world.MODE_FINAL,
                  "start_final": link.START_MODES["final"], "reasons": icd.REASONS,
                  "commands": list(scenario.COMMANDS), "thrusters": icd.THRUSTER_COUNT}))
"""


def _probe(dbc: Path) -> dict[str, object]:
    env = {**os.environ, "GNC_ICD_DBC": str(dbc)}
    proc = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    return dict(json.loads(proc.stdout))


def test_a_changed_mode_and_a_new_reason_reach_every_module(tmp_path: Path) -> None:
    text = DBC.read_text()
    mode_line = next(line for line in text.splitlines() if line.startswith("VAL_ 512 mode "))
    reason_line = next(line for line in text.splitlines() if line.startswith("VAL_ 512 reason "))
    assert '5 "SAFE"' in mode_line and '4 "FINAL"' in mode_line
    changed = (text.replace(mode_line, mode_line.replace('5 "SAFE"', '9 "SAFE"').replace('4 "FINAL"', '8 "FINAL"'))
               .replace(reason_line, reason_line.replace(" ;", ' 6 "THRUSTER_FAULT" ;')))
    (tmp_path / "gnc_icd.dbc").write_text(changed)
    got = _probe(tmp_path / "gnc_icd.dbc")
    assert got["safe"] == 9 and got["final"] == 8 and got["start_final"] == 8
    assert dict(got["reasons"])["THRUSTER_FAULT"] == 6  # type: ignore[arg-type]
    assert _probe(DBC)["safe"] == icd.MODES["SAFE"] == 5


def test_enumerations_and_counts_match_the_value_tables() -> None:
    assert icd.THRUSTER_COUNT == 16
    assert icd.name_of(icd.REASONS, icd.REASONS["CONE"]) == "CONE" and icd.name_of(icd.REASONS, 200) == "?200"
    assert set(icd.COMMANDS) >= {"NONE", "GO", "HOLD", "ABORT"}


def test_frames_sit_in_their_senders_id_block() -> None:
    db = icd.load_database()
    for m in db.messages:
        block = icd.GROUND_TO_FLIGHT if m.senders == ["GROUND"] else icd.FLIGHT_TO_GROUND
        assert m.senders in (["GROUND"], ["FLIGHT"]) and m.frame_id in block, m.name
