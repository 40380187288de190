"""Thruster allocation: the minimum-sum-duty LP of [B21] eq 33 and the look-up table built from it (G10).

B_s (6 x 16) maps thruster forces to the body wrench tau = [Fx, Fy, Fz, Nx, Ny, Nz] (N, N*m); column i is
[d_i; p_i x d_i] for the unit direction d_i and position p_i (body axes, about the CoM). For a duty vector
delta in [0, 1]^16 the mean wrench over a PWM period is F_max B_s delta.

* :func:`optimal_allocation` -- [B21] eq 33, min 1^T delta s.t. F_max B_s delta = tau, 0 <= delta <= 1,
  solved by HiGHS every call (the simulator's per-cycle reference). A demand beyond the thrusters' reach is
  scaled down uniformly to the largest feasible fraction (reported), then allocated.
* :func:`build_lut` -- the same LP for the 12 signed unit demands +-e_i; among the optimal duty vectors a
  second LP picks the one with the smallest largest duty (spreads the work over symmetric thrusters), and the
  support is then re-solved exactly so that F_max B_s L_i = +-e_i to rounding.
* :func:`lut_allocation` -- the on-board law: delta = sum_i max(tau_i, 0) L_i^+ + max(-tau_i, 0) L_i^-,
  scaled uniformly if any duty exceeds 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

Arr = NDArray[np.float64]
AXES = ("Fx", "Fy", "Fz", "Nx", "Ny", "Nz")
HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


class AllocationError(RuntimeError):
    """The thruster layout cannot produce a demanded wrench (or HiGHS failed)."""


@dataclass(frozen=True)
class ThrusterLayout:
    """force_n: thrust of each thruster (N); positions_m, directions: (n, 3) in chaser body axes."""

    force_n: float
    positions_m: Arr
    directions: Arr

    def __post_init__(self) -> None:
        if self.positions_m.shape != self.directions.shape or self.positions_m.shape[1:] != (3,):
            raise ValueError(f"positions_m/directions: expected matching (n, 3) arrays, got "
                             f"{self.positions_m.shape} and {self.directions.shape}")
        norms = np.linalg.norm(self.directions, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ValueError(f"directions[{int(np.argmax(np.abs(norms - 1.0)))}]: expected a unit vector")
        if not self.force_n > 0.0:
            raise ValueError(f"force_n: expected a number > 0, got {self.force_n!r}")

    @property
    def count(self) -> int:
        return int(self.positions_m.shape[0])

    def b_matrix(self) -> Arr:
        """B_s, 6 x n: column i = [d_i; p_i x d_i] ([B21] (30)-(32))."""
        torque = np.cross(self.positions_m, self.directions)
        return np.vstack([self.directions.T, torque.T])

    def wrench(self, duty: Arr) -> Arr:
        """Mean wrench [N, N*m] of a duty vector."""
        return self.force_n * (self.b_matrix() @ duty)


def layout_from_vehicle(source: str | None = None) -> ThrusterLayout:
    """The chaser's thrusters from the vehicle file (the physics package's loader and validation)."""
    from ground_sim.vehicle.config import load_vehicle

    t = load_vehicle(source).thrusters
    return ThrusterLayout(float(t.force_n), np.array(t.positions_m, dtype=np.float64),
                          np.array(t.directions, dtype=np.float64))


def _min_fuel(layout: ThrusterLayout, tau: Arr) -> Arr | None:
    n = layout.count
    res = linprog(np.ones(n), A_eq=layout.force_n * layout.b_matrix(), b_eq=tau, bounds=[(0.0, 1.0)] * n,
                  method="highs", options=HIGHS_OPTIONS)
    if res.status == 2:
        return None
    if res.status != 0:
        raise AllocationError(f"HiGHS failed on the allocation LP: status {res.status}, {res.message}")
    return np.asarray(res.x, dtype=np.float64)


def _max_fraction(layout: ThrusterLayout, tau: Arr) -> float:
    """Largest s in [0, 1] with s * tau reachable (LP over [delta, s])."""
    n = layout.count
    a_eq = np.hstack([layout.force_n * layout.b_matrix(), -tau.reshape(6, 1)])
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(c, A_eq=a_eq, b_eq=np.zeros(6), bounds=[(0.0, 1.0)] * (n + 1), method="highs",
                  options=HIGHS_OPTIONS)
    if res.status != 0:
        raise AllocationError(f"HiGHS failed on the reach LP: status {res.status}, {res.message}")
    return float(res.x[-1])


@dataclass(frozen=True)
class Allocation:
    duty: Arr  # (n,) in [0, 1]
    scale: float  # fraction of the demand delivered (1 unless the demand was out of reach)


def optimal_allocation(layout: ThrusterLayout, tau: Arr) -> Allocation:
    """[B21] eq 33 for one demand (the per-cycle optimal reference)."""
    tau = np.asarray(tau, dtype=np.float64)
    if not np.any(tau):
        return Allocation(np.zeros(layout.count), 1.0)
    duty = _min_fuel(layout, tau)
    if duty is not None:
        return Allocation(np.clip(duty, 0.0, 1.0), 1.0)
    s = _max_fraction(layout, tau)
    duty = _min_fuel(layout, s * (1.0 - 1e-12) * tau)
    if duty is None:
        raise AllocationError(f"demand {tau.tolist()} is unreachable even scaled by {s:g}")
    return Allocation(np.clip(duty, 0.0, 1.0), s * (1.0 - 1e-12))


def _balanced_unit_entry(layout: ThrusterLayout, tau: Arr) -> Arr:
    n = layout.count
    b = layout.force_n * layout.b_matrix()
    first = _min_fuel(layout, tau)
    if first is None:
        raise AllocationError(f"unit demand {tau.tolist()} is not reachable by the layout (rank or signs)")
    fuel = float(np.sum(first))
    # Second LP: same demand, fuel no worse than optimal (+1e-12 relative), minimise the largest duty t.
    a_ub = np.vstack([np.hstack([np.eye(n), -np.ones((n, 1))]), np.append(np.ones(n), 0.0)])
    b_ub = np.append(np.zeros(n), fuel * (1.0 + 1e-12))
    c = np.zeros(n + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=np.hstack([b, np.zeros((6, 1))]), b_eq=tau,
                  bounds=[(0.0, 1.0)] * (n + 1), method="highs", options=HIGHS_OPTIONS)
    if res.status != 0:
        raise AllocationError(f"HiGHS failed on the balancing LP: status {res.status}, {res.message}")
    duty = np.asarray(res.x[:n], dtype=np.float64)
    # Exact polish on the support: the minimum-norm solution of B_S x = tau keeps the balanced split and
    # removes the solver's feasibility tolerance from the table.
    support = duty > 1e-9 * float(np.max(duty))
    x, *_ = np.linalg.lstsq(b[:, support], tau, rcond=None)
    polished = np.zeros(n)
    polished[support] = x
    if np.any(polished < 0.0) or np.max(np.abs(b @ polished - tau)) > 1e-14 * max(1.0, float(np.max(np.abs(tau)))):
        return duty  # polishing left the cone (should not happen for a vertex support): keep the LP point
    return polished


@dataclass(frozen=True)
class ThrusterLut:
    """L^+ and L^- (6 x n): duty per unit of positive / negative demand on each axis (per N or per N*m)."""

    pos: Arr
    neg: Arr
    layout: ThrusterLayout


def build_lut(layout: ThrusterLayout) -> ThrusterLut:
    if np.linalg.matrix_rank(layout.b_matrix()) != 6:
        raise AllocationError("thruster layout: B_s has rank < 6, the wrench space is not spanned")
    pos = np.array([_balanced_unit_entry(layout, e) for e in np.eye(6)])
    neg = np.array([_balanced_unit_entry(layout, -e) for e in np.eye(6)])
    return ThrusterLut(pos, neg, layout)


def build_failed_luts(layout: ThrusterLayout) -> list[ThrusterLut]:
    """One LUT per single-thruster failure: entry f is :func:`build_lut` of the layout without thruster f,
    its column f zero (the isolated thruster is never commanded). Raises if any remaining 15 cannot span
    the wrench space (the layout is then not single-fault tolerant)."""
    out = []
    for f in range(layout.count):
        keep = np.array([j != f for j in range(layout.count)])
        sub = ThrusterLayout(layout.force_n, layout.positions_m[keep], layout.directions[keep])
        try:
            lut = build_lut(sub)
        except AllocationError as e:
            raise AllocationError(f"thruster {f} isolated: {e}") from e
        pos = np.zeros((6, layout.count))
        neg = np.zeros((6, layout.count))
        pos[:, keep] = lut.pos
        neg[:, keep] = lut.neg
        out.append(ThrusterLut(pos, neg, layout))
    return out


def lut_allocation(lut: ThrusterLut, tau: Arr) -> Allocation:
    """The on-board law (G10): superpose the signed unit entries, then scale uniformly if saturated."""
    tau = np.asarray(tau, dtype=np.float64)
    duty = np.maximum(tau, 0.0) @ lut.pos + np.maximum(-tau, 0.0) @ lut.neg
    peak = float(np.max(duty)) if duty.size else 0.0
    if peak > 1.0:
        return Allocation(duty / peak, 1.0 / peak)
    return Allocation(duty, 1.0)


def fuel_delta_v(layout: ThrusterLayout, duties: Arr, period_s: float, mass_kg: float) -> float:
    """Integral of the thrust acceleration over a duty history ([B21] Table 5's measure), m/s."""
    return float(np.sum(duties) * layout.force_n * period_s / mass_kg)
