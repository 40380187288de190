"""SIL smoke run on a given flight library (``make check`` passes the ASan+UBSan build).

Runs one scenario in-process through ctypes, like ``ground-sim run --mode sil``, but with
``--lib`` instead of build/host/lib/libgnc_sil.so (and ``--exchange-lib``, ``--kernels-lib`` instead of
its libgx_exchange.so and libgx_kernels.so). A sanitizer report aborts the process (the
library is built with -fno-sanitize-recover), which fails the run. With ``--expect-same-as RUN_DIR``
(a run of the normal build) the outcome, the cycles and the telemetry must be identical, bit for bit.
A shortened scenario normally ends in ``timeout``; ``failed`` or ``aborted`` fail the smoke run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ground_sim import kernels
from ground_sim import scenario as scn
from ground_sim.session import RunRequest, execute
from ground_sim.validate import ConfigError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sil_smoke", description=__doc__.splitlines()[0])
    p.add_argument("--lib", type=Path, required=True, help="the flight core as a shared library")
    p.add_argument("--exchange-lib", type=Path, default=None,
                   help="the compiled SIL exchange (ground_sim/native) as a shared library")
    p.add_argument("--kernels-lib", type=Path, default=None,
                   help="the simulator's compiled kernels (ground_sim/native) as a shared library")
    p.add_argument("--scenario", default="final_approach_short", help="packaged scenario name or YAML path")
    p.add_argument("--duration", type=float, default=None, help="shorten the scenario to this many seconds")
    p.add_argument("--out", type=Path, required=True, help="run directory to write")
    p.add_argument("--expect-same-as", type=Path, default=None, help="run directory this run must reproduce")
    a = p.parse_args(argv)
    if not a.lib.is_file():
        print(f"sil_smoke: --lib {a.lib}: no such file", file=sys.stderr)
        return 2
    try:
        sc = scn.load(a.scenario)
        if a.duration is not None:
            sc = scn.with_duration(sc, a.duration)
    except ConfigError as exc:
        print(f"sil_smoke: {exc}", file=sys.stderr)
        return 2
    if a.kernels_lib is not None:
        if not a.kernels_lib.is_file():
            print(f"sil_smoke: --kernels-lib {a.kernels_lib}: no such file", file=sys.stderr)
            return 2
        os.environ[kernels.LIBRARY_ENV] = str(a.kernels_lib)   # read at the first kernel's load
    ref: dict[str, object] | None = None
    if a.expect_same_as is not None:
        try:
            ref = json.loads((a.expect_same_as / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            print(f"sil_smoke: --expect-same-as {a.expect_same_as}: no readable summary.json ({exc})", file=sys.stderr)
            return 2
    status, run_dir = execute(RunRequest(scenario=sc, mode="sil", out=a.out, progress=False, report=False,
                                         sil_lib=a.lib, exchange_lib=a.exchange_lib))
    s = json.loads((run_dir / "summary.json").read_text())
    print(f"sil_smoke: {a.scenario} {s['sim_time_s']} s, {s['cycles']} cycles on {a.lib} and "
          f"{kernels.library_path()}: outcome {s['outcome']}, "
          f"telemetry {s['telemetry_sha256'][:16]}, flight rejects {s['frames'].get('flight_rejected')}")
    if s["outcome"] in ("failed", "aborted"):
        print(f"sil_smoke: run {s['outcome']} (exit {status}): {s.get('reason', '')}", file=sys.stderr)
        return 1
    if ref is not None:
        for key in ("outcome", "cycles", "telemetry_sha256"):
            if s[key] != ref[key]:
                print(f"sil_smoke: {key} {s[key]} differs from the reference run's {ref[key]} ({a.expect_same_as})",
                      file=sys.stderr)
                return 1
        print(f"sil_smoke: identical to the reference run {a.expect_same_as}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
