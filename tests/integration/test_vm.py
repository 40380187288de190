"""The HIL micro-VM (hil/vm/): one boot proves the bus inside is real SocketCAN.

``hil/vm/run.sh`` boots Debian's kernel under QEMU and runs ``hil/vm/selftest.py``
in the guest: python-can sends frames on vcan0 that ``candump -L`` records and a
second socket receives, and a fresh interpreter times the numpy/scipy/can/cantools
import. The host side here judges what came back: the exit status, the two output
streams, the candump log (parsed by python-can's own candump reader), the guest's
mounts, clock and environment. A second, short boot checks the timeout path.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import pytest

REPO = Path(__file__).resolve().parents[2]
RUN = REPO / "hil" / "vm" / "run.sh"
SELFTEST = REPO / "hil" / "vm" / "selftest.py"
VENV_PY = REPO / ".venv" / "bin" / "python"
PROBE_ID = 0x7FF  # selftest's candump-readiness probe frames


@dataclass(frozen=True)
class VmRun:
    rc: int
    stdout: str
    stderr: str
    result: dict[str, Any]
    timing: dict[str, float]
    host_t0: float
    host_t1: float
    workdir: Path
    token: str


@pytest.fixture(scope="module")
def vm(tmp_path_factory: pytest.TempPathFactory) -> VmRun:
    # The work dir is under /tmp on the host: the guest has its own tmpfs /tmp,
    # so this also proves run.sh keeps the caller's cwd the host's.
    work = tmp_path_factory.mktemp("vm")
    token = secrets.token_hex(8)
    env = dict(
        os.environ,
        HIL_VM_TEST_TOKEN=token,
        VM_PASS_ENV="HIL_VM_TEST_TOKEN",
        VM_TIMING_FILE=str(work / "timing.json"),
    )
    t0 = time.time()
    proc = subprocess.run(
        [str(RUN), "--timeout", "900", "--", str(VENV_PY), str(SELFTEST), "result.json"],
        cwd=work, env=env, capture_output=True, text=True, timeout=1000, check=False,
    )
    t1 = time.time()
    result_file = work / "result.json"
    result = json.loads(result_file.read_text()) if result_file.exists() else {}
    timing_file = work / "timing.json"
    timing = json.loads(timing_file.read_text()) if timing_file.exists() else {}
    return VmRun(proc.returncode, proc.stdout, proc.stderr, result, timing, t0, t1, work, token)


def test_command_succeeds_and_streams_are_separate(vm: VmRun) -> None:
    assert vm.rc == 0, f"run.sh exit {vm.rc}; stderr:\n{vm.stderr}"
    assert vm.stdout.splitlines() == ["selftest-stdout-marker"]
    assert "selftest-stderr-marker" in vm.stderr.splitlines()
    assert re.search(r"^vm: vcan0 up after \d+\.\d s$", vm.stderr, re.M)
    for boot_noise in ("Linux version", "vm-init:", "EXT4-fs", "[    0."):
        assert boot_noise not in vm.stdout and boot_noise not in vm.stderr


def test_guest_is_the_debian_kernel_with_the_host_tree(vm: VmRun) -> None:
    kver = (REPO / "build/vm/kernel/READY").read_text().split("kver=")[1].split()[0]
    r = vm.result
    assert r["uname"][0] == "Linux" and r["uname"][2] == kver and r["uname"][1] == "hil-vm"
    assert r["euid"] == 0
    assert r["cwd"] == str(vm.workdir)
    assert r["env_token"] == vm.token
    fs = r["fs"]
    assert fs["/"] == "9p" and fs[str(vm.workdir)] == "9p"
    assert fs["/tmp"] == "tmpfs" and fs["/dev/shm"] == "tmpfs"
    assert fs[str(REPO / ".venv")] == "ext4"  # the prepared image, not 9p
    assert r["native_vcan_rc"] == 0  # have-native-vcan.sh: yes, inside the VM


def test_guest_clock_is_the_hosts(vm: VmRun) -> None:
    # The RTC is read at boot with 1 s resolution.
    assert vm.host_t0 - 2.0 <= vm.result["guest_time_s"] <= vm.host_t1 + 2.0


def test_second_socket_receives_every_frame(vm: VmRun) -> None:
    bus = vm.result["bus"]
    assert len(bus["sent"]) == 64
    assert bus["received"] == bus["sent"]


def test_candump_log_parses_and_matches(vm: VmRun) -> None:
    log = Path(vm.result["bus"]["candump_log"])
    assert log.parent == vm.workdir  # written in the guest, read on the host
    lines = log.read_text().splitlines()
    line_re = re.compile(r"^\(\d+\.\d{6}\) vcan0 [0-9A-F]{3}#([0-9A-F]{2})*$")
    assert lines and all(line_re.match(line) for line in lines), lines[:5]
    msgs = [m for m in can.CanutilsLogReader(str(log)) if m.arbitration_id != PROBE_ID]
    assert [[m.arbitration_id, bytes(m.data).hex()] for m in msgs] == vm.result["bus"]["sent"]
    stamps = [m.timestamp for m in msgs]
    assert stamps == sorted(stamps)
    assert vm.host_t0 - 2.0 <= stamps[0] and stamps[-1] <= vm.host_t1 + 2.0
    assert all(m.channel == "vcan0" and not m.is_extended_id for m in msgs)


def test_import_time_and_timing_file(vm: VmRun, capsys: pytest.CaptureFixture[str]) -> None:
    t = vm.timing
    assert set(t) >= {"boot_s", "command_s", "total_s"}
    assert 0 < t["boot_s"] and 0 < t["command_s"]
    assert t["total_s"] >= t["boot_s"] + t["command_s"]
    assert vm.result["import_s"] > 0
    with capsys.disabled():
        print(f"\n[vm] boot to vcan0 {t['boot_s']:.1f} s, command {t['command_s']:.1f} s, "
              f"total {t['total_s']:.1f} s; numpy+scipy+can+cantools import in the VM "
              f"{vm.result['import_s']:.1f} s")


def test_timeout_stops_the_vm(tmp_path: Path) -> None:
    t0 = time.monotonic()
    proc = subprocess.run([str(RUN), "--timeout", "3", "--", "sleep", "600"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 124, proc.stderr
    assert time.monotonic() - t0 < 60
    m = re.search(r"timed out after 3 s; boot log: (\S+)", proc.stderr)
    assert m, proc.stderr
    ctl = str(Path(m.group(1)).parent)
    leftovers = subprocess.run(["pgrep", "-f", f"vm.ctl={ctl}"], capture_output=True, text=True)
    assert leftovers.stdout == "", "qemu still running after the timeout"


def test_capability_check_on_this_host() -> None:
    proc = subprocess.run([str(REPO / "hil/vm/have-native-vcan.sh")], capture_output=True,
                          text=True, check=False)
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        af_can = True
    except OSError:
        af_can = False
    if not af_can:  # this project's machines: the kernel has no CAN
        assert proc.returncode == 1
        assert proc.stderr.startswith("have-native-vcan: no AF_CAN")
    if proc.returncode == 1:
        assert len(proc.stderr.strip().splitlines()) == 1
    assert proc.returncode in (0, 1)
    forced = subprocess.run([str(REPO / "hil/vm/have-native-vcan.sh")], capture_output=True,
                            text=True, env=dict(os.environ, HIL_FORCE_VM="1"), check=False)
    assert forced.returncode == 1 and "HIL_FORCE_VM" in forced.stderr
