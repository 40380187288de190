"""Studies on the offline tables: glideslope table lookup against a fresh LP, LUT fuel against the optimal LP."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ground_sim.tables import mission as M
from ground_sim.tables.thruster_lut import (build_lut, fuel_delta_v, layout_from_vehicle, lut_allocation,
                                            optimal_allocation)

from gnc_studies.demand_history import demand_history, setup_from_vehicle
from gnc_studies.table_vs_fresh import compare


@pytest.fixture(scope="module")
def leg():  # type: ignore[no-untyped-def]
    mission = M.default_mission()
    model, spec, plan = M.glideslope_leg(mission)
    return mission, model, spec, plan


def test_table_lookup_versus_fresh_lp(leg) -> None:  # type: ignore[no-untyped-def]
    mission, model, _, plan = leg
    nominal = compare(mission, model, plan, 0.0, (0.0, 0.0, 0.0), 0.0)
    assert nominal.table.dv_1norm_mps == pytest.approx(nominal.fresh.dv_1norm_mps, rel=1e-6)
    dispersed = compare(mission, model, plan)  # 2 m along V-bar, 1 mm/s per axis, 10 min late
    for out in (dispersed.table, dispersed.fresh):
        assert out.arrival_pos_err_m < 1e-3 and out.arrival_vel_err_mps < 1e-9
    # The fresh LP is optimal for the actual state and epoch: the table can only cost more (to ENERM noise).
    assert dispersed.fresh.dv_1norm_mps <= dispersed.table.dv_1norm_mps * (1 + 1e-4)


def test_lut_costs_more_than_optimal_on_a_final_approach_history() -> None:
    setup = dataclasses.replace(setup_from_vehicle(), duration_s=240.0)
    history = demand_history(setup, seed=1)
    layout = layout_from_vehicle()
    lut = build_lut(layout)
    opt = [optimal_allocation(layout, tau) for tau in history]
    tab = [lut_allocation(lut, tau) for tau in history]
    assert all(a.scale == 1.0 and b.scale == 1.0 for a, b in zip(opt, tab))
    for tau, a, b in zip(history[::40], opt[::40], tab[::40]):
        np.testing.assert_allclose(layout.wrench(a.duty), tau, atol=1e-8)
        np.testing.assert_allclose(layout.wrench(b.duty), tau, atol=1e-12)
    f_opt = fuel_delta_v(layout, np.array([a.duty for a in opt]), setup.period_s, setup.mass_kg)
    f_lut = fuel_delta_v(layout, np.array([b.duty for b in tab]), setup.period_s, setup.mass_kg)
    # Per cycle the LP is optimal, so the LUT can only cost more; on this history (torque-dominated:
    # the target's limit cycle is slow) by ~3 %, [B21] Table 5's direction.
    assert all(fuel_delta_v(layout, np.array([b.duty]), setup.period_s, setup.mass_kg)
               >= fuel_delta_v(layout, np.array([a.duty]), setup.period_s, setup.mass_kg) * (1 - 1e-7)
               for a, b in zip(opt[::40], tab[::40]))
    assert f_lut > 1.01 * f_opt
