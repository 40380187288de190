"""Real-time HIL with a ground pause: the flight's own-time rule in closed loop (docs/fdir.md §1).

One run of ``data/rt_ground_pause_slew.yaml`` cut short: attitude_slew in real time, the ground silent
(no tick, no sensor frame) from 3 s to 11 s, mid-slew, then back until 16 s. The flight's timer is
phase-locked to the ticks and the ground applies each period's command in that period, so before the
pause the loop is the lockstep one: every period has its status and the FDIR finds nothing (before
the phase lock, real time applied every command one period late and the FDIR isolated thrusters during
the slew). While silent: zero torque, force and on-times within 3 periods of the 2 s input age, the
rate's magnitude constant (no spin-up), SAFE 6 s after the last input; after it the ticks re-phase
the flight and every period has its status again.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

from ground_sim.icd import MODES

REPO = Path(__file__).resolve().parents[2]
GROUND_SIM = Path(sys.executable).with_name("ground-sim")
SCENARIO = REPO / "tests" / "integration" / "data" / "rt_ground_pause_slew.yaml"
PAUSE_S, RESUME_S, DURATION_S = 3.0, 11.0, 16.0
HOLD_S, SAFE_S, MARGIN_PERIODS = 2.0, 6.0, 3   # att_hold_s, att_loss_s (gnc_mission_config_t), acceptance


def _run(tmp: Path) -> tuple[dict[str, Any], list[dict[str, str]], float]:
    doc = yaml.safe_load(SCENARIO.read_text())
    doc["duration_s"] = DURATION_S
    for f in doc["faults"]:
        assert f["start_s"] == PAUSE_S
        f["end_s"] = RESUME_S
    sc = tmp / "pause.yaml"
    sc.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = tmp / "run"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", str(sc), "--mode", "hil", "--realtime",
                           "--no-progress", "--no-report", "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    # exit 1 is the verdict (the flight ends in SAFE after a pause: "aborted"), not a failure of the run
    assert proc.returncode in (0, 1), proc.stdout[-2000:] + proc.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    with (out / "telemetry.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    return summary, rows, float(doc["control_period_s"])


def test_realtime_ground_pause_keeps_the_own_time_rule(tmp_path: Path) -> None:
    s, rows, period = _run(tmp_path)
    assert s["lockstep"] is False and s["cycles"] == round(DURATION_S / period) == len(rows)
    assert abs(s["loop_wall_s"] - s["sim_time_s"]) <= 0.02 * s["sim_time_s"]
    assert sum(s["frames"]["rejected"].values()) == 0
    fp = s["flight_process"]
    assert fp["exit_status"] == 0
    pause_periods = round((RESUME_S - PAUSE_S) / period)
    assert fp["missing_ticks"] >= pause_periods and fp["rephasings"] >= s["cycles"] - pause_periods - 1

    t = [float(r["t_s"]) for r in rows]
    mode = [int(r["mode"]) for r in rows]
    # Before the pause: every period got its own command in time, and the FDIR saw nothing wrong.
    assert all(m >= 0 for ti, m in zip(t, mode) if ti < PAUSE_S), "a period before the pause had no status"
    assert [d for d in s["fdir"]["detections"] if d["t_s"] < PAUSE_S] == []
    assert [i for i in s["fdir"]["isolations"] if i["t_s"] < PAUSE_S] == []

    # While silent: the flight's own-time cycles are the commands applied (their status placed by
    # GNC_VALVE.untimed), zero from 3 periods past the input age to the end of the pause.
    last_input = PAUSE_S - period
    zero_from = last_input + HOLD_S + MARGIN_PERIODS * period
    silent = [(ti, r) for ti, r in zip(t, rows) if PAUSE_S <= ti < RESUME_S]
    assert all(int(r["mode"]) >= 0 for _, r in silent), "an own-time cycle's status was not taken"
    keys = [f"torque_cmd_{a}_nm" for a in "xyz"] + [f"force_cmd_{a}_n" for a in "xyz"] + \
        [f"t_on_{j}_s" for j in range(16)]
    fired = [ti for ti, r in silent if any(float(r[k]) != 0.0 for k in keys)]
    assert not fired or max(fired) < zero_from, f"commands at {fired} s, input age {HOLD_S} s from {last_input} s"
    assert fired, "the slew was still commanding when the ground paused: the pause must come mid-slew"
    # No spin-up: torque-free, the rate's magnitude stays (its body components precess).
    w = [math.sqrt(sum(float(r[f"w_{a}_rps"]) ** 2 for a in "xyz")) for ti, r in silent if ti >= zero_from]
    assert w[0] > 1e-3, "no rate to keep: the check would be empty"
    assert max(w) - min(w) < 1e-6
    # SAFE once the attitude is 6 s old (first own cycle beyond it), within the 3-period margin.
    safe = [ti for ti, r in silent if int(r["mode"]) == MODES["SAFE"]]
    assert safe and last_input + SAFE_S <= safe[0] <= last_input + SAFE_S + MARGIN_PERIODS * period
    assert all(int(r["mode"]) == MODES["SAFE"] for ti, r in silent if ti >= safe[0])

    # After it: the ticks re-phase the flight and every period has its status again.
    assert all(m >= 0 for ti, m in zip(t, mode) if ti >= RESUME_S), "a period after the pause had no status"
    assert s["late_status"] == 0
