"""``ground-sim run``: one scenario in SIL or HIL, leaving a run directory.

Everything the user gave (the scenario file and every option) is checked before anything starts: no run
directory, no process and no VM exists until the input is known to be good. Input errors exit 2, one line
each; the run ends with one line saying how it went.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ground_sim import scenario as scn
from ground_sim.rundir import OutPathError, check_out
from ground_sim.validate import ConfigError, error_lines

#: Longest lockstep wait for the flight's status frame that makes sense [s].
STATUS_TIMEOUT_MAX_S = 600.0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("run", help="run a scenario (SIL or HIL) and write a run directory",
                       description="Run one scenario and write a run directory with telemetry, the bus log, "
                                   "a summary and an HTML report.")
    p.add_argument("--scenario", required=True, help="packaged scenario name (see `ground-sim scenarios`) "
                                                     "or a YAML path")
    p.add_argument("--mode", choices=("sil", "hil"), default="sil",
                   help="sil: flight code in-process (default); hil: flight process over SocketCAN "
                        "(boots the micro-VM when this host has no vcan)")
    p.add_argument("--out", required=True, help="run directory to create; must not exist yet")
    p.add_argument("--force", action="store_true",
                   help="replace --out if it is a previous run directory of ground-sim")
    p.add_argument("--realtime", action="store_true", help="HIL only: real-time pacing instead of lockstep")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="override the scenario duration [s]")
    p.add_argument("--channel", default="vcan0", help="SocketCAN interface (HIL)")
    p.add_argument("--status-timeout", type=float, default=5.0, metavar="SECONDS",
                   help="lockstep: how long to wait for the flight's status frame each cycle [s]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it is shown only on a terminal)")
    p.add_argument("--inside-vm", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=main)


def _fail(lines: list[str]) -> int:
    for line in lines:
        print(f"ground-sim run: {line}", file=sys.stderr)
    return 2


def check_args(args: argparse.Namespace) -> list[str]:
    """The option errors, one line each (empty when all are good)."""
    errors = []
    t = args.status_timeout
    if not (math.isfinite(t) and 0.0 < t <= STATUS_TIMEOUT_MAX_S):
        errors.append(f"--status-timeout: expected a number of seconds in (0, {STATUS_TIMEOUT_MAX_S:g}], got {t!r}")
    if args.realtime and args.mode == "sil":
        errors.append("--realtime needs --mode hil")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0.0):
        errors.append(f"--duration: expected a positive number of seconds, got {args.duration!r}")
    if not args.channel or len(args.channel) > 15 or not args.channel.replace("_", "").replace("-", "").isalnum():
        errors.append(f"--channel: expected a network interface name such as vcan0 or can0, got {args.channel!r}")
    return errors


def main(args: argparse.Namespace) -> int:
    errors = check_args(args)
    sc = None
    try:
        sc = scn.load(args.scenario)
        if args.duration is not None and not errors:
            sc = scn.with_duration(sc, args.duration)
    except ConfigError as exc:
        errors += error_lines(exc)
    try:
        check_out(args.out, args.force)
    except OutPathError as exc:
        errors.append(str(exc))
    if errors or sc is None:
        return _fail(errors)

    # Imported here: the simulator stack is heavy, and `ground-sim --help` should not pay for it.
    from ground_sim.flight_process import FlightProcessError
    from ground_sim.session import RunRequest, execute, native_vcan, run_in_vm

    out = Path(args.out)
    progress = not args.no_progress and sys.stderr.isatty()
    if args.mode == "hil" and not args.inside_vm:
        ok, why = native_vcan(args.channel)
        if not ok:
            print(f"ground-sim run: native {args.channel} unavailable ({why})", file=sys.stderr)
            status = run_in_vm(sys.argv[1:], out)  # the same command line, inside the VM
            _final_line(out)
            return status
    req = RunRequest(scenario=sc, mode=args.mode, out=out, realtime=args.realtime, channel=args.channel,
                     inside_vm=args.inside_vm, progress=progress, report=not args.inside_vm,
                     status_timeout_s=args.status_timeout, force=args.force)
    try:
        status, final = execute(req)
    except OutPathError as exc:
        return _fail([str(exc)])
    except (FlightProcessError, OSError) as exc:
        print(f"ground-sim run: {exc}", file=sys.stderr)
        return 1
    if not args.inside_vm:
        _final_line(final)
    return status


def _final_line(run_dir: Path) -> None:
    from ground_sim.verdict import final_line

    path = run_dir / "summary.json"
    if not path.exists():
        print(f"ground-sim run: no summary in {run_dir} (the run did not finish)", file=sys.stderr)
        return
    print(final_line(json.loads(path.read_text(encoding="utf-8")), run_dir))
