"""``ground-sim run``: one scenario in SIL or HIL, leaving a run directory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ground_sim import scenario as scn
from ground_sim.validate import ConfigError


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("run", help="run a scenario (SIL or HIL) and write a run directory")
    p.add_argument("--scenario", required=True, help="packaged scenario name or a YAML path")
    p.add_argument("--mode", choices=("sil", "hil"), default="hil")
    p.add_argument("--out", required=True, type=Path, help="run directory to write")
    p.add_argument("--realtime", action="store_true", help="HIL only: real-time pacing instead of lockstep")
    p.add_argument("--duration", type=float, default=None, help="override the scenario duration [s]")
    p.add_argument("--channel", default="vcan0", help="SocketCAN interface (HIL)")
    p.add_argument("--status-timeout", type=float, default=5.0, help="lockstep wait for the flight status [s]")
    p.add_argument("--alloc", choices=("flight", "optimal"), default="flight",
                   help="thruster allocation flown: the flight's LUT (default), or the experiment of issue 7 "
                        "where the ground re-allocates the flight's commanded wrench every cycle with the "
                        "[B21] eq 33 LP (HiGHS), same PWM quantisation and minimum on-time (SIL only)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    # Imported here: the simulator stack is heavy, and `ground-sim --help` should not pay for it.
    from ground_sim.flight_process import FlightProcessError
    from ground_sim.session import RunRequest, execute

    try:
        sc = scn.load(args.scenario)
        if args.duration is not None:
            sc = scn.with_duration(sc, args.duration)
    except ConfigError as exc:
        print(f"ground-sim run: {exc}", file=sys.stderr)
        return 2
    if args.realtime and args.mode == "sil":
        print("ground-sim run: --realtime needs --mode hil", file=sys.stderr)
        return 2
    if args.alloc != "flight" and args.mode != "sil":
        print("ground-sim run: --alloc optimal is a SIL experiment (needs --mode sil)", file=sys.stderr)
        return 2
    req = RunRequest(scenario=sc, mode=args.mode, out=args.out, realtime=args.realtime, channel=args.channel,
                     progress=not args.no_progress,
                     status_timeout_s=args.status_timeout, alloc=args.alloc)
    try:
        status, _ = execute(req)
    except (FlightProcessError, OSError) as exc:
        print(f"ground-sim run: {exc}", file=sys.stderr)
        return 1
    return status
