"""``ground-sim icd``: the frames of the ICD and the nominal bus load."""

from __future__ import annotations

import argparse
import json

from ground_sim.icd import Icd, bus_load, frame_bits_worst_case


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("icd", help="list the ICD frames and the nominal bus load")
    p.add_argument("--bitrate", type=float, default=1_000_000.0, help="bus bit rate [bit/s]")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    icd = Icd()
    load = bus_load(icd, args.bitrate)
    if args.json:
        print(json.dumps({"bits_per_second": load.bits_per_second, "frames_per_second": load.frames_per_second,
                          "load_fraction": load.fraction, "bitrate": load.bitrate,
                          "frame_bits_worst_case": frame_bits_worst_case(8)}))
        return 0
    for m in icd.db.messages:
        cyc = f"{m.cycle_time} ms" if m.cycle_time else "event"
        print(f"0x{m.frame_id:03X} {m.name:<16} {cyc:>8}  {len(m.signals)} signals  {m.comment or ''}")
    print(f"nominal load: {load.frames_per_second:.0f} frames/s, {load.bits_per_second:.0f} bit/s "
          f"(worst-case stuffing) = {100 * load.fraction:.3f} % of {load.bitrate / 1e6:g} Mbit/s")
    return 0
