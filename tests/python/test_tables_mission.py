"""Mission tables in the ELERM: the HP3->HP4 glideslope plan and its open-loop arrival."""

from __future__ import annotations

import numpy as np
import pytest

from ground_sim.dynamics.relative import propagate_relative_si
from ground_sim.tables import mission as M
from ground_sim.tables.elerm import TargetTrack
from ground_sim.tables.glideslope import hump_excursion


@pytest.fixture(scope="module")
def leg():  # type: ignore[no-untyped-def]
    mission = M.default_mission()
    model, spec, plan = M.glideslope_leg(mission)
    return mission, model, spec, plan


def test_elerm_glideslope_is_optimal_and_inside_its_corridor(leg) -> None:  # type: ignore[no-untyped-def]
    _, model, spec, plan = leg
    assert plan.status == "optimal" and len(plan.dv_mps) == M.GLS_ARCS + 1
    for k in range(M.GLS_ARCS):
        exc, _ = hump_excursion(model, spec, k, plan.rho_m[k], plan.v_plus_mps[k], grid=1201)
        assert exc <= spec.delta_m[k] + 1e-6
    np.testing.assert_allclose(plan.rho_m[:, 1:], 0.0, atol=1e-12)  # nodes on the V-bar line


def test_elerm_plan_open_loop_arrives(leg) -> None:  # type: ignore[no-untyped-def]
    # Executed with the dynamics package's own ELERM propagation (independent of our STM integration).
    mission, _, _, plan = leg
    t0 = mission.leg_epoch_s(3)
    track = TargetTrack.propagate(mission.moon, mission.target_epoch_si, t0, t0 + M.GLS_DURATION_S)
    x = np.concatenate([plan.rho_m[0], plan.dv_mps[0]])
    for k in range(M.GLS_ARCS):
        ta, tb = t0 + plan.times_s[k], t0 + plan.times_s[k + 1]
        _, x = propagate_relative_si("elerm", ta, tb, track.state_si(ta), x, mission.moon)
        x[3:] += plan.dv_mps[k + 1]
    np.testing.assert_allclose(x[:3], M.GLS_HANDOVER_M, atol=1e-7)
    np.testing.assert_allclose(x[3:], 0.0, atol=1e-12)
