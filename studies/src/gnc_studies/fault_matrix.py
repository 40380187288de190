"""The fault matrix: every fault type of the scenario ``faults:`` section in each phase of the approach,
one seeded SIL run each, judged from the truth (docs/validation.md, "Fault matrix").

Why: single-fault tolerance is a property of the whole loop (injection on the ground's side of the link,
the flight's FDIR and collision avoidance manoeuvre, the truth judge); each row is one short run cut from
a packaged scenario so that the whole matrix fits in about half an hour on one core.

Phases (start state, fault time t_f, run length):

* ``far_hold``: HP0 (50.9 km, ISL) from ``heracles_full``; t_f = 600 s, 1 800 s in all.
* ``transfer``: HP2 (2.2 km, NAC) -> HP3 (100 m): ``heracles_full``'s start moved to HP2 with the target
  at the phase of its planned HP2 departure (t = 60 h), ground GO at 600, 1 200 and 1 800 s (the
  navigation is ready for the second: the leg departs at 1 200 s); t_f = 1 500 s (5 min into the leg), the
  run cut 20 min later (TRANSFER_S: the whole 8 h leg per row would take the matrix's whole budget; the
  leg's arrival at HP3 is judged on the nominal leg, docs/fdir.md §4).
* ``glideslope``: HP3 hold, GO at 300 s (``final_approach``); t_f = 900 s, 1 800 s in all (the first
  half hour of the glideslope's five hours, near 100 m).
* ``final``: the SDRE final approach from 12 m (``final_approach_short``, under 10 m from ~100 s);
  t_f = 100 s, 900 s in all (nominal contact at 564 s).
* ``docking``: the same run with t_f = 250 s, at 3.8 m, inside the docking camera's 5 m: its relative
  sensor is the docking camera (``dcam``), whose outage falls back on the WAC.

Faults (one per row, from t_f to the end unless a window is given): ``frame_loss`` 10 % of every frame,
both directions; ``frame_delay`` sensor frames 2 cycles for 60 s; ``frame_corrupt`` 5 % of every frame,
one bit; ``sensor_outage`` of the phase's relative sensor for 60 s; ``sensor_bias`` of it, 2 % of the range
across the line of sight (its quoted range noise); ``thruster_stuck_on`` of thruster 4 (+x body, toward the
target when pointing at it), ``thruster_stuck_off`` of thruster 0 (-x, braking), ``thruster_degraded`` of
thruster 0 at 30 %; ``tick_stop`` 30 s; ``flight_restart`` at t_f. ``ground_restart`` is refused at load
(the simulator cannot restart itself and keep its truth): its row says so.

``--acceptance`` runs the acceptance set instead (each run to its end, judged against the berthing
criteria): the final approach from 12 m with a stuck-off thruster (0: -x, 4: +x, 9 and 13: lateral), a
thruster at 30 % (4, 9), 10 % loss of every frame in both directions, a stuck-on thruster (4, toward the
target), and a 60 s WAC outage at 10 m answered by the collision avoidance manoeuvre, the hold at 100 m,
and the ground's HOLD, GO (back to HP3) and GO (the glideslope again) from the run's command schedule.

Run:  .venv/bin/gnc-studies fault-matrix --out DIR [--phases final,...] [--faults frame_loss,...]
      .venv/bin/gnc-studies fault-matrix --acceptance --out DIR [--only stuck_off_0,...]
Writes DIR/fault_matrix.json, DIR/fault_matrix.md (the table docs/validation.md quotes) and the run
directories DIR/runs/<phase>-<fault>/ (``--acceptance``: DIR/acceptance.json, DIR/acceptance.md).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ground_sim import scenario as scn
from ground_sim.faults import FAULT_TYPES
from ground_sim.icd import MODES, REASONS, name_of

PERIOD_S = 0.5
HOUR = 3600.0
TRANSFER_S = 2700.0                   # the 8 h leg departs at 1 200 s (the second GO); cut 20 min after the fault
HP2_M = [-900.3, -1909.7, 477.7]
HP2_DEPART_H = 60.0                   # the planned HP2 departure after the heracles_full epoch
NRHO_PERIOD_S = 1.5091496 / 2.661699e-6   # period [TU] / n [rad/s]
MOON_N_RPS = 2.661699e-6              # the Moon's mean motion (the CR3BP time unit)
STUCK_ON, STUCK_OFF = 4, 0


@dataclass(frozen=True)
class Phase:
    name: str
    base: str
    fault_s: float
    duration_s: float
    sensor: str          # the relative sensor active in this phase
    range_m: float       # the range at the fault, for the bias


PHASES: dict[str, Phase] = {p.name: p for p in (
    Phase("far_hold", "heracles_full", 600.0, 1800.0, "isl", 50_930.0),
    Phase("transfer", "heracles_full", 1500.0, TRANSFER_S, "nac", 2_100.0),
    Phase("glideslope", "final_approach", 900.0, 1800.0, "wac", 100.0),
    Phase("final", "final_approach_short", 100.0, 900.0, "wac", 10.0),
    # Inside the docking camera's 5 m (from ~160 s): its own outage and bias, and every other fault there.
    Phase("docking", "final_approach_short", 250.0, 900.0, "dcam", 3.8),
)}


def fault_entry(kind: str, ph: Phase) -> dict[str, Any]:
    t = ph.fault_s
    if kind == "frame_loss":
        return {"type": kind, "frames": "all", "probability": 0.1, "start_s": t}
    if kind == "frame_delay":
        return {"type": kind, "frames": "sensors", "cycles": 2, "start_s": t, "end_s": t + 60.0}
    if kind == "frame_corrupt":
        return {"type": kind, "frames": "all", "probability": 0.05, "bits": 1, "start_s": t}
    if kind == "sensor_outage":
        return {"type": kind, "sensor": ph.sensor, "start_s": t, "end_s": t + 60.0}
    if kind == "sensor_bias":
        return {"type": kind, "sensor": ph.sensor, "bias": [0.0, round(0.02 * ph.range_m, 3), 0.0], "start_s": t}
    if kind == "thruster_stuck_on":
        return {"type": kind, "thruster": STUCK_ON, "start_s": t}
    if kind == "thruster_stuck_off":
        return {"type": kind, "thruster": STUCK_OFF, "start_s": t}
    if kind == "thruster_degraded":
        return {"type": kind, "thruster": STUCK_OFF, "factor": 0.3, "start_s": t}
    if kind == "tick_stop":
        return {"type": kind, "start_s": t, "end_s": t + 30.0}
    if kind == "flight_restart":
        return {"type": kind, "t_s": t}
    if kind == "ground_restart":
        return {"type": kind, "t_s": t}
    raise ValueError(f"--faults: unknown fault type {kind!r}")


def phase_doc(ph: Phase) -> dict[str, Any]:
    """The phase's scenario document (no faults yet)."""
    doc: dict[str, Any] = yaml.safe_load(scn.resolve(ph.base).read_text())
    doc["duration_s"] = ph.duration_s
    if ph.name == "transfer":
        # HP2 at rest, the target where heracles_full has it at the planned HP2 departure: the leg then
        # flies with the transfer table's transition data for that epoch (a leg flown early uses them too).
        t = HP2_DEPART_H * HOUR
        target = dict(doc["truth"]["target"])
        target["mean_anomaly_deg"] = (float(target["mean_anomaly_deg"]) + 360.0 * t / NRHO_PERIOD_S) % 360.0
        moon = dict(doc["truth"]["moon"])
        moon["nu0_rad"] = _true_anomaly(float(moon["nu0_rad"]), float(moon["ecc"]), MOON_N_RPS * t)
        doc["truth"] = {**doc["truth"], "target": target, "moon": moon,
                        "chaser": {**doc["truth"]["chaser"], "rho_m": HP2_M}}
        doc["commands"] = [{"t_s": 600.0 * k, "command": "GO"} for k in (1, 2, 3)]
    return doc


def _true_anomaly(nu0: float, e: float, dm: float) -> float:
    """The true anomaly dm of mean anomaly after nu0 on an orbit of eccentricity e (Kepler's equation)."""
    ea0 = 2.0 * math.atan(math.sqrt((1 - e) / (1 + e)) * math.tan(nu0 / 2.0))
    m = ea0 - e * math.sin(ea0) + dm
    ea = m
    for _ in range(50):
        ea -= (ea - e * math.sin(ea) - m) / (1.0 - e * math.cos(ea))
    return 2.0 * math.atan2(math.sqrt(1 + e) * math.sin(ea / 2.0), math.sqrt(1 - e) * math.cos(ea / 2.0))


def _telemetry(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def detection(kind: str, ph: Phase, summary: dict[str, Any], rows: list[dict[str, str]]) -> str:
    """What the flight noticed first after t_f: an FDIR detection (thruster faults) or a SAFE entry."""
    t_f = ph.fault_s
    if kind.startswith("thruster_"):
        det = [d for d in summary.get("fdir", {}).get("detections", []) if d["t_s"] >= t_f - 1e-9]
        iso = [i for i in summary.get("fdir", {}).get("isolations", []) if i["t_s"] >= t_f - 1e-9]
        if det:
            d = det[0]
            text = f"{d['kind']} {d['thruster']} +{d['t_s'] - t_f:.1f} s"
            if iso:
                last = iso[-1]
                text += f"; isolated {last['thrusters']} +{last['t_s'] - t_f:.1f} s"
            return text
    safe = MODES["SAFE"]
    for r in rows:
        if float(r["t_s"]) >= t_f - 1e-9 and int(r["mode"]) == safe:
            return f"SAFE ({name_of(REASONS, int(r['reason']))}) +{float(r['t_s']) - t_f:.1f} s"
    return "none"


def end_state(summary: dict[str, Any], rows: list[dict[str, str]]) -> str:
    if summary["outcome"] in ("collision", "berthed"):
        return str(summary["outcome"])
    modes = [int(r["mode"]) for r in rows if int(r["mode"]) >= 0]
    last = name_of(MODES, modes[-1]) if modes else "no status"
    return f"{summary['outcome']}, {last}"


def run_row(ph: Phase, kind: str, runs: Path) -> dict[str, Any]:
    doc = phase_doc(ph)
    doc["name"] = f"{ph.base}_{ph.name}_{kind}"
    doc["faults"] = [fault_entry(kind, ph)]
    spec = runs / f"{ph.name}-{kind}.yaml"
    spec.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = runs / f"{ph.name}-{kind}"
    cli = Path(sys.executable).with_name("ground-sim")
    t0 = time.monotonic()
    proc = subprocess.run([str(cli), "run", "--scenario", str(spec), "--mode", "sil", "--out", str(out),
                           "--no-progress", "--no-report", "--force"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    row: dict[str, Any] = {"phase": ph.name, "fault": kind, "entry": doc["faults"][0], "wall_s": round(wall, 1)}
    if not (out / "summary.json").exists():
        lines = proc.stderr.strip().splitlines()
        row.update(result="refused at load" if proc.returncode == 2 else "no summary",
                   message=lines[-1] if lines else "")
        return row
    summary = json.loads((out / "summary.json").read_text())
    rows = _telemetry(out / "telemetry.csv")
    row.update(result=end_state(summary, rows), collision=summary["collision"],
               min_range_m=summary["min_range_m"], delta_v_mps=summary["delta_v_mps"],
               keepout_violations=summary["keepout_violations"], cone_violations=summary["cone_violations"],
               detection=detection(kind, ph, summary, rows), cycles=summary["cycles"],
               final=summary["final"], fdir=summary.get("fdir"), applied=summary["faults"][0]["applied"])
    return row


def table(rows: list[dict[str, Any]]) -> str:
    head = ("| phase | fault | end | closest [m] | Δv [m/s] | keep-out cycles | detection (from t_f) | wall [s] |\n"
            "|---|---|---|---|---|---|---|---|\n")
    body = []
    for r in rows:
        if "min_range_m" not in r:
            why = str(r.get("message", "")).rsplit("type: ", 1)[-1]   # the one-line error, without its prefix
            body.append(f"| {r['phase']} | {r['fault']} | {r['result']} (exit 2): {why} | — | — | — | — "
                        f"| {r['wall_s']} |")
            continue
        body.append(f"| {r['phase']} | {r['fault']} | {r['result']} | {r['min_range_m']:.2f} | {r['delta_v_mps']:.3f} "
                    f"| {r['keepout_violations']} | {r['detection']} | {r['wall_s']} |")
    return head + "\n".join(body) + "\n"


@dataclass(frozen=True)
class Acceptance:
    name: str
    faults: tuple[dict[str, Any], ...]
    duration_s: float = 900.0
    commands: tuple[dict[str, Any], ...] = ()


T_FINAL = 100.0   # final_approach_short is under 10 m from about here
ACCEPTANCE: tuple[Acceptance, ...] = (
    *(Acceptance(f"stuck_off_{j}", ({"type": "thruster_stuck_off", "thruster": j, "start_s": T_FINAL},))
      for j in (0, 4, 9, 13)),
    *(Acceptance(f"degraded_30pct_{j}", ({"type": "thruster_degraded", "thruster": j, "factor": 0.3,
                                          "start_s": T_FINAL},)) for j in (4, 9)),
    Acceptance("frame_loss_10pct_all", ({"type": "frame_loss", "frames": "all", "probability": 0.1},)),
    Acceptance("stuck_on_4", ({"type": "thruster_stuck_on", "thruster": 4, "start_s": T_FINAL},)),
    # SAFE -> CAM back along -V-bar -> hold beyond 100 m; HOLD, GO (resume to HP3), GO (glideslope, 5 h),
    # FINAL, contact: ~21 000 s. Spare GOs: one too early is rejected (one cycle of bad input).
    Acceptance("wac_outage_60s", ({"type": "sensor_outage", "sensor": "wac", "start_s": T_FINAL,
                                   "end_s": T_FINAL + 60.0},), 24_000.0,
               ({"t_s": 1500.0, "command": "HOLD"}, {"t_s": 1600.0, "command": "GO"},
                {"t_s": 2200.0, "command": "GO"}, {"t_s": 2500.0, "command": "GO"},
                {"t_s": 2800.0, "command": "GO"})),
)


def run_acceptance(a: Acceptance, runs: Path) -> dict[str, Any]:
    doc: dict[str, Any] = yaml.safe_load(scn.resolve("final_approach_short").read_text())
    doc.update(name=f"final_approach_short_{a.name}", duration_s=a.duration_s, faults=list(a.faults))
    if a.commands:
        doc["commands"] = list(a.commands)
    spec = runs / f"acceptance-{a.name}.yaml"
    spec.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = runs / f"acceptance-{a.name}"
    cli = Path(sys.executable).with_name("ground-sim")
    t0 = time.monotonic()
    subprocess.run([str(cli), "run", "--scenario", str(spec), "--mode", "sil", "--out", str(out), "--no-progress",
                    "--no-report", "--force"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    if not (out / "summary.json").exists():
        return {"name": a.name, "result": "no summary", "wall_s": round(wall, 1)}
    s = json.loads((out / "summary.json").read_text())
    rows = _telemetry(out / "telemetry.csv")
    safe = MODES["SAFE"]
    modes = []
    for r in rows:
        m = name_of(MODES, int(r["mode"])) if int(r["mode"]) >= 0 else "none"
        if not modes or modes[-1][0] != m:
            modes.append((m, float(r["t_s"])))
    return {"name": a.name, "result": s["outcome"], "collision": s["collision"], "min_range_m": s["min_range_m"],
            "delta_v_mps": s["delta_v_mps"], "keepout_violations": s["keepout_violations"],
            "cone_violations": s["cone_violations"], "final": s["final"], "sim_time_s": s["sim_time_s"],
            "fdir": s.get("fdir"), "applied": [f["applied"] for f in s["faults"]],
            "safe_cycles": sum(1 for r in rows if int(r["mode"]) == safe),
            "modes": [f"{m}@{t:.0f}" for m, t in modes], "wall_s": round(wall, 1)}


def acceptance_table(rows: list[dict[str, Any]]) -> str:
    head = ("| run | outcome | position [m] | speed [mm/s] | attitude [deg] | rate [deg/s] | closest [m] | Δv [m/s] "
            "| FDIR | end [s] | wall [s] |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = []
    for r in rows:
        if "final" not in r:
            body.append(f"| {r['name']} | {r['result']} | | | | | | | | | {r['wall_s']} |")
            continue
        f = r["final"]
        iso = r["fdir"]["isolations"] if r.get("fdir") else []
        fdir = "; ".join(f"{i['thrusters']} at {i['t_s']:.1f} s" for i in iso) or "—"
        body.append(f"| {r['name']} | {r['result']} | {f['pos_err_m']:.3f} | {1000 * f['speed_mps']:.1f} "
                    f"| {f['att_err_deg']:.2f} | {f['rate_dps']:.3f} | {r['min_range_m']:.2f} | {r['delta_v_mps']:.3f} "
                    f"| {fdir} | {r['sim_time_s']:.0f} | {r['wall_s']} |")
    return head + "\n".join(body) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gnc-studies fault-matrix", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="directory for the table, the JSON and the runs")
    ap.add_argument("--phases", default=",".join(PHASES), help="comma-separated subset of " + ", ".join(PHASES))
    ap.add_argument("--faults", default=",".join(FAULT_TYPES), help="comma-separated subset of the fault types")
    ap.add_argument("--acceptance", action="store_true", help="run the acceptance set instead of the matrix")
    ap.add_argument("--only", default="", help="--acceptance: comma-separated subset of the run names ("
                    + ", ".join(a.name for a in ACCEPTANCE) + ")")
    args = ap.parse_args(argv)
    if args.acceptance:
        names = [n for n in args.only.split(",") if n]
        for n in names:
            if n not in {a.name for a in ACCEPTANCE}:
                ap.error(f"--only: unknown acceptance run {n!r} (expected one of "
                         f"{', '.join(a.name for a in ACCEPTANCE)})")
        runs = args.out / "runs"
        runs.mkdir(parents=True, exist_ok=True)
        done: list[dict[str, Any]] = []
        for a in ACCEPTANCE:
            if names and a.name not in names:
                continue
            done.append(run_acceptance(a, runs))
            print(acceptance_table(done[-1:]).splitlines()[-1], flush=True)
            (args.out / "acceptance.json").write_text(json.dumps(done, indent=2))
        (args.out / "acceptance.md").write_text(acceptance_table(done))
        print(acceptance_table(done))
        return 0
    phases = [p for p in args.phases.split(",") if p]
    kinds = [k for k in args.faults.split(",") if k]
    for p in phases:
        if p not in PHASES:
            ap.error(f"--phases: unknown phase {p!r} (expected one of {', '.join(PHASES)})")
    for k in kinds:
        if k not in FAULT_TYPES:
            ap.error(f"--faults: unknown fault type {k!r} (expected one of {', '.join(FAULT_TYPES)})")
    runs = args.out / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    rows = []
    for p in phases:
        for k in kinds:
            row = run_row(PHASES[p], k, runs)
            rows.append(row)
            print(table([row]).splitlines()[-1], flush=True)
            (args.out / "fault_matrix.json").write_text(json.dumps(rows, indent=2))
    (args.out / "fault_matrix.md").write_text(table(rows))
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
