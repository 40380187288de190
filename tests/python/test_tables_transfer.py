"""Two-impulse transfer data (HP0 -> HP3): adjoint = forward (G11), and the plan arrives where it was aimed."""

from __future__ import annotations

import numpy as np
import pytest

from ground_sim.dynamics.relative import elerm_stm_si, propagate_relative_si
from ground_sim.tables import mission as M
from ground_sim.tables.elerm import TargetTrack
from ground_sim.tables.transfer import adjoint_transfer, forward_transfer


@pytest.fixture(scope="module")
def mission() -> M.Mission:
    return M.default_mission()


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("leg", [0, 1, 2])
def test_adjoint_equals_forward(mission: M.Mission, leg: int) -> None:
    tof = M.LEG_TOF_S[leg]
    model = M.leg_model(mission, mission.leg_epoch_s(leg), tof)
    args = (tof, np.array(M.HOLD_POINTS_M[leg]), np.zeros(3), np.array(M.HOLD_POINTS_M[leg + 1]), np.zeros(3))
    adj, fwd = adjoint_transfer(model, *args), forward_transfer(model, *args)
    assert _rel(adj.x_f0, fwd.x_f0) < 1e-9
    assert _rel(adj.y_f1, fwd.y_f1) < 1e-9
    assert _rel(adj.dv1_mps, fwd.dv1_mps) < 1e-9 and _rel(adj.dv2_mps, fwd.dv2_mps) < 1e-9
    # With a coast before the first burn too (free drift, G11).
    adj2, fwd2 = adjoint_transfer(model, *args, t1_s=0.25 * tof), forward_transfer(model, *args, t1_s=0.25 * tof)
    assert _rel(adj2.dv1_mps, fwd2.dv1_mps) < 1e-9 and _rel(adj2.y_f1, fwd2.y_f1) < 1e-9


def test_stm_matches_the_dynamics_package(mission: M.Mission) -> None:
    # Our dense-target LTV integration against the physics engineer's own STM (independent integration).
    t0, tof = mission.leg_epoch_s(2), M.LEG_TOF_S[2]
    model = M.leg_model(mission, t0, tof)
    track = TargetTrack.propagate(mission.moon, mission.target_epoch_si, t0, t0 + tof)
    phi_ref, _ = elerm_stm_si(t0, t0 + tof, track.state_si(t0), mission.moon)
    assert _rel(model.transition(0.0, tof), phi_ref) < 1e-9


@pytest.mark.parametrize("leg", [0, 1, 2])
def test_plan_executed_open_loop_arrives(mission: M.Mission, leg: int) -> None:
    t0, tof = mission.leg_epoch_s(leg), M.LEG_TOF_S[leg]
    model = M.leg_model(mission, t0, tof)
    rho0, rhof = np.array(M.HOLD_POINTS_M[leg]), np.array(M.HOLD_POINTS_M[leg + 1])
    data = adjoint_transfer(model, tof, rho0, np.zeros(3), rhof, np.zeros(3))
    track = TargetTrack.propagate(mission.moon, mission.target_epoch_si, t0, t0 + tof)
    x0 = np.concatenate([rho0, data.dv1_mps])
    _, xf = propagate_relative_si("elerm", t0, t0 + tof, track.state_si(t0), x0, mission.moon)
    scale = float(np.linalg.norm(rhof - rho0))
    assert np.linalg.norm(xf[:3] - rhof) < 1e-9 * scale  # metres: < 5e-5 m on the 38 km leg
    np.testing.assert_allclose(xf[3:] + data.dv2_mps, 0.0, atol=1e-12)


def test_transfer_rejects_bad_first_impulse_time(mission: M.Mission) -> None:
    model = M.leg_model(mission, 0.0, 3600.0)
    with pytest.raises(ValueError, match="t1_s"):
        forward_transfer(model, 3600.0, np.zeros(3), np.zeros(3), np.ones(3), np.zeros(3), t1_s=3600.0)
