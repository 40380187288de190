"""The flight receiver's reject counts reach the ground exact beyond the 10 bits GNC_TLM_RX carries them in.

A SIL run (the real flight library) in which every sensor frame arrives with a flipped bit for the whole run:
the flight rejects 6 frames per cycle on CRC (and counts each sensor stale), 1 800 in 300 cycles. The
flight sends its counts modulo 1024 and the ground unwraps them, so the summary holds the true totals,
not the 1023 at which a saturating counter would stop.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

from ground_sim import scenario as scn
from ground_sim.counters import WrappedCounters

GROUND_SIM = Path(sys.executable).with_name("ground-sim")


def test_more_than_1023_rejects_arrive_as_the_true_count(tmp_path: Path) -> None:
    doc = yaml.safe_load(scn.resolve("attitude_slew").read_text())
    doc["faults"] = [{"type": "frame_corrupt", "frames": "sensors", "probability": 1.0}]
    path = tmp_path / "corrupt.yaml"
    path.write_text(yaml.safe_dump(doc))
    out = tmp_path / "run"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", str(path), "--mode", "sil", "--out", str(out),
                           "--no-progress", "--no-report"], capture_output=True, text=True, timeout=600)
    assert (out / "summary.json").exists(), proc.stderr
    s = json.loads((out / "summary.json").read_text())
    corrupted = s["faults"][0]["applied"]["frames_corrupted"]
    assert corrupted > 1023 and s["cycles"] == 300
    # Each corrupted frame is sent before that cycle's tick, so the last GNC_TLM_RX counts them all.
    assert s["frames"]["flight_rejected"]["crc"] == corrupted
    assert s["frames"]["flight_rejected"]["stale"] > 1023
    assert "flight_rejected_at_least" not in s["frames"]


def test_unwrap_is_exact_across_many_wraps() -> None:
    w = WrappedCounters()
    true = 0
    for step in [0, 1, 1023, 5, 1000, 24, 999, 0, 700, 700, 700]:  # fewer than 1024 per frame
        true += step
        w.update({"rej_crc": true % 1024})
    assert w.totals()["rej_crc"] == true
