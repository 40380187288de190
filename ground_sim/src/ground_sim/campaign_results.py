"""Campaign statistics, recomputed from the per-run summaries (so a restart gives the same aggregate).

One row per run: the dispersion draws (recomputed from seed and index), the
outcome and reason, final errors, delta-v, closest approach, cone violations,
SAFE entries when the summary reports them, and wall time. ``campaign.json``
holds the success rate with its exact (Clopper-Pearson) 95 % interval,
nearest-rank percentiles (each one a value some run actually reached),
outcomes and failures by reason; throughput comes from ``sessions.json``, the
record of the sessions that executed runs.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from scipy.stats import beta

from ground_sim import dispersions as disp

if TYPE_CHECKING:
    from ground_sim.campaign_spec import Plan

QUANTITIES = ("pos_err_m", "speed_mps", "att_err_deg", "rate_dps", "delta_v_mps", "min_range_m")
CRITERIA = ("pos_err_m", "speed_mps", "att_err_deg", "rate_dps")
PERCENTILES = (("p50", 50.0), ("p90", 90.0), ("p99", 99.0), ("max", 100.0))
Row = dict[str, Any]


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact binomial interval for k successes in n trials."""
    if n <= 0:
        return (math.nan, math.nan)
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2.0, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1.0 - a / 2.0, k + 1, n - k))
    return (lo, hi)


def nearest_rank(values: list[float], q: float) -> float | None:
    """The smallest value with at least q % of the values at or below it (q = 100: the maximum)."""
    xs = sorted(x for x in values if x is not None and math.isfinite(x))
    if not xs:
        return None
    i = min(len(xs) - 1, max(0, math.ceil(q / 100.0 * len(xs)) - 1))
    return float(xs[i])


def _criteria(plan: Plan) -> dict[str, float]:
    doc = yaml.safe_load(plan.scenario_text)
    return {k: float(v) for k, v in dict(doc.get("success", {})).items() if k in CRITERIA + ("cone_range_m",)}


def _failure_reason(row: Row, criteria: dict[str, float]) -> str:
    """Why a run did not berth: the flight's reason, or the criteria it missed at the end."""
    if row["outcome"] == "error":
        return "error: " + str(row["reason"] or "no summary")
    if row["outcome"] == "timeout":
        missed = [k for k in CRITERIA if k in criteria and row[k] is not None and row[k] > criteria[k]]
        if row["cone_violations"]:
            missed.append("cone")
        return "timeout: criteria not met (" + (", ".join(missed) or "none") + ")"
    return f"{row['outcome']}: {row['reason'] or 'no reason given'}"


def rows(plan: Plan) -> list[Row]:
    """One row per run index, complete or not."""
    src = disp.read_source(str(plan.scenario_file))
    out: list[Row] = []
    for k in range(plan.spec.runs):
        _, _, rd = disp.draw_run(src.dispersions, src.doc, src.vehicle_doc, plan.spec.seed, k, src.fault_families)
        row: Row = {"run": k, "sim_seed": rd.sim_seed}
        summary_file = plan.run_dir(k) / "summary.json"
        if summary_file.exists():
            s = json.loads(summary_file.read_text(encoding="utf-8"))
            final = s.get("final", {})
            row.update(outcome=s["outcome"], reason=s.get("reason") or "", cycles=int(s["cycles"]),
                       sim_time_s=float(s["sim_time_s"]), **{q: _f(final.get(q)) for q in CRITERIA},
                       delta_v_mps=_f(s.get("delta_v_mps")), min_range_m=_f(s.get("min_range_m")),
                       cone_violations=int(s.get("cone_violations", 0)), wall_time_s=float(s["wall_time_s"]),
                       telemetry_sha256=s["telemetry_sha256"])
            if "safe_entries" in s:
                row["safe_entries"] = int(s["safe_entries"])
        else:
            err = plan.run_dir(k).with_name(plan.run_dir(k).name + ".error.txt")
            last = err.read_text(encoding="utf-8").strip().splitlines()[-1] if err.exists() else "not run"
            row.update(outcome="error", reason=last, cycles=0, sim_time_s=None,
                       **{q: None for q in CRITERIA}, delta_v_mps=None, min_range_m=None, cone_violations=None,
                       wall_time_s=None, telemetry_sha256=None)
        row.update(rd.columns())
        out.append(row)
    return out


def _by_fault_type(table: list[Row]) -> dict[str, dict[str, int]]:
    """Outcome counts per drawn fault type (``none``: the runs that drew no fault)."""
    out: dict[str, Counter[str]] = {}
    for r in table:
        kind = str(r.get("fault", "none")).split(" ", 1)[0]
        out.setdefault(kind, Counter())[str(r["outcome"])] += 1
    return {k: dict(sorted(c.items())) for k, c in sorted(out.items())}


def _f(x: Any) -> float | None:
    return None if x is None else float(x)


def summarise(plan: Plan, table: list[Row]) -> dict[str, Any]:
    complete = [r for r in table if r["outcome"] != "error"]
    berthed = sum(r["outcome"] == "berthed" for r in complete)
    n = len(complete)
    lo, hi = clopper_pearson(berthed, n)
    criteria = _criteria(plan)
    failures: dict[str, dict[str, Any]] = {}
    for r in table:
        if r["outcome"] != "berthed":
            f = failures.setdefault(_failure_reason(r, criteria), {"count": 0, "runs": []})
            f["count"] += 1
            f["runs"].append(r["run"])
    safe = [r["safe_entries"] for r in complete if "safe_entries" in r]
    return {
        "campaign": plan.name,
        "scenario": plan.scenario_name,
        "seed": plan.spec.seed,
        "runs": plan.spec.runs,
        "complete": n,
        "berthed": berthed,
        "success_rate": berthed / n if n else math.nan,
        "success_ci95": [lo, hi],
        "outcomes": dict(sorted(Counter(r["outcome"] for r in table).items())),
        "percentiles": {q: {name: nearest_rank([r[q] for r in complete if r[q] is not None], p)
                            for name, p in PERCENTILES} for q in QUANTITIES},
        "criteria": criteria,
        "cone_violations_total": int(sum(r["cone_violations"] or 0 for r in complete)),
        "runs_with_cone_violations": int(sum(1 for r in complete if r["cone_violations"])),
        "safe_entries_total": int(sum(safe)) if safe else None,
        "failures": dict(sorted(failures.items(), key=lambda kv: -kv[1]["count"])),
        "dispersed": sorted(plan.dispersions.entries),
        **({"by_fault_type": _by_fault_type(table)} if plan.fault_families else {}),
        "reproduce": plan.reproduce(0).replace("--dispersion-index 0", "--dispersion-index K")
                                       .replace("repro-00000", "repro-K"),
    }


def record_session(out: Path, executed: list[int], wall_s: float, workers: int, plan: Plan) -> None:
    """Append one session that ran runs (its wall time, runs and cycles) to ``sessions.json``."""
    path = out / "sessions.json"
    sessions = json.loads(path.read_text(encoding="utf-8")) if path.exists() else []
    cycles = 0
    for k in executed:
        cycles += int(json.loads((plan.run_dir(k) / "summary.json").read_text())["cycles"])
    sessions.append({"runs": len(executed), "cycles": cycles, "wall_s": round(wall_s, 3), "workers": workers})
    _write_json(path, sessions)


def throughput(out: Path) -> dict[str, Any]:
    path = out / "sessions.json"
    sessions = json.loads(path.read_text(encoding="utf-8")) if path.exists() else []
    wall = sum(s["wall_s"] for s in sessions)
    runs = sum(s["runs"] for s in sessions)
    cycles = sum(s["cycles"] for s in sessions)
    return {"sessions": len(sessions), "runs_executed": runs, "wall_s": round(wall, 3),
            "workers": max((s["workers"] for s in sessions), default=0),
            "runs_per_h": round(3600.0 * runs / wall, 1) if wall > 0 else None,
            "cycles_per_s": round(cycles / wall, 1) if wall > 0 else None}


def aggregate(plan: Plan) -> tuple[list[Row], dict[str, Any]]:
    table = rows(plan)
    summary = summarise(plan, table)
    summary["throughput"] = throughput(plan.out)
    return table, summary


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False, default=_nan) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _nan(x: Any) -> Any:
    raise TypeError(f"not JSON: {x!r}")


def _clean(data: Any) -> Any:
    """NaN (no complete run) as null: campaign.json stays strict JSON."""
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, dict):
        return {k: _clean(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_clean(v) for v in data]
    return data


def write(out: Path, table: list[Row], summary: dict[str, Any]) -> None:
    """results.parquet, results.csv and campaign.json."""
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    columns: list[str] = []
    for r in table:
        columns.extend(c for c in r if c not in columns)
    arrays = {c: [r.get(c) for r in table] for c in columns}
    t = pa.table(arrays)
    pq.write_table(t, out / "results.parquet.tmp")
    os.replace(out / "results.parquet.tmp", out / "results.parquet")
    pcsv.write_csv(t, out / "results.csv.tmp")
    os.replace(out / "results.csv.tmp", out / "results.csv")
    _write_json(out / "campaign.json", _clean(summary))


def as_numbers(table: list[Row], column: str) -> np.ndarray:
    return np.array([np.nan if r.get(column) is None else float(r[column]) for r in table], dtype=np.float64)
