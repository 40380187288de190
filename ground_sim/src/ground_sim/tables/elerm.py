"""ELERM transition model along the target orbit, built on the dynamics package's public functions.

The dynamics package (``ground_sim.dynamics``, physics engineer) owns the ER3BP, the target propagation and
the ELERM state matrix A(t) ([B20] (12)-(13), seed notes 1.6). This module only wires them together for the
table generators: the target is propagated once per leg with dense output
(``ground_sim.dynamics.er3bp.propagate``), and A(t) = ``elerm_matrix_si`` evaluated on it feeds
:class:`ground_sim.tables.transition.LtvModel`, which integrates the variational equations.

Times: ``leg_epoch_s`` is the leg start after the scenario epoch (t = 0 of the Moon's ellipse and of the
target state); the model's own times are seconds from the leg start, as in the flight tables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.constants import DU_M, TU_S, VU_MPS
from ground_sim.dynamics.er3bp import propagate
from ground_sim.dynamics.primaries import MoonOrbit
from ground_sim.dynamics.relative import elerm_matrix_si
from ground_sim.tables.transition import LtvModel

Arr = NDArray[np.float64]
_SCALE = np.array([DU_M] * 3 + [VU_MPS] * 3)


@dataclass
class TargetTrack:
    """The target's absolute state (M frame, SI) over [t0_s, t1_s] after the scenario epoch, dense."""

    moon: MoonOrbit
    t0_s: float
    t1_s: float
    _sol: object

    @classmethod
    def propagate(cls, moon: MoonOrbit, target_epoch_si: Arr, t0_s: float, t1_s: float) -> "TargetTrack":
        """Propagate from the scenario epoch (t = 0, state ``target_epoch_si``) and keep [t0_s, t1_s]."""
        if not (0.0 <= t0_s < t1_s and math.isfinite(t1_s)):
            raise ValueError(f"target track: expected 0 <= t0_s < t1_s, got {t0_s!r}, {t1_s!r}")
        sol = propagate(np.asarray(target_epoch_si, dtype=np.float64) / _SCALE, 0.0, t1_s / TU_S, moon,
                        dense=True)
        if getattr(sol, "status", -1) != 0:
            raise RuntimeError(f"target propagation failed or hit the Moon: {getattr(sol, 'message', '')}")
        return cls(moon, t0_s, t1_s, sol)

    def state_si(self, t_s: float) -> Arr:
        """Target [r, v] in M (m, m/s) at t_s after the scenario epoch."""
        if not (self.t0_s - 1e-6 <= t_s <= self.t1_s + 1e-6):
            raise ValueError(f"t_s: {t_s!r} outside the propagated span [{self.t0_s}, {self.t1_s}] s")
        return np.asarray(self._sol.sol(t_s / TU_S), dtype=np.float64) * _SCALE  # type: ignore[attr-defined]


def elerm_model(moon: MoonOrbit, target_epoch_si: Arr, leg_epoch_s: float, duration_s: float,
                label: str = "elerm") -> LtvModel:
    """Transition model of one leg: A(t) of the ELERM along the propagated target orbit."""
    track = TargetTrack.propagate(moon, target_epoch_si, leg_epoch_s, leg_epoch_s + duration_s)

    def a_of_t(t_rel_s: float) -> Arr:
        t_abs = leg_epoch_s + t_rel_s
        return elerm_matrix_si(t_abs, track.state_si(t_abs), moon)

    name = (f"{label}(e={moon.ecc:.17g}, nu0={moon.nu0:.17g} rad, leg epoch {leg_epoch_s:.17g} s, "
            f"T={duration_s:.17g} s)")
    return LtvModel(a_of_t, label=name)
