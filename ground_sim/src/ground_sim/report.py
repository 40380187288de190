"""Run reports: PNG plots and an index.html from a run directory.

Reads ``telemetry.csv`` (and ``timing.csv`` when present) and draws each plot
whose columns exist, so one report serves attitude-only and full rendezvous
runs. ``ground-sim report RUN_DIR`` re-renders a report.
"""

from __future__ import annotations

import html
import json
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on the bench
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from ground_sim.icd import MODES  # noqa: E402
from ground_sim.timeline import HOLD_POINT_NAMES, HOLD_POINTS_M  # noqa: E402

Columns = dict[str, NDArray[np.float64]]


def read_csv(path: Path) -> Columns:
    with open(path, encoding="ascii") as f:
        header = f.readline().strip().split(",")
    if not header or header == [""]:
        return {}
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return {h: np.zeros(0) for h in header}
    return {h: data[:, i] for i, h in enumerate(header)}


def _has(c: Columns, *names: str) -> bool:
    return all(n in c and c[n].size > 0 for n in names)


def _plot_attitude_error(c: Columns, ax: plt.Axes) -> None:
    ax.semilogy(c["t_s"], np.maximum(c["att_err_deg"], 1e-6), label="pointing / attitude error")
    ax.set_ylabel("error [deg]")
    ax.set_title("Attitude error")


def _plot_rates(c: Columns, ax: plt.Axes) -> None:
    for a in "xyz":
        ax.plot(c["t_s"], np.degrees(c[f"w_{a}_rps"]), label=f"$\\omega_{a}$")
    ax.set_ylabel("rate c/l, body [deg/s]")
    ax.set_title("Chaser angular rate")


def _plot_torque(c: Columns, ax: plt.Axes) -> None:
    for a in "xyz":
        ax.plot(c["t_s"], c[f"torque_cmd_{a}_nm"], label=f"$N_{a}$")
    ax.set_ylabel("commanded torque [N m]")
    ax.set_title("Commanded torque (flight telemetry)")


def _plot_duty(c: Columns, ax: plt.Axes) -> None:
    period = float(np.median(np.diff(c["t_s"]))) if c["t_s"].size > 1 else 1.0
    duty = np.array([c[f"t_on_{j}_s"] for j in range(16)]) / period
    im = ax.imshow(duty, aspect="auto", interpolation="nearest", origin="lower", vmin=0.0, vmax=1.0,
                   extent=(float(c["t_s"][0]), float(c["t_s"][-1]) + period, -0.5, 15.5), cmap="viridis")
    plt.colorbar(im, ax=ax, label="duty cycle")
    ax.set_ylabel("thruster")
    ax.set_title("Thruster duty cycles")


def _plot_range(c: Columns, ax: plt.Axes) -> None:
    ax.semilogy(c["t_s"], np.maximum(c["range_m"], 1e-3), label="range")
    ax.set_ylabel("range [m]")
    ax.set_title("Range")


def _plot_dv(c: Columns, ax: plt.Axes) -> None:
    ax.plot(c["t_s"], c["dv_cum_mps"], label="cumulative")
    ax.set_ylabel("delta-v [m/s]")
    ax.set_title("Cumulative delta-v (integral of thrust acceleration)")


CONE_HALF_ANGLE_DEG = 25.0


def _plot_trajectory(c: Columns, ax: plt.Axes, second: str) -> None:
    """LVLH projection x-`second` of the true trajectory, hold points within its extent, the approach cone."""
    x, y = c["rho_x_m"], c[f"rho_{second}_m"]
    ax.plot(x, y, lw=1.2, label="chaser (truth)")
    if _has(c, "nav_x_m", f"nav_{second}_m"):
        ok = np.isfinite(c["nav_x_m"])
        ax.plot(c["nav_x_m"][ok], c[f"nav_{second}_m"][ok], lw=0.6, alpha=0.7, label="flight estimate")
    ax.plot(x[:1], y[:1], "go", ms=5, label="start")
    ax.plot(x[-1:], y[-1:], "rs", ms=5, label="end")
    span = max(float(np.max(np.abs(x))), float(np.max(np.abs(y))), 1.0) * 1.15
    k = 1 if second == "y" else 2
    for name, hp in zip(HOLD_POINT_NAMES, HOLD_POINTS_M):
        if abs(hp[0]) <= span and abs(hp[k]) <= span:
            ax.plot(hp[0], hp[k], "k^", ms=6)
            ax.annotate(name, (hp[0], hp[k]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    t = np.tan(np.radians(CONE_HALF_ANGLE_DEG))
    ax.plot([-span, 0.0, -span], [span * t, 0.0, -span * t], "r--", lw=0.8, label="25° approach cone")
    ax.set_xlabel("x = V-bar [m]")
    ax.set_ylabel(f"{second} = {'-H' if second == 'y' else 'R-bar'} [m]")
    ax.set_title(f"LVLH trajectory, x-{second} projection")
    ax.set_aspect("equal", adjustable="datalim")


def _plot_range_rate(c: Columns, ax: plt.Axes) -> None:
    rr = (c["rho_x_m"] * c["v_x_mps"] + c["rho_y_m"] * c["v_y_mps"] + c["rho_z_m"] * c["v_z_mps"]) \
        / np.maximum(c["range_m"], 1e-9)
    ax.plot(c["t_s"], rr, label="range rate")
    ax.set_ylabel("range rate [m/s]")
    ax.set_title("Range rate")


def _plot_sdre_iter(c: Columns, ax: plt.Axes) -> None:
    it = np.where(c["sdre_iter"] >= 0, c["sdre_iter"], np.nan)
    ax.plot(c["t_s"], it, ".", ms=2, label="Newton-Kleinman iterations")
    ax.set_ylabel("iterations / cycle")
    ax.set_title("SDRE solver iterations (flight status)")


def _plot_mode(c: Columns, ax: plt.Axes) -> None:
    ax.step(c["t_s"], c["mode"], where="post", label="mode")
    ax.set_yticks(list(MODES.values()), list(MODES))
    ax.set_title("GNC mode (flight status)")


def _plot_attitude_reference(c: Columns, ax: plt.Axes) -> None:
    ax.step(c["t_s"], c["att_ref"], where="post", label="attitude reference")
    if "tgt_att" in c:
        ax.step(c["t_s"], c["tgt_att"] + 0.1, where="post", label="target-attitude estimate (+0.1)", alpha=0.6)
    ax.set_yticks(range(4), ["POINTING / INVALID", "PROFILE / UPDATED", "RELATIVE / PREDICT", "REJECTED"])
    ax.set_title("[B21] 6.2 attitude reference and WAC target estimate (flight status)")


def _plot_cycle_time(c: Columns, ax: plt.Axes) -> None:
    ax.plot(c["cycle"], c["cycle_time_us"], ".", ms=2, label="GNC cycle")
    ax.set_xlabel("cycle")
    ax.set_ylabel("cycle time [us]")
    ax.set_title("Flight GNC cycle time")


PLOTS: list[tuple[str, tuple[str, ...], Callable[[Columns, plt.Axes], None], str]] = [
    ("trajectory_xz.png", ("rho_x_m", "rho_z_m"), lambda c, ax: _plot_trajectory(c, ax, "z"), "telemetry"),
    ("trajectory_xy.png", ("rho_x_m", "rho_y_m"), lambda c, ax: _plot_trajectory(c, ax, "y"), "telemetry"),
    ("mode.png", ("t_s", "mode"), _plot_mode, "telemetry"),
    ("attitude_error.png", ("t_s", "att_err_deg"), _plot_attitude_error, "telemetry"),
    ("attitude_reference.png", ("t_s", "att_ref"), _plot_attitude_reference, "telemetry"),
    ("rates.png", ("t_s", "w_x_rps", "w_y_rps", "w_z_rps"), _plot_rates, "telemetry"),
    ("torque.png", ("t_s", "torque_cmd_x_nm", "torque_cmd_y_nm", "torque_cmd_z_nm"), _plot_torque, "telemetry"),
    ("thruster_duty.png", ("t_s",) + tuple(f"t_on_{j}_s" for j in range(16)), _plot_duty, "telemetry"),
    ("range.png", ("t_s", "range_m"), _plot_range, "telemetry"),
    ("range_rate.png", ("t_s", "range_m", "v_x_mps", "v_y_mps", "v_z_mps"), _plot_range_rate, "telemetry"),
    ("sdre_iterations.png", ("t_s", "sdre_iter"), _plot_sdre_iter, "telemetry"),
    ("delta_v.png", ("t_s", "dv_cum_mps"), _plot_dv, "telemetry"),
    ("cycle_time.png", ("cycle", "cycle_time_us"), _plot_cycle_time, "timing"),
]


def render(run_dir: Path) -> Path:
    """Render ``run_dir/report/``; returns the path of index.html."""
    run_dir = Path(run_dir)
    out = run_dir / "report"
    out.mkdir(exist_ok=True)
    sources: dict[str, Columns] = {"telemetry": read_csv(run_dir / "telemetry.csv")}
    timing = run_dir / "timing.csv"
    sources["timing"] = read_csv(timing) if timing.exists() else {}
    made: list[str] = []
    for name, cols, fn, src in PLOTS:
        c = sources[src]
        if not _has(c, *cols):
            continue
        fig, ax = plt.subplots(figsize=(8, 3.6), dpi=100)
        fn(c, ax)
        if ax.get_xlabel() == "":
            ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        fig.savefig(out / name)
        plt.close(fig)
        made.append(name)
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {"outcome": "(run not finished)"}
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td><code>{html.escape(json.dumps(v))}</code></td></tr>"
                   for k, v in summary.items())
    imgs = "".join(f'<figure><img src="{n}" alt="{n}"><figcaption>{n}</figcaption></figure>' for n in made)
    title = html.escape(f"{summary.get('scenario', run_dir.name)}: {summary.get('outcome')}")
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
            "<style>body{font-family:sans-serif;margin:2em}td,th{text-align:left;padding:2px 8px;"
            "vertical-align:top}img{max-width:100%}</style></head>"
            f"<body><h1>{title}</h1><table>{rows}</table>{imgs}</body></html>\n")
    index = out / "index.html"
    index.write_text(page, encoding="utf-8")
    return index
