"""The latch valves in the simulator (GNC_VALVE.iso_mask), and the ground's counting of lost flight frames.

The thruster model cuts an isolated thruster whatever its valve does; a SIL run with a stuck-on valve
shows the flight's isolation reaching the truth; 10 % loss of the flight's frames is counted by the
ground's E2E window as lost frames, not as rejects.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from ground_sim import scenario as scn
from ground_sim.vehicle.config import load_vehicle
from ground_sim.vehicle.thrusters import ThrusterSet

GROUND_SIM = Path(sys.executable).with_name("ground-sim")
CFG = load_vehicle().thrusters
PERIOD_S = 0.5
ISOLATION_LIMIT_S = 5.0      # acceptance: a stuck-on thruster isolated within 5 s


def run(tmp: Path, base: str, faults: list[dict[str, Any]], duration_s: float) -> tuple[dict[str, Any],
                                                                                         list[dict[str, str]]]:
    doc = yaml.safe_load(scn.resolve(base).read_text())
    doc["duration_s"] = duration_s
    doc["faults"] = faults
    spec = tmp / "s.yaml"
    spec.write_text(yaml.safe_dump(doc))
    out = tmp / "run"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", str(spec), "--mode", "sil", "--out", str(out),
                           "--no-progress", "--no-report"], capture_output=True, text=True, timeout=600)
    assert (out / "summary.json").exists(), proc.stderr
    with open(out / "telemetry.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return json.loads((out / "summary.json").read_text()), rows


@pytest.mark.parametrize("ideal", [True, False])
def test_isolated_thruster_gives_no_pulse_even_fully_open(ideal: bool) -> None:
    ts = ThrusterSet(CFG, np.random.default_rng(3), ideal=ideal)
    ts.set_isolated(1 << 5 | 1 << 12)
    pulses = ts.command(0.0, np.full(16, PERIOD_S), PERIOD_S)   # every valve open the whole period
    assert sorted(p.thruster for p in pulses) == [j for j in range(16) if j not in (5, 12)]
    assert ts.isolated_periods.tolist() == [1 if j in (5, 12) else 0 for j in range(16)]
    ts.set_isolated(0)   # reopened: it fires again
    assert 5 in {p.thruster for p in ts.command(PERIOD_S, np.full(16, PERIOD_S), PERIOD_S)}


@pytest.mark.parametrize("mask", [-1, 1 << 16])
def test_iso_mask_out_of_range_is_an_error(mask: int) -> None:
    with pytest.raises(ValueError, match="iso_mask: expected 0..65535"):
        ThrusterSet(CFG, np.random.default_rng(0)).set_isolated(mask)


def test_stuck_on_is_isolated_and_its_force_is_gone_from_the_truth(tmp_path: Path) -> None:
    j, t_f = 3, 5.0
    s, rows = run(tmp_path, "attitude_slew", [{"type": "thruster_stuck_on", "thruster": j, "start_s": t_f}], 30.0)
    bit = 1 << j
    iso = [i for i in s["fdir"]["isolations"] if i["iso_mask"] & bit]
    assert iso, s["fdir"]
    t_iso = iso[0]["t_s"]
    assert t_f < t_iso <= t_f + ISOLATION_LIMIT_S
    assert s["fdir"]["iso_mask"] == bit and s["fdir"]["detections"][0]["kind"] == "stuck_on"
    first = next(k for k, r in enumerate(rows) if int(r["iso_mask"]) & bit)
    # Row k's fired_mask is the truth over period k-1: the isolating period itself, then one more for the
    # decay tail of the last stuck pulse; from then on thruster j gives no thrust while its valve stays open.
    assert int(rows[first]["fired_mask"]) & bit
    after = rows[first + 2:]
    assert len(after) > 20 and all(not int(r["fired_mask"]) & bit for r in after)
    applied = s["faults"][0]["applied"]
    assert applied["isolated_periods"] == sum(1 for r in rows[first:] if int(r["iso_mask"]) & bit)
    # Before the isolation the stuck valve gave its full-period pulses: the truth saw them.
    assert all(int(r["fired_mask"]) & bit for r in rows if t_f + PERIOD_S <= float(r["t_s"]) <= t_iso)
    assert s["collision"] is False and s["outcome"] != "collision"
    rate = max(float(np.linalg.norm([float(r["w_x_rps"]), float(r["w_y_rps"]), float(r["w_z_rps"])]))
               for r in rows[first:])
    assert rate < 0.05   # no spin-up after the isolation


def test_lost_flight_frames_are_counted_as_lost_not_rejected(tmp_path: Path) -> None:
    """10 % of the flight's frames lost (window ending before the run, so every loss is followed by a
    frame of its ID): the ground's E2E window counts each as lost and rejects none."""
    s, _ = run(tmp_path, "attitude_slew", [{"type": "frame_loss", "frames": "flight", "probability": 0.1,
                                            "start_s": 1.0, "end_s": 25.0}], 30.0)
    applied = s["faults"][0]["applied"]["frames_lost"]
    assert applied > 50
    assert s["frames"]["rejected"].get("counter", 0) == 0 and sum(s["frames"]["rejected"].values()) == 0
    assert sum(s["frames"]["lost"].values()) == applied
    assert s["status_timeouts"] == 0   # a lost status is the injected loss, not a dead flight


def test_valve_log_records_rises_and_mask_changes_only() -> None:
    from ground_sim.faults import ValveLog

    def valve(mask: int, count: int, kind: int = 1, j: int = 3) -> dict[str, int]:
        return {"iso_mask": mask, "detections": count, "fdir_kind": kind, "fdir_thruster": j,
                "stale_cycles": 0, "untimed": 0}
    log = ValveLog()
    log.note(0.0, valve(0, 0))
    log.note(0.5, None)                       # a lost GNC_VALVE: nothing happened as far as the ground knows
    log.note(1.0, valve(1 << 3, 1))
    log.note(1.5, valve(1 << 3, 1))
    log.note(2.0, valve(1 << 5, 2, kind=2, j=5))
    log.note(2.5, valve(0, 0))                # the flight re-initialised: its counter falls, no detection
    s = log.summary()
    assert [(d["kind"], d["thruster"], d["t_s"]) for d in s["detections"]] == [("stuck_on", 3, 1.0),
                                                                               ("stuck_off", 5, 2.0)]
    assert [(i["thrusters"], i["t_s"]) for i in s["isolations"]] == [([3], 1.0), ([5], 2.0), ([], 2.5)]
    assert s["iso_mask"] == 0


def test_stuck_off_with_final_approach_pulses_is_isolated_and_nominal_has_margin(tmp_path: Path) -> None:
    """FINAL fires 11-14 ms pulses; a stuck-off thruster must still be isolated, the right one, and the
    nominal run's residuals must stay inside the flight's noise model (docs/fdir.md section 3)."""
    (tmp_path / "nominal").mkdir()
    (tmp_path / "fault").mkdir()
    s, _ = run(tmp_path / "nominal", "final_approach_short", [], 200.0)
    m = s["fdir"]["margins"]
    assert s["fdir"]["detections"] == [] and m["residuals"] == 399
    assert 0.1 < m["residual_energy_per_axis"] < 1.0, m     # the model bounds the SIL's noise, not by far
    assert m["max_window_stat"] < 44.2 and m["max_cusum"] < 24.3 and m["max_stuck_on_stat"] < 42.9, m
    s, _ = run(tmp_path / "fault", "final_approach_short",
               [{"type": "thruster_stuck_off", "thruster": 0, "start_s": 100.0}], 200.0)
    det = s["fdir"]["detections"]
    assert [(d["kind"], d["thruster"]) for d in det] == [("stuck_off", 0)], det
    assert 100.0 < det[0]["t_s"] <= 160.0 and s["fdir"]["iso_mask"] == 1
