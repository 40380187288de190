"""Benchmark the HIL micro-VM (figures for docs/hil-vm.md; not a test).

    .venv/bin/python hil/vm/bench.py [--boots N] [--roundtrips N] [--out FILE.json]

Measures, on this host:
  * boot to vcan0 and per-run overhead: N runs of ``hil/vm/run.sh -- true``
    (``boot_s`` = QEMU start to vcan0 up, ``total_s - command_s`` = overhead);
  * the numpy+scipy+python-can+cantools import inside the VM, in a fresh
    interpreter, with the prepared Python images and cached /usr (default)
    and without them (``VM_NO_IMAGES=1 VM_USR_CACHE=none``: all over plain 9p);
  * python-can round trips per second on the guest's vcan0;
  * the same import natively on the host, for scale.
Wall times on a shared 2-core machine depend on what else runs, so it also
records the host load average and the CPU seconds the VM used (QEMU's user+sys
time, which contention inflates far less than wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
RUN = HERE / "run.sh"
VENV_PY = REPO / ".venv" / "bin" / "python"
IMPORT_STATEMENT = "import numpy, scipy.linalg, scipy.integrate, scipy.optimize, can, cantools"


def children_cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def vm_run(cmd: list[str], work: Path, extra_env: dict[str, str]) -> dict[str, Any]:
    """One run.sh boot; returns its timing JSON plus the VM's CPU seconds."""
    timing = work / "timing.json"
    timing.unlink(missing_ok=True)
    env = dict(os.environ, VM_TIMING_FILE=str(timing), **extra_env)
    cpu0 = children_cpu_s()
    proc = subprocess.run([str(RUN), "--", *cmd], cwd=work, env=env, check=False,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"run.sh {' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
    out: dict[str, Any] = json.loads(timing.read_text())
    out["cpu_s"] = children_cpu_s() - cpu0
    out["overhead_s"] = out["total_s"] - out["command_s"]
    return out


def selftest(work: Path, roundtrips: int, extra_env: dict[str, str]) -> dict[str, Any]:
    result = work / "selftest.json"
    run = vm_run([str(VENV_PY), str(HERE / "selftest.py"), str(result), "--frames", "8",
                  "--roundtrips", str(roundtrips)], work, extra_env)
    guest = json.loads(result.read_text())
    return {"run": run, "import_s": guest["import_s"],
            "python_can_roundtrips_per_s": guest.get("python_can_roundtrips_per_s")}


def summary(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boots", type=int, default=3, help="runs of 'true' for boot/overhead")
    ap.add_argument("--roundtrips", type=int, default=5000, help="python-can round trips")
    ap.add_argument("--skip-before", action="store_true", help="skip the plain-9p import run")
    ap.add_argument("--out", type=Path, help="write the figures as JSON here too")
    args = ap.parse_args(argv)
    subprocess.run([str(HERE / "build.sh")], check=True)
    report: dict[str, Any] = {"host_cpus": os.cpu_count(), "load_avg_start": os.getloadavg()}
    t0 = time.perf_counter()
    subprocess.run([str(VENV_PY), "-c", IMPORT_STATEMENT], check=True)
    report["host_native_import_s"] = time.perf_counter() - t0
    with tempfile.TemporaryDirectory(dir=REPO / "build" / "vm") as tmp:
        work = Path(tmp)
        boots = [vm_run(["true"], work, {}) for _ in range(args.boots)]
        report["true_runs"] = boots
        report["boot_s"] = summary([b["boot_s"] for b in boots])
        report["overhead_s"] = summary([b["overhead_s"] for b in boots])
        report["after"] = selftest(work, args.roundtrips, {})
        if not args.skip_before:
            report["before"] = selftest(work, 0, {"VM_NO_IMAGES": "1", "VM_USR_CACHE": "none"})
    report["load_avg_end"] = os.getloadavg()
    text = json.dumps(report, indent=1)
    if args.out:
        args.out.write_text(text)
    print(text)
    b, o, a = report["boot_s"], report["overhead_s"], report["after"]
    print(f"boot to vcan0: median {b['median']:.1f} s (min {b['min']:.1f}) over {args.boots} runs; "
          f"per-run overhead median {o['median']:.1f} s (min {o['min']:.1f})", file=sys.stderr)
    print(f"import in VM: {a['import_s']:.1f} s with images"
          + (f", {report['before']['import_s']:.1f} s over plain 9p" if "before" in report else "")
          + f"; host native {report['host_native_import_s']:.2f} s; python-can "
          f"{a['python_can_roundtrips_per_s']:.0f} round trips/s; load {report['load_avg_start']}"
          f" -> {report['load_avg_end']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
