"""Run reports: an index.html that says whether the run passed, then the plots (PNG).

The page opens with the verdict and the criteria table (value, limit, pass or fail), then the key
figures rounded with units, the provenance (commit, flight binary hash, package versions, the input
copies) and the plots. Each plot is drawn only when its columns exist and are not all zero, so one report
serves attitude-only and full rendezvous runs; a plot left out says why. Long runs are decimated into
min/max envelopes per pixel column, so no excursion is lost. The columns come from the run's binary
telemetry (``telemetry.npy``, written beside the CSV; read in chunks, only the plotted columns kept) at
disk speed and in memory of 8 bytes per plotted value; the CSV is parsed only for a run directory without
it. Drawing is then the cost (about 0.5 s of CPU per figure whatever the run's length); a long run's
figures are drawn in worker processes over the cores. ``ground-sim report RUN_DIR`` re-renders a report.
"""

from __future__ import annotations

import html
import io
import json
import math
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; no display on the bench
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from ground_sim import verdict  # noqa: E402
from ground_sim.icd import MODES  # noqa: E402
from ground_sim.rundir import read_column_file  # noqa: E402
from ground_sim.timeline import HOLD_POINT_NAMES, HOLD_POINTS_M  # noqa: E402

Columns = dict[str, NDArray[np.float64]]
#: Series longer than this are drawn as min/max envelopes over this many bins (about one per pixel column).
ENVELOPE_BINS = 1600
#: Rows per parser process when a long CSV is parsed in parallel.
PARALLEL_ROWS = 100_000


def _parse(chunk: bytes) -> NDArray[np.float64]:
    return np.loadtxt(io.BytesIO(chunk), delimiter=",", ndmin=2, dtype=np.float64)


def read_csv(path: Path) -> Columns:
    with open(path, "rb") as f:
        header = f.readline().decode("ascii").strip().split(",")
        body = f.read()
    if not header or header == [""]:
        return {}
    if not body.strip():
        return {h: np.zeros(0) for h in header}
    rows = body.count(b"\n")
    workers = min(os.cpu_count() or 1, max(1, rows // PARALLEL_ROWS))
    if workers == 1:
        data = _parse(body)
    else:  # the text parser is the cost of a long run's report: split it at line ends over the cores
        cuts = [0]
        for k in range(1, workers):
            cuts.append(body.index(b"\n", len(body) * k // workers) + 1)
        cuts.append(len(body))
        chunks = [body[a:b] for a, b in zip(cuts, cuts[1:]) if b > a]
        with ProcessPoolExecutor(len(chunks)) as pool:
            data = np.vstack(list(pool.map(_parse, chunks)))
    return {h: data[:, i] for i, h in enumerate(header)}


def _wanted() -> set[str]:
    """Every column a plot or the final geometry reads (the report loads no others)."""
    cols = {c for _, names, _, _ in PLOTS for c in names} | {c for names in SIGNAL.values() for c in names}
    return cols | {"q_cl_w", "q_cl_x", "q_cl_y", "q_cl_z", "tgt_att", "nav_vx_mps", "nav_vy_mps", "nav_vz_mps",
                   "nav_x_m", "nav_y_m", "nav_z_m"}


def read_table(run_dir: Path, stem: str) -> Columns:
    """The columns of ``<stem>.npy`` (written beside the CSV by the run; read in chunks at disk speed),
    or, for a run directory without a complete one (older ground-sim, run killed mid-write), of
    ``<stem>.csv``. Only the columns the plots use are kept."""
    want = _wanted()
    cols = read_column_file(run_dir / f"{stem}.npy", wanted=sorted(want))
    csv_path = run_dir / f"{stem}.csv"
    if cols is not None:
        with open(csv_path, "rb") as f:
            header = f.readline().decode("ascii").strip().split(",")
        if [h for h in header if h in want] == list(cols):  # the same run's rows: same columns, same order
            return cols
    return {k: v for k, v in read_csv(csv_path).items() if k in want}


def envelope(t: NDArray[np.float64], y: NDArray[np.float64], bins: int = ENVELOPE_BINS
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """(bin start times, min, max) of y over equal-count bins; None when the series is short enough."""
    n = y.size
    if n <= 2 * bins:
        return None
    per = int(math.ceil(n / bins))
    m = (n // per) * per
    head_t = t[:m:per]
    yy = y[:m].reshape(-1, per)
    with np.errstate(all="ignore"):
        lo, hi = np.nanmin(yy, axis=1), np.nanmax(yy, axis=1)
    if m < n:
        head_t = np.append(head_t, t[m])
        lo = np.append(lo, np.nanmin(y[m:]))
        hi = np.append(hi, np.nanmax(y[m:]))
    return head_t, lo, hi


def _line(ax: plt.Axes, t: NDArray[np.float64], y: NDArray[np.float64], label: str, **kw: Any) -> None:
    """A time series: the line itself, or for a long run its min/max envelope (every excursion stays)."""
    env = envelope(t, y)
    if env is None:
        ax.plot(t, y, label=label, **kw)
        return
    tb, lo, hi = env
    lines = ax.plot(tb, hi, lw=0.6, label=f"{label} (min/max per bin)", **kw)
    ax.fill_between(tb, lo, hi, step="post", color=lines[0].get_color(), alpha=0.5, lw=0)
    ax.plot(tb, lo, lw=0.6, color=lines[0].get_color(), **{k: v for k, v in kw.items() if k == "drawstyle"})


def _has(c: Columns, *names: str) -> bool:
    return all(n in c and c[n].size > 0 for n in names)


def _plot_attitude_error(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["t_s"], np.maximum(c["att_err_deg"], 1e-6), "pointing / attitude error")
    ax.set_yscale("log")
    ax.set_ylabel("error [deg]")
    ax.set_title("Attitude error")


def _plot_rates(c: Columns, ax: plt.Axes) -> None:
    for a in "xyz":
        _line(ax, c["t_s"], np.degrees(c[f"w_{a}_rps"]), f"ω{a}")  # plain text: mathtext parsing costs more than the plot
    ax.set_ylabel("rate c/l, body [deg/s]")
    ax.set_title("Chaser angular rate")


def _plot_torque(c: Columns, ax: plt.Axes) -> None:
    for a in "xyz":
        _line(ax, c["t_s"], c[f"torque_cmd_{a}_nm"], f"N{a}")
    ax.set_ylabel("commanded torque [N m]")
    ax.set_title("Commanded torque (flight telemetry)")


def _plot_duty(c: Columns, ax: plt.Axes) -> None:
    period = float(np.median(np.diff(c["t_s"]))) if c["t_s"].size > 1 else 1.0
    duty = np.array([c[f"t_on_{j}_s"] for j in range(16)]) / period
    if duty.shape[1] > 2 * ENVELOPE_BINS:  # the largest duty per bin: no firing disappears
        per = int(math.ceil(duty.shape[1] / ENVELOPE_BINS))
        pad = (-duty.shape[1]) % per
        duty = np.pad(duty, ((0, 0), (0, pad))).reshape(16, -1, per).max(axis=2)
    im = ax.imshow(duty, aspect="auto", interpolation="nearest", origin="lower", vmin=0.0, vmax=1.0,
                   extent=(float(c["t_s"][0]), float(c["t_s"][-1]) + period, -0.5, 15.5), cmap="viridis")
    plt.colorbar(im, ax=ax, label="duty cycle")
    ax.set_ylabel("thruster")
    ax.set_title("Thruster duty cycles" + (" (largest per bin)" if c["t_s"].size > 2 * ENVELOPE_BINS else ""))


def _plot_range(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["t_s"], np.maximum(c["range_m"], 1e-3), "range")
    ax.set_yscale("log")
    ax.set_ylabel("range [m]")
    ax.set_title("Range")


def _plot_dv(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["t_s"], c["dv_cum_mps"], "cumulative")
    ax.set_ylabel("delta-v [m/s]")
    ax.set_title("Cumulative delta-v (integral of thrust acceleration)")


CONE_HALF_ANGLE_DEG = 25.0


def _plot_trajectory(c: Columns, ax: plt.Axes, second: str) -> None:
    """LVLH projection x-`second` of the true trajectory, hold points within its extent, the approach cone."""
    x, y = c["rho_x_m"], c[f"rho_{second}_m"]
    step = max(1, x.size // 20_000)  # a smooth path: a point every few cycles is indistinguishable
    ax.plot(np.append(x[::step], x[-1]), np.append(y[::step], y[-1]), lw=1.2, label="chaser (truth)")
    if _has(c, "nav_x_m", f"nav_{second}_m"):
        ok = np.isfinite(c["nav_x_m"])
        ax.plot(c["nav_x_m"][ok][::step], c[f"nav_{second}_m"][ok][::step], lw=0.6, alpha=0.7,
                label="flight estimate")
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
    _line(ax, c["t_s"], rr, "range rate")
    ax.set_ylabel("range rate [m/s]")
    ax.set_title("Range rate")


def _plot_sdre_iter(c: Columns, ax: plt.Axes) -> None:
    it = np.where(c["sdre_iter"] >= 0, c["sdre_iter"], np.nan)
    env = envelope(c["t_s"], it)
    if env is None:
        ax.plot(c["t_s"], it, ".", ms=2, label="Newton-Kleinman iterations")
    else:
        _line(ax, c["t_s"], it, "Newton-Kleinman iterations")
    ax.set_ylabel("iterations / cycle")
    ax.set_title("SDRE solver iterations (flight status)")


def _plot_mode(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["t_s"], c["mode"], "mode", drawstyle="steps-post")
    ax.set_yticks(list(MODES.values()), list(MODES))
    ax.set_title("GNC mode (flight status)")


def _plot_attitude_reference(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["t_s"], c["att_ref"], "attitude reference", drawstyle="steps-post")
    if "tgt_att" in c:
        _line(ax, c["t_s"], c["tgt_att"] + 0.1, "target-attitude estimate (+0.1)", drawstyle="steps-post", alpha=0.6)
    ax.set_yticks(range(4), ["POINTING / INVALID", "PROFILE / UPDATED", "RELATIVE / PREDICT", "REJECTED"])
    ax.set_title("Attitude reference and target-attitude estimate (flight status)")


def _plot_cycle_time(c: Columns, ax: plt.Axes) -> None:
    _line(ax, c["cycle"], c["cycle_time_us"], "GNC cycle", marker=".", ms=2, ls="none")
    ax.set_xlabel("cycle")
    ax.set_ylabel("cycle time [us]")
    ax.set_title("Flight GNC cycle time (measured by the flight process)")


def _plot_nav_error(c: Columns, ax: plt.Axes, quantity: str) -> None:
    """Navigation error (estimate - truth) per axis against the flight's own +-3 sigma."""
    if quantity == "pos":
        est, tru, sig, unit = ("nav_x_m", "nav_y_m", "nav_z_m"), ("rho_x_m", "rho_y_m", "rho_z_m"), "nav_sig_pos_m", "m"
    else:
        est, tru, sig, unit = (("nav_vx_mps", "nav_vy_mps", "nav_vz_mps"), ("v_x_mps", "v_y_mps", "v_z_mps"),
                               "nav_sig_vel_mps", "m/s")
    t = c["t_s"]
    for axis, e, r in zip("xyz", est, tru):
        _line(ax, t, c[e] - c[r], f"{axis} error")
    three = 3.0 * c[sig]
    _line(ax, t, three, "+3σ (flight estimate)", color="k", ls="--")
    _line(ax, t, -three, "-3σ", color="k", ls="--")
    ax.set_ylabel(f"estimate - truth [{unit}]")
    ax.set_yscale("symlog", linthresh=1e-3 if unit == "m" else 1e-5)
    ax.set_title(f"Navigation {'position' if quantity == 'pos' else 'velocity'} error against its ±3σ (LVLH axes)")


def _outline(ax: plt.Axes, corners_body: NDArray[np.float64], r_l: NDArray[np.float64], dcm_lb: NDArray[np.float64],
             k: int, **kw: Any) -> None:
    pts = (dcm_lb @ corners_body.T).T + r_l
    ax.fill(pts[:, 0], pts[:, k], **kw)


def _plot_final_geometry(c: Columns, ax: plt.Axes, vehicle: dict[str, Any], second: str) -> None:
    """The chaser and the target drawn to scale at the last telemetry row (x-`second` plane of the LVLH)."""
    from ground_sim import quaternion as quat

    k = 1 if second == "y" else 2
    ch, tg = vehicle["chaser"], vehicle["target"]
    half_l, rad = 0.5 * float(ch["length_m"]), float(ch["radius_m"])
    # Outline of the chaser cylinder (axis = body x) in the plane spanned by body x and the plane's axis.
    box = np.array([[-half_l, -rad, -rad], [half_l, -rad, -rad], [half_l, rad, rad], [-half_l, rad, rad]])
    box[:, 2 if k == 1 else 1] = 0.0
    q = np.array([c["q_cl_w"][-1], c["q_cl_x"][-1], c["q_cl_y"][-1], c["q_cl_z"][-1]])
    r = np.array([c["rho_x_m"][-1], c["rho_y_m"][-1], c["rho_z_m"][-1]])
    dcm_lc = quat.dcm(q).T  # quat.dcm maps LVLH -> body
    _outline(ax, box, r, dcm_lc, k, fill=False, ec="tab:blue", lw=1.5, label="chaser (end of run)")
    port_c = r + dcm_lc @ np.asarray(ch["docking_port_m"], dtype=float)
    tl = float(tg["length_m"])
    tbox = np.array([[-tl / 2, -tl / 2, -tl / 2], [tl / 2, -tl / 2, -tl / 2], [tl / 2, tl / 2, tl / 2],
                     [-tl / 2, tl / 2, tl / 2]])
    tbox[:, 2 if k == 1 else 1] = 0.0
    _outline(ax, tbox, np.zeros(3), np.eye(3), k, fill=False, ec="tab:red", lw=1.5,
             label="target (size from the camera model; LVLH-aligned)")
    port_t = np.asarray(tg["docking_port_m"], dtype=float)
    ax.plot(port_c[0], port_c[k], "b.", ms=8, label="chaser port")
    ax.plot(port_t[0], port_t[k], "r.", ms=8, label="target port")
    x, y = c["rho_x_m"], c[f"rho_{second}_m"]
    span = max(2.0 * tl, 2.0 * float(np.hypot(r[0], r[k])), 4.0 * rad)
    near = np.hypot(x, y) <= span
    ax.plot(x[near], y[near], lw=0.8, color="0.5", label="chaser path")
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.set_aspect("equal")
    ax.set_xlabel("x = V-bar [m]")
    ax.set_ylabel(f"{second} = {'-H' if second == 'y' else 'R-bar'} [m]")
    ax.set_title(f"Chaser and target at the end (t = {c['t_s'][-1]:.1f} s), x-{second} plane")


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
    ("nav_position_error.png", ("t_s", "nav_x_m", "nav_y_m", "nav_z_m", "rho_x_m", "nav_sig_pos_m"),
     lambda c, ax: _plot_nav_error(c, ax, "pos"), "telemetry"),
    ("nav_velocity_error.png", ("t_s", "nav_vx_mps", "nav_vy_mps", "nav_vz_mps", "v_x_mps", "nav_sig_vel_mps"),
     lambda c, ax: _plot_nav_error(c, ax, "vel"), "telemetry"),
    ("cycle_time.png", ("cycle", "cycle_time_us"), _plot_cycle_time, "timing"),
]
#: Columns that must not be all zero (or all NaN) for a plot to say anything.
SIGNAL = {"cycle_time.png": ("cycle_time_us",), "torque.png": ("torque_cmd_x_nm", "torque_cmd_y_nm", "torque_cmd_z_nm"),
          "nav_position_error.png": ("nav_x_m",), "nav_velocity_error.png": ("nav_vx_mps",),
          "sdre_iterations.png": ("sdre_iter",)}


def _meaningful(c: Columns, name: str) -> bool:
    for col in SIGNAL.get(name, ()):
        x = c[col]
        if name == "sdre_iterations.png":
            return bool(np.any(x > 0))
        if not np.any(np.isfinite(x) & (x != 0.0)):
            return False
    return True


def _figure(name: str, fn: Callable[[Columns, plt.Axes], None], c: Columns, out: Path, square: bool = False) -> None:
    fig, ax = plt.subplots(figsize=(6, 6) if square else (8, 3.6), dpi=100)
    fn(c, ax)
    if ax.get_xlabel() == "":
        ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / name)
    plt.close(fig)


#: The figures of one render, set before the worker processes fork (they inherit it; lambdas need not pickle).
_JOBS: list[tuple[str, Callable[[Columns, plt.Axes], None], Columns, Path, bool]] = []
#: Below this many rows the figures are drawn in this process: forking costs more than it saves.
PARALLEL_FIGURE_ROWS = 20_000


def _draw_job(i: int) -> None:
    name, fn, c, out, square = _JOBS[i]
    _figure(name, fn, c, out, square)


def _draw_all(jobs: list[tuple[str, Callable[[Columns, plt.Axes], None], Columns, Path, bool]], rows: int) -> None:
    """Draw every figure; for a long run in worker processes over the cores (drawing, mostly text
    layout, is the report's cost once the columns load from the binary telemetry)."""
    import multiprocessing
    import threading

    workers = min(os.cpu_count() or 1, len(jobs), 4)
    # fork only a single-threaded process: a lock held by another thread at the fork would hang a worker
    if (workers < 2 or rows < PARALLEL_FIGURE_ROWS or threading.active_count() > 1
            or "fork" not in multiprocessing.get_all_start_methods()):
        for job in jobs:
            _figure(*job)
        return
    _JOBS[:] = jobs
    try:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            list(pool.map(_draw_job, range(len(jobs))))
    finally:
        _JOBS.clear()


def _load_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _vehicle(run_dir: Path) -> dict[str, Any] | None:
    import yaml

    try:
        doc = yaml.safe_load((run_dir / "vehicle.yaml").read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return None
    return doc if isinstance(doc, dict) and "chaser" in doc and "target" in doc else None


def _e(x: Any) -> str:
    return html.escape(str(x))


def _num(x: Any, unit: str = "", digits: int = 3) -> str:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return _e(x)
    if isinstance(x, int):
        text = f"{x:,}".replace(",", "\u202f")
    elif x != 0.0 and (abs(x) >= 1e6 or abs(x) < 10 ** -digits):
        text = f"{x:.{digits}g}"
    else:
        text = f"{x:.{digits}f}"
    return _e(f"{text} {unit}".strip())


def _criteria_html(summary: dict[str, Any]) -> str:
    rows = verdict.criteria(summary)
    if not rows:
        return "<p>No success criteria in this summary (written by an older ground-sim).</p>"
    body = "".join(
        f"<tr class='{'pass' if c.ok else 'fail'}'><td>{_e(c.name)}</td><td>{_e(c.text())}</td>"
        f"<td>&le; {_e(c.text(c.limit))}</td><td class='mark'>{verdict.PASS if c.ok else verdict.FAIL}</td></tr>"
        for c in rows)
    return ("<table class='criteria'><thead><tr><th>criterion</th><th>value</th><th>limit</th><th></th></tr>"
            f"</thead><tbody>{body}</tbody></table>")


def _figures_html(summary: dict[str, Any]) -> str:
    final = summary.get("frames") or {}
    gnc = summary.get("gnc") or {}
    rows = [
        ("mode", _e(summary.get("mode")), ""),
        ("cycles", _num(summary.get("cycles")), f"simulated {_num(summary.get('sim_time_s'), 's', 1)}, "
                                                  f"wall {_num(summary.get('wall_time_s'), 's', 1)}"),
        ("delta-v", _num(summary.get("delta_v_mps"), "m/s", 4), "integral of the thrust acceleration"),
        ("minimum range", _num(summary.get("min_range_m"), "m", 3), "chaser to target centre of mass"),
        ("frames", f"{_num(final.get('tx'))} sent, {_num(final.get('rx'))} received", ""),
        ("rejected by the ground", _e(", ".join(f"{k} {v}" for k, v in (final.get("rejected") or {}).items())), ""),
        ("rejected by the flight", _e(", ".join(f"{k} {v}" for k, v in (final.get("flight_rejected") or {}).items())),
         ""),
        ("GNC cycle time", f"p50 {_num(gnc.get('cycle_us_p50'), 'µs', 1)}, p99 {_num(gnc.get('cycle_us_p99'), 'µs', 1)}",
         _e(summary.get("gnc_cycle_time_source", ""))),
        ("SDRE iterations", f"mean {_num(gnc.get('sdre_iter_mean'), '', 2)}, max {_num(gnc.get('sdre_iter_max'))}", ""),
        ("deadline misses", _num(summary.get("deadline_misses")), ""),
        ("telemetry SHA-256", f"<code>{_e(summary.get('telemetry_sha256', ''))}</code>", "fingerprint of telemetry.csv"),
    ]
    body = "".join(f"<tr><th>{_e(k)}</th><td>{v}</td><td class='note'>{n}</td></tr>" for k, v, n in rows)
    return f"<table>{body}</table>"


def _delta_v_html(summary: dict[str, Any]) -> str:
    """Δv delivered (the truth's impulses) and commanded (F t_on / m), per use and per flight mode."""
    dv = summary.get("delta_v")
    if not isinstance(dv, dict):
        return "<p>No Δv breakdown in this summary (written by an older ground-sim).</p>"

    def row(name: str, b: dict[str, Any]) -> str:
        cells = [_num(b.get(f"{way}{use}_mps"), "m/s", 4) for way in ("delivered", "commanded")
                 for use in ("", "_translation", "_attitude")]
        return f"<tr><th>{_e(name)}</th>" + "".join(f"<td>{c}</td>" for c in cells) + f"<td>{_num(b.get('firings'))}</td></tr>"

    head = ("<tr><th></th><th colspan='3'>delivered</th><th colspan='3'>commanded</th><th></th></tr>"
            "<tr><th>mode</th>" + "<th>total</th><th>translation</th><th>attitude</th>" * 2 + "<th>firings</th></tr>")
    body = row("all", dv) + "".join(row(m, b) for m, b in (dv.get("by_mode") or {}).items())
    note = ("<p class='note'>Delivered: the truth's Σ∫|F|dt/m (short non-ideal pulses count with their "
            "efficiency η). Commanded: thrust × the flight's commanded on-time / mass. Translation and attitude: "
            "each thruster's on-time split by the allocation's force and torque duties of the commanded wrench. "
            "Firings: thruster-periods commanded on.</p>")
    return f"<table class='criteria'><thead>{head}</thead><tbody>{body}</tbody></table>{note}"


def _provenance_html(run_dir: Path) -> str:
    p = _load_json(run_dir / "provenance.json")
    if not p:
        return "<p>No provenance.json in this run directory (written by an older ground-sim).</p>"
    dirty = {True: "yes (uncommitted changes)", False: "no", None: "unknown"}[p.get("git_dirty")]
    pk = ", ".join(f"{k} {v}" for k, v in (p.get("packages") or {}).items() if v)
    copies = [n for n in ("scenario.yaml", "scenario.effective.yaml", "vehicle.yaml", "can.log")
              if (run_dir / n).exists()]
    links = " ".join(f"<a href='../{n}'>{n}</a>" for n in copies)
    rows = [("git commit", f"<code>{_e(p.get('git_commit') or 'unknown')}</code>"), ("uncommitted changes", _e(dirty)),
            ("flight binary", f"<code>{_e(p.get('flight_binary'))}</code>"),
            ("its SHA-256", f"<code>{_e(p.get('flight_binary_sha256') or 'unreadable')}</code>"),
            ("Python", _e(p.get("python"))), ("packages", _e(pk)),
            ("command", f"<code>{_e(' '.join(p.get('command') or []))}</code>"), ("inputs as run", links)]
    return "<table>" + "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows) + "</table>"


STYLE = ("body{font-family:sans-serif;margin:2em;max-width:70em}td,th{text-align:left;padding:2px 8px;"
         "vertical-align:top}img{max-width:100%}.pass .mark{color:#080}.fail .mark{color:#c00}"
         ".criteria td,.criteria th{border-bottom:1px solid #ccc}.mark{font-weight:bold;font-size:120%}"
         ".note{color:#555}.verdict{font-size:130%}.ok{color:#080}.bad{color:#c00}figure{margin:1em 0}")


def render(run_dir: Path) -> Path:
    """Render ``run_dir/report/``; returns the path of index.html."""
    run_dir = Path(run_dir)
    out = run_dir / "report"
    out.mkdir(exist_ok=True)
    sources: dict[str, Columns] = {"telemetry": read_table(run_dir, "telemetry")}
    sources["timing"] = read_table(run_dir, "timing") if (run_dir / "timing.csv").exists() else {}
    summary = _load_json(run_dir / "summary.json") or {"outcome": "(run not finished)"}
    for stale in [p[0] for p in PLOTS] + ["final_geometry_xz.png", "final_geometry_xy.png"]:
        (out / stale).unlink(missing_ok=True)  # the report's own files: a re-render must not show old plots
    made: list[tuple[str, str]] = []
    notes: list[str] = []
    tel = sources["telemetry"]
    vehicle = _vehicle(run_dir)
    jobs: list[tuple[str, Callable[[Columns, plt.Axes], None], Columns, Path, bool]] = []
    if vehicle is not None and _has(tel, "rho_x_m", "q_cl_w"):
        for second in ("z", "y"):
            name = f"final_geometry_x{second}.png"
            jobs.append((name, lambda c, ax, s=second: _plot_final_geometry(c, ax, vehicle, s), tel, out, True))
            made.append((name, f"Chaser and target outlines at the end of the run, x-{second} plane"))
    for name, cols, fn, src in PLOTS:
        c = sources[src]
        if not _has(c, *cols):
            continue
        if not _meaningful(c, name):
            if name == "cycle_time.png":
                notes.append("Flight GNC cycle time: not plotted, all zero. In SIL the flight core has no clock "
                             "of its own (it reports 0); the summary's GNC cycle time is the wall time of the "
                             "in-process call instead.")
            else:
                notes.append(f"{name.removesuffix('.png').replace('_', ' ')}: not plotted, no data (all zero or absent).")
            continue
        jobs.append((name, fn, c, out, False))
        made.append((name, name.removesuffix(".png").replace("_", " ")))
    _draw_all(jobs, max((v.size for v in tel.values()), default=0))
    outcome = str(summary.get("outcome"))
    good = outcome in ("berthed", "completed")
    title = f"{summary.get('scenario', run_dir.name)}: {outcome}"
    reason = f" ({summary['reason']})" if summary.get("reason") else ""
    imgs = "".join(f'<figure><img src="{_e(n)}" alt="{_e(cap)}"><figcaption>{_e(cap)}</figcaption></figure>'
                   for n, cap in made)
    note_html = "".join(f"<p class='note'>{_e(n)}</p>" for n in notes)
    page = (f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{_e(title)}</title>"
            f"<style>{STYLE}</style></head><body>"
            f"<h1>{_e(summary.get('scenario', run_dir.name))}</h1>"
            f"<p class='verdict'>Outcome: <b class='{'ok' if good else 'bad'}'>{_e(outcome)}</b>{_e(reason)}</p>"
            f"<h2>Success criteria</h2>{_criteria_html(summary)}"
            f"<h2>Key figures</h2>{_figures_html(summary)}"
            f"<h2>Δv delivered and commanded</h2>{_delta_v_html(summary)}"
            f"<h2>Provenance</h2>{_provenance_html(run_dir)}"
            f"<h2>Plots</h2>{note_html}{imgs}"
            f"<p class='note'>Raw data: <a href='../summary.json'>summary.json</a>, "
            f"<a href='../telemetry.csv'>telemetry.csv</a></p></body></html>\n")
    index = out / "index.html"
    index.write_text(page, encoding="utf-8")
    return index
