"""HIL runs as a user starts them: a run directory outside the checkout, random traffic on the bus, and the
ground side alone against a flight computer already on the bus (``--flight external``).

Each test is one HIL run (on a host without CAN: one micro-VM boot each), judged on what it leaves on
the host: the run directory, the bus log and the summary's frame counts.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import can
import pytest

REPO = Path(__file__).resolve().parents[2]
GROUND_SIM = Path(sys.executable).with_name("ground-sim")
FLIGHT = REPO / "build" / "host" / "bin" / "gnc_flight"
#: Scripts the guest runs must live where it sees the host's files (not /tmp: the guest's own tmpfs).
SCRATCH = REPO / "build" / "hil-test"
#: The ground's receive filter (ground_sim.link.FLIGHT_FILTER): standard IDs 0x200..0x2FF.
FLIGHT_BLOCK = range(0x200, 0x300)


def _summary(run: Path) -> dict[str, Any]:
    return json.loads((run / "summary.json").read_text())


def _bus_log(path: Path) -> list[can.Message]:
    return list(can.CanutilsLogReader(str(path)))


def _complete(run: Path) -> None:
    for name in ("summary.json", "telemetry.csv", "telemetry.npy", "can.log", "flight.log", "provenance.json",
                 "report/index.html"):
        assert (run / name).is_file(), f"{name} missing in {run}"
    marker = json.loads((run / ".ground-sim-run").read_text())
    assert marker["complete"] is True
    assert not run.with_name(run.name + ".partial").exists()


def test_make_hil_leaves_a_complete_run_outside_the_checkout(tmp_path: Path) -> None:
    run = tmp_path / "elsewhere" / "slew"      # /tmp on the host: outside the checkout, a tmpfs in the guest
    assert REPO not in run.parents
    proc = subprocess.run(["make", "--no-print-directory", "hil", "SCENARIO=attitude_slew", f"RUN_DIR={run}"],
                          cwd=REPO, capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    _complete(run)
    s = _summary(run)
    assert s["outcome"] == "completed" and s["cycles"] == 300 and s["mode"] in ("hil-vm", "hil-vcan")
    assert str(run / "report" / "index.html") in proc.stdout  # the closing line names the report
    assert len(_bus_log(run / "can.log")) == s["frames"]["tx"] + s["frames"]["rx"]


def test_bus_log_holds_every_frame_the_ground_received_under_random_traffic(tmp_path: Path) -> None:
    # The flight program is a wrapper that starts cangen (random IDs, lengths and data) on the flight's
    # bus and then becomes gnc_flight: in the micro-VM both run in the guest, next to the bridge.
    SCRATCH.mkdir(parents=True, exist_ok=True)
    wrapper = SCRATCH / f"flight-with-cangen-{os.getpid()}.sh"
    wrapper.write_text("#!/bin/sh\n# random traffic for about the first third of the run, then the flight alone\n"
                       "cangen vcan0 -g 1 -I r -L r -D r -n 600 &\n"
                       f"exec {shlex.quote(str(FLIGHT))} \"$@\"\n")
    wrapper.chmod(0o755)
    run = tmp_path / "noisy"
    try:
        proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--mode", "hil",
                               "--flight-bin", str(wrapper), "--out", str(run), "--no-progress", "--no-report"],
                              cwd=REPO, capture_output=True, text=True, timeout=1200)
    finally:
        wrapper.unlink(missing_ok=True)
    assert (run / "summary.json").exists(), proc.stderr[-3000:]
    s = _summary(run)
    assert s["cycles"] == 300, proc.stderr[-2000:]
    log = _bus_log(run / "can.log")
    flight_frames = 15 * s["cycles"]               # GNC_TX_FRAMES per cycle
    random_frames = len(log) - s["frames"]["tx"] - flight_frames
    assert random_frames >= 500, f"only {random_frames} random frames on the bus"
    # What passes the ground's filter is what it read: the flight's frames and the random ones in its block.
    in_block = [m for m in log if not m.is_extended_id and m.arbitration_id in FLIGHT_BLOCK]
    assert s["frames"]["rx"] == len(in_block)
    assert s["frames"]["rx"] > flight_frames        # random frames reached the ground ...
    assert sum(s["frames"]["rejected"].values()) > 0  # ... and its receiver rejected them


def test_flight_external_runs_the_ground_against_a_flight_already_on_the_bus(tmp_path: Path) -> None:
    """gnc_flight started first, on its own, then the ground side alone with ``--flight external``; the ground
    starts and stops nothing on the flight side. Needs a native vcan0: ``--flight external`` has no micro-VM
    fallback (the ground would have to run inside the VM, under emulation), so a host without CAN checks
    only the refusal below."""
    if subprocess.run([str(REPO / "hil/vm/have-native-vcan.sh")], capture_output=True).returncode != 0:
        pytest.skip("no native vcan0 on this host")
    run = tmp_path / "external"
    flight = subprocess.Popen([str(FLIGHT), "--iface", "vcan0", "--start-mode", "init", "--period", "0.5",
                               "--lockstep"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert flight.stderr is not None and "ready" in flight.stderr.readline()
        proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--mode", "hil", "--flight",
                               "external", "--channel", "vcan0", "--duration", "5", "--out", str(run),
                               "--no-progress", "--no-report"], cwd=REPO, capture_output=True, text=True,
                              timeout=600)
        assert flight.poll() is None, "the ground stopped the external flight"
    finally:
        flight.terminate()
        flight.wait(timeout=30)
    assert (run / "summary.json").exists(), proc.stderr[-3000:]
    s = _summary(run)
    assert s["mode"] == "hil-external" and s["cycles"] == 10 and s["status_timeouts"] == 0
    assert s["frames"]["rx"] == 15 * 10           # every flight frame of every cycle, nothing else
    assert sum(s["frames"]["flight_rejected"].values()) == 0
    assert "external" in s["transport"] and "--iface vcan0" in s["flight_expected"]
    prov = json.loads((run / "provenance.json").read_text())
    assert prov["flight_binary"] == "external flight computer on vcan0" and prov["flight_binary_sha256"] is None
    assert len(_bus_log(run / "can.log")) == s["frames"]["tx"] + s["frames"]["rx"]


def test_flight_external_without_the_interface_is_a_clear_error(tmp_path: Path) -> None:
    native = subprocess.run([str(REPO / "hil/vm/have-native-vcan.sh"), "--channel", "vcan0"],
                            capture_output=True).returncode == 0
    if native:
        pytest.skip("this host has vcan0")
    out = tmp_path / "run"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--mode", "hil", "--flight",
                           "external", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and not out.exists() and not out.with_name("run.partial").exists()
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ground-sim run: --flight external: no usable interface vcan0")
