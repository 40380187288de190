"""The fast truth right-hand side against the vector physics functions it re-spells.

* the scalar RHS equals the composition of er3bp / lvlh / quaternion / rigid_body functions;
* the segment variables of a rise/fall transient are an exact change of variables (chain rule);
* whole cycles of ``Truth.step`` equal a solve_ivp integration of the reference RHS in physical
  variables (no change of variables, small steps through every transient).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ground_sim import quaternion as quat
from ground_sim.dynamics.constants import AU_MPS2, DU_M, TU_S, VU_MPS
from ground_sim.dynamics.er3bp import accel_m, diff_gravity, frame_accel
from ground_sim.dynamics.lvlh import omega_li_only
from ground_sim.vehicle.config import load_vehicle_doc
from ground_sim.vehicle.rigid_body import euler_rate
from ground_sim.vehicle.thrusters import Segment
from ground_sim.vehicle.truth import ATOL, Truth, truth_config_from_mapping
from ground_sim.vehicle.truth_rhs import ChaserBody, SegmentDynamics

VEH = load_vehicle_doc()
# ~60 h after HP0 ([B21] §7), as in bench_truth: the HIL geometry at 100 m
MA_DEG = (113.0 + 60.0 * 3600.0 / (6.562 * 86400.0) * 360.0) % 360.0


def _cfg(ideal: bool = False, **chaser: Any) -> Any:
    ch = {"rho_m": [-100.0, 3.0, -2.0], "rho_dot_mps": [0.02, -0.01, 0.005],
          "q_cl": list(quat.from_rotvec([0.3, -0.2, 0.5])), "w_cl_rps": [2e-3, -1e-3, 3e-3]}
    ch.update(chaser)
    return truth_config_from_mapping(VEH, {"target": {"mean_anomaly_deg": MA_DEG}, "chaser": ch,
                                           "thrusters": {"ideal": ideal}})


def reference_rhs(truth: Truth, t: float, y: np.ndarray, seg: Segment) -> np.ndarray:
    """The truth ODE in physical variables from the validated vector functions (the pre-optimisation RHS)."""
    moon = truth.cfg.moon
    veh = truth.cfg.vehicle
    prim = moon.state(t / TU_S)
    r, vv = y[0:3] / DU_M, y[3:6] / VU_MPS
    a_t = accel_m(r, vv, prim)
    d, dd = y[6:9] / DU_M, y[9:12] / VU_MPS
    a_rel = diff_gravity(r, d, prim) + frame_accel(d, dd, prim)
    c_lm, w_li = omega_li_only(r, vv, a_t, prim)
    q, w = y[12:16], y[16:19]
    rcl = quat.dcm(q)
    force, torque = seg.force_torque(t)
    out = np.empty(19)
    out[0:3] = y[3:6]
    out[3:6] = a_t * AU_MPS2
    out[6:9] = y[9:12]
    out[9:12] = a_rel * AU_MPS2 + c_lm.T @ (rcl.T @ force) / veh.mass_kg
    out[12:16] = quat.derivative(q, w - rcl @ (w_li / TU_S))
    out[16:19] = euler_rate(veh.inertia_kgm2, np.linalg.inv(veh.inertia_kgm2), w, torque)
    return out


def _dynamics(truth: Truth, seg: Segment) -> SegmentDynamics:
    veh = truth.cfg.vehicle
    return SegmentDynamics(ChaserBody(truth.cfg.moon, veh.mass_kg, veh.inertia_kgm2), seg)


def _fired(truth: Truth) -> list[tuple[float, float]]:
    """Command four thrusters (force and torque) and return the breakpoint intervals of the period."""
    on = np.zeros(16)
    on[[1, 6, 9, 14]] = [0.03, 0.11, 0.05, 0.2]
    truth.thrusters.command(truth.t, on, 0.5)
    bps = truth.thrusters.breakpoints(truth.t, truth.t + 0.5)
    return list(zip(bps[:-1], bps[1:]))


@pytest.mark.parametrize("ideal", [True, False])
def test_scalar_rhs_equals_vector_functions(ideal: bool) -> None:
    truth = Truth(_cfg(ideal), 5)
    rng = np.random.default_rng(3)
    for a, b in _fired(truth):
        seg = truth.thrusters.segment(a, b)
        if ideal:
            dyn = _dynamics(truth, seg)
        else:   # T = 0 view of the same segment: the steady part only, z = y
            steady = Segment(a, b, 0.0, seg.force_a, seg.force_b, seg.torque_a, seg.torque_b, seg.mag_a, seg.mag_b)
            dyn, seg = _dynamics(truth, steady), steady
        assert not dyn.transient
        for _ in range(5):
            y = truth._y.copy()
            y[6:12] += rng.normal(size=6) * [300, 300, 300, 0.1, 0.1, 0.1]
            y[12:16] = quat.canonical(rng.normal(size=4))
            y[16:19] = rng.normal(size=3) * 0.01
            t = a + rng.uniform(0, b - a)
            got, ref = dyn.rhs(t, y), reference_rhs(truth, t, y, seg)
            scale = np.abs(ref) + ATOL * 1e-3
            # 1e-10 is rounding: the relative block sums terms ~1e4 larger than the result (frame terms)
            assert np.max(np.abs(got - ref) / scale) < 1e-10, (got - ref) / scale


def test_transient_variables_are_an_exact_change_of_variables() -> None:
    """d/dt to_state(t, z(t)) = f(t, y): the chain rule along ż = rhs(t, z), central differences."""
    truth = Truth(_cfg(), 5)
    checked = 0
    for a, b in _fired(truth):
        seg = truth.thrusters.segment(a, b)
        dyn = _dynamics(truth, seg)
        if not dyn.transient:
            continue
        for frac in (0.2, 0.7):
            t = a + frac * (b - a)
            z = truth._y.copy()
            z[12:16] = quat.canonical(z[12:16] + [0.0, 0.01, -0.02, 0.03])
            z[16:19] += [1e-3, -2e-3, 5e-4]
            zd = dyn.rhs(t, z)

            def central(h: float) -> np.ndarray:
                return (dyn.to_state(t + h, z + h * zd) - dyn.to_state(t - h, z - h * zd)) / (2 * h)
            h = 1e-3 * seg.time_constant_s
            ydot = (4.0 * central(h / 2) - central(h)) / 3.0       # Richardson: O(h^4)
            y = dyn.to_state(t, z)
            ref = reference_rhs(truth, t, y, seg)
            # Chaser blocks (the target block is z = y). The transient's share of these rates is ~1e-2
            # (|k| T against |ω|), so an algebra slip would show far above the 1e-7 bound; the second
            # term is the differences' rounding floor (segments whose tail has decayed to ~e^-18).
            for sl in (slice(9, 12), slice(12, 16), slice(16, 19)):
                floor = 10.0 * np.finfo(float).eps * np.linalg.norm(y[sl]) / h
                assert np.linalg.norm(ydot[sl] - ref[sl]) <= 1e-7 * np.linalg.norm(ref[sl]) + floor, sl
            checked += 1
    assert checked >= 4


def _reference_step(truth: Truth, y: np.ndarray, t0: float, on: np.ndarray) -> np.ndarray:
    """One control period in physical variables at 10x tighter tolerances (no change of variables)."""
    truth.thrusters.command(t0, on, 0.5)
    bps = truth.thrusters.breakpoints(t0, t0 + 0.5)
    for a, b in zip(bps[:-1], bps[1:]):
        seg = truth.thrusters.segment(a, b)
        sol = solve_ivp(lambda t, x, seg=seg: reference_rhs(truth, t, x, seg), (a, b), y, method="DOP853",
                        rtol=1e-12, atol=ATOL / 10)
        y = sol.y[:, -1].copy()
    y[12:16] = quat.canonical(y[12:16])
    truth.thrusters.prune(t0 + 0.5)
    return y


def test_truth_steps_equal_reference_integration() -> None:
    """8 non-ideal cycles (rise/fall transients, torques, tumbling chaser): fast path = reference."""
    fast, ref = Truth(_cfg(), 9), Truth(_cfg(), 9)
    rng = np.random.default_rng(4)
    y = ref._y.copy()
    y0 = y.copy()
    for k in range(8):
        on = np.zeros(16)
        idx = rng.choice(16, size=5, replace=False)
        on[idx] = rng.uniform(0.012, 0.3, size=5)
        fast.step(on, 0.5)
        y = _reference_step(ref, y, 0.5 * k, on)
    got = fast._y
    # Bounds ~5x the differences measured on this machine (target 2.9e-7 m, 6e-13 m/s; δ 4.5e-11 m;
    # δ̇, q, ω 6e-13); the original physical-variable integration at the same tolerances gave 4e-8 m,
    # 5e-13 m/s, 1e-12 m and 4-9e-13. As a disturbance over these 4 s the bounds are < 1e-12 m/s² and
    # < 1e-9 N·m, far below any unmodelled effect.
    assert np.linalg.norm(got[0:3] - y[0:3]) < 2e-6            # target, m (rtol 1e-11 of 7e7 m is 7e-4 m)
    assert np.linalg.norm(got[3:6] - y[3:6]) < 3e-12           # target, m/s
    assert np.linalg.norm(got[6:9] - y[6:9]) < 3e-10           # δ, m
    assert np.linalg.norm(got[9:12] - y[9:12]) < 3e-12         # δ̇, m/s
    assert np.linalg.norm(got[12:16] - y[12:16]) < 3e-12       # q_c/l
    assert np.linalg.norm(got[16:19] - y[16:19]) < 3e-12       # ω_c/i, rad/s
    # the run was not trivial: thrust changed the relative velocity and the rates
    assert np.linalg.norm(got[16:19] - y0[16:19]) > 1e-3 and fast.delta_v_mps > 0.05
