"""``ground-sim run``: one scenario in SIL or HIL, leaving a run directory.

Everything the user gave (the scenario file and every option) is checked before anything starts: no run
directory, no process and no VM exists until the input is known to be good. Input errors exit 2, one line
each; the run ends with one line saying how it went.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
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
    p.add_argument("--channel", default="vcan0", help="SocketCAN interface (HIL): vcan0, or a real bus such as can0")
    p.add_argument("--flight", choices=("local", "external"), default="local",
                   help="HIL: local starts gnc_flight itself (here, or in the micro-VM when this host has no "
                        "CAN); external runs the ground side only, against a flight computer already on "
                        "--channel (started with --lockstep or --realtime as this run)")
    p.add_argument("--flight-bin", type=Path, default=None, metavar="PATH",
                   help="HIL, local flight: the flight program to start (default build/host/bin/gnc_flight)")
    p.add_argument("--status-timeout", type=float, default=5.0, metavar="SECONDS",
                   help="lockstep: how long to wait for the flight's status frame each cycle [s]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it is shown only on a terminal)")
    p.add_argument("--seed", type=int, default=None,
                   help="simulator seed; with --dispersion-index, the campaign seed the draws come from")
    p.add_argument("--dispersion-index", type=int, default=None, metavar="K",
                   help="apply draw K of the scenario's dispersions section (= run K of a campaign)")
    p.add_argument("--no-report", action="store_true", help="skip rendering report/ (campaign runs)")
    p.add_argument("--integrator", choices=("compiled", "scipy"), default=None,
                   help="truth DOP853: compiled (default) or scipy's (the cross-check, same bits)")
    p.add_argument("--exchange", choices=("compiled", "python"), default="compiled",
                   help="the ground's per-cycle I/O in its compiled parts (default: SIL lockstep frames in one "
                        "call per cycle, telemetry lines) or all in Python (the cross-check, the same bytes); "
                        "runs with faults always exchange frames one by one")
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
    elif args.flight == "external" and args.mode != "hil":
        errors.append("--flight external needs --mode hil")
    elif args.flight == "external":
        from ground_sim.session import native_vcan

        ok, why = native_vcan(args.channel)
        if not ok:  # no micro-VM fallback: the flight computer is on this host's bus or nowhere
            errors.append(f"--flight external: no usable interface {args.channel} on this host ({why})")
    if args.flight_bin is not None:
        if args.mode != "hil" or args.flight == "external":
            errors.append("--flight-bin needs --mode hil with the local flight")
        elif not (args.flight_bin.is_file() and os.access(args.flight_bin, os.X_OK)):
            errors.append(f"--flight-bin: {str(args.flight_bin)!r} is not an executable file")
    return errors


def main(args: argparse.Namespace) -> int:
    # A dispersed (or re-seeded) run is an ordinary scenario file written here; copied into the run dir.
    inputs = Path(tempfile.mkdtemp(prefix="ground-sim-inputs-"))
    try:
        return _main(args, inputs)
    finally:
        shutil.rmtree(inputs, ignore_errors=True)


def _main(args: argparse.Namespace, inputs: Path) -> int:
    from ground_sim import dispersions

    errors = check_args(args)
    sc = None
    try:
        sc = scn.load(str(dispersions.prepare_run(args.scenario, args.seed, args.dispersion_index, inputs)))
        if args.duration is not None and not errors:
            sc = scn.with_duration(sc, args.duration)
        if args.integrator is not None:
            from ground_sim.vehicle.truth import with_integrator
            sc = with_integrator(sc, args.integrator)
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
    from ground_sim.session import RunRequest, execute

    out = Path(args.out)
    progress = not args.no_progress and sys.stderr.isatty()
    req = RunRequest(scenario=sc, mode=args.mode, out=out, realtime=args.realtime, channel=args.channel,
                     progress=progress, report=not args.no_report,
                     status_timeout_s=args.status_timeout, force=args.force, flight=args.flight,
                     exchange=args.exchange,
                     flight_bin=args.flight_bin.resolve() if args.flight_bin is not None else None)
    try:
        status, final = execute(req)
        if any(inputs.iterdir()):
            shutil.copytree(inputs, final / "inputs")
    except OutPathError as exc:
        return _fail([str(exc)])
    except (FlightProcessError, OSError) as exc:
        print(f"ground-sim run: {exc}", file=sys.stderr)
        return 1
    _final_line(final)
    return status


def _final_line(run_dir: Path) -> None:
    from ground_sim.verdict import final_line

    path = run_dir / "summary.json"
    if not path.exists():
        print(f"ground-sim run: no summary in {run_dir} (the run did not finish)", file=sys.stderr)
        return
    print(final_line(json.loads(path.read_text(encoding="utf-8")), run_dir))
