"""HIL over a real SocketCAN bus: attitude slew, host SIL = HIL, bad frames, real time, clean ends.

The runs start on this host exactly as a user starts them (``ground-sim run --mode hil``): where
the host has no CAN, each boots the micro-VM with the flight process and vcan0 inside, and the
simulator here reaches the bus through the guest's CAN bridge (python-can ``socketcand``). Where
the host has a native vcan0 the same commands run on it. The tests assert on the run directories
and exit statuses the module fixture leaves.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
GROUND_SIM = Path(sys.executable).with_name("ground-sim")
RT_SECONDS = float(os.environ.get("HIL_RT_SECONDS", "60"))


def _step(out: Path, name: str, cmd: list[str], timeout_s: float = 900.0) -> None:
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout_s)
    (out / f"{name}.out").write_text(proc.stdout + proc.stderr)
    (out / f"{name}.rc").write_text(str(proc.returncode))
    print(f"[hil] {name}: exit {proc.returncode} after {time.monotonic() - t0:.1f} s", file=sys.stderr)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("hil")
    run = [str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--no-progress"]
    _step(out, "slew", [*run, "--mode", "hil", "--out", str(out / "slew")])
    _step(out, "sil", [*run, "--mode", "sil", "--out", str(out / "sil")])
    _step(out, "inject", [sys.executable, str(REPO / "tests/integration/inject_bad_frames.py"),
                          str(out / "inject.json")])
    _step(out, "noiface", [*run, "--mode", "hil", "--channel", "vcan9", "--duration", "5",
                           "--out", str(out / "noiface")])
    _step(out, "realtime", [*run, "--mode", "hil", "--realtime", "--duration", repr(RT_SECONDS),
                            "--out", str(out / "realtime")])
    _step(out, "sil_rt", [*run, "--mode", "sil", "--duration", repr(RT_SECONDS), "--no-report",
                          "--out", str(out / "sil_rt")])
    return out


def _summary(run: Path) -> dict[str, Any]:
    return json.loads((run / "summary.json").read_text())


def _rc(session: Path, name: str) -> int:
    return int((session / f"{name}.rc").read_text())


def _log(session: Path, name: str) -> str:
    return (session / f"{name}.out").read_text()[-3000:]


def test_attitude_slew_converges_over_socketcan(session: Path) -> None:
    assert _rc(session, "slew") == 0, _log(session, "slew")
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


def test_every_frame_is_on_the_bus_log_in_bus_order(session: Path) -> None:
    log = session / "slew" / "can.log"
    lines = log.read_text().splitlines()
    s = _summary(session / "slew")
    # Every frame either side sent is on the bus log (tx by the ground, rx from the flight).
    assert len(lines) == s["frames"]["tx"] + s["frames"]["rx"]
    ids = [int(line.split()[2].split("#")[0], 16) for line in lines]
    assert sum(1 for i in ids if i < 0x200) == s["frames"]["tx"]
    stamps = [float(line[1:line.index(")")]) for line in lines]
    assert stamps == sorted(stamps)
    # Lockstep order on the bus: each tick (0x100) comes before the status (0x200) that answers it.
    ticks = [k for k, i in enumerate(ids) if i == 0x100]
    statuses = [k for k, i in enumerate(ids) if i == 0x200]
    assert len(ticks) == len(statuses) == s["cycles"]
    assert all(t < st for t, st in zip(ticks, statuses))
    assert all(st < t for st, t in zip(statuses, ticks[1:]))


def test_every_logged_frame_decodes_with_cantools(session: Path) -> None:
    log = session / "slew" / "can.log"
    lines = log.read_text().splitlines()
    dbc = REPO / "icd" / "gnc_icd.dbc"
    out = subprocess.run([str(GROUND_SIM.with_name("cantools")), "decode", str(dbc)], input=log.read_text(),
                         capture_output=True, text=True, check=True).stdout
    assert "Unknown frame id" not in out
    assert out.count(" ::") == len(lines)


def test_host_sil_and_lockstep_hil_give_identical_telemetry(session: Path) -> None:
    assert _rc(session, "slew") == 0 and _rc(session, "sil") == 0, _log(session, "sil")
    hil, sil = _summary(session / "slew"), _summary(session / "sil")
    assert sil["mode"] == "sil" and hil["mode"] in ("hil-vm", "hil-vcan")
    assert hil["cycles"] == sil["cycles"] == 300
    assert hil["telemetry_sha256"] == sil["telemetry_sha256"]


def test_flight_process_is_started_and_reaped_cleanly(session: Path) -> None:
    s = _summary(session / "slew")
    fp = s["flight_process"]
    assert fp["exit_status"] == 0 and fp["exit"] == "signal"  # stopped by SIGTERM at the end of the run
    assert fp["cycles"] == s["cycles"] and fp["rx"] == s["frames"]["tx"] and fp["tx"] == s["frames"]["rx"]
    flight_log = (session / "slew" / "flight.log").read_text()
    assert "gnc_flight: ready" in flight_log and flight_log.rstrip().endswith("exit status 0")
    if s["mode"] == "hil-vm":
        assert s["vm_boot_s"] > 0 and "socketcand" in s["transport"]
        bridge = [line for line in flight_log.splitlines() if line.startswith("socketcand_bridge: host->bus")]
        assert len(bridge) == 1 and bridge[0].endswith("exit 0")
        assert f"host->bus {s['frames']['tx']} frames, bus->host {s['frames']['rx']}," in bridge[0]


def test_bad_frames_are_counted_and_ignored(session: Path) -> None:
    assert _rc(session, "inject") == 0, _log(session, "inject")
    r = json.loads((session / "inject.json").read_text())
    assert r["statuses"] == [0, 1, 2, 3]                # one cycle per good tick, none for the repeat
    rej = r["flight"]["rejects"]
    assert rej == {"crc": 1, "counter": 1, "dlc": 1, "stale": 1, "unknown_id": 1}
    assert sum(r["ground_rejects"].values()) == 0
    assert r["flight"]["exit_status"] == 0


def test_missing_interface_is_a_clear_error(session: Path) -> None:
    assert _rc(session, "noiface") == 1
    text = (session / "noiface.out").read_text()
    assert "vcan9" in text and "Traceback" not in text
    assert not (session / "noiface").exists()  # no run directory that looks complete


def test_realtime_run_keeps_the_clock(session: Path) -> None:
    assert _rc(session, "realtime") in (0, 1), _log(session, "realtime")
    s = _summary(session / "realtime")
    assert s["lockstep"] is False
    assert s["cycles"] == round(RT_SECONDS / s["control_period_s"])
    # The ground paces itself on the wall clock: the loop lasts the simulated time.
    assert abs(s["loop_wall_s"] - s["sim_time_s"]) <= 0.02 * s["sim_time_s"]
    assert isinstance(s["deadline_misses"], int)
    assert s["gnc"]["cycle_us_p99"] is not None and s["gnc"]["cycle_us_max"] >= s["gnc"]["cycle_us_p50"]
    # Every tick the ground sent reached the flight once: its cycles (own timer) less those without a
    # tick plus the extra ticks it found in one period. The last tick may still be unread at the stop.
    fp = s["flight_process"]
    assert fp["exit_status"] == 0 and sum(s["frames"]["rejected"].values()) == 0
    consumed = fp["cycles"] - fp["missing_ticks"] + fp["extra_ticks"]
    assert s["cycles"] - 1 <= consumed <= s["cycles"]
    assert fp["rx"] == s["frames"]["tx"]


def test_realtime_applies_each_command_in_its_period(session: Path) -> None:
    """The flight phase-locked to the ticks, each period's command applied in that period: real time is
    the lockstep loop, bit for bit, whenever every period had exactly its tick and its status in time."""
    s = _summary(session / "realtime")
    fp = s["flight_process"]
    assert fp["rephase_errors"] == 0 and fp["tick_delay_s"] == 0.1 * s["control_period_s"]
    assert fp["rephasings"] >= s["cycles"] - fp["missing_ticks"] - 1
    if s["late_status"] or fp["missing_ticks"] or fp["extra_ticks"]:
        pytest.skip(f"not every period on time (late {s['late_status']}, missing ticks {fp['missing_ticks']}, "
                    f"extra {fp['extra_ticks']}): the hash is expected to differ")
    assert _rc(session, "sil_rt") == 0, _log(session, "sil_rt")
    assert s["telemetry_sha256"] == _summary(session / "sil_rt")["telemetry_sha256"]
    assert s["fdir"]["detections"] == []


def _qemu_of(can_log: Path) -> list[int]:
    out = subprocess.run(["pgrep", "-f", f"path={can_log}"], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def test_host_killed_mid_run_ends_the_vm(tmp_path: Path) -> None:
    native = subprocess.run([str(REPO / "hil/vm/have-native-vcan.sh")], capture_output=True).returncode == 0
    if native:
        pytest.skip("native vcan0: no VM to end")
    out = tmp_path / "killed"
    proc = subprocess.Popen([str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--mode", "hil", "--realtime",
                             "--no-progress", "--out", str(out)], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    can_log = out.with_name(out.name + ".partial") / "can.log"
    telemetry = can_log.with_name("telemetry.csv")
    end = time.monotonic() + 600
    while time.monotonic() < end and proc.poll() is None:
        if telemetry.exists() and len(telemetry.read_text().splitlines()) > 3:
            break
        time.sleep(0.5)
    assert proc.poll() is None, "the run ended before it could be killed"
    assert _qemu_of(can_log), "no QEMU serving this run"
    proc.send_signal(signal.SIGKILL)  # no clean-up on the host at all
    proc.wait()
    end = time.monotonic() + 60
    while time.monotonic() < end and _qemu_of(can_log):
        time.sleep(0.5)
    assert not _qemu_of(can_log), "QEMU outlived the host process"
    # The bridge saw the host go, stopped the flight and flushed the bus log.
    assert can_log.read_text().count(" vcan0 100#") >= 3
