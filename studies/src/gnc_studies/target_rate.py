"""Berthing against the target's limit-cycle rate: final_approach_short in SIL with the Gateway's
dead-band rate swept (amplitude 1 deg per axis), non-ideal sensors and thrusters.

Why: the seeds do not give the target's attitude motion (seed notes G7); the berthing criteria
(1 deg, 0.05 deg/s relative) can only be met when the chaser can follow the target, and its
only relative-attitude sensor is the WAC (up to 5 deg per sample). This shows where that ends.

Run:  .venv/bin/gnc-studies target-rate [--out DIR] [--rates 0.005,0.01,...]
Writes DIR/target_rate.json and prints a Markdown table (docs/validation.md quotes it).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from ground_sim import scenario as scen



def run_case(rate_dps: float, work: Path, scenario_name: str) -> dict:
    sc = scen.load(scenario_name)
    vehicle = yaml.safe_load(sc.vehicle_path().read_text())
    vehicle["target"]["attitude_limit_cycle"]["rate_rps"] = [math.radians(rate_dps)] * 3
    vpath = work / f"vehicle_{rate_dps}.yaml"
    vpath.write_text(yaml.safe_dump(vehicle))
    raw = dict(sc.raw)
    raw["vehicle"] = str(vpath)
    raw["name"] = f"{sc.name}_rate_{rate_dps}"
    spath = work / f"scenario_{rate_dps}.yaml"
    spath.write_text(yaml.safe_dump(raw))
    out = work / f"run_{rate_dps}"
    cli = Path(sys.executable).with_name("ground-sim")
    subprocess.run([str(cli), "run", "--scenario", str(spath), "--mode", "sil",
                    "--out", str(out), "--no-progress"], check=False, capture_output=True)
    summary = json.loads((out / "summary.json").read_text())
    return {"target_rate_dps": rate_dps, "outcome": summary["outcome"], **summary["final"],
            "delta_v_mps": summary["delta_v_mps"], "cycles": summary["cycles"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--rates", default="0.005,0.01,0.02,0.05,0.109")
    ap.add_argument("--scenario", default="final_approach_short")
    args = ap.parse_args(argv)
    rates = [float(r) for r in args.rates.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        rows = [run_case(r, Path(tmp), args.scenario) for r in rates]
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "target_rate.json").write_text(json.dumps(rows, indent=2))
    print("| target rate per axis [deg/s] | outcome | position [m] | speed [m/s] | attitude [deg] | rate [deg/s] "
          "| delta-v [m/s] | cycles |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['target_rate_dps']} | {r['outcome']} | {r['pos_err_m']:.3f} | {r['speed_mps']:.4f} | "
              f"{r['att_err_deg']:.2f} | {r['rate_dps']:.3f} | {r['delta_v_mps']:.3f} | {r['cycles']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
