"""Chaser rigid body (Euler equations, P_c) and the target limit cycle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ground_sim import quaternion as quat
from ground_sim.vehicle.config import LimitCycleConfig, load_vehicle
from ground_sim.vehicle.rigid_body import euler_rate, p_c, p_c_printed
from ground_sim.vehicle.target_attitude import TargetLimitCycle

INERTIA = load_vehicle().inertia_kgm2


def test_pc_equals_numerical_jacobian_and_corrected_print() -> None:
    w0 = np.array([1e-3, -2e-3, 3e-3])
    h = 1e-7
    jac = np.zeros((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        f = lambda w: -np.cross(w, INERTIA @ w)  # noqa: E731
        jac[:, k] = (f(w0 + e) - f(w0 - e)) / (2 * h)
    assert np.allclose(p_c(INERTIA, w0), jac, atol=1e-10)
    assert np.allclose(p_c_printed(INERTIA, w0), jac, atol=1e-10)


def test_torque_free_motion_conserves_energy_and_momentum_norm() -> None:
    inv = np.linalg.inv(INERTIA)
    w0 = np.array([0.02, 0.05, -0.03])

    def f(t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate((quat.derivative(y[:4], y[4:]), euler_rate(INERTIA, inv, y[4:], np.zeros(3))))
    sol = solve_ivp(f, (0, 600), np.concatenate((quat.IDENTITY, w0)), method="DOP853", rtol=1e-12, atol=1e-14)
    wf, qf = sol.y[4:, -1], sol.y[:4, -1]
    e0, ef = w0 @ INERTIA @ w0, wf @ INERTIA @ wf
    assert ef == pytest.approx(e0, rel=1e-10)
    # angular momentum is constant in the inertial frame: H_I = R^T (I ω)
    h0 = INERTIA @ w0
    hf = quat.dcm(qf).T @ (INERTIA @ wf)
    assert np.allclose(hf, h0, rtol=0, atol=1e-8 * np.linalg.norm(h0))
    assert not np.allclose(wf, w0, atol=1e-3)  # the asymmetric body really tumbled


def test_limit_cycle_bounds_period_and_kinematics() -> None:
    cfg = LimitCycleConfig(amplitude_rad=np.radians([5.0, 5.0, 5.0]), rate_rps=np.array([0.0019] * 3),
                           phase=np.array([0.0, 0.3, 0.7]))
    lc = TargetLimitCycle(cfg)
    period = 4 * np.radians(5.0) / 0.0019
    assert period == pytest.approx(183.7, abs=0.1)   # seed notes G7
    ts = np.linspace(0, 400, 2001)
    th = np.array([lc.angles(t)[0] for t in ts])
    assert np.max(np.abs(th)) <= np.radians(5.0) + 1e-15
    assert np.max(th[:, 0]) > np.radians(4.99)
    assert np.allclose(lc.angles(17.0)[0], lc.angles(17.0 + period)[0], atol=1e-12)
    # ω_t/l (target axes) is the rate of q_t/l: compare with a central difference away from bounces
    h = 1e-4
    for t in (3.0, 57.0, 120.0):
        q, w = lc.state(t)
        qd = (lc.state(t + h)[0] - lc.state(t - h)[0]) / (2 * h)
        assert np.allclose(qd, quat.derivative(q, w), atol=1e-9)
