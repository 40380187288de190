"""Feed gnc_flight good and bad frames over SocketCAN, on whichever HIL transport this host has.

Runs on the host: the flight side is started as for a HIL run (``ground_sim.session.HilSide``:
this host's vcan0, or the micro-VM's behind the guest's CAN bridge), so the bad frames cross the
same bridge as the simulator's. Writes a JSON report (argv[1]) that tests/integration/test_hil.py checks:
the statuses the flight process answered, the flight's own reject counters
(from its exit summary) and the ground's. Bad frames are built from copies
of frames already sent, so each one costs exactly one reject of its kind and
does not disturb the counter sequence of the good frames.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ground_sim.icd import Icd, repo_root
from ground_sim.session import HilSide

SENSOR_VALUES = {
    "SNS_POS_XY": {"pos_x": -100.0, "pos_y": 0.0},
    "SNS_POS_Z": {"pos_z": 0.0, "suite": 3, "valid_pos": 1, "valid_vel": 1, "valid_att": 1, "valid_rate": 1,
                  "valid_tgt_att": 1},
    "SNS_VEL": {"vel_x": 0.0, "vel_y": 0.0, "vel_z": 0.0},
    "SNS_ATT": {"q_x": 0.0, "q_y": 0.1, "q_z": 0.0},
    "SNS_RATE": {"rate_x": 0.0, "rate_y": 0.0, "rate_z": 0.0},
    "SNS_TGT_ATT": {"q_x": 0.0, "q_y": 0.0, "q_z": 0.0},
}


def main(out: Path) -> int:
    binary = repo_root() / "build" / "host" / "bin" / "gnc_flight"
    hil = HilSide(binary, "vcan0", realtime=False, period_s=0.5, start_mode="init",
                  log_path=out.with_suffix(".flight.log"), can_log=out.with_suffix(".can.log"))
    try:
        hil.open()
        return run(hil, out)
    except BaseException:
        hil.kill()
        raise


def run(hil: HilSide, out: Path) -> int:
    link = hil.link  # python-can, flight frames only (0x200..0x2FF)
    tx, rx = Icd(), Icd()
    statuses: list[int] = []

    def send(fid: int, data: bytes) -> None:
        link.send([(fid, data)])

    def cycle(k: int, skip: str | None = None) -> tuple[int, bytes]:
        for name, vals in SENSOR_VALUES.items():
            if name != skip:
                send(*tx.encode(name, vals))
        tick = tx.encode("GND_TICK", {"cycle": k, "sim_time": 0.5 * k})
        send(*tick)
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            frame = link.recv(0.5)
            if frame is None:
                continue
            sig = rx.check(*frame)
            if sig is not None and frame[0] == 0x200:
                statuses.append(int(sig["cycle"]))
                if int(sig["cycle"]) == k:
                    break
        return tick

    cycle(0)
    tick1 = cycle(1)
    vel = tx.encode("SNS_VEL", SENSOR_VALUES["SNS_VEL"])  # a good frame, sent below
    send(*vel)
    bad_crc = bytearray(vel[1])
    bad_crc[0] ^= 0x40
    send(vel[0], bytes(bad_crc))            # bad CRC (a corrupted copy)
    send(vel[0], vel[1][:7])                # wrong DLC (a truncated copy)
    send(0x1F0, bytes(8))                   # unknown ID inside the ground->flight block
    send(*tick1)                            # a repeated tick: same counter, must not run a cycle
    time.sleep(0.5)
    cycle(2, skip="SNS_POS_XY")             # one sensor frame missing: stale at cycle 2
    cycle(3)
    time.sleep(0.3)
    while (frame := link.recv(0.2)) is not None:   # anything late (must be nothing)
        sig = rx.check(*frame)
        if sig is not None and frame[0] == 0x200:
            statuses.append(int(sig["cycle"]))
    summary = hil.stop()
    report = {"statuses": statuses, "flight": summary, "ground_rejects": rx.rejects.as_dict(), "mode": hil.mode}
    out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
