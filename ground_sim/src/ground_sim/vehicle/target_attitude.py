"""Target (Gateway) attitude limit cycle about the LVLH (seed notes G7, [B21] §3.3, §6.3).

Per axis a triangular dead-band bounce θ_i(t) = A_i tri(t/P_i + φ_i), P_i = 4 A_i / θ̇_i,
composed as R_tl = R1(θx) R2(θy) R3(θz) ([B21] (12)). ω_t/l in target axes follows
exactly from the Euler-angle rates (no small-angle approximation).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ground_sim import quaternion as quat
from ground_sim.vehicle.config import LimitCycleConfig

Arr = NDArray[np.float64]


def _tri(x: float) -> tuple[float, float]:
    """Unit triangle wave of period 1 (value in [-1, 1], zero at x = 0 rising) and its slope."""
    f = (x + 0.25) % 1.0
    if f < 0.5:
        return 4.0 * f - 1.0, 4.0
    return 3.0 - 4.0 * f, -4.0


class TargetLimitCycle:
    """Prescribed target attitude q_t/l(t), ω_t/l(t) (target body axes)."""

    def __init__(self, cfg: LimitCycleConfig) -> None:
        self._amp = cfg.amplitude_rad
        self._phase = cfg.phase
        with np.errstate(divide="ignore"):
            self._period = np.where(cfg.rate_rps > 0.0, 4.0 * cfg.amplitude_rad / np.maximum(cfg.rate_rps, 1e-300),
                                    math.inf)

    def angles(self, t_s: float) -> tuple[Arr, Arr]:
        """(θ, θ̇) per axis, rad and rad/s."""
        th, thd = np.zeros(3), np.zeros(3)
        for i in range(3):
            if self._amp[i] == 0.0 or not math.isfinite(self._period[i]):
                continue
            val, slope = _tri(t_s / self._period[i] + self._phase[i])
            th[i] = self._amp[i] * val
            thd[i] = self._amp[i] * slope / self._period[i]
        return th, thd

    def state(self, t_s: float) -> tuple[Arr, Arr]:
        """(q_t/l, ω_t/l in target axes) at time t."""
        (tx, ty, tz), (dx, dy, dz) = self.angles(t_s)
        # l -> a (about z), a -> b (about y), b -> t (about x): q_t/l = q_a/l ⊗ q_b/a ⊗ q_t/b.
        q = quat.mul(quat.mul(quat.axis_rotation(2, tz), quat.axis_rotation(1, ty)), quat.axis_rotation(0, tx))
        # ω = [θ̇x, 0, 0] + R1 [0, θ̇y, 0] + R1 R2 [0, 0, θ̇z], R_i the passive axis rotations, written out
        sx, cx, sy, cy = math.sin(tx), math.cos(tx), math.sin(ty), math.cos(ty)
        w = np.array([dx - dz * sy, dy * cx + dz * cy * sx, -dy * sx + dz * cy * cx])
        return quat.canonical(q), w
