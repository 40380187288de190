"""HIL over a real SocketCAN bus: attitude slew, SIL = HIL, bad frames, real time.

One micro-VM boot (``hil/vm/run.sh``) runs ``vm_session.sh``, which leaves run
directories and exit statuses in a temporary folder; the tests below assert on
them. Where this host has a native vcan0 the session runs directly.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
GROUND_SIM = Path(sys.executable).with_name("ground-sim")


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # Under the repo: the VM sees the host filesystem over 9p at the same paths.
    out = REPO / "build" / "test-hil"
    subprocess.run(["rm", "-rf", str(out)], check=True)
    out.mkdir(parents=True)
    script = REPO / "tests" / "integration" / "vm_session.sh"
    native = subprocess.run([str(REPO / "hil" / "vm" / "have-native-vcan.sh")], capture_output=True).returncode == 0
    cmd = [str(script), str(out)] if native else [str(REPO / "hil" / "vm" / "run.sh"), "--timeout", "1500", "--",
                                                  str(script), str(out)]
    env = dict(os.environ, VM_TIMING_FILE=str(out / "vm_timing.json"))
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=1800)
    (out / "session.log").write_text(proc.stdout + proc.stderr)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def _summary(run: Path) -> dict[str, Any]:
    return json.loads((run / "summary.json").read_text())


def _rc(session: Path, name: str) -> int:
    return int((session / f"{name}.rc").read_text())


def test_attitude_slew_converges_over_socketcan(session: Path) -> None:
    assert _rc(session, "slew") == 0, (session / "slew.out").read_text()[-2000:]
    s = _summary(session / "slew")
    assert s["mode"] in ("hil-vm", "hil-vcan") and s["lockstep"] is True
    assert s["outcome"] == "completed"
    assert s["cycles"] >= 200
    assert s["final"]["att_err_deg"] < 0.5
    assert sum(s["frames"]["rejected"].values()) == 0
    assert sum(s["frames"]["flight_rejected"].values()) == 0
    assert s["status_timeouts"] == 0
    for key in ("cycle_us_p50", "cycle_us_p99", "cycle_us_max"):
        assert s["gnc"][key] is not None and s["gnc"][key] > 0


def test_every_logged_frame_decodes_with_cantools(session: Path) -> None:
    log = session / "slew" / "can.log"
    lines = log.read_text().splitlines()
    s = _summary(session / "slew")
    # Every frame either side sent is on the bus log (tx by the ground, rx from the flight).
    assert len(lines) == s["frames"]["tx"] + s["frames"]["rx"]
    dbc = REPO / "icd" / "gnc_icd.dbc"
    out = subprocess.run([str(GROUND_SIM.with_name("cantools")), "decode", str(dbc)], input=log.read_text(),
                         capture_output=True, text=True, check=True).stdout
    assert "Unknown frame id" not in out
    assert out.count(" ::") == len(lines)


def test_sil_and_lockstep_hil_give_identical_telemetry(session: Path) -> None:
    assert _rc(session, "hil_short") == 0 and _rc(session, "sil_short") == 0
    hil, sil = _summary(session / "hil_short"), _summary(session / "sil_short")
    assert sil["mode"] == "sil" and hil["mode"] in ("hil-vm", "hil-vcan")
    assert hil["cycles"] == sil["cycles"] == 30
    assert hil["telemetry_sha256"] == sil["telemetry_sha256"]


def test_bad_frames_are_counted_and_ignored(session: Path) -> None:
    assert _rc(session, "inject") == 0, (session / "inject.out").read_text()[-2000:]
    r = json.loads((session / "inject.json").read_text())
    assert r["statuses"] == [0, 1, 2, 3]                # one cycle per good tick, none for the repeat
    rej = r["flight"]["rejects"]
    assert rej == {"crc": 1, "counter": 1, "dlc": 1, "stale": 1, "unknown_id": 1}
    assert sum(r["ground_rejects"].values()) == 0
    assert r["flight"]["exit_status"] == 0


def test_missing_interface_is_a_clear_error(session: Path) -> None:
    assert _rc(session, "noiface") != 0
    assert "vcan9" in (session / "noiface.out").read_text()


def test_realtime_run_reports_deadlines_and_cycle_times(session: Path) -> None:
    assert _rc(session, "realtime") in (0, 1), (session / "realtime.out").read_text()[-2000:]
    s = _summary(session / "realtime")
    assert s["lockstep"] is False
    assert s["wall_time_s"] >= 0.95 * float(os.environ.get("HIL_RT_SECONDS", "60"))
    assert isinstance(s["deadline_misses"], int)
    assert s["gnc"]["cycle_us_p99"] is not None and s["gnc"]["cycle_us_max"] >= s["gnc"]["cycle_us_p50"]
