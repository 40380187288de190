"""Checks run INSIDE the HIL micro-VM (by tests/integration/test_vm.py and
hil/vm/bench.sh), writing their findings as JSON for the host to judge.

    hil/vm/run.sh -- .venv/bin/python hil/vm/selftest.py OUT.json [--frames N]
        [--roundtrips N]

What it does, on the guest's real vcan0:
  * starts ``candump -L vcan0`` (can-utils) recording to OUT.candump.log;
  * sends N frames from a python-can ``socketcan`` Bus and receives them on a
    second Bus (a separate socket: SocketCAN loops frames back to other
    sockets on the same interface), then stops candump;
  * optionally measures python-can send+receive round trips per second;
  * times ``import numpy, scipy, can, cantools`` in a fresh interpreter;
  * runs hil/vm/have-native-vcan.sh (it must answer 0 in the guest);
  * reports the guest's view: kernel, mounts of / and /tmp, time, cwd, env.
Prints one marker line on stdout and one on stderr so the caller can check
that the two streams arrive separately. Exit status 0 when every step ran.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

_T_START = time.perf_counter()
import can  # noqa: E402  (timed: python-can's own import is part of the cost)

_T_CAN = time.perf_counter()

IMPORT_STATEMENT = "import numpy, scipy.linalg, scipy.integrate, scipy.optimize, can, cantools"


def frames_to_send(count: int) -> list[tuple[int, bytes]]:
    """Distinct 11-bit IDs, DLCs 0..8 and payloads that differ frame to frame."""
    out: list[tuple[int, bytes]] = []
    for k in range(count):
        can_id = (0x100 + 37 * k) & 0x7FF
        dlc = k % 9
        out.append((can_id, bytes((k * 13 + i) & 0xFF for i in range(dlc))))
    return out


def wait_for_candump_ready(proc: subprocess.Popen[bytes], probe: can.BusABC, log: Path) -> None:
    """candump has no 'ready' signal: send probe frames until one is logged."""
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"candump exited early with {proc.returncode}")
        probe.send(can.Message(arbitration_id=0x7FF, data=b"\xaa", is_extended_id=False))
        time.sleep(0.2)
        if log.exists() and log.stat().st_size > 0:
            return
    raise RuntimeError("candump logged nothing within 30 s")


def bus_check(out_json: Path, count: int) -> dict[str, Any]:
    log = out_json.with_suffix(".candump.log")
    log.unlink(missing_ok=True)
    with can.Bus(interface="socketcan", channel="vcan0") as tx, can.Bus(
        interface="socketcan", channel="vcan0"
    ) as rx, log.open("wb") as log_file:
        dump = subprocess.Popen(["candump", "-L", "vcan0"], stdout=log_file)
        try:
            wait_for_candump_ready(dump, tx, log)
            while rx.recv(timeout=0.0) is not None:  # drop the probes
                pass
            sent = frames_to_send(count)
            received: list[tuple[int, str]] = []
            for can_id, data in sent:
                tx.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))
                msg = rx.recv(timeout=5.0)
                if msg is None:
                    raise RuntimeError(f"frame 0x{can_id:03X} not received within 5 s")
                received.append((msg.arbitration_id, bytes(msg.data).hex()))
            time.sleep(0.5)  # let candump write the last lines
        finally:
            dump.send_signal(signal.SIGINT)
            dump.wait(timeout=10)
    return {
        "candump_log": str(log),
        "sent": [[can_id, data.hex()] for can_id, data in sent],
        "received": [[can_id, data] for can_id, data in received],
    }


def roundtrip_rate(count: int) -> float:
    """python-can send on one socket + receive on another, per second."""
    with can.Bus(interface="socketcan", channel="vcan0") as tx, can.Bus(
        interface="socketcan", channel="vcan0"
    ) as rx:
        msg = can.Message(arbitration_id=0x123, data=bytes(8), is_extended_id=False)
        t0 = time.perf_counter()
        for _ in range(count):
            tx.send(msg)
            if rx.recv(timeout=5.0) is None:
                raise RuntimeError("round-trip frame lost")
        return count / (time.perf_counter() - t0)


def import_seconds() -> float:
    """Wall time of a fresh interpreter importing the simulator's stack."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", IMPORT_STATEMENT], check=True)
    return time.perf_counter() - t0


def mount_of(path: str) -> str:
    """Filesystem type of the mount that holds path (last match in /proc/mounts)."""
    best, fstype = "", "?"
    for line in Path("/proc/mounts").read_text().splitlines():
        fields = line.split()
        mnt = fields[1]
        if (path == mnt or path.startswith(mnt.rstrip("/") + "/")) and len(mnt) >= len(best):
            best, fstype = mnt, fields[2]
    return fstype


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="result JSON path (candump log goes beside it)")
    ap.add_argument("--frames", type=int, default=64, help="frames in the bus check")
    ap.add_argument("--roundtrips", type=int, default=0, help="round trips to time (0: skip)")
    ap.add_argument("--no-import", action="store_true", help="skip the import timing")
    args = ap.parse_args(argv)
    print("selftest-stdout-marker", flush=True)
    print("selftest-stderr-marker", file=sys.stderr, flush=True)
    result: dict[str, Any] = {
        "guest_time_s": time.time(),
        "uname": list(os.uname()),
        "cwd": os.getcwd(),
        "euid": os.geteuid(),
        "env_token": os.environ.get("HIL_VM_TEST_TOKEN"),
        "fs": {p: mount_of(p) for p in ("/", "/tmp", "/dev/shm", sys.prefix, os.getcwd())},
    }
    phases: dict[str, float] = {"import_can": _T_CAN - _T_START}
    result["phases_s"] = phases
    t = time.perf_counter()
    check = Path(__file__).resolve().with_name("have-native-vcan.sh")
    result["native_vcan_rc"] = subprocess.run([str(check)], check=False).returncode
    phases["have_native_vcan"] = time.perf_counter() - t
    t = time.perf_counter()
    result["bus"] = bus_check(args.out.resolve(), args.frames)
    phases["bus_check"] = time.perf_counter() - t
    if args.roundtrips > 0:
        t = time.perf_counter()
        result["python_can_roundtrips_per_s"] = roundtrip_rate(args.roundtrips)
        phases["roundtrips"] = time.perf_counter() - t
    if not args.no_import:
        result["import_s"] = import_seconds()
    args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
