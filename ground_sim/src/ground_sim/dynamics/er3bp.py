"""Absolute ER3BP motion about the Moon, in the rotating frame M (seed notes 1.3, 1.5).

All quantities normalised (DU, TU). State ``y = [r, v]`` with r the position
w.r.t. the Moon and v = [ṙ]_M the velocity as seen in M, both in M components.

* ``gravity``: [B21] (4), the acceleration in a Moon-centred inertially oriented
  frame (direct Moon and Earth terms plus the indirect term of the accelerating
  origin);
* ``accel_m``: acceleration as seen in M (adds Coriolis, Euler and centrifugal
  terms of ω_m/i = ν̇ ẑ);
* ``jerk_m``: its time derivative as seen in M (seed notes 1.5), needed for
  the derivative of ω_l/m;
* ``diff_gravity``: g(r + ρ) - g(r) without the catastrophic cancellation
  at short range (Battin-style f(q) form, seed notes 1.4 numerical note).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ground_sim.dynamics.constants import DU_M, MOON_RADIUS_M, MU
from ground_sim.dynamics.primaries import MoonOrbit, PrimaryState
from ground_sim.dynamics.vec3 import cross, dot, mv

Arr = NDArray[np.float64]

# Stated integrator tolerances for absolute propagation (normalised state of order 0.1-1).
RTOL: float = 1e-12
ATOL: float = 1e-14


def _inv_cube_vec(x: Arr) -> Arr:
    r2 = dot(x, x)
    return x / (r2 * math.sqrt(r2))


def gravity(r: Arr, prim: PrimaryState, mu: float = MU) -> Arr:
    """[B21] (4): inertial acceleration of a body at r from the Moon (M components)."""
    d = r + prim.r_em_vec
    return -mu * _inv_cube_vec(r) - (1.0 - mu) * (_inv_cube_vec(d) - _inv_cube_vec(prim.r_em_vec))


def kepler_diff(x: Arr, delta: Arr) -> Arr:
    """(x+δ)/|x+δ|^3 - x/|x|^3 evaluated without cancellation for |δ| << |x|.

    With q = (2 x·δ + δ·δ)/|x|^2 (formed from small terms only), s^3 = (1+q)^{3/2} and
    s^3 - 1 = q (3 + 3q + q^2) / (1 + s^3), the difference is [δ - x (s^3 - 1)] / |x+δ|^3.
    """
    xx = dot(x, x)
    q = (2.0 * dot(x, delta) + dot(delta, delta)) / xx
    s3 = (1.0 + q) ** 1.5
    f = q * (3.0 + 3.0 * q + q * q) / (1.0 + s3)
    y = x + delta
    yy = dot(y, y)
    return (delta - x * f) / (yy * math.sqrt(yy))


def diff_gravity(r: Arr, rho: Arr, prim: PrimaryState, mu: float = MU) -> Arr:
    """g(r + ρ) - g(r): the NERM right-hand side [B20] (4) (the indirect term cancels)."""
    d = r + prim.r_em_vec
    return -mu * kepler_diff(r, rho) - (1.0 - mu) * kepler_diff(d, rho)


def frame_accel(r: Arr, v: Arr, prim: PrimaryState) -> Arr:
    """Apparent terms -2ω×v - ω̇×r - ω×(ω×r) of the rotating frame M."""
    w, wd = prim.omega, prim.omega_dot
    return -2.0 * cross(w, v) - cross(wd, r) - cross(w, cross(w, r))


def accel_m(r: Arr, v: Arr, prim: PrimaryState, mu: float = MU) -> Arr:
    """[r̈]_M = g - 2ω×v - ω̇×r - ω×(ω×r) (seed notes 1.3)."""
    return gravity(r, prim, mu) + frame_accel(r, v, prim)


def _grad_g(x: Arr) -> Arr:
    """G(x) = ∂(-x/|x|^3)/∂x = -(I - 3 x̂x̂ᵀ)/|x|^3."""
    rr = dot(x, x)
    n = math.sqrt(rr)
    return -(np.eye(3) - 3.0 * np.outer(x, x) / rr) / (rr * n)


def jerk_m(r: Arr, v: Arr, a: Arr, prim: PrimaryState, mu: float = MU) -> Arr:
    """d/dt|_M of [r̈]_M (seed notes 1.5), analytic."""
    d = r + prim.r_em_vec
    rd = prim.r_em_vec_dot
    gdot = mu * mv(_grad_g(r), v) + (1.0 - mu) * (mv(_grad_g(d), v + rd) - mv(_grad_g(prim.r_em_vec), rd))
    w, wd, wdd = prim.omega, prim.omega_dot, prim.omega_ddot
    return (gdot - 2.0 * cross(wd, v) - 2.0 * cross(w, a) - cross(wdd, r) - cross(wd, v)
            - cross(wd, cross(w, r)) - cross(w, cross(wd, r)) - cross(w, cross(w, v)))


def rhs(t: float, y: Arr, moon: MoonOrbit, mu: float = MU) -> Arr:
    """ODE right-hand side for one body, y = [r, v] in M, normalised."""
    prim = moon.state(t)
    r, v = y[:3], y[3:6]
    return np.concatenate((v, accel_m(r, v, prim, mu)))


def rhs_many(t: float, y: Arr, moon: MoonOrbit, mu: float = MU) -> Arr:
    """Several bodies stacked [r1, v1, r2, v2, ...], each with the plain absolute equations."""
    prim = moon.state(t)
    out = np.empty_like(y)
    for k in range(0, y.size, 6):
        r, v = y[k:k + 3], y[k + 3:k + 6]
        out[k:k + 3] = v
        out[k + 3:k + 6] = accel_m(r, v, prim, mu)
    return out


def jacobi(y: ArrayLike, mu: float = MU) -> float:
    """CR3BP Jacobi constant of a Moon-centred M state (e = 0 only).

    C = (x_b^2 + y_b^2) + 2(1-μ)/r_1 + 2μ/r_2 - |v|^2 with barycentric x_b = 1 - μ - x, y_b = -y.
    """
    s = np.asarray(y, dtype=np.float64)
    x, yy, z = s[0], s[1], s[2]
    r2 = math.sqrt(x * x + yy * yy + z * z)
    r1 = math.sqrt((x - 1.0) ** 2 + yy * yy + z * z)
    v2 = float(s[3:6] @ s[3:6])
    return (1.0 - mu - x) ** 2 + yy * yy + 2.0 * (1.0 - mu) / r1 + 2.0 * mu / r2 - v2


def moon_impact_event(radius_du: float = MOON_RADIUS_M / DU_M, offset: int = 0) -> Callable[..., float]:
    """Terminal solve_ivp event: |r| crosses the lunar radius (body at y[offset:offset+3])."""
    def event(t: float, y: Arr, *args: object) -> float:
        return float(np.linalg.norm(y[offset:offset + 3])) - radius_du
    event.terminal = True  # type: ignore[attr-defined]
    event.direction = -1.0  # type: ignore[attr-defined]
    return event


def propagate(y0: ArrayLike, t0: float, t1: float, moon: MoonOrbit, *, mu: float = MU,
              rtol: float = RTOL, atol: float = ATOL, dense: bool = False,
              t_eval: Sequence[float] | None = None, impact: bool = True) -> object:
    """Absolute propagation of one or several stacked bodies with DOP853 (scipy solve_ivp).

    Returns the scipy OdeResult; ``status == 1`` with a ``t_events`` entry means a Moon impact.
    """
    y = np.asarray(y0, dtype=np.float64)
    if y.ndim != 1 or y.size % 6 != 0 or not np.all(np.isfinite(y)):
        raise ValueError(f"state: expected finite [r, v] blocks of 6, got {y!r}")
    events = [moon_impact_event(offset=k) for k in range(0, y.size, 6)] if impact else None
    fun = rhs if y.size == 6 else rhs_many
    return solve_ivp(fun, (t0, t1), y, method="DOP853", rtol=rtol, atol=atol, args=(moon, mu),
                     dense_output=dense, t_eval=t_eval, events=events)
