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
import tempfile
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ground_sim import dispersions as disp
from ground_sim import scenario as scn
from ground_sim.validate import ConfigError

CONNECT_TIMEOUT_S = 5.0
TASK_RETRIES = 3            # a task whose worker is lost is rescheduled; these cover errors raised in it
RUN_DIGITS = 5


class Spec(BaseModel):
    """A campaign spec file."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    scenario: str = Field(min_length=1)
    runs: int = Field(gt=0, le=10**RUN_DIGITS)
    seed: int = Field(ge=0, le=disp.SEED_MAX)
    description: str = ""
    duration_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)   # override the scenario's
    run_timeout_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)  # wall limit of one run
    dispersions: dict[str, Any] = Field(default_factory=dict)
    faults: list[Any] = Field(default_factory=list)

    @field_validator("runs", "seed", mode="before")
    @classmethod
    def _integer(cls, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"expected an integer, got {value!r}")
        return value

    @field_validator("faults")
    @classmethod
    def _no_faults(cls, value: list[Any]) -> list[Any]:
        if value:
            raise ValueError("fault injection is not implemented yet: leave faults empty")
        return value


def campaign_dir() -> Path:
    return Path(str(resources.files("ground_sim") / "campaigns"))


def available() -> list[str]:
    return sorted(p.stem for p in campaign_dir().glob("*.yaml"))


def resolve_spec(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ConfigError("campaign", f"file not found: {p}")
        return p
    q = campaign_dir() / f"{name_or_path}.yaml"
    if not q.exists():
        raise ConfigError("campaign", f"unknown campaign {name_or_path!r} (available: {', '.join(available())})")
    return q


def load_spec(name_or_path: str) -> tuple[Path, Spec]:
    path = resolve_spec(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError("campaign", f"{path}: not valid YAML: {exc}") from None
    if not isinstance(raw, dict):
        raise ConfigError("campaign", f"{path}: expected a mapping, got {type(raw).__name__}")
    try:
        spec = Spec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(*disp.format_error(exc, "campaign")) from None
    return path, spec


@dataclass(frozen=True)
class Plan:
    """A validated campaign, ready to run into ``out``."""

    name: str
    spec_path: Path
    spec: Spec
    out: Path
    scenario_text: str          # DIR/scenario.yaml: the scenario with the merged dispersions
    scenario_name: str
    dispersions: disp.Dispersions

    @property
    def scenario_file(self) -> Path:
        return self.out / "scenario.yaml"

    def run_dir(self, index: int) -> Path:
        return self.out / "runs" / f"{index:0{RUN_DIGITS}d}"

    def command(self, index: int, out: Path | None = None) -> list[str]:
        """The ``ground-sim run`` arguments of run ``index`` (without the program)."""
        return ["run", "--scenario", str(self.scenario_file), "--seed", str(self.spec.seed),
                "--dispersion-index", str(index), "--mode", "sil",
                "--out", str(out if out is not None else self.run_dir(index))]

    def reproduce(self, index: int) -> str:
        """The one command that repeats run ``index`` alone."""
        args = self.command(index, Path(f"runs/repro-{index:0{RUN_DIGITS}d}"))
        return "ground-sim " + " ".join(args)


def prepare(spec_name: str, out: Path) -> Plan:
    """Validate a spec against its scenario; nothing is written. Raises ConfigError (one line)."""
    spec_path, spec = load_spec(spec_name)
    src = disp.read_source(spec.scenario)
    override = disp.parse(spec.dispersions, "campaign.dispersions")
    merged = disp.merged(src.dispersions, override)
    doc = dict(src.doc)
    doc["vehicle"] = src.vehicle_ref
    if spec.duration_s is not None:
        doc["duration_s"] = float(spec.duration_s)
    doc["dispersions"] = disp.to_plain(merged)
    text = (f"# Campaign {spec_path.stem}: {src.path} with the campaign's dispersions merged in.\n"
            f"# Run K: ground-sim run --scenario <this file> --seed {spec.seed} --dispersion-index K --mode sil\n"
            + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=110))
    plan = Plan(spec_path.stem, spec_path.resolve(), spec, out.resolve(), text, str(doc.get("name", "")), merged)
    _check_draws(plan, src, doc)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", f"{out} exists and is not a directory")
    existing = plan.scenario_file
    if existing.exists() and not _same_campaign(existing.read_text(encoding="utf-8"), text):
        raise ConfigError("--out", f"{out} holds another campaign (its scenario.yaml differs); choose another --out")
    return plan


def _same_campaign(a: str, b: str) -> bool:
    """Same scenario, dispersions and seed (the spec's name and run count may differ: runs extend)."""
    def key(t: str) -> list[str]:
        return [line for line in t.splitlines() if not line.startswith("# Campaign ")]
    return key(a) == key(b)


def _check_draws(plan: Plan, src: disp.Source, doc: dict[str, Any]) -> None:
    """The dispersed documents load: run 0 in full, every run's vehicle document (paths, shapes, physics)."""
    from ground_sim.vehicle.config import vehicle_from_mapping
    from ground_sim.vehicle.truth import truth_config_from_mapping

    base = dict(doc)
    base.pop("dispersions")
    scratch = Path(tempfile.mkdtemp(prefix="ground-sim-campaign-check-"))
    try:
        source = disp.Source(src.path, base, src.vehicle_doc, src.vehicle_ref, plan.dispersions, False)
        path, _ = disp.write_run_files(source, plan.spec.seed, 0, scratch)
        scn.load(str(path))
        # The truth loader builds the target's orbit (slow): run 0 only; the vehicle loader is cheap.
        sdoc, vdoc, _ = disp.draw_run(plan.dispersions, base, src.vehicle_doc, plan.spec.seed, 0)
        truth_config_from_mapping(vdoc, dict(sdoc.get("truth", {})), path="scenario.truth")
        for k in range(plan.spec.runs):
            _, vdoc, _ = disp.draw_run(plan.dispersions, base, src.vehicle_doc, plan.spec.seed, k)
            try:
                vehicle_from_mapping(vdoc)
            except ConfigError as exc:
                raise ConfigError(f"run {k}", f"its draws give an invalid vehicle: {exc}") from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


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

    from ground_sim import campaign_report, campaign_results

    with connect(scheduler, workers) as client:
        write_inputs(plan)
        todo = pending(plan)
        n_workers = len(client.scheduler_info().get("workers", {}))
        print(f"campaign {plan.name}: {plan.spec.runs} runs, {len(todo)} to run, "
              f"{plan.spec.runs - len(todo)} already complete; {n_workers} workers")
        print(f"dashboard: {client.dashboard_link}")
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
