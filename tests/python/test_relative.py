"""Relative models: ENERM vs two absolute propagations, ELERM limits (HCW, [U17] 2.57), quadratic error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from ground_sim.dynamics import er3bp, relative
from ground_sim.dynamics.constants import DU_M, TU_S, VU_MPS
from ground_sim.dynamics.lvlh import LvlhKinematics, kinematics
from ground_sim.dynamics.nrho import state_at_mean_anomaly
from ground_sim.dynamics.primaries import MoonOrbit

MOON = MoonOrbit(ecc=0.0549, nu0=0.4)
SIX_H = 6 * 3600.0 / TU_S


def _rel_from_abs(t: float, target: np.ndarray, chaser: np.ndarray, moon: MoonOrbit) -> np.ndarray:
    k = kinematics(t, target, moon)
    rho = k.c_lm @ (chaser[:3] - target[:3])
    rho_dot = k.c_lm @ (chaser[3:] - target[3:]) - np.cross(k.omega_lm, rho)
    return np.concatenate((rho, rho_dot))


def _abs_from_rel(t: float, target: np.ndarray, rel: np.ndarray, moon: MoonOrbit) -> np.ndarray:
    k = kinematics(t, target, moon)
    d = k.c_lm.T @ rel[:3]
    dd = k.c_lm.T @ (rel[3:] + np.cross(k.omega_lm, rel[:3]))
    return target + np.concatenate((d, dd))


@pytest.mark.parametrize("mean_anomaly_deg", [113.0, 330.0])
def test_enerm_equals_difference_of_absolute_propagations(mean_anomaly_deg: float) -> None:
    target0 = state_at_mean_anomaly(math.radians(mean_anomaly_deg))
    rel0 = np.array([-100.0, 20.0, 30.0]) / DU_M
    rel0 = np.concatenate((rel0, np.array([0.01, -0.02, 0.005]) / VU_MPS))
    chaser0 = _abs_from_rel(0.0, target0, rel0, MOON)
    sol = er3bp.propagate(np.concatenate((target0, chaser0)), 0.0, SIX_H, MOON, rtol=1e-13, atol=1e-16)
    yf = sol.y[:, -1]
    ref = _rel_from_abs(SIX_H, yf[:6], yf[6:], MOON)
    tf, rf = relative.propagate_relative("enerm", 0.0, SIX_H, target0, rel0, MOON)
    err_m = float(np.linalg.norm(rf[:3] - ref[:3]) * DU_M)
    print(f"ENERM vs absolute difference after 6 h (M={mean_anomaly_deg}): {err_m:.2e} m")
    assert err_m < 0.01
    assert np.linalg.norm(rf[3:] - ref[3:]) * VU_MPS < 1e-6
    assert np.allclose(tf, yf[:6], rtol=0, atol=1e-12)
    assert np.linalg.norm(rf[:3]) * DU_M > 100.0  # it moved: the test is not trivial


def _two_body_kin(nu: float, e: float, n: float) -> tuple[LvlhKinematics, float, float, float]:
    k = 1 + e * math.cos(nu)
    nud = n * k**2 / (1 - e**2) ** 1.5
    nudd = -2 * n**2 * e * math.sin(nu) * k**3 / (1 - e**2) ** 3
    mu_r3 = n**2 * (k / (1 - e**2)) ** 3
    a = 1.0
    r = a * (1 - e**2) / k
    kin = LvlhKinematics(c_lm=np.eye(3), omega_lm=np.zeros(3), omega_lm_dot=np.zeros(3),
                         omega_li=np.array([0.0, -nud, 0.0]), omega_li_dot=np.array([0.0, -nudd, 0.0]),
                         r_l=np.array([0.0, 0.0, -r]), r_em_l=np.array([1e9, 0.0, 0.0]), accel_m=np.zeros(3))
    return kin, nud, nudd, mu_r3


@pytest.mark.parametrize("e,nu", [(0.0, 0.3), (0.3, 1.2), (0.6, 4.0)])
def test_elerm_two_body_limit_is_urbina_ltv(e: float, nu: float) -> None:
    n = 1.0
    kin, nud, nudd, mu_r3 = _two_body_kin(nu, e, n)
    # mu = 1 puts the whole mass in the central body and removes the Earth term: the two-body limit
    a = relative.a_matrix_from(kin, mu=mu_r3 * float(np.linalg.norm(kin.r_l)) ** 3)
    a21 = np.array([[nud**2 - mu_r3, 0, nudd], [0, -mu_r3, 0], [-nudd, 0, nud**2 + 2 * mu_r3]])
    a22 = np.array([[0, 0, 2 * nud], [0, 0, 0], [-2 * nud, 0, 0]])
    assert np.allclose(a[3:, :3], a21, atol=1e-12)
    assert np.allclose(a[3:, 3:], a22, atol=1e-14)
    assert np.array_equal(a[:3, 3:], np.eye(3)) and not a[:3, :3].any()


def test_elerm_circular_two_body_is_hcw() -> None:
    n = 1.0754716e-3    # PRISMA mean motion, rad/s
    kin, _, _, mu_r3 = _two_body_kin(0.0, 0.0, n)
    a = relative.a_matrix_from(kin, mu=mu_r3 * float(np.linalg.norm(kin.r_l)) ** 3)
    dt = 900.0
    phi = expm(a * dt)
    w, s, c = n, math.sin(n * dt), math.cos(n * dt)
    # seed notes 1.13.4 (in-plane x, z) plus the y oscillator
    rr = np.array([[1, 6 * (w * dt - s)], [0, 4 - 3 * c]])
    rv = np.array([[4 / w * s - 3 * dt, 2 / w * (1 - c)], [-2 / w * (1 - c), s / w]])
    vr = np.array([[0, 6 * w * (1 - c)], [0, 3 * w * s]])
    vv = np.array([[4 * c - 3, 2 * s], [-2 * s, c]])
    ix = [0, 2]
    assert np.allclose(phi[np.ix_(ix, ix)], rr, atol=1e-9)
    assert np.allclose(phi[np.ix_(ix, [3, 5])], rv, atol=1e-7)
    assert np.allclose(phi[np.ix_([3, 5], ix)], vr, atol=1e-12)
    assert np.allclose(phi[np.ix_([3, 5], [3, 5])], vv, atol=1e-9)
    assert phi[1, 1] == pytest.approx(c) and phi[1, 4] == pytest.approx(s / w) and phi[4, 1] == pytest.approx(-w * s)


def test_elerm_error_grows_quadratically_with_separation() -> None:
    target0 = state_at_mean_anomaly(math.radians(113.0))
    t1 = SIX_H
    errs = []
    seps = (500.0, 1000.0, 2000.0, 4000.0)
    direction = np.array([-0.8, 0.36, 0.48])
    for d in seps:
        rel0 = np.concatenate((direction * d / DU_M, np.zeros(3)))
        _, rn = relative.propagate_relative("enerm", 0.0, t1, target0, rel0, MOON)
        _, rl = relative.propagate_relative("elerm", 0.0, t1, target0, rel0, MOON)
        errs.append(float(np.linalg.norm(rn[:3] - rl[:3]) * DU_M))
    slopes = np.diff(np.log(errs)) / np.diff(np.log(seps))
    print("ELERM - ENERM position error [m]:", errs, "log-log slopes:", slopes)
    assert np.all(np.abs(slopes - 2.0) < 0.05)


def test_c_models_equal_e_models_at_zero_eccentricity() -> None:
    circ = MoonOrbit(ecc=0.0, nu0=0.4)
    target0 = state_at_mean_anomaly(2.0)
    rel0 = np.array([1e-6, -2e-6, 0.5e-6, 1e-6, 0.0, -1e-6])
    for e_m, c_m in (("enerm", "cnerm"), ("elerm", "clerm")):
        ta, ra = relative.propagate_relative(e_m, 0.0, 0.05, target0, rel0, circ)
        tb, rb = relative.propagate_relative(c_m, 0.0, 0.05, target0, rel0, MOON)  # C-model ignores the ellipse
        assert np.allclose(ra, rb, rtol=1e-10, atol=0) and np.allclose(ta, tb, atol=1e-13)
    # ...while in the ER3BP the circular model differs measurably
    _, re = relative.propagate_relative("enerm", 0.0, 0.05, target0, rel0, MOON)
    _, rc = relative.propagate_relative("cnerm", 0.0, 0.05, target0, rel0, MOON)
    assert np.linalg.norm(re - rc) > 1e-3 * np.linalg.norm(re)


def test_stm_matches_linear_propagation_and_si_scaling() -> None:
    target0_si = state_at_mean_anomaly(1.0) * np.array([DU_M] * 3 + [VU_MPS] * 3)
    t1 = 3 * 3600.0
    phi, tf = relative.elerm_stm_si(0.0, t1, target0_si, MOON)
    x0 = np.array([-200.0, 10.0, 30.0, 0.02, 0.0, -0.01])
    _, x1 = relative.propagate_relative_si("elerm", 0.0, t1, target0_si, x0, MOON)
    assert np.allclose(phi @ x0, x1, rtol=1e-9, atol=1e-9)
    # A(t) in SI is the normalised A rescaled: check one element's units (1/s^2 block)
    a_si = relative.elerm_matrix_si(0.0, target0_si, MOON)
    a_nd = relative.elerm_matrix(0.0, target0_si / np.array([DU_M] * 3 + [VU_MPS] * 3), MOON)
    assert a_si[3, 0] == pytest.approx(a_nd[3, 0] / TU_S**2, rel=1e-14)
    sol = er3bp.propagate(target0_si / np.array([DU_M] * 3 + [VU_MPS] * 3), 0.0, t1 / TU_S, MOON)
    assert np.allclose(tf, sol.y[:, -1] * np.array([DU_M] * 3 + [VU_MPS] * 3), rtol=1e-9)


def test_unknown_model_is_refused() -> None:
    with pytest.raises(ValueError, match="relative model"):
        relative.propagate_relative("hcw", 0.0, 1.0, np.ones(6), np.zeros(6), MOON)
