"""The mission the flight tables are generated for: hold points, epochs, the target orbit, and the tables.

Default mission ([B21] §7, seed notes 2.1, G4, G5): target on the 9:2 southern L2 NRHO at mean anomaly 113°
at the scenario epoch (t = 0), the chaser then at HP0; Moon eccentricity 0.0549 and true anomaly 0 at the
epoch. Each hold point is held before its departure (``HOLD_S``: [B21] gives the transfer times only; the
holds let the navigation converge, an open-loop leg flying on the estimate at departure: 5 h at HP0 for
the ISL's 3 % range noise at 50 km, 2 h at HP2 where the filter restarts on the NAC, 1 h at HP1 and HP3).
Legs HP0 -> HP1 -> HP2 -> HP3 (40 h, 12 h, 8 h) are two-impulse transfers (``transfer``); the
HP3 -> HP4 leg (6 h, 100 m on V-bar) is flown as a fuel-optimal glideslope (``glideslope``) from HP3 to the
SDRE hand-over point 10 m short of the target in the first 5 h, the last hour being left to the SDRE.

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
from ground_sim.tables import GENERATOR_VERSION
from ground_sim.tables.elerm import elerm_model
from ground_sim.tables.glideslope import GlideslopePlan, GlideslopeSpec, solve_lp
from ground_sim.tables.transfer import TransferData, adjoint_transfer
from ground_sim.tables.transition import LtvModel

Arr = NDArray[np.float64]
HOUR = 3600.0
HOLD_POINTS_M: tuple[tuple[float, float, float], ...] = (
    (-50_000.0, -7_602.4, 5_994.6), (-11_457.3, -7_602.4, 5_994.6), (-900.3, -1_909.7, 477.7),
    (-100.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # [B21] §7, LVLH, m
LEG_TOF_S: tuple[float, ...] = (40 * HOUR, 12 * HOUR, 8 * HOUR, 6 * HOUR)  # HPk -> HPk+1
HOLD_S: tuple[float, ...] = (5 * HOUR, 1 * HOUR, 2 * HOUR, 1 * HOUR)  # at HPk before its departure


def departure_epochs_s() -> tuple[float, ...]:
    """Planned departures from HP0..HP3 and the nominal HP4 time, s after the scenario epoch."""
    out, t = [], 0.0
    for hold, tof in zip(HOLD_S, LEG_TOF_S):
        t += hold
        out.append(t)
        t += tof
    return (*out, t)
GLS_HANDOVER_M: tuple[float, float, float] = (-10.0, 0.0, 0.0)  # glideslope end, SDRE takes over
GLS_DURATION_S = 5 * HOUR
GLS_ARCS = 10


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


def _mission_inputs(mission: Mission) -> dict[str, object]:
    return {"mission": mission.label, "moon_ecc": mission.moon.ecc, "moon_nu0_rad": mission.moon.nu0,
            "target_epoch_m_mps": [float(x) for x in mission.target_epoch_si],
            "hold_points_m": [list(hp) for hp in HOLD_POINTS_M], "hp_epochs_s": list(mission.hp_epochs_s),
            "model": "ELERM (ground_sim.dynamics.relative.elerm_matrix_si), DOP853 rtol 1e-12"}


def generate_c(scenario: str | None = None) -> dict[str, str]:
    from ground_sim.tables.generate import GLS_PATH, XFER_PATH, glideslope_c, transfer_c

    mission = mission_for(scenario)
    base = _mission_inputs(mission)
    legs = []
    for k, t0, d in transfer_legs(mission):
        legs.append({"from_hp": k, "to_hp": k + 1, "leg_epoch_s": t0, "duration_s": d.duration_s,
                     "rho0_m": d.rho0_m, "rhodot0_mps": d.rhodot0_mps, "rhof_m": d.rhof_m,
                     "rhodotf_mps": d.rhodotf_mps, "x_f0": d.x_f0, "y_rho_inv": d.y_rho_inv,
                     "y_rhodot": d.y_rhodot, "dv1_mps": d.dv1_mps, "dv2_mps": d.dv2_mps})
    xfer = transfer_c(legs, {**base, "method": "adjoint (dual system), t1 = t0, t2 = tf",
                             "tof_s": list(LEG_TOF_S[:3])})
    model, spec, plan = glideslope_leg(mission)
    gls = glideslope_c(glideslope_table_fields(model, plan, mission.leg_epoch_s(3)),
                       {**base, "law": "U17 GL#3 LP (HiGHS), per-arc ELERM, sampled + exchange excursion cuts",
                        "rho0_m": list(HOLD_POINTS_M[3]), "rhof_m": list(GLS_HANDOVER_M), "T_s": GLS_DURATION_S,
                        "N": GLS_ARCS, "delta_m": list(spec.delta_m), "generator_version": GENERATOR_VERSION})
    return {XFER_PATH: xfer, GLS_PATH: gls}
