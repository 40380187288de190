"""Primaries' motion, absolute ER3BP equations, differential gravity, jerk, Jacobi constant."""

from __future__ import annotations

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest

from ground_sim.dynamics import er3bp
from ground_sim.dynamics.constants import DU_M, MU, TU_S, VU_MPS
from ground_sim.dynamics.nrho import G4_STATE, nrho_9_2
from ground_sim.dynamics.primaries import CR3BP, MoonOrbit

MOON = MoonOrbit(ecc=0.0549, nu0=0.7)


def test_units() -> None:
    assert TU_S == pytest.approx(375_699.9, abs=0.1)  # seed notes round it to 375 699.5
    assert VU_MPS == pytest.approx(1023.157, abs=1e-3)


def test_true_anomaly_epoch_and_derivatives() -> None:
    assert MOON.true_anomaly(0.0) == pytest.approx(0.7, abs=1e-14)
    h = 1e-4
    for t in (0.0, 1.3, 4.0, 9.5):
        s = MOON.state(t)
        sp, sm = MOON.state(t + h), MOON.state(t - h)
        assert (sp.nu - sm.nu) / (2 * h) == pytest.approx(s.nu_dot, rel=1e-8)
        assert (sp.nu_dot - sm.nu_dot) / (2 * h) == pytest.approx(s.nu_ddot, abs=1e-8)
        assert (sp.nu_ddot - sm.nu_ddot) / (2 * h) == pytest.approx(s.nu_dddot, abs=1e-8)
        assert (sp.r_em - sm.r_em) / (2 * h) == pytest.approx(s.r_em_dot, abs=1e-9)
        # Keplerian two-body radial equation with G(Me+Mm) = 1: r̈ - r ν̇² = -1/r²
        r_dd = (sp.r_em - 2 * s.r_em + sm.r_em) / h**2
        assert r_dd - s.r_em * s.nu_dot**2 == pytest.approx(-1.0 / s.r_em**2, abs=1e-6)
    # one anomalistic period is 2π TU
    assert MOON.true_anomaly(2 * math.pi) - MOON.true_anomaly(0.0) == pytest.approx(2 * math.pi, abs=1e-12)


def test_cr3bp_is_circular() -> None:
    s = CR3BP.state(3.0)
    assert (s.nu_dot, s.nu_ddot, s.r_em) == (1.0, 0.0, 1.0)


def test_differential_gravity_is_cancellation_free() -> None:
    r = G4_STATE[:3].copy()
    prim = MOON.state(0.3)
    getcontext().prec = 50
    for rho_m in (1.0, 100.0, 1e4):
        rho = np.array([0.3, -0.5, 0.8]) / np.sqrt(0.98) * rho_m / DU_M
        # reference: the naive difference in 50-digit decimal arithmetic (exact inputs)
        rl, pl, el = ([Decimal(float(c)) for c in x] for x in (r, rho, prim.r_em_vec))
        mu = Decimal(MU)

        def g(x: list[Decimal]) -> list[Decimal]:
            d = [a + b for a, b in zip(x, el)]
            nx = sum(c * c for c in x).sqrt() ** 3
            nd = sum(c * c for c in d).sqrt() ** 3
            ne = sum(c * c for c in el).sqrt() ** 3
            return [-mu * a / nx - (1 - mu) * (b / nd - c / ne) for a, b, c in zip(x, d, el)]
        gp, g0 = g([a + b for a, b in zip(rl, pl)]), g(rl)
        ref = np.array([float(a - b) for a, b in zip(gp, g0)])
        got = er3bp.diff_gravity(r, rho, prim)
        naive = er3bp.gravity(r + rho, prim) - er3bp.gravity(r, prim)
        err = np.linalg.norm(got - ref) / np.linalg.norm(ref)
        assert err < 1e-12, (rho_m, err)
        if rho_m <= 100.0:
            # the naive double-precision form is orders of magnitude worse: the reason for the new form
            assert np.linalg.norm(naive - ref) / np.linalg.norm(ref) > 100 * err


def test_jerk_equals_finite_difference_of_acceleration() -> None:
    sol = er3bp.propagate(G4_STATE, 0.0, 0.8, MOON, dense=True)
    h = 2e-6
    for t in (0.1, 0.5, 0.74):  # the last one near perilune
        y, yp, ym = sol.sol(t), sol.sol(t + h), sol.sol(t - h)
        a = er3bp.accel_m(y[:3], y[3:], MOON.state(t))
        ap = er3bp.accel_m(yp[:3], yp[3:], MOON.state(t + h))
        am = er3bp.accel_m(ym[:3], ym[3:], MOON.state(t - h))
        j = er3bp.jerk_m(y[:3], y[3:], a, MOON.state(t))
        fd = (ap - am) / (2 * h)
        assert np.linalg.norm(j - fd) < 1e-6 * np.linalg.norm(j)


def test_jacobi_conserved_over_a_period() -> None:
    orb = nrho_9_2()
    sol = er3bp.propagate(orb.state0, 0.0, orb.period, CR3BP, t_eval=np.linspace(0, orb.period, 60))
    c = np.array([er3bp.jacobi(y) for y in sol.y.T])
    c0 = er3bp.jacobi(orb.state0)
    rel = float(np.max(np.abs(c - c0)) / abs(c0))
    print(f"Jacobi max relative drift over one period: {rel:.2e}")
    assert rel < 1e-10


def test_rotating_frame_equations_match_inertial_integration() -> None:
    """The M-frame equations equal an independent integration in Moon-centred inertial axes."""
    from scipy.integrate import solve_ivp
    y0 = np.array([-0.02, 0.01, -0.15, 0.03, 0.11, -0.01])
    t1 = 0.4
    sol_m = er3bp.propagate(y0, 0.0, t1, MOON)

    def rot(theta: float) -> np.ndarray:  # M components -> inertial components
        c, s = math.cos(theta), math.sin(theta)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])

    def f(t: float, y: np.ndarray) -> np.ndarray:
        p = MOON.state(t)
        c = rot(p.nu - MOON.nu0)
        r = y[:3]
        rem = c @ p.r_em_vec
        d = r + rem
        g = -MU * r / np.linalg.norm(r) ** 3 - (1 - MU) * (d / np.linalg.norm(d) ** 3 - rem / np.linalg.norm(rem) ** 3)
        return np.concatenate((y[3:], g))
    w0 = MOON.state(0.0).omega
    yi0 = np.concatenate((y0[:3], y0[3:] + np.cross(w0, y0[:3])))
    soli = solve_ivp(f, (0, t1), yi0, method="DOP853", rtol=1e-12, atol=1e-14)
    p1 = MOON.state(t1)
    c1 = rot(p1.nu - MOON.nu0)
    r_m = c1.T @ soli.y[:3, -1]
    v_m = c1.T @ soli.y[3:, -1] - np.cross(p1.omega, r_m)
    assert np.allclose(sol_m.y[:3, -1], r_m, atol=1e-11)
    assert np.allclose(sol_m.y[3:, -1], v_m, atol=1e-10)
