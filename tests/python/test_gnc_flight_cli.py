"""gnc_flight's command line and its start-up errors, on a host without a CAN bus.

This machine's kernel has no AF_CAN, so the process must stop at once with one clear line
naming the interface and a non-zero status; bad options must give status 2 and the usage.
(The bus behaviour itself is tested inside the micro-VM: tests/integration.)
"""

from __future__ import annotations

import errno
import socket
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BINARY = REPO / "build" / "host" / "bin" / "gnc_flight"


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    if not BINARY.exists():
        pytest.fail(f"{BINARY} is missing: build it with `make` first")
    return subprocess.run([str(BINARY), *args], capture_output=True, text=True, timeout=10)


def _host_has_af_can() -> bool:
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as e:
        assert e.errno == errno.EAFNOSUPPORT, e
        return False
    return True


def test_vcan0_without_can_support_is_a_clear_error() -> None:
    r = _run("--iface", "vcan0")
    assert r.returncode == 1
    assert r.stdout == ""  # no summary: it never ran
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "vcan0" in lines[0]
    assert "ready" not in r.stderr
    if not _host_has_af_can():
        assert "AF_CAN" in lines[0] and "errno 97" in lines[0]


def test_missing_interface_names_it() -> None:
    r = _run("--iface", "gncnosuch7", "--realtime")
    assert r.returncode == 1
    assert "gncnosuch7" in r.stderr
    if _host_has_af_can():
        assert "no such interface" in r.stderr
    else:
        assert "AF_CAN" in r.stderr


@pytest.mark.parametrize(
    ("args", "complaint"),
    [
        ((), "--iface is required"),
        (("--iface",), "missing value for: --iface"),
        (("--iface", "vcan0", "--bogus"), "unknown option: --bogus"),
        (("--iface", "vcan0", "--lockstep", "--realtime"), "exclusive"),
        (("--iface", "vcan0", "--period", "0"), "--period"),
        (("--iface", "vcan0", "--period", "-0.5"), "--period"),
        (("--iface", "vcan0", "--period", "2.0"), "--period"),  # longer than the ICD's on-time field
        (("--iface", "vcan0", "--period", "0.5s"), "--period"),
        (("--iface", "vcan0", "--period", "nan"), "--period"),
        (("--iface", "vcan0", "--max-cycles", "-3"), "--max-cycles"),
        (("--iface", "vcan0", "--max-cycles", "ten"), "--max-cycles"),
        (("--iface", "a_name_far_too_long_for_linux"), "--iface"),
        (("--iface", "vcan0", "--start-mode"), "missing value for: --start-mode"),
        (("--iface", "vcan0", "--start-mode", "hold"), "--start-mode must be init or final"),
        (("--iface", "vcan0", "--start-mode", "FINAL"), "--start-mode must be init or final"),
        (("--iface", "vcan0", "--start-mode", ""), "--start-mode must be init or final"),
        (("--iface", "vcan0", "--thrusters"), "missing value for: --thrusters"),
        (("--iface", "vcan0", "--thrusters", "perfect"), "--thrusters must be nonideal or ideal"),
        (("--iface", "vcan0", "--thrusters", "IDEAL"), "--thrusters must be nonideal or ideal"),
    ],
)
def test_bad_options_exit_2_with_usage(args: tuple[str, ...], complaint: str) -> None:
    r = _run(*args)
    assert r.returncode == 2, r.stderr
    assert complaint in r.stderr
    assert "usage: gnc_flight" in r.stderr
    assert r.stdout == ""


def test_help_goes_to_stdout_and_succeeds() -> None:
    r = _run("--help")
    assert r.returncode == 0
    assert r.stdout.startswith("usage: gnc_flight")
    assert "--realtime" in r.stdout and "--max-cycles" in r.stdout


@pytest.mark.parametrize("mode", ["init", "final"])
def test_start_mode_is_accepted_and_reaches_the_bus_error(mode: str) -> None:
    # A valid start mode passes option parsing and node set-up (the mission reset, the start mode):
    # the process then stops at the missing interface, on any host.
    r = _run("--iface", "gncnosuch7", "--start-mode", mode)
    assert r.returncode == 1, r.stderr
    assert "usage" not in r.stderr and "gncnosuch7" in r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("model", ["nonideal", "ideal"])
def test_thruster_model_is_accepted_and_reaches_the_bus_error(model: str) -> None:
    # A valid model passes parsing and gnc_node_config_set_thrusters + gnc_node_init (exit 2 otherwise).
    r = _run("--iface", "gncnosuch7", "--thrusters", model)
    assert r.returncode == 1, r.stderr
    assert "usage" not in r.stderr and "gncnosuch7" in r.stderr


def test_help_lists_the_start_mode() -> None:
    r = _run("--help")
    assert r.returncode == 0
    assert "--start-mode" in r.stdout and "init" in r.stdout and "final" in r.stdout
