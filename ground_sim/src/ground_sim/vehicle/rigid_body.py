"""Chaser rigid-body attitude: full Euler equations and the [B20] linearisation matrix P_c.

SI: inertia kg·m², rates rad/s, torques N·m, body (principal) axes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground_sim.dynamics.vec3 import cross

Arr = NDArray[np.float64]


def skew(w: ArrayLike) -> Arr:
    x, y, z = np.asarray(w, dtype=np.float64)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def euler_rate(inertia: Arr, inertia_inv: Arr, w: Arr, torque: Arr) -> Arr:
    """ω̇ = I⁻¹ (N - ω × Iω) ([B20] (5), [B21] (11)): the full, nonlinear Euler equations."""
    return inertia_inv @ (torque - cross(w, inertia @ w))


def p_c(inertia: Arr, w: ArrayLike) -> Arr:
    """P_c = -∂(ω × Iω)/∂ω = [Iω]× - [ω]× I ([B20] (14) with the G6 typo corrected)."""
    wv = np.asarray(w, dtype=np.float64)
    return skew(inertia @ wv) - skew(wv) @ inertia


def p_c_printed(inertia: Arr, w: ArrayLike) -> Arr:
    """P_c element by element as in [B20] (14) for diagonal I, with (2,1) read as (I^z - I^x) ω^z."""
    ix, iy, iz = np.diag(inertia)
    wx, wy, wz = np.asarray(w, dtype=np.float64)
    return np.array([
        [0.0, (iy - iz) * wz, (iy - iz) * wy],
        [(iz - ix) * wz, 0.0, (iz - ix) * wx],
        [(ix - iy) * wy, (ix - iy) * wx, 0.0],
    ])
