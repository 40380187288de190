"""Relative translational models in the target LVLH: ENERM, ELERM, CNERM, CLERM ([B20] (11)-(13)).

Each propagates the target's absolute state in M together with the chaser's
relative state in L. E-models use the given Moon ellipse; C-models the CR3BP
(e = 0) — "the same equations with the CR3BP" [B20]. Normalised inside;
the ``*_si`` helpers take and return SI (m, m/s, s).

Public API for the table generators (STMs of the ELERM / CLERM):

* ``elerm_matrix(t, target, moon)`` -> the 6x6 A(t) of seed notes 1.6 (normalised);
* ``elerm_matrix_si(t_s, target_si, moon)`` -> the same for a state in m, m/s, time in s;
* ``elerm_stm_si(t0_s, t1_s, target0_si, moon)`` -> (Φ(t1, t0) in SI, target state at t1 in SI);
* ``propagate_relative_si(model, t0_s, t1_s, target0_si, rel0_si, moon)`` -> (target1_si, rel1_si).

Target states are [r, v] in M (position from the Moon, velocity seen in M);
relative states [ρ, ρ̇] in the target's LVLH (derivative seen in L).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ground_sim.dynamics.constants import DU_M, MU, TU_S, VU_MPS
from ground_sim.dynamics.er3bp import ATOL, RTOL, accel_m, jerk_m, kepler_diff
from ground_sim.dynamics.lvlh import LvlhKinematics, kinematics_from
from ground_sim.dynamics.primaries import MoonOrbit
from ground_sim.dynamics.vec3 import cross

Arr = NDArray[np.float64]
MODELS: tuple[str, ...] = ("enerm", "elerm", "cnerm", "clerm")

# Absolute tolerance of the relative block (normalised; 1e-20 DU = 4e-12 m): error control
# on the relative state is then set by RTOL, whatever the separation.
ATOL_REL: float = 1e-20


def _skew(w: Arr) -> Arr:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _target_kin(t: float, target: Arr, moon: MoonOrbit, mu: float) -> tuple[Arr, LvlhKinematics]:
    prim = moon.state(t)
    r, v = target[:3], target[3:6]
    a = accel_m(r, v, prim, mu)
    kin = kinematics_from(r, v, a, jerk_m(r, v, a, prim, mu), prim)
    return a, kin


def enerm_accel(rho: Arr, rho_dot: Arr, kin: LvlhKinematics, mu: float = MU) -> Arr:
    """[B20] (11): [ρ̈]_L of the nonlinear model, cancellation-free differential gravity."""
    w, wd = kin.omega_li, kin.omega_li_dot
    dg = -mu * kepler_diff(kin.r_l, rho) - (1.0 - mu) * kepler_diff(kin.r_l + kin.r_em_l, rho)
    return dg - 2.0 * cross(w, rho_dot) - cross(wd, rho) - cross(w, cross(w, rho))


def a_matrix_from(kin: LvlhKinematics, mu: float = MU) -> Arr:
    """A(t) of [B20] (12)-(13) / seed notes 1.6 from the LVLH kinematics."""
    om = _skew(kin.omega_li)
    omd = _skew(kin.omega_li_dot)
    r = kin.r_l
    d = kin.r_l + kin.r_em_l
    rn2, dn2 = float(r @ r), float(d @ d)
    grav = (-mu / rn2**1.5 * (np.eye(3) - 3.0 * np.outer(r, r) / rn2)
            - (1.0 - mu) / dn2**1.5 * (np.eye(3) - 3.0 * np.outer(d, d) / dn2))
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, :3] = -omd - om @ om + grav
    a[3:, 3:] = -2.0 * om
    return a


def elerm_matrix(t: float, target: ArrayLike, moon: MoonOrbit, mu: float = MU) -> Arr:
    """ELERM state matrix A(t) (normalised) for the target state [r, v] in M at time t (TU)."""
    _, kin = _target_kin(t, np.asarray(target, dtype=np.float64), moon, mu)
    return a_matrix_from(kin, mu)


def _scale() -> Arr:
    return np.array([DU_M] * 3 + [VU_MPS] * 3)


def elerm_matrix_si(t_s: float, target_si: ArrayLike, moon: MoonOrbit, mu: float = MU) -> Arr:
    """A(t) for a relative state in m, m/s and time in s (target [r, v] in M, SI)."""
    s = _scale()
    a = elerm_matrix(t_s / TU_S, np.asarray(target_si, dtype=np.float64) / s, moon, mu)
    return (s[:, None] * a / s[None, :]) / TU_S


def _moon_for(model: str, moon: MoonOrbit) -> MoonOrbit:
    if model not in MODELS:
        raise ValueError(f"relative model: expected one of {', '.join(MODELS)}, got {model!r}")
    return MoonOrbit(ecc=0.0, nu0=moon.nu0) if model.startswith("c") else moon


def relative_rhs(model: str, moon: MoonOrbit, mu: float = MU) -> Callable[[float, Arr], Arr]:
    """RHS for y = [target r, v (M), ρ, ρ̇ (L)] (12 states, normalised)."""
    linear = model.endswith("lerm")
    m = _moon_for(model, moon)

    def f(t: float, y: Arr) -> Arr:
        a, kin = _target_kin(t, y[:6], m, mu)
        rho, rho_dot = y[6:9], y[9:12]
        if linear:
            rel = a_matrix_from(kin, mu) @ y[6:12]
        else:
            rel = np.concatenate((rho_dot, enerm_accel(rho, rho_dot, kin, mu)))
        return np.concatenate((y[3:6], a, rel))
    return f


def propagate_relative(model: str, t0: float, t1: float, target0: ArrayLike, rel0: ArrayLike,
                       moon: MoonOrbit, mu: float = MU, rtol: float = RTOL) -> tuple[Arr, Arr]:
    """Propagate target and relative state with one of the four models (normalised)."""
    y0 = np.concatenate((np.asarray(target0, dtype=np.float64), np.asarray(rel0, dtype=np.float64)))
    if y0.shape != (12,) or not np.all(np.isfinite(y0)):
        raise ValueError(f"state: expected finite target [6] and relative [6] states, got {y0!r}")
    atol = np.array([ATOL] * 6 + [ATOL_REL] * 6)
    sol = solve_ivp(relative_rhs(model, moon, mu), (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"relative propagation failed: {sol.message}")
    yf = sol.y[:, -1]
    return yf[:6].copy(), yf[6:].copy()


def propagate_relative_si(model: str, t0_s: float, t1_s: float, target0_si: ArrayLike, rel0_si: ArrayLike,
                          moon: MoonOrbit, mu: float = MU) -> tuple[Arr, Arr]:
    """SI wrapper of ``propagate_relative``: states in m, m/s; times in s."""
    s = _scale()
    tf, rf = propagate_relative(model, t0_s / TU_S, t1_s / TU_S, np.asarray(target0_si) / s,
                                np.asarray(rel0_si) / s, moon, mu)
    return tf * s, rf * s


def elerm_stm(t0: float, t1: float, target0: ArrayLike, moon: MoonOrbit, mu: float = MU,
              rtol: float = RTOL) -> tuple[Arr, Arr]:
    """Φ(t1, t0) of the ELERM (or CLERM if moon is circular) and the target at t1, normalised."""
    def f(t: float, y: Arr) -> Arr:
        a, kin = _target_kin(t, y[:6], moon, mu)
        phi = y[6:].reshape(6, 6)
        return np.concatenate((y[3:6], a, (a_matrix_from(kin, mu) @ phi).ravel()))
    y0 = np.concatenate((np.asarray(target0, dtype=np.float64), np.eye(6).ravel()))
    atol = np.array([ATOL] * 6 + [1e-14] * 36)
    sol = solve_ivp(f, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"STM propagation failed: {sol.message}")
    yf = sol.y[:, -1]
    return yf[6:].reshape(6, 6), yf[:6].copy()


def elerm_stm_si(t0_s: float, t1_s: float, target0_si: ArrayLike, moon: MoonOrbit,
                 mu: float = MU) -> tuple[Arr, Arr]:
    """Φ(t1, t0) for a relative state in m, m/s (times in s) and the target state at t1 (SI)."""
    s = _scale()
    phi, tf = elerm_stm(t0_s / TU_S, t1_s / TU_S, np.asarray(target0_si) / s, moon, mu)
    return s[:, None] * phi / s[None, :], tf * s
