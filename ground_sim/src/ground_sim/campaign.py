"""Monte Carlo campaigns: many dispersed SIL runs of one scenario on Dask, and their statistics.

A campaign spec (YAML) names a scenario, a number of runs, a seed and optional
dispersions that override the scenario's own. ``prepare`` validates it and
writes ``DIR/scenario.yaml``: the scenario with the merged dispersions, so
run ``k`` is exactly ``ground-sim run --scenario DIR/scenario.yaml --seed SEED
--dispersion-index k --mode sil``. Each run is that command, executed as its
own subprocess from a Dask task (the flight library keeps a per-process arena;
a subprocess also keeps a crash to one run), written to a scratch directory
and renamed to ``DIR/runs/NNNNN`` once complete. A restarted campaign skips
run directories that hold a ``summary.json``; the statistics are always
recomputed from those summaries (``ground_sim.campaign_results``).
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import logging
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ground_sim import campaign_report, campaign_results
from ground_sim.campaign_spec import RUN_DIGITS, Plan, prepare
from ground_sim.validate import ConfigError

__all__ = ["Plan", "prepare", "run", "execute_run"]
CONNECT_TIMEOUT_S = 5.0
TASK_RETRIES = 3            # a task whose worker is lost is rescheduled; these cover errors raised in it


# -- one run, inside a Dask task ------------------------------------------------------------------

def _die_with_parent() -> None:
    """In the child: get SIGKILL when the worker that started it dies (no orphan writing on)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG


def execute_run(args: list[str], final: str, timeout_s: float | None) -> dict[str, Any]:
    """Run ``ground-sim <args>`` into a scratch directory, then rename it to ``final`` (atomic).

    Returns a small record for the progress display; the statistics read the run directory.
    """
    dest = Path(final)
    index = int(dest.name)
    if (dest / "summary.json").exists():
        return {"index": index, "status": "skipped", "outcome": _outcome(dest)}
    scratch = dest.parent / ".scratch" / f"{dest.name}-{uuid.uuid4().hex[:8]}"
    scratch.parent.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "ground_sim.cli", *args, "--no-progress", "--no-report"]
    i = cmd.index("--out")
    cmd[i + 1] = str(scratch)
    t0 = time.monotonic()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, preexec_fn=_die_with_parent)
        rc, out, err = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as exc:
        rc, out, err = -1, str(exc.stdout or ""), f"run exceeded {timeout_s} s wall time"
    wall = time.monotonic() - t0
    error_file = dest.with_name(dest.name + ".error.txt")
    if (scratch / "summary.json").exists():
        (scratch / "run.log").write_text(out + err, encoding="utf-8")
        if dest.exists() and not (dest / "summary.json").exists():
            shutil.rmtree(dest)               # an incomplete leftover (not written by a campaign)
        try:
            os.rename(scratch, dest)          # the run directory appears complete or not at all
        except OSError:
            if not (dest / "summary.json").exists():
                raise
            shutil.rmtree(scratch, ignore_errors=True)   # a retried copy finished first
        error_file.unlink(missing_ok=True)
        return {"index": index, "status": "done", "outcome": _outcome(dest), "exit": rc, "wall_s": wall}
    shutil.rmtree(scratch, ignore_errors=True)
    shutil.rmtree(scratch.with_name(scratch.name + ".partial"), ignore_errors=True)
    error_file.write_text(f"exit status {rc}\n{' '.join(cmd)}\n{out}{err}", encoding="utf-8")
    last = (err.strip().splitlines() or ["no output"])[-1]
    return {"index": index, "status": "error", "outcome": "error", "exit": rc, "wall_s": wall, "error": last}


def _outcome(run_dir: Path) -> str:
    return str(json.loads((run_dir / "summary.json").read_text())["outcome"])


# -- the cluster ----------------------------------------------------------------------------------

@contextlib.contextmanager
def connect(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A Dask client: an existing scheduler, or a LocalCluster of single-threaded worker processes."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError("--scheduler", f"cannot reach {scheduler}: {exc}") from None
        with client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":8787",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


class Bar:
    """One line on stderr: runs done, berthed so far and the running success rate (terminal only)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled and sys.stderr.isatty()
        self.done = self.berthed = 0
        self.t0 = time.monotonic()

    def update(self, outcome: str) -> None:
        self.done += 1
        self.berthed += outcome == "berthed"
        if not self.enabled:
            return
        frac = self.done / max(self.total, 1)
        rate = 100.0 * self.berthed / self.done
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        sys.stderr.write(f"\r[{'#' * int(30 * frac):<30}] {self.done}/{self.total}  berthed {self.berthed} "
                         f"({rate:5.1f} %)  ETA {eta:6.0f} s ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def write_inputs(plan: Plan) -> None:
    """The campaign's own files: its scenario (with dispersions) and a copy of the spec."""
    (plan.out / "runs").mkdir(parents=True, exist_ok=True)
    shutil.rmtree(plan.out / "runs" / ".scratch", ignore_errors=True)  # left by a killed earlier session
    if not plan.scenario_file.exists():
        tmp = plan.scenario_file.with_name("scenario.yaml.tmp")
        tmp.write_text(plan.scenario_text, encoding="utf-8")
        tmp.replace(plan.scenario_file)
    if plan.spec_path != (plan.out / "spec.yaml").resolve():
        shutil.copyfile(plan.spec_path, plan.out / "spec.yaml")


def pending(plan: Plan) -> list[int]:
    return [k for k in range(plan.spec.runs) if not (plan.run_dir(k) / "summary.json").exists()]


def run(plan: Plan, workers: int, scheduler: str | None, progress: bool = True) -> int:
    """Execute the missing runs, then aggregate; returns the exit status (0: every run complete)."""
    from distributed import as_completed

    with connect(scheduler, workers) as client:
        write_inputs(plan)
        todo = pending(plan)
        n_workers = len(client.scheduler_info().get("workers", {}))
        print(f"campaign {plan.name}: {plan.spec.runs} runs, {len(todo)} to run, "
              f"{plan.spec.runs - len(todo)} already complete; {n_workers} workers")
        served = "dashboard" in client.scheduler_info().get("services", {})
        print(f"dashboard: {client.dashboard_link if served else 'not served by this scheduler'}")
        t0 = time.monotonic()
        token = uuid.uuid4().hex[:8]
        futures = [client.submit(execute_run, plan.command(k), str(plan.run_dir(k)), plan.spec.run_timeout_s,
                                 key=f"{plan.name}-{k:0{RUN_DIGITS}d}-{token}", retries=TASK_RETRIES, pure=False)
                   for k in todo]
        bar = Bar(len(todo), progress)
        errors: list[str] = []
        executed: list[int] = []
        for fut in as_completed(futures):
            try:
                rec = fut.result()
            except Exception as exc:   # the task failed on every attempt (e.g. workers lost repeatedly)
                rec = {"status": "error", "outcome": "error", "error": f"{type(exc).__name__}: {exc}",
                       "index": int(str(fut.key).split("-")[-2])}
            if rec["status"] == "done":
                executed.append(int(rec["index"]))
            elif rec["status"] == "error":
                errors.append(f"run {rec['index']}: {rec.get('error', '')}")
            bar.update(str(rec["outcome"]))
        bar.close()
        wall = time.monotonic() - t0
    if executed:
        campaign_results.record_session(plan.out, executed, wall, n_workers, plan)
    for line in errors[:10]:
        print(f"ground-sim campaign: {line}", file=sys.stderr)
    table, summary = campaign_results.aggregate(plan)
    campaign_results.write(plan.out, table, summary)
    report = campaign_report.render(plan, table, summary)
    rate = summary["success_rate"]
    lo, hi = summary["success_ci95"]
    print(f"berthed {summary['berthed']}/{summary['complete']} complete of {summary['runs']}"
          + (f": {100 * rate:.2f} % (95 % CI {100 * lo:.2f}-{100 * hi:.2f} %)" if not math.isnan(rate) else ""))
    print(f"campaign: {plan.out / 'campaign.json'}\nreport: {report}")
    return 0 if summary["complete"] == summary["runs"] else 1
