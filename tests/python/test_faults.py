"""Fault injection: each family in a short SIL run (applied, counted, reproducible) and the bad-input cases.

Each run is a separate ``ground-sim run`` process (the SIL node's arena holds two nodes per process).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from ground_sim import icd
from ground_sim import scenario as scn

GROUND_SIM = Path(sys.executable).with_name("ground-sim")
PERIOD_S = 0.5
DURATION_S = 5.0          # 10 cycles
WINDOW = {"start_s": 1.0, "end_s": 3.0}
WINDOW_CYCLES = 4         # t = 1.0, 1.5, 2.0, 2.5
FORCE_N = 10.0


def write(tmp: Path, base: str, faults: list[dict[str, Any]], name: str = "s", **over: Any) -> Path:
    doc = yaml.safe_load(scn.resolve(base).read_text())
    doc.update(over)
    doc["duration_s"] = DURATION_S
    doc["faults"] = faults
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def run(tmp: Path, scenario: Path, out: str) -> tuple[dict[str, Any], list[dict[str, str]]]:
    d = tmp / out
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", str(scenario), "--mode", "sil", "--out", str(d),
                           "--no-progress"], capture_output=True, text=True, timeout=600)
    assert (d / "summary.json").exists(), proc.stderr
    with open(d / "telemetry.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return json.loads((d / "summary.json").read_text()), rows


@pytest.fixture(scope="module")
def nominal(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], list[dict[str, str]]]:
    tmp = tmp_path_factory.mktemp("nominal")
    return run(tmp, write(tmp, "attitude_slew_ideal", []), "run")


def busiest_thruster(rows: list[dict[str, str]]) -> int:
    sums = [sum(float(r[f"t_on_{j}_s"]) for r in rows) for j in range(16)]
    j = max(range(16), key=lambda i: sums[i])
    assert sums[j] > 0.0
    return j


def test_no_faults_no_column_and_no_entries(nominal: tuple[dict[str, Any], list[dict[str, str]]]) -> None:
    summary, rows = nominal
    assert summary["faults"] == [] and "fault_mask" not in rows[0]
    assert summary["collision"] is False and summary["first_contact_s"] is None


def test_frame_loss_counts_and_reproducible(tmp_path: Path) -> None:
    sc = write(tmp_path, "attitude_slew", [{"type": "frame_loss", "frames": "all", "probability": 0.2, "burst": 2}])
    a, rows_a = run(tmp_path, sc, "a")
    b, _ = run(tmp_path, sc, "b")
    assert a["telemetry_sha256"] == b["telemetry_sha256"]
    assert a["faults"] == b["faults"]
    lost = a["faults"][0]["applied"]["frames_lost"]
    assert lost > 0
    assert {r["fault_mask"] for r in rows_a} == {"1"}
    # What the flight did not get, it counts as stale; what the ground did not get, it does without.
    assert sum(a["frames"].get("flight_rejected", {}).values()) > 0 or a["status_timeouts"] == 0


def test_sensor_frames_lost_in_window_are_exactly_the_window(tmp_path: Path) -> None:
    s, rows = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "frame_loss", "frames": "sensors",
                                                                "probability": 1.0, **WINDOW}]), "r")
    # every SNS_ frame of the ICD, every cycle of the window (six sensors, the docking mechanism and
    # the docking camera's two)
    n_sensor_frames = sum(1 for m in icd.load_database().messages if str(m.name).startswith("SNS_"))
    assert n_sensor_frames == 9
    assert s["faults"][0]["applied"]["frames_lost"] == n_sensor_frames * WINDOW_CYCLES
    assert [r["fault_mask"] for r in rows] == ["0", "0", "1", "1", "1", "1", "0", "0", "0", "0"]


def test_frame_corrupt_both_directions_is_rejected_by_crc(tmp_path: Path) -> None:
    s, _ = run(tmp_path, write(tmp_path, "attitude_slew", [
        {"type": "frame_corrupt", "frames": "flight", "probability": 0.3, "bits": 2},
        {"type": "frame_corrupt", "frames": "sensors", "probability": 0.3}]), "r")
    down, up = (f["applied"].get("frames_corrupted", 0) for f in s["faults"])
    assert down > 0 and up > 0
    assert s["frames"]["rejected"]["crc"] == down   # the ground's receiver saw every corrupted frame
    assert 0 < s["frames"]["flight_rejected"]["crc"] <= up   # as of its last GNC_TLM_RX received


def test_frame_delay_holds_frames(tmp_path: Path) -> None:
    s, _ = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "frame_delay", "frames": ["SNS_RATE"],
                                                             "cycles": 2, **WINDOW}]), "r")
    applied = s["faults"][0]["applied"]
    assert applied["frames_delayed"] == WINDOW_CYCLES and applied["frames_never_sent"] == 0


def test_sensor_outage_invalid_and_absent(tmp_path: Path) -> None:
    inv, _ = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "sensor_outage", "sensor": "gyro", **WINDOW},
                                                              {"type": "sensor_outage", "sensor": "wac", **WINDOW}]),
                 "inv")
    assert inv["faults"][0]["applied"]["cycles_invalid"] == WINDOW_CYCLES
    assert inv["faults"][1]["applied"] == {}            # at 2.2 km the NAC is the active suite, not the WAC
    ab, _ = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "sensor_outage", "sensor": "star_tracker",
                                                             "mode": "absent", **WINDOW}], name="ab"), "ab")
    assert ab["faults"][0]["applied"]["frames_withheld"] == WINDOW_CYCLES
    assert ab["frames"]["flight_rejected"]["stale"] >= WINDOW_CYCLES


def test_sensor_bias_changes_the_run_reproducibly(tmp_path: Path,
                                                 nominal: tuple[dict[str, Any], list[dict[str, str]]]) -> None:
    sc = write(tmp_path, "attitude_slew_ideal", [{"type": "sensor_bias", "sensor": "star_tracker",
                                                  "bias": [0.0, 2.0, 0.0]}])
    a, _ = run(tmp_path, sc, "a")
    b, _ = run(tmp_path, sc, "b")
    assert a["faults"][0]["applied"]["frames_biased"] == 10
    assert a["telemetry_sha256"] == b["telemetry_sha256"] != nominal[0]["telemetry_sha256"]


def test_thruster_faults_force_the_valves(tmp_path: Path,
                                          nominal: tuple[dict[str, Any], list[dict[str, str]]]) -> None:
    j = busiest_thruster(nominal[1])
    off, _ = run(tmp_path, write(tmp_path, "attitude_slew_ideal", [{"type": "thruster_stuck_off", "thruster": j}],
                                 name="off"), "off")
    assert off["faults"][0]["applied"]["impulse_ns"] == 0.0
    assert off["faults"][0]["applied"]["cycles_overridden"] > 0
    quiet = (j + 8) % 16
    on, _ = run(tmp_path, write(tmp_path, "attitude_slew_ideal", [{"type": "thruster_stuck_on", "thruster": quiet,
                                                                   **WINDOW}], name="on"), "on")
    # Ideal thrusters: exactly F over the whole period of each cycle in the window, whatever was commanded.
    assert on["faults"][0]["applied"]["cycles"] == WINDOW_CYCLES
    assert on["faults"][0]["applied"]["impulse_ns"] == pytest.approx(FORCE_N * PERIOD_S * WINDOW_CYCLES, rel=1e-9)
    deg, rows = run(tmp_path, write(tmp_path, "attitude_slew_ideal", [{"type": "thruster_degraded", "thruster": j,
                                                                       "factor": 0.4}], name="deg"), "deg")
    commanded = sum(float(r[f"t_on_{j}_s"]) for r in rows)
    assert deg["faults"][0]["applied"]["impulse_ns"] == pytest.approx(0.4 * FORCE_N * commanded, rel=1e-6)


def test_tick_stop_runs_no_cycle_and_is_no_timeout(tmp_path: Path) -> None:
    s, rows = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "tick_stop", **WINDOW}]), "r")
    assert s["faults"][0]["applied"]["ticks_withheld"] == WINDOW_CYCLES
    # Four withheld ticks are a counter jump of 5, beyond the E2E window (3): the flight rejects the first
    # tick after the gap and resynchronises on it, so at most that one cycle is a timeout.
    assert s["status_timeouts"] <= 1 and s["cycles"] == 10
    stopped = [r for r in rows if r["fault_mask"] == "1"]
    assert len(stopped) == WINDOW_CYCLES
    assert all(r["mode"] == "-1" and all(float(r[f"t_on_{j}_s"]) == 0.0 for j in range(16)) for r in stopped)
    assert sum(r["mode"] == "-1" for r in rows if r["fault_mask"] == "0") == s["status_timeouts"]


def test_flight_restart_reinitialises_the_node(tmp_path: Path) -> None:
    s, rows = run(tmp_path, write(tmp_path, "attitude_slew", [{"type": "flight_restart", "t_s": 2.0}]), "r")
    assert s["faults"][0]["applied"] == {"restarts": 1, "at_s": 2.0}
    # The restarted flight's transmit counters start again: the ground's receiver sees one jump per frame ID.
    assert s["frames"]["rejected"]["counter"] > 0
    assert [r["fault_mask"] for r in rows][:4] == ["0"] * 4


def test_collision_is_the_outcome(tmp_path: Path) -> None:
    """Heading for the target at 0.5 m/s from 6 m: 16 x 10 N on 1000 kg cannot stop it in 3.1 m."""
    doc = yaml.safe_load(scn.resolve("final_approach_short").read_text())
    doc["truth"]["chaser"]["rho_m"] = [-6.0, 0.0, 0.0]
    doc["truth"]["chaser"]["rho_dot_mps"] = [0.5, 0.0, 0.0]
    doc["duration_s"] = 10.0
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(doc))
    s, _ = run(tmp_path, path, "c")
    assert s["outcome"] == "collision" and s["collision"] is True
    assert 6.2 <= s["first_contact_s"] < 10.0 and s["contact"]["relative_speed_mps"] > 0.1
    assert s["contact"]["kind"] == "collision" and s["cycles"] < 20   # the run ends at the collision


BAD = [
    ({"type": "bogus"}, "faults[0].type: unknown type 'bogus'"),
    ({"type": "frame_loss", "probability": 1.5}, "faults[0].probability: expected a number <= 1, got 1.5"),
    ({"type": "frame_loss", "probability": -0.1}, "faults[0].probability: expected a number >= 0"),
    ({"type": "thruster_stuck_on", "thruster": 16}, "faults[0].thruster: expected a number <= 15, got 16"),
    ({"type": "tick_stop", "start_s": 1.0, "end_s": 6.0}, "faults[0].end_s: after the end of the run"),
    ({"type": "tick_stop", "start_s": 5.0}, "faults[0].start_s: at or after the end of the run"),
    ({"type": "flight_restart", "t_s": 9.0}, "faults[0].t_s: at or after the end of the run"),
    ({"type": "frame_delay", "frames": "ticks", "cycles": 1}, "faults[0].frames: only ground->flight frames"),
    ({"type": "frame_loss", "frames": ["NOPE"], "probability": 0.1}, "faults[0].frames: 'NOPE' is not a frame"),
    ({"type": "ground_restart", "t_s": 1.0}, "faults[0].type: ground_restart is not supported"),
    ({"type": "sensor_bias", "sensor": "gyro", "bias": [0, 0]}, "faults[0].bias"),
]


@pytest.mark.parametrize(("entry", "message"), BAD)
def test_bad_fault_entry_is_one_line_naming_the_field_exit_2(tmp_path: Path, entry: dict[str, Any],
                                                              message: str) -> None:
    out = tmp_path / "out"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", str(write(tmp_path, "attitude_slew", [entry])),
                           "--out", str(out), "--no-progress"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"scenario.{message}" in lines[0], proc.stderr
    assert not out.exists()


def test_docking_camera_outage_rewrites_its_own_flags_and_counts_cycles(tmp_path: Path) -> None:
    # start inside the camera's 5 m so that it tracks; its two frames carry their own `valid`
    doc = yaml.safe_load(scn.resolve("final_approach_short").read_text())
    truth = {**doc["truth"], "chaser": {**doc["truth"]["chaser"], "rho_m": [-4.0, 0.0, 0.0]}}
    inv, rows = run(tmp_path, write(tmp_path, "final_approach_short", [
        {"type": "sensor_outage", "sensor": "dcam", **WINDOW}], "inv", truth=truth), "inv")
    assert inv["faults"][0]["applied"] == {"cycles_invalid": WINDOW_CYCLES}   # once a cycle, not per frame
    assert [r["fault_mask"] for r in rows] == ["0", "0", "1", "1", "1", "1", "0", "0", "0", "0"]
    absent, _ = run(tmp_path, write(tmp_path, "final_approach_short", [
        {"type": "sensor_outage", "sensor": "dcam", "mode": "absent", **WINDOW}], "abs", truth=truth), "abs")
    assert absent["faults"][0]["applied"] == {"frames_withheld": 2 * WINDOW_CYCLES}
    # no stale count either way (the receiver does not stale-check the camera, gnc/rx.h); withheld for 4
    # cycles, each camera ID resumes with a counter jump of 5, beyond the E2E window of 3: one frame each
    assert sum(inv["frames"]["flight_rejected"].values()) == 0
    assert {k: v for k, v in absent["frames"]["flight_rejected"].items() if v} == {"counter": 2}
