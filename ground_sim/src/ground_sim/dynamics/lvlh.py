"""Target LVLH frame L (Fehse) and its angular velocity from the target state (seed notes 1.1, 1.5).

x = V-bar, y = -H (h = r × [ṙ]_M, the velocity seen from M), z = R-bar (toward
the Moon). ω_l/m and its derivative are analytic in the target's position,
velocity, acceleration and jerk in M — no finite differences. Normalised units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.constants import MU
from ground_sim.dynamics.er3bp import accel_m, jerk_m
from ground_sim.dynamics.primaries import MoonOrbit, PrimaryState
from ground_sim.dynamics.vec3 import cross, dot, mv, norm

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class LvlhKinematics:
    """LVLH geometry at one instant (normalised units, L components unless stated)."""

    c_lm: Arr              # 3x3, maps M components to L components
    omega_lm: Arr          # ω_l/m, rad/TU
    omega_lm_dot: Arr      # [ω̇_l/m]_L, rad/TU^2
    omega_li: Arr          # ω_l/i = ω_l/m + C_LM ω_m/i
    omega_li_dot: Arr      # [ω̇_l/i]_L ([B21] (10))
    r_l: Arr               # target position w.r.t. the Moon, L components
    r_em_l: Arr            # Moon w.r.t. Earth, L components
    accel_m: Arr           # target [r̈]_M (M components)


def dcm_lm(r: Arr, v: Arr) -> Arr:
    """C_LM from the target position and M-relative velocity."""
    h = cross(r, v)
    k = -r / norm(r)
    j = -h / norm(h)
    i = cross(j, k)
    return np.vstack((i, j, k))


def kinematics_from(r: Arr, v: Arr, a: Arr, jerk: Arr, prim: PrimaryState) -> LvlhKinematics:
    """Seed notes 1.5 steps 2-3, given a and j (as seen in M)."""
    h = cross(r, v)
    hn = norm(h)
    rn = norm(r)
    zh = h / hn
    rdot = dot(r, v) / rn
    hdot = dot(h, cross(r, a)) / hn
    za = dot(zh, a)
    zj = dot(zh, jerk)
    w_lm = np.array([0.0, -hn / rn**2, -rn / hn * za])
    wd_lm = np.array([
        0.0,
        -hdot / rn**2 + 2.0 * hn * rdot / rn**3,
        -rn / hn * ((rdot / rn - 2.0 * hdot / hn) * za + zj),
    ])
    c = dcm_lm(r, v)
    w_mi = mv(c, prim.omega)
    w_li = w_lm + w_mi
    wd_li = wd_lm + mv(c, prim.omega_dot) - cross(w_lm, w_mi)
    return LvlhKinematics(c_lm=c, omega_lm=w_lm, omega_lm_dot=wd_lm, omega_li=w_li, omega_li_dot=wd_li,
                          r_l=mv(c, r), r_em_l=mv(c, prim.r_em_vec), accel_m=a)


def kinematics(t: float, target: Arr, moon: MoonOrbit, mu: float = MU) -> LvlhKinematics:
    """LVLH kinematics of a target state [r, v] (M, normalised) at time t (TU)."""
    prim = moon.state(t)
    r, v = target[:3], target[3:6]
    a = accel_m(r, v, prim, mu)
    return kinematics_from(r, v, a, jerk_m(r, v, a, prim, mu), prim)


def omega_li_only(r: Arr, v: Arr, a: Arr, prim: PrimaryState) -> tuple[Arr, Arr]:
    """(C_LM, ω_l/i in L) without the jerk: enough for attitude kinematics."""
    h = cross(r, v)
    hn = norm(h)
    rn = norm(r)
    c = dcm_lm(r, v)
    w_lm = np.array([0.0, -hn / rn**2, -rn / hn * dot(h, a) / hn])
    return c, w_lm + mv(c, prim.omega)
