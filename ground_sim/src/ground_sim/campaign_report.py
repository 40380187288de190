"""The campaign report: ``DIR/report/index.html`` with its figures (PNG, matplotlib Agg)."""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ground_sim.campaign_results import CRITERIA, QUANTITIES, Row, as_numbers

if TYPE_CHECKING:
    from ground_sim.campaign_spec import Plan

WORST = 10
UNITS = {"pos_err_m": "m", "speed_mps": "m/s", "att_err_deg": "deg", "rate_dps": "deg/s",
         "delta_v_mps": "m/s", "min_range_m": "m"}


def severity(row: Row, criteria: dict[str, float]) -> float:
    """How far a run is from success: failures first, then the largest final error over its bound."""
    ratios = [row[k] / criteria[k] for k in CRITERIA if k in criteria and row.get(k) is not None]
    worst = max(ratios, default=math.inf)
    return worst + (1e6 if row["outcome"] != "berthed" else 0.0)


def _dispersion_columns(table: list[Row]) -> list[str]:
    fixed = {"run", "sim_seed", "outcome", "reason", "cycles", "sim_time_s", "delta_v_mps", "min_range_m",
             "cone_violations", "wall_time_s", "telemetry_sha256", "safe_entries", "fault", *CRITERIA}
    return [c for c in table[0] if c not in fixed] if table else []


def render(plan: Plan, table: list[Row], summary: dict[str, Any]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = plan.out / "report"
    out.mkdir(exist_ok=True)
    ok = np.array([r["outcome"] == "berthed" for r in table])
    crit = summary["criteria"]
    figs: list[tuple[str, str]] = []

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, q in zip(axes.flat, QUANTITIES):
        x = as_numbers(table, q)
        x = x[np.isfinite(x)]
        if x.size:
            ax.hist(x, bins=max(5, min(40, int(math.sqrt(x.size)) * 2)), color="#4477aa")
        if q in crit:
            ax.axvline(crit[q], color="#cc3311", ls="--", label="criterion")
            ax.legend(fontsize=7)
        ax.set_title(f"{q} [{UNITS[q]}]", fontsize=9)
    fig.tight_layout()
    figs.append((_save(fig, out, "histograms.png", plt), "Final errors, delta-v and closest approach"))

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (a, b) in zip(axes, (("pos_err_m", "speed_mps"), ("att_err_deg", "rate_dps"))):
        xa, xb = as_numbers(table, a), as_numbers(table, b)
        ax.scatter(xa[ok], xb[ok], s=10, color="#228833", label="berthed")
        ax.scatter(xa[~ok], xb[~ok], s=14, color="#cc3311", marker="x", label="not berthed")
        if a in crit and b in crit:
            ax.add_patch(matplotlib.patches.Rectangle((0, 0), crit[a], crit[b], fill=False, ec="k", ls="--",
                                                      label="criteria"))
        ax.set_xlabel(f"{a} [{UNITS[a]}]")
        ax.set_ylabel(f"{b} [{UNITS[b]}]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    figs.append((_save(fig, out, "final_scatter.png", plt), "Final errors against the berthing criteria box"))

    fig, ax = plt.subplots(figsize=(6, 4))
    dv = np.sort(as_numbers(table, "delta_v_mps")[np.isfinite(as_numbers(table, "delta_v_mps"))])
    if dv.size:
        ax.step(dv, np.arange(1, dv.size + 1) / dv.size, where="post")
    ax.set_xlabel("delta-v [m/s]")
    ax.set_ylabel("fraction of runs")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    figs.append((_save(fig, out, "delta_v_cdf.png", plt), "Delta-v, cumulative distribution"))

    cols = _dispersion_columns(table)
    if cols:
        ncol = 4
        nrow = math.ceil(len(cols) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(12, 2.6 * nrow), squeeze=False)
        rng = np.random.default_rng(0)  # jitter only, for legibility
        for ax, c in zip(axes.flat, cols):
            x = as_numbers(table, c)
            ax.scatter(x, ok + rng.uniform(-0.08, 0.08, ok.size), s=6, c=np.where(ok, "#228833", "#cc3311"))
            edges = np.quantile(x, np.linspace(0, 1, 6)) if x.size >= 10 else np.array([x.min(), x.max()])
            idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
            mids = [(edges[i] + edges[i + 1]) / 2 for i in range(len(edges) - 1) if np.any(idx == i)]
            rates = [ok[idx == i].mean() for i in range(len(edges) - 1) if np.any(idx == i)]
            ax.plot(mids, rates, "k.-", lw=1)
            ax.set_ylim(-0.15, 1.15)
            ax.set_title(c, fontsize=7)
            ax.tick_params(labelsize=6)
        for ax in list(axes.flat)[len(cols):]:
            ax.axis("off")
        fig.tight_layout()
        figs.append((_save(fig, out, "success_vs_parameters.png", plt),
                     "Success (1) or not (0) against each dispersed parameter; line: success rate per quintile"))

    worst = sorted((r for r in table), key=lambda r: -severity(r, crit))[:WORST]
    (out / "index.html").write_text(_page(plan, summary, figs, worst, crit), encoding="utf-8")
    return out / "index.html"


def _save(fig: Any, out: Path, name: str, plt: Any) -> str:
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return html.escape(str(x))


def _page(plan: Plan, s: dict[str, Any], figs: list[tuple[str, str]], worst: list[Row],
          crit: dict[str, float]) -> str:
    lo, hi = s["success_ci95"]
    rate = s["success_rate"]
    head = (f"<h1>Campaign {html.escape(plan.name)}</h1><p>{html.escape(plan.spec.description)}</p>"
            f"<p>Scenario <code>{html.escape(s['scenario'])}</code>, seed {s['seed']}: {s['runs']} runs, "
            f"{s['complete']} complete, {s['berthed']} berthed")
    if rate == rate:  # not NaN
        head += f" = {100 * rate:.2f} % (95 % Clopper-Pearson {100 * lo:.2f} to {100 * hi:.2f} %)"
    head += "</p>"
    pct = "".join(f"<tr><td>{q}</td>" + "".join(f"<td>{_fmt(v)}</td>" for v in s["percentiles"][q].values())
                  + "</tr>" for q in QUANTITIES)
    fails = "".join(f"<tr><td>{html.escape(k)}</td><td>{v['count']}</td><td>{_fmt(v['runs'][:20])}</td></tr>"
                    for k, v in s["failures"].items()) or "<tr><td colspan=3>none</td></tr>"
    rows = "".join(
        f"<tr><td>{r['run']}</td><td>{_fmt(r['outcome'])}</td><td>{_fmt(r['reason'])}</td>"
        + "".join(f"<td>{_fmt(r.get(k))}</td>" for k in CRITERIA)
        + f"<td><code>{html.escape(plan.reproduce(int(r['run'])))}</code></td></tr>" for r in worst)
    crit_hdr = "".join(f"<th>{k} (&le; {_fmt(crit.get(k))})</th>" for k in CRITERIA)
    pics = "".join(f"<h2>{html.escape(t)}</h2><img src='{n}' alt='{html.escape(t)}'>" for n, t in figs)
    thr = html.escape(json.dumps(s.get("throughput", {})))
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>Campaign "
        f"{html.escape(plan.name)}</title><style>body{{font-family:sans-serif;margin:2em;max-width:1250px}}"
        "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;font-size:12px}"
        "img{max-width:100%}</style></head><body>"
        f"{head}<h2>Percentiles (nearest rank, complete runs)</h2><table><tr><th>quantity</th><th>p50</th>"
        f"<th>p90</th><th>p99</th><th>max</th></tr>{pct}</table>"
        f"<h2>Failures by reason</h2><table><tr><th>reason</th><th>runs</th><th>indices</th></tr>{fails}</table>"
        f"<h2>Worst runs</h2><table><tr><th>run</th><th>outcome</th><th>reason</th>{crit_hdr}"
        f"<th>reproduce</th></tr>{rows}</table>{pics}<h2>Throughput</h2><p><code>{thr}</code></p>"
        "</body></html>\n")
