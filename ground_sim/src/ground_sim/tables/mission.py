"""The mission the flight tables are generated for: hold points, epochs, the target orbit, and the tables.

Default mission ([B21] §7): target on the 9:2 southern L2 NRHO at mean anomaly 113° at the scenario epoch
(t = 0), the chaser then at HP0; Moon eccentricity 0.0549 and true anomaly 0 at the epoch. The hold points,
transfer times and holds are the mission timeline's (``ground_sim.timeline``). Legs HP0 -> HP1 -> HP2 -> HP3
are two-impulse transfers (``transfer``); HP3 -> HP4 is the fuel-optimal glideslope (``glideslope``).
``ground_sim.tables.generate`` writes the C tables from what this module computes.

A scenario file can replace the target orbit and the Moon (its ``truth.moon`` and ``truth.target`` sections,
read by the physics package's loader); the hold-point timeline stays the one above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.constants import DU_M, VU_MPS
from ground_sim.dynamics.nrho import state_at_mean_anomaly
from ground_sim.dynamics.primaries import MoonOrbit
from ground_sim.tables.elerm import elerm_model
from ground_sim.tables.glideslope import GlideslopePlan, GlideslopeSpec, solve_lp
from ground_sim.tables.transfer import TransferData, adjoint_transfer
from ground_sim.tables.transition import LtvModel
from ground_sim.timeline import GLS_ARCS, GLS_DURATION_S, GLS_HANDOVER_M, HOLD_POINTS_M, LEG_TOF_S, departure_epochs_s

Arr = NDArray[np.float64]


def gls_bounds_m(n_arcs: int = GLS_ARCS) -> tuple[float, ...]:
    """Excursion bound per hump: 5 % of the nominal range at the start of the hump, at least 0.25 m."""
    x0, xf = HOLD_POINTS_M[3][0], GLS_HANDOVER_M[0]
    return tuple(max(0.25, 0.05 * abs(x0 + (xf - x0) * k / n_arcs)) for k in range(n_arcs))


@dataclass(frozen=True)
class Mission:
    moon: MoonOrbit
    target_epoch_si: Arr  # target [r, v] in M at t = 0 (m, m/s)
    label: str
    hp_epochs_s: tuple[float, ...] = field(default_factory=departure_epochs_s)

    def leg_epoch_s(self, leg: int) -> float:
        return self.hp_epochs_s[leg]


def default_mission() -> Mission:
    scale = np.array([DU_M] * 3 + [VU_MPS] * 3)
    target = state_at_mean_anomaly(math.radians(113.0)) * scale
    return Mission(MoonOrbit(0.0549, 0.0), target, "default (NRHO 9:2 M=113 deg at HP0, e_M=0.0549, nu_M0=0)")


def mission_for(scenario: str | None) -> Mission:
    """``None`` or ``"default"``: the default mission; otherwise the target orbit of a scenario file."""
    if scenario in (None, "default"):
        return default_mission()
    from ground_sim import scenario as scn
    from ground_sim.vehicle.config import load_vehicle_doc
    from ground_sim.vehicle.truth import truth_config_from_mapping

    sc = scn.load(scenario)
    cfg = truth_config_from_mapping(load_vehicle_doc(), sc.section("truth"), "scenario.truth")
    return Mission(cfg.moon, np.array(cfg.target_state, dtype=np.float64), f"scenario {sc.name}")


def leg_model(mission: Mission, leg_epoch_s: float, duration_s: float) -> LtvModel:
    return elerm_model(mission.moon, mission.target_epoch_si, leg_epoch_s, duration_s)


def transfer_legs(mission: Mission) -> list[tuple[int, float, TransferData]]:
    """(from_hp, leg epoch, data) for HP0->HP1, HP1->HP2, HP2->HP3 by the adjoint method."""
    out = []
    for k in range(3):
        t0, tof = mission.leg_epoch_s(k), LEG_TOF_S[k]
        model = leg_model(mission, t0, tof)
        data = adjoint_transfer(model, tof, np.array(HOLD_POINTS_M[k]), np.zeros(3), np.array(HOLD_POINTS_M[k + 1]),
                                np.zeros(3))
        out.append((k, t0, data))
    return out


def glideslope_spec(duration_s: float = GLS_DURATION_S, n_arcs: int = GLS_ARCS,
                    rho0: Arr | None = None, v0: Arr | None = None) -> GlideslopeSpec:
    return GlideslopeSpec("vbar", np.array(HOLD_POINTS_M[3]) if rho0 is None else rho0,
                          np.zeros(3) if v0 is None else v0, np.array(GLS_HANDOVER_M), np.zeros(3),
                          duration_s, n_arcs, gls_bounds_m(n_arcs))


def glideslope_leg(mission: Mission) -> tuple[LtvModel, GlideslopeSpec, GlideslopePlan]:
    t0 = mission.leg_epoch_s(3)
    model = leg_model(mission, t0, GLS_DURATION_S)
    spec = glideslope_spec()
    plan = solve_lp(model, spec)
    if plan.status != "optimal":
        raise RuntimeError("the mission glideslope corridor is infeasible; widen gls_bounds_m")
    return model, spec, plan


def glideslope_table_fields(model: LtvModel, plan: GlideslopePlan, leg_epoch_s: float) -> dict[str, object]:
    nodes = [{"t_s": float(plan.times_s[k]), "rho_m": plan.rho_m[k], "v_plus_mps": plan.v_plus_mps[k],
              "dv_mps": plan.dv_mps[k]} for k in range(len(plan.times_s))]
    arcs = []
    for k in range(len(plan.times_s) - 1):
        phi = model.transition(float(plan.times_s[k]), float(plan.times_s[k + 1]))
        arcs.append({"phi_rr": phi[:3, :3], "phi_rv_inv": np.linalg.inv(phi[:3, 3:]), "phi_vr": phi[3:, :3],
                     "phi_vv": phi[3:, 3:], "delta_m": plan.delta_m[k], "excursion_m": float(plan.excursion_m[k])})
    return {"nodes": nodes, "arcs": arcs, "leg_epoch_s": leg_epoch_s, "duration_s": float(plan.times_s[-1]),
            "v_initial_mps": np.zeros(3), "v_final_mps": plan.v_plus_mps[-1], "cost_mps": plan.cost_1norm_mps()}
