"""Two-impulse transfers between hold points from LTV transition data: adjoint method and forward STM.

Adjoint (dual system) method, [B21] A1-A19 with the seed-notes corrections (G11): with y = x (C = I) the dual
system dxbar/deta = A(t_f - eta)^T xbar (A4) is integrated from eta = 0 with xbar(0) = e_i for every output
i; its fundamental matrix Psi(eta) gives the stacked dual responses Xbar(t_f - t_0) = Psi(t_f - t_0)^T
(= the response of y(t_f) to x_0, (A12)) and Ybar(t_f - t_1) = (B^T Psi(t_f - t_1))^T (the response to an
impulse at t_1, theorem (A6)). The impulses are then (A14)-(A19) with the full x_0:
    d1 = Ybar_rho(t_f - t_1)^-1 (rho_f - Xbar_rho x_0)
    d2 = rhodot_f - Xbar_rhodot x_0 - Ybar_rhodot(t_f - t_1) d1          (t_2 = t_f)
Forward method: the same quantities from Phi(t_f, t_0) and Phi(t_f, t_1) integrated forward in time. The
two are mathematically equal (Xbar = Phi(t_f, t_0), Ybar = Phi(t_f, t_1) B); the test checks it numerically.
The first impulse is at the leg start (t_1 = t_0); a later t_1 includes free drift (G11).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ground_sim.tables.transition import LtvModel

Arr = NDArray[np.float64]
B_IMPULSE = np.vstack([np.zeros((3, 3)), np.eye(3)])  # impulses change the velocity only


@dataclass(frozen=True)
class TransferData:
    """What the flight code needs for one leg (LVLH, SI; times from the leg start)."""

    duration_s: float  # t_f - t_0
    t1_s: float  # first impulse time
    x_f0: Arr  # Xbar(t_f - t_0) = Phi(t_f, t_0), 6x6
    y_f1: Arr  # Ybar(t_f - t_1) = Phi(t_f, t_1) B, 6x3
    rho0_m: Arr
    rhodot0_mps: Arr
    rhof_m: Arr
    rhodotf_mps: Arr
    dv1_mps: Arr
    dv2_mps: Arr
    method: str

    @property
    def y_rho_inv(self) -> Arr:
        return np.linalg.inv(self.y_f1[:3])

    @property
    def y_rhodot(self) -> Arr:
        return self.y_f1[3:]

    def total_dv_mps(self) -> float:
        return float(np.linalg.norm(self.dv1_mps) + np.linalg.norm(self.dv2_mps))


def impulses(x_f0: Arr, y_f1: Arr, x0: Arr, rhof: Arr, rhodotf: Arr) -> tuple[Arr, Arr]:
    """(A14)-(A19) with the full x_0 (G11); also the on-board law of transfer_table.h."""
    d1 = np.linalg.solve(y_f1[:3], rhof - x_f0[:3] @ x0)
    d2 = rhodotf - x_f0[3:] @ x0 - y_f1[3:] @ d1
    return d1, d2


def dual_fundamental(state_matrix: Callable[[float], Arr], t_f: float, etas: list[float], rtol: float = 1e-12,
                     atol: float = 1e-14) -> list[Arr]:
    """Psi(eta) of the dual system dPsi/deta = A(t_f - eta)^T Psi, Psi(0) = I, at the requested eta >= 0."""
    def rhs(eta: float, y: Arr) -> Arr:
        return (state_matrix(t_f - eta).T @ y.reshape(6, 6)).reshape(36)
    order = sorted(set(etas))
    if order[-1] == 0.0:
        return [np.eye(6) for _ in etas]
    sol = solve_ivp(rhs, (0.0, order[-1]), np.eye(6).reshape(36), method="DOP853", t_eval=order,
                    rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"dual-system integration failed: {sol.message}")
    by_eta = {e: sol.y[:, i].reshape(6, 6) for i, e in enumerate(order)}
    return [by_eta[e] for e in etas]


def _check(duration_s: float, t1_s: float) -> None:
    if not (duration_s > 0.0 and 0.0 <= t1_s < duration_s):
        raise ValueError(f"t1_s: expected 0 <= t1_s < duration_s = {duration_s!r}, got {t1_s!r}")


def adjoint_transfer(model: LtvModel, duration_s: float, rho0: Arr, rhodot0: Arr, rhof: Arr, rhodotf: Arr,
                     t1_s: float = 0.0) -> TransferData:
    """[B21] A1-A19: transfer data from the dual system integrated backward from t_f."""
    _check(duration_s, t1_s)
    psi0, psi1 = dual_fundamental(model.state_matrix, duration_s, [duration_s, duration_s - t1_s],
                                  model.rtol, model.atol)
    x_f0 = psi0.T
    y_f1 = (B_IMPULSE.T @ psi1).T
    x0 = np.concatenate([rho0, rhodot0])
    d1, d2 = impulses(x_f0, y_f1, x0, rhof, rhodotf)
    return TransferData(duration_s, t1_s, x_f0, y_f1, rho0, rhodot0, rhof, rhodotf, d1, d2, "adjoint")


def forward_transfer(model: LtvModel, duration_s: float, rho0: Arr, rhodot0: Arr, rhof: Arr, rhodotf: Arr,
                     t1_s: float = 0.0) -> TransferData:
    """The same from the forward STM: Phi(t_f, t_0) and Phi(t_f, t_1) B."""
    _check(duration_s, t1_s)
    x_f0 = model.transition(0.0, duration_s)
    y_f1 = (model.transition(t1_s, duration_s) if t1_s > 0.0 else x_f0) @ B_IMPULSE
    x0 = np.concatenate([rho0, rhodot0])
    d1, d2 = impulses(x_f0, y_f1, x0, rhof, rhodotf)
    return TransferData(duration_s, t1_s, x_f0, y_f1, rho0, rhodot0, rhof, rhodotf, d1, d2, "forward")
