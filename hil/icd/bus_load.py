#!/usr/bin/env python3
"""Nominal bus load of the ICD: every periodic frame at its DBC cycle time, worst-case bit stuffing.

    .venv/bin/python hil/icd/bus_load.py [--dbc hil/icd/gnc_icd.dbc] [--bitrate 1000000] [--markdown]

Frame length on the wire (classical CAN, 11-bit ID, DLC 8) is ground_sim.icd.frame_bits_worst_case:
34 + 8*DLC stuffable bits (SOF..CRC) + one stuff bit per 4 after the first + 13 fixed bits
(CRC delimiter, ACK slot and delimiter, EOF, intermission) = 135 bits for 8 bytes.
Event frames (cycle time 0, e.g. GND_CMD) are listed but not counted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ground_sim.icd import Icd, bus_load, frame_bits_worst_case


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dbc", type=Path, default=None, help="DBC file (default: the project's ICD)")
    p.add_argument("--bitrate", type=float, default=1_000_000.0, help="bus bit rate [bit/s]")
    p.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = p.parse_args(argv)
    if not args.bitrate > 0:
        p.error(f"--bitrate must be > 0, got {args.bitrate}")
    icd = Icd(args.dbc)
    load = bus_load(icd, bitrate=args.bitrate)
    rows = []
    for msg in sorted(icd.db.messages, key=lambda m: m.frame_id):
        bits = frame_bits_worst_case(int(msg.length))
        rate = 1000.0 / msg.cycle_time if msg.cycle_time else 0.0
        direction = "ground->flight" if msg.frame_id < 0x200 else "flight->ground"
        rows.append((f"0x{msg.frame_id:03X}", msg.name, direction, msg.length, bits, rate, bits * rate))
    if args.markdown:
        print("| ID | Frame | Direction | DLC | bits (worst case) | rate [Hz] | bit/s |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]:g} | {r[6]:g} |")
    else:
        for r in rows:
            print(f"{r[0]} {r[1]:<16} {r[2]:<15} dlc={r[3]} bits={r[4]} rate={r[5]:g} Hz -> {r[6]:g} bit/s")
    print(f"total: {load.frames_per_second:g} frames/s, {load.bits_per_second:g} bit/s = "
          f"{100.0 * load.fraction:.3f} % of {args.bitrate:g} bit/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
