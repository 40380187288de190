"""On-board table lookup versus a fresh LP solve for the same glideslope leg, in the nonlinear truth.

The flight code flies the precomputed HP3 -> HP4 plan (glideslope_table.h) by closed-loop node targeting:
at node k, with the (here perfectly known) state, v_cmd = Phi_rv_k^-1 (rho_{k+1} - Phi_rr_k rho) and the
last node nulls the velocity to v_f. A ground re-plan instead solves the LP afresh from the actual state and
epoch and flies it open loop. Both run in the ENERM (nonlinear relative motion, dynamics package) from the
same dispersed start; the differences in delta-v and arrival error are what the table costs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.relative import propagate_relative_si
from ground_sim.tables import mission as M
from ground_sim.tables.elerm import TargetTrack
from ground_sim.tables.glideslope import GlideslopePlan, solve_lp
from ground_sim.tables.transition import TransitionModel

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class LegOutcome:
    dv_total_mps: float  # sum of impulse 2-norms
    dv_1norm_mps: float  # sum of impulse 1-norms (the LP's cost)
    arrival_pos_err_m: float  # |rho(T) - rho_f|
    arrival_vel_err_mps: float  # |v(T+) - v_f|


@dataclass(frozen=True)
class Comparison:
    table: LegOutcome
    fresh: LegOutcome
    epoch_shift_s: float
    rho0_m: Arr
    v0_mps: Arr


def _fly(track: TargetTrack, epoch_s: float, plan_times: Arr, x0: Arr,
         impulse: Callable[[int, Arr], Arr]) -> LegOutcome:
    x = x0.copy()
    dvs = []
    n = len(plan_times) - 1
    for k in range(n + 1):
        dv = impulse(k, x)
        dvs.append(dv)
        x[3:] += dv
        if k < n:
            t0, t1 = epoch_s + plan_times[k], epoch_s + plan_times[k + 1]
            _, x = propagate_relative_si("enerm", t0, t1, track.state_si(t0), x, track.moon)
    dv_arr = np.array(dvs)
    return LegOutcome(float(np.sum(np.linalg.norm(dv_arr, axis=1))), float(np.sum(np.abs(dv_arr))),
                      float(np.linalg.norm(x[:3] - np.array(M.GLS_HANDOVER_M))), float(np.linalg.norm(x[3:])))


def compare(mission: M.Mission, table_model: TransitionModel, table_plan: GlideslopePlan, d_rho_x_m: float = 2.0,
            dv0_mps: tuple[float, float, float] = (1e-3, -1e-3, 1e-3), epoch_shift_s: float = 600.0) -> Comparison:
    """Dispersed start (along-line offset, velocity error) and a late leg start versus the plan's epoch."""
    epoch = mission.leg_epoch_s(3) + epoch_shift_s
    rho0 = np.array(M.HOLD_POINTS_M[3]) + np.array([d_rho_x_m, 0.0, 0.0])
    v0 = np.array(dv0_mps)
    duration = float(table_plan.times_s[-1])
    track = TargetTrack.propagate(mission.moon, mission.target_epoch_si, epoch, epoch + duration)
    times = table_plan.times_s
    phis = [table_model.transition(float(times[k]), float(times[k + 1])) for k in range(len(times) - 1)]

    def table_law(k: int, x: Arr) -> Arr:
        if k == len(times) - 1:
            return table_plan.v_plus_mps[-1] - x[3:]
        v_cmd = np.linalg.solve(phis[k][:3, 3:], table_plan.rho_m[k + 1] - phis[k][:3, :3] @ x[:3])
        return v_cmd - x[3:]

    x0 = np.concatenate([rho0, v0])
    table = _fly(track, epoch, times, x0, table_law)
    fresh_model = M.leg_model(mission, epoch, duration)
    fresh_plan = solve_lp(fresh_model, M.glideslope_spec(duration, len(times) - 1, rho0, v0))
    if fresh_plan.status != "optimal":
        raise RuntimeError("fresh LP infeasible for the dispersed start")
    fresh = _fly(track, epoch, fresh_plan.times_s, x0, lambda k, x: fresh_plan.dv_mps[k])
    return Comparison(table, fresh, epoch_shift_s, rho0, v0)
