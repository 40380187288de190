"""LVLH kinematics (seed notes 1.5): ω_l/m and its derivative against finite differences."""

from __future__ import annotations

import numpy as np

from ground_sim.dynamics import er3bp, lvlh
from ground_sim.dynamics.vec3 import cross
from ground_sim.dynamics.nrho import nrho_9_2
from ground_sim.dynamics.primaries import MoonOrbit, PrimaryState

MOON = MoonOrbit(ecc=0.0549, nu0=1.1)


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0.0]])


def test_frame_axes() -> None:
    orb = nrho_9_2()
    r, v = orb.state0[:3], orb.state0[3:]
    c = lvlh.dcm_lm(r, v)
    assert np.allclose(c @ c.T, np.eye(3), atol=1e-15)
    assert np.allclose(c[2], -r / np.linalg.norm(r))                # z = R-bar toward the Moon
    h = np.cross(r, v)
    assert np.allclose(c[1], -h / np.linalg.norm(h))                # y = -H
    assert float(c[0] @ v) > 0.0                                    # x along the velocity side


def test_omega_and_derivative_equal_finite_differences_along_the_orbit() -> None:
    orb = nrho_9_2()
    sol = er3bp.propagate(orb.state0, 0.0, 0.78, MOON, dense=True)
    h = 1e-6
    for t in (0.05, 0.4, 0.7, 0.74, 0.76):   # the last ones within ~0.02 TU of perilune
        y = sol.sol(t)
        k = lvlh.kinematics(t, y, MOON)
        kp, km = lvlh.kinematics(t + h, sol.sol(t + h), MOON), lvlh.kinematics(t - h, sol.sol(t - h), MOON)
        cdot = (kp.c_lm - km.c_lm) / (2 * h)
        # Ċ_LM = -[ω_l/m]× C_LM
        w_fd = -cdot @ k.c_lm.T
        w_fd = np.array([w_fd[2, 1], w_fd[0, 2], w_fd[1, 0]])
        assert np.linalg.norm(w_fd - k.omega_lm) < 1e-6 * np.linalg.norm(k.omega_lm), t
        wd_fd = (kp.omega_lm - km.omega_lm) / (2 * h)
        assert np.linalg.norm(wd_fd - k.omega_lm_dot) < 1e-5 * np.linalg.norm(k.omega_lm_dot), t
        # composition [B21] (9)-(10): ω_l/i and its derivative in L
        assert np.allclose(k.omega_li, k.omega_lm + k.c_lm @ MOON.state(t).omega)
        wli_fd = (kp.omega_li - km.omega_li) / (2 * h)
        assert np.linalg.norm(wli_fd - k.omega_li_dot) < 1e-5 * np.linalg.norm(k.omega_li_dot), t


def test_keplerian_limit_is_urbina_omega() -> None:
    """Two-body orbit, non-rotating frame: ω_l/m = -ν̇ Ŷ and ω̇ = -ν̈ Ŷ ([U17] (2.17), (2.46))."""
    e, p = 0.3, 1.0
    zero = np.zeros(3)
    prim = PrimaryState(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, np.array([1e9, 0, 0]), zero, zero, zero, zero)
    for nu in (0.2, 1.5, 3.0):
        rn = p / (1 + e * np.cos(nu))
        r = rn * np.array([np.cos(nu), np.sin(nu), 0.0])
        v = np.sqrt(1 / p) * np.array([-np.sin(nu), e + np.cos(nu), 0.0])
        a = -r / rn**3
        j = -(v / rn**3 - 3 * r * float(r @ v) / rn**5)
        k = lvlh.kinematics_from(r, v, a, j, prim)
        nud = np.sqrt(1 / p**3) * (1 + e * np.cos(nu)) ** 2
        nudd = -2 * e * np.sin(nu) * (1 + e * np.cos(nu)) ** 3 / p**3
        assert np.allclose(k.omega_lm, [0, -nud, 0], atol=1e-14)
        assert np.allclose(k.omega_lm_dot, [0, -nudd, 0], atol=1e-13)
