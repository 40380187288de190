"""SIL closed loop: the SDRE final approach from 12 m to port contact.

Runs ``final_approach_short`` (non-ideal WAC sensors and thrusters) through the real flight
library (build/host/lib/libgnc_sil.so) and the ER3BP truth, then checks the run directory: a clean
link, the SDRE active and converged on every FINAL cycle, no approach-cone violation, and the flight
reaching BERTHED without ever going to SAFE. About 15 s of wall time on this machine.

The truth at contact must meet the scenario's berthing criteria (0.10 m, 0.01 m/s, 1 deg, 0.05 deg/s).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ground_sim.icd import MODES, SOLVER_STATUS

REPO = Path(__file__).resolve().parents[2]
GROUND_SIM = Path(sys.executable).with_name("ground-sim")
SCENARIO = "final_approach_short"
MODE_SAFE = MODES["SAFE"]
MODE_FINAL = MODES["FINAL"]
SOLVER_CONVERGED = SOLVER_STATUS["CONVERGED"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sil_final") / SCENARIO
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", SCENARIO, "--mode", "sil", "--out", str(out),
                           "--no-progress"], cwd=REPO, capture_output=True, text=True, timeout=300)
    # The exit status reflects the outcome; the run directory is judged below either way.
    assert (out / "summary.json").exists(), proc.stderr[-3000:]
    return out


def _summary(run: Path) -> dict[str, Any]:
    return json.loads((run / "summary.json").read_text())


def _telemetry(run: Path) -> list[dict[str, str]]:
    with (run / "telemetry.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_link_is_clean(run_dir: Path) -> None:
    s = _summary(run_dir)
    assert s["mode"] == "sil" and s["lockstep"] is True
    assert sum(s["frames"]["rejected"].values()) == 0
    assert sum(s["frames"]["flight_rejected"].values()) == 0


def test_sdre_active_and_converged_on_every_final_cycle(run_dir: Path) -> None:
    rows = _telemetry(run_dir)
    final = [r for r in rows if int(r["mode"]) == MODE_FINAL]
    assert all(int(r["solver"]) == SOLVER_CONVERGED for r in final)
    assert all(1 <= int(r["sdre_iter"]) <= 15 for r in final)
    assert _summary(run_dir)["cone_violations"] == 0


def test_flight_reaches_berthed_without_safe(run_dir: Path) -> None:
    s = _summary(run_dir)
    rows = _telemetry(run_dir)
    assert s["reason"] == "flight reports BERTHED (contact)"
    assert all(int(r["mode"]) != MODE_SAFE for r in rows)
    assert s["final"]["pos_err_m"] < 0.2 and s["final"]["speed_mps"] < 0.02   # near contact, slow


def test_berthed_within_the_criteria(run_dir: Path) -> None:
    s = _summary(run_dir)
    assert s["outcome"] == "berthed", s["reason"]
    crit, final = s["success"], s["final"]
    for key in ("pos_err_m", "speed_mps", "att_err_deg", "rate_dps"):
        assert final[key] <= crit[key], (key, final[key], crit[key])

