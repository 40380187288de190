"""``gnc-studies compare``: the allocation / PWM comparison matrix, against [B21] Table 5's direction.

The matrix {flight LUT, ground per-cycle LP} x {ideal, non-ideal} x {2 Hz, 1 Hz} of one scenario in
SIL (lockstep, in-process flight core):

* non-ideal / ideal: the packaged scenario ``<name>`` and its ``<name>_ideal`` variant (perfect sensors
  and thrusters);
* 2 Hz / 1 Hz: the file's control (= PWM) period (0.5 s) and a copy at 1.0 s built in memory with
  :func:`ground_sim.scenario.with_control_period` (the flight node follows it, ``gnc_node_default_config_period``);
* LUT / optimal: the flight's own on-times, or the per-cycle LP of :mod:`gnc_studies.alloc_optimal`
  injected into the runner as an actuation strategy.

Each case is one run directory ``DIR/<case>/`` written by a fresh process (the flight core keeps its
SuiteSparse arena per process). ``DIR/compare.json`` has every case's figures, ``DIR/compare.md`` the
table, ``DIR/compare_delta_v.png`` the delta-v bars next to [B21] Table 5's.

[B21] Table 5 (15.4 / 16.1 m/s optimal ideal / non-ideal, 22.1 / 27.1 m/s LUT) is for a HERACLES
manoeuvre whose segment, geometry, mass, gains and PWM frequency the paper does not give (seed notes
§3.3: "NR"): its absolute numbers cannot be reproduced. What is compared is the direction: optimal < LUT,
ideal < non-ideal, and 2 Hz vs 1 Hz ([B21] Figs. 22-23: the higher PWM frequency performs better).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from ground_sim import scenario as scn
from ground_sim.validate import ConfigError

DEFAULT_SCENARIO = "final_approach_short"
PERIODS_S = (0.5, 1.0)
ALLOCS = ("flight", "optimal")
#: [B21] Table 5, "integral of the acceleration at the thruster over the manoeuvre" [m/s].
TABLE5_MPS = {("optimal", True): 15.4, ("optimal", False): 16.1, ("flight", True): 22.1, ("flight", False): 27.1}
ALLOC_SHORT = {"flight": "LUT", "optimal": "optimal"}


@dataclass(frozen=True)
class Case:
    alloc: str       # "flight" (the LUT on board) or "optimal" (the ground LP experiment)
    ideal: bool
    period_s: float

    @property
    def name(self) -> str:
        return f"{ALLOC_SHORT[self.alloc].lower()}_{'ideal' if self.ideal else 'nonideal'}_{self.hz:g}hz"

    @property
    def hz(self) -> float:
        return 1.0 / self.period_s

    def label(self) -> str:
        return f"{ALLOC_SHORT[self.alloc]}, {'ideal' if self.ideal else 'non-ideal'}, {self.hz:g} Hz"


def cases() -> list[Case]:
    return [Case(a, i, p) for a in ALLOCS for i in (True, False) for p in PERIODS_S]


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("compare", help="LUT vs per-cycle optimal allocation, ideal vs non-ideal, 2 Hz vs 1 Hz "
                                       "PWM (SIL), against the direction of [B21] Table 5")
    p.add_argument("--scenario", default=DEFAULT_SCENARIO,
                   help=f"packaged scenario with an _ideal variant (default {DEFAULT_SCENARIO})")
    p.add_argument("--out", required=True, type=Path, help="directory for the runs, compare.json/.md and the chart")
    p.add_argument("--duration", type=float, default=None, help="override the scenario duration [s] (tests)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel (each in its own process; default 1)")
    p.add_argument("--reports", action="store_true", help="also render each run's report/ (slower)")
    p.set_defaults(func=main)


def _variants(name: str, duration: float | None) -> dict[tuple[bool, float], scn.Scenario]:
    """(ideal, period) -> scenario: the file pair at its own period and an in-memory 1 s copy."""
    out: dict[tuple[bool, float], scn.Scenario] = {}
    for ideal in (True, False):
        sc = scn.load(f"{name}_ideal" if ideal else name)
        if sc.ideal != ideal:
            raise ConfigError("scenario", f"{sc.name}: expected ideal: {str(ideal).lower()}")
        if duration is not None:
            sc = scn.with_duration(sc, duration)
        for period in PERIODS_S:
            out[(ideal, period)] = sc if sc.control_period_s == period else scn.with_control_period(sc, period)
    return out


def _run_case(sc: scn.Scenario, alloc: str, out: Path, report: bool) -> dict[str, Any]:
    """One SIL run in this (fresh) process; returns its summary."""
    from ground_sim.session import RunRequest, execute
    from ground_sim.tables.thruster_lut import layout_from_vehicle

    from gnc_studies.alloc_optimal import LpActuation

    actuation = LpActuation(layout_from_vehicle(str(sc.vehicle_path()))) if alloc == "optimal" else None
    # force: a rerun of the matrix replaces its own earlier case directories (never anything else).
    _, final = execute(RunRequest(scenario=sc, mode="sil", out=out, progress=False, report=report,
                                  actuation=actuation, force=True))
    return dict(json.loads((final / "summary.json").read_text()))


def _row(case: Case, summary: dict[str, Any] | None, error: str | None, run_dir: Path) -> dict[str, Any]:
    row: dict[str, Any] = {"case": case.name, "label": case.label(), "alloc": case.alloc, "ideal": case.ideal,
                           "period_s": case.period_s, "pwm_hz": case.hz, "run_dir": str(run_dir),
                           "table5_mps": TABLE5_MPS[(case.alloc, case.ideal)]}
    if summary is None:
        row.update({"outcome": "error", "reason": error or "", "delta_v_mps": None})
        return row
    row.update({k: summary.get(k) for k in ("outcome", "reason", "delta_v_mps", "final", "cycles", "sim_time_s",
                                            "wall_time_s", "min_range_m", "cone_violations", "allocation",
                                            "control_period_s", "flight_period_s")})
    if "allocation_experiment" in summary:
        row["allocation_experiment"] = summary["allocation_experiment"]
    return row


def _direction(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The three directions of [B21] Table 5 / Figs. 22-23, pair by pair (None where a run is missing)."""
    by = {(r["alloc"], r["ideal"], r["period_s"]): r for r in rows}

    def dv(key: tuple[str, bool, float]) -> float | None:
        r = by.get(key)
        v = None if r is None else r.get("delta_v_mps")
        return None if v is None else float(v)

    checks: list[dict[str, Any]] = []

    def add(what: str, a: tuple[str, bool, float], b: tuple[str, bool, float], claim: str) -> None:
        va, vb = dv(a), dv(b)
        same = by.get(a, {}).get("outcome") == by.get(b, {}).get("outcome")
        checks.append({"check": what, "a": Case(*a).name, "b": Case(*b).name, "a_mps": va, "b_mps": vb,
                       "claim": claim, "holds": None if va is None or vb is None else va < vb,
                       "ratio_b_over_a": None if not va or vb is None else vb / va, "same_outcome": same})

    for ideal in (True, False):
        for p in PERIODS_S:
            add("optimal < LUT", ("optimal", ideal, p), ("flight", ideal, p), "[B21] Table 5")
    for alloc in ALLOCS:
        for p in PERIODS_S:
            add("ideal < non-ideal", (alloc, True, p), (alloc, False, p), "[B21] Table 5")
    for alloc in ALLOCS:
        for ideal in (True, False):
            add("2 Hz < 1 Hz", (alloc, ideal, 0.5), (alloc, ideal, 1.0), "[B21] Figs. 22-23 (trajectories only)")
    return checks


def _fmt(x: Any, spec: str) -> str:
    return "—" if x is None else format(float(x), spec)


def write_markdown(path: Path, result: dict[str, Any]) -> None:
    rows = result["cases"]
    lines = [f"# Allocation / PWM comparison: `{result['scenario']}` (SIL)", "",
             f"Generated by `{result['command']}` on {result['generated_utc']}.", "",
             "| Case | Outcome | Δv [m/s] | pos err [m] | speed [m/s] | att err [deg] | rate [deg/s] | cycles "
             "| wall [s] | [B21] Table 5 [m/s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f = r.get("final") or {}
        lines.append(f"| {r['label']} | {r['outcome']} | {_fmt(r.get('delta_v_mps'), '.4f')} "
                     f"| {_fmt(f.get('pos_err_m'), '.3f')} | {_fmt(f.get('speed_mps'), '.4f')} "
                     f"| {_fmt(f.get('att_err_deg'), '.2f')} | {_fmt(f.get('rate_dps'), '.3f')} "
                     f"| {r.get('cycles', '—')} | {_fmt(r.get('wall_time_s'), '.1f')} | {r['table5_mps']:g} |")
    lines += ["", "Direction ([B21] Table 5: optimal < LUT and ideal < non-ideal; Figs. 22-23: the higher PWM "
              "frequency does better):", "",
              "| Check | a | b | Δv a [m/s] | Δv b [m/s] | b / a | holds | same outcome |", "|---|---|---|---|---|---|---|---|"]
    for c in result["direction"]:
        holds = "—" if c["holds"] is None else ("yes" if c["holds"] else "**no**")
        lines.append(f"| {c['check']} | {c['a']} | {c['b']} | {_fmt(c['a_mps'], '.4f')} | {_fmt(c['b_mps'], '.4f')} "
                     f"| {_fmt(c['ratio_b_over_a'], '.3f')} | {holds} | {'yes' if c['same_outcome'] else 'no'} |")
    lines += ["", "Δv is the truth's integral of the thrust acceleration over the run ([B21] Table 5's measure); a run "
              "ends at flight BERTHED (contact) or at the scenario duration, so compare Δv only between runs with "
              "the same outcome. [B21] Table 5's absolute figures are for an unspecified HERACLES manoeuvre "
              "(seed notes §3.3: NR) and cannot be reproduced; only the direction is compared.", ""]
    path.write_text("\n".join(lines), encoding="utf-8")


def write_chart(path: Path, result: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    groups = [(a, i) for a in ALLOCS for i in (True, False)]
    names = [f"{ALLOC_SHORT[a]}\n{'ideal' if i else 'non-ideal'}" for a, i in groups]
    by = {(r["alloc"], r["ideal"], r["period_s"]): r for r in result["cases"]}
    x = np.arange(len(groups))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), dpi=100, gridspec_kw={"width_ratios": [3, 2]})
    w = 0.38
    for n, (p, colour) in enumerate(zip(PERIODS_S, ("tab:blue", "tab:orange"))):
        vals = [by.get((a, i, p), {}).get("delta_v_mps") for a, i in groups]
        ys = [np.nan if v is None else float(v) for v in vals]
        bars = ax.bar(x + (n - 0.5) * w, ys, w, label=f"{1.0 / p:g} Hz PWM", color=colour)
        for b, (a, i) in zip(bars, groups):
            outcome = by.get((a, i, p), {}).get("outcome", "")
            if np.isfinite(b.get_height()):
                ax.annotate(outcome, (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom",
                            fontsize=7, rotation=90, xytext=(0, 2), textcoords="offset points")
    ax.set_xticks(x, names)
    ax.set_ylabel("Δv [m/s]")
    ax.set_title(f"This project: {result['scenario']} (SIL)")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    ax.margins(y=0.25)
    bx.bar(x, [TABLE5_MPS[g] for g in groups], 0.6, color="tab:gray")
    bx.set_xticks(x, names)
    bx.set_title("[B21] Table 5 (manoeuvre and PWM not given)")
    bx.set_ylabel("thrust consumption [m/s]")
    bx.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Thruster allocation fuel: direction vs [B21] Table 5 (absolute values not comparable)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(args: argparse.Namespace) -> int:
    try:
        variants = _variants(args.scenario, args.duration)
    except ConfigError as exc:
        print(f"gnc-studies compare: {exc}", file=sys.stderr)
        return 2
    if args.jobs < 1:
        print("gnc-studies compare: --jobs must be >= 1", file=sys.stderr)
        return 2
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    todo = cases()
    t0 = time.monotonic()
    results: dict[Case, tuple[dict[str, Any] | None, str | None]] = {}
    # One fresh process per run (max_tasks_per_child=1): the flight core's static arena holds a few nodes only.
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn"), max_tasks_per_child=1) as pool:
        futures = {c: pool.submit(_run_case, variants[(c.ideal, c.period_s)], c.alloc, out / c.name, args.reports)
                   for c in todo}
        for c, fut in futures.items():
            try:
                results[c] = (fut.result(), None)
            except Exception as exc:  # noqa: BLE001 -- one failed case is reported, the others still count
                results[c] = (None, f"{type(exc).__name__}: {exc}")
            s = results[c][0]
            print(f"compare: {c.name}: {s['outcome'] if s else 'error'}, "
                  f"dv {s['delta_v_mps'] if s else float('nan'):.4f} m/s", file=sys.stderr)
    rows = [_row(c, *results[c], out / c.name) for c in todo]
    argv = ["gnc-studies", "compare", "--scenario", args.scenario, "--out", str(out)]
    if args.duration is not None:
        argv += ["--duration", repr(args.duration)]
    result: dict[str, Any] = {
        "scenario": args.scenario,
        "command": " ".join(argv),
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "mode": "sil",
        "duration_s": {f"{'ideal' if i else 'nonideal'}_{1.0 / p:g}hz": sc.duration_s for (i, p), sc in variants.items()},
        "wall_time_s": round(time.monotonic() - t0, 1),
        "cases": rows,
        "direction": _direction(rows),
        "table5_mps": {f"{ALLOC_SHORT[a]} {'ideal' if i else 'non-ideal'}": v for (a, i), v in TABLE5_MPS.items()},
        "notes": ("[B21] Table 5 is for an unspecified HERACLES manoeuvre (segment, geometry, mass, gains and PWM "
                  "not given; seed notes 3.3: NR): its absolute values cannot be reproduced, only the direction "
                  "(optimal < LUT, ideal < non-ideal; higher PWM frequency better, Figs. 22-23) is compared. "
                  "The optimal cases are a ground experiment: the flight's commanded wrench re-allocated by the "
                  "fuel-optimal LP every cycle, same quantisation and minimum on-time; the node's navigation "
                  "propagates with its own commanded wrench."),
    }
    (out / "compare.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    write_markdown(out / "compare.md", result)
    write_chart(out / "compare_delta_v.png", result)
    print(f"compare: {out / 'compare.md'}")
    return 0 if all(r["outcome"] != "error" for r in rows) else 1
