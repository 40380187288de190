"""State-transition models Phi(t1, t0) for the impulsive guidance generators.

A model maps two times (seconds from the leg start) to the transition matrix of the relative state
``[position; velocity]`` in target LVLH (Fehse: x = V-bar, y = -H, z = R-bar toward the attracting body).
Two kinds:

* :class:`HcwModel` -- Hill-Clohessy-Wiltshire at a given mean motion, closed form ([U17] (4.7), (4.68)).
  ``plane=True`` keeps the in-plane state ``[x, z, vx, vz]`` (the thesis case), otherwise the full
  ``[x, y, z, vx, vy, vz]``.
* :class:`LtvModel` -- any linear time-varying model ``xdot = A(t) x`` with A supplied as a callable
  (the ELERM state matrix of the dynamics package along the target orbit); Phi is obtained by integrating
  the variational equations with scipy's DOP853.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

Matrix = NDArray[np.float64]


class TransitionModel(Protocol):
    """Anything that gives Phi(t1, t0) of the relative state; times in s from the leg start."""

    @property
    def position_dim(self) -> int:
        """2 for the in-plane state [x, z, vx, vz], 3 for [x, y, z, vx, vy, vz]."""
        ...

    @property
    def name(self) -> str:
        """Short label recorded in table provenance."""
        ...

    def transition(self, t0_s: float, t1_s: float) -> Matrix:
        """Phi(t1, t0), shape (2p, 2p)."""
        ...

    def transition_grid(self, t0_s: float, times_s: Sequence[float]) -> list[Matrix]:
        """Phi(t, t0) for every t in ``times_s`` (each >= t0), one integration where possible."""
        ...


def hcw_blocks(mean_motion_rad_s: float, dt_s: float) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    """In-plane HCW blocks Phi_rr, Phi_rv, Phi_vr, Phi_vv for state (x, z) ([U17] (4.68)).

    ``dt_s`` is the elapsed time t - t0 ([U17] (4.7) writes t where it means t - t0, G14).
    """
    w = mean_motion_rad_s
    s, c = math.sin(w * dt_s), math.cos(w * dt_s)
    prr = np.array([[1.0, 6.0 * (w * dt_s - s)], [0.0, 4.0 - 3.0 * c]])
    prv = np.array([[4.0 * s / w - 3.0 * dt_s, 2.0 * (1.0 - c) / w], [-2.0 * (1.0 - c) / w, s / w]])
    pvr = np.array([[0.0, 6.0 * w * (1.0 - c)], [0.0, 3.0 * w * s]])
    pvv = np.array([[4.0 * c - 3.0, 2.0 * s], [-2.0 * s, c]])
    return prr, prv, pvr, pvv


def hcw_transition(mean_motion_rad_s: float, dt_s: float, plane: bool) -> Matrix:
    """Closed-form HCW Phi(t0 + dt, t0); in-plane (4x4) or full (6x6, with the y oscillator)."""
    prr, prv, pvr, pvv = hcw_blocks(mean_motion_rad_s, dt_s)
    inplane = np.block([[prr, prv], [pvr, pvv]])
    if plane:
        return inplane
    w = mean_motion_rad_s
    s, c = math.sin(w * dt_s), math.cos(w * dt_s)
    full = np.zeros((6, 6))
    ip = [0, 2, 3, 5]  # x, z, vx, vz inside the 6-state
    full[np.ix_(ip, ip)] = inplane
    full[1, 1], full[1, 4], full[4, 1], full[4, 4] = c, s / w, -w * s, c
    return full


@dataclass(frozen=True)
class HcwModel:
    """Circular-orbit relative motion at a constant mean motion (rad/s)."""

    mean_motion_rad_s: float
    plane: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean_motion_rad_s) and self.mean_motion_rad_s > 0.0):
            raise ValueError(f"mean_motion_rad_s: expected a finite number > 0, got {self.mean_motion_rad_s!r}")

    @property
    def position_dim(self) -> int:
        return 2 if self.plane else 3

    @property
    def name(self) -> str:
        return f"hcw(n={self.mean_motion_rad_s:.17g} rad/s, {'in-plane' if self.plane else '3-D'})"

    def transition(self, t0_s: float, t1_s: float) -> Matrix:
        return hcw_transition(self.mean_motion_rad_s, t1_s - t0_s, self.plane)

    def transition_grid(self, t0_s: float, times_s: Sequence[float]) -> list[Matrix]:
        return [self.transition(t0_s, t) for t in times_s]


StateMatrixFn = Callable[[float], Matrix]


@dataclass
class LtvModel:
    """Phi of ``xdot = A(t) x`` by integrating ``Phi' = A(t) Phi`` (6x6, SI units, t in s from leg start).

    ``state_matrix`` must return the 6x6 A(t) of the relative state [rho; rhodot] in LVLH; for the mission
    it is the ELERM matrix of the dynamics package evaluated along the propagated target orbit.
    """

    state_matrix: StateMatrixFn
    label: str = "ltv"
    rtol: float = 1e-12
    atol: float = 1e-14
    _cache: dict[tuple[float, float], Matrix] = field(default_factory=dict, repr=False)

    @property
    def position_dim(self) -> int:
        return 3

    @property
    def name(self) -> str:
        return self.label

    def _rhs(self, t: float, y: Matrix) -> Matrix:
        a = self.state_matrix(t)
        return (a @ y.reshape(6, 6)).reshape(36)

    def transition_grid(self, t0_s: float, times_s: Sequence[float]) -> list[Matrix]:
        times = [float(t) for t in times_s]
        if not times:
            return []
        if min(times) < t0_s:
            raise ValueError("times_s: every time must be >= t0_s")
        t_end = max(times)
        if t_end == t0_s:
            return [np.eye(6) for _ in times]
        order = sorted(set(times))
        sol = solve_ivp(self._rhs, (t0_s, t_end), np.eye(6).reshape(36), method="DOP853",
                        t_eval=order, rtol=self.rtol, atol=self.atol)
        if not sol.success:
            raise RuntimeError(f"STM integration failed on [{t0_s}, {t_end}] s: {sol.message}")
        by_time = {t: sol.y[:, i].reshape(6, 6).copy() for i, t in enumerate(order)}
        return [by_time[t] for t in times]

    def transition(self, t0_s: float, t1_s: float) -> Matrix:
        key = (float(t0_s), float(t1_s))
        if key not in self._cache:
            self._cache[key] = self.transition_grid(t0_s, [t1_s])[0]
        return self._cache[key].copy()
