"""The figures of docs/tables.md: look-up-table allocation fuel against the optimal LP, and the glideslope
table lookup against a fresh LP solved from a dispersed start.

    gnc-studies tables-compare [--history-s S] [--seed N]      (prints JSON)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

import numpy as np

from ground_sim.tables import mission as M
from ground_sim.tables.thruster_lut import build_lut, fuel_delta_v, layout_from_vehicle, lut_allocation, optimal_allocation

from gnc_studies.demand_history import demand_history, setup_from_vehicle
from gnc_studies.table_vs_fresh import compare


def figures(history_s: float, seed: int) -> dict[str, Any]:
    setup = dataclasses.replace(setup_from_vehicle(), duration_s=history_s)
    hist = demand_history(setup, seed=seed)
    layout = layout_from_vehicle()
    lut = build_lut(layout)
    f_opt = fuel_delta_v(layout, np.array([optimal_allocation(layout, t).duty for t in hist]), setup.period_s,
                         setup.mass_kg)
    f_lut = fuel_delta_v(layout, np.array([lut_allocation(lut, t).duty for t in hist]), setup.period_s,
                         setup.mass_kg)
    mission = M.default_mission()
    model, _, plan = M.glideslope_leg(mission)
    res: dict[str, Any] = {"lut_vs_optimal": {"history_s": history_s, "cycles": len(hist), "seed": seed,
                                              "optimal_mps": f_opt, "lut_mps": f_lut,
                                              "lut_extra_percent": 100.0 * (f_lut / f_opt - 1.0)}}
    for name, c in (("nominal", compare(mission, model, plan, 0.0, (0.0, 0.0, 0.0), 0.0)),
                    ("dispersed", compare(mission, model, plan))):
        res[f"table_vs_fresh_{name}"] = {
            "rho0_m": c.rho0_m.tolist(), "v0_mps": c.v0_mps.tolist(), "epoch_shift_s": c.epoch_shift_s,
            "table": dataclasses.asdict(c.table), "fresh": dataclasses.asdict(c.fresh)}
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gnc-studies tables-compare", description=__doc__.splitlines()[0])
    ap.add_argument("--history-s", type=float, default=900.0, help="length of the final-approach demand history [s]")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    print(json.dumps(figures(args.history_s, args.seed), indent=1))
    return 0
