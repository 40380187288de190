"""The 9:2 southern L2 NRHO of the target (seed notes G4) and its placement on the ER3BP.

``correct_nrho`` runs a fixed-period single-shooting differential correction
in the CR3BP (M frame, Moon-centred): the orbit is symmetric about the x-z
plane, so starting at apolune on y = 0 with v = [0, ẏ0, 0], it must cross
y = 0 again at half the period with v_x = v_z = 0. The three free parameters
(x0, z0, ẏ0) are corrected with the state transition matrix until those three
conditions hold. The period is 2/9 of the synodic month (9:2 resonance).

"Mean anomaly" of the target (seed notes G4): M = 2π (t - t_peri)/P; the
apolune start has M = π. ``state_at_mean_anomaly`` propagates the corrected
CR3BP orbit to the requested M; placing that state at t = 0 in an ER3BP with
a given Moon true anomaly is the scenario epoch ([B21] §7: HP0 at M ≈ 113°).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ground_sim import memo
from ground_sim.dynamics.constants import MU, SYNODIC_MONTH_S, TU_S
from ground_sim.dynamics.er3bp import ATOL, RTOL, _grad_g, accel_m
from ground_sim.dynamics.primaries import CR3BP

Arr = NDArray[np.float64]

# Seed notes G4 reference apolune state (Moon-centred M, normalised) and period.
G4_STATE: Arr = np.array([-0.0340228, 0.0, -0.1819912, 0.0, 0.1029303, 0.0])
G4_BARYCENTRIC: tuple[float, float, float] = (1.0218727880, -0.1819911597, -0.1029302619)
G4_PERIOD_TU: float = 1.50914955
PERIOD_9_2_TU: float = 2.0 / 9.0 * SYNODIC_MONTH_S / TU_S
_MAX_NEWTON = 20


@dataclass(frozen=True)
class Nrho:
    """A corrected periodic CR3BP orbit: apolune state (M, normalised) and period (TU)."""

    state0: Arr
    period: float
    residual: float       # |[y, vx, vz]| at the half period after correction
    iterations: int


def g4_barycentric_to_m() -> Arr:
    """The G4 barycentric values mapped to M (rotation by 180° about z, origin at the Moon)."""
    x, z, vy = G4_BARYCENTRIC
    return np.array([1.0 - MU - x, 0.0, z, 0.0, -vy, 0.0])


def _stm_rhs(t: float, y: Arr) -> Arr:
    prim = CR3BP.state(t)
    r, v = y[:3], y[3:6]
    a = accel_m(r, v, prim)
    d = r + prim.r_em_vec
    # Jacobian of [r̈]_M w.r.t. (r, v) in the CR3BP rotating frame (ω = ẑ).
    grav = MU * _grad_g(r) + (1.0 - MU) * _grad_g(d)
    cent = np.diag([1.0, 1.0, 0.0])
    cor = np.array([[0.0, 2.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    jac = np.zeros((6, 6))
    jac[:3, 3:] = np.eye(3)
    jac[3:, :3] = grav + cent
    jac[3:, 3:] = cor
    phi = y[6:].reshape(6, 6)
    return np.concatenate((v, a, (jac @ phi).ravel()))


def _half_period_map(s0: Arr, half: float) -> tuple[Arr, Arr]:
    y0 = np.concatenate((s0, np.eye(6).ravel()))
    sol = solve_ivp(_stm_rhs, (0.0, half), y0, method="DOP853", rtol=RTOL, atol=ATOL)
    if not sol.success:
        raise RuntimeError(f"NRHO correction: propagation failed: {sol.message}")
    yf = sol.y[:, -1]
    return yf[:6], yf[6:].reshape(6, 6)


def correct_nrho(guess: Arr | None = None, period: float = PERIOD_9_2_TU, tol: float = 1e-12) -> Nrho:
    """Fixed-period differential correction of the symmetric NRHO (see module docstring)."""
    s = np.array(G4_STATE if guess is None else guess, dtype=np.float64)
    rows, cols = [1, 3, 5], [0, 2, 4]
    res = math.inf
    for it in range(1, _MAX_NEWTON + 1):
        sf, phi = _half_period_map(s, 0.5 * period)
        g = sf[rows]
        res = float(np.linalg.norm(g))
        if res < tol:
            return Nrho(state0=s, period=period, residual=res, iterations=it)
        dx = np.linalg.solve(phi[np.ix_(rows, cols)], -g)
        s[cols] += dx
    raise RuntimeError(f"NRHO correction did not converge (residual {res:.3e})")


def _cache_file() -> Path | None:
    """Where the corrected orbit is memoised across processes (``ground_sim.memo``), or None.

    The key hashes the correction's own code and inputs and the numpy/scipy versions, so a change to any
    of them computes afresh; the stored floats are exact (``float.hex``).
    """
    import scipy

    from ground_sim.dynamics import constants, er3bp, primaries

    return memo.path_for("nrho-9-2", [*(Path(m) for m in (__file__, er3bp.__file__, constants.__file__,
                                                           primaries.__file__)),
                                      f"{np.__version__} {scipy.__version__} {PERIOD_9_2_TU.hex()}",
                                      G4_STATE.tobytes()])


def _load(path: Path | None) -> Nrho | None:
    d = memo.load(path)
    try:
        return Nrho(state0=np.array(memo.floats(d["state0"])), period=float.fromhex(d["period"]),
                    residual=float.fromhex(d["residual"]), iterations=int(d["iterations"]))
    except (ValueError, KeyError, TypeError):
        return None   # absent or unreadable: compute it again


def _store(path: Path | None, o: Nrho) -> None:
    memo.store(path, {"state0": memo.hex_floats(o.state0.tolist()), "period": o.period.hex(),
                      "residual": o.residual.hex(), "iterations": o.iterations})


@lru_cache(maxsize=1)
def nrho_9_2() -> Nrho:
    """The corrected 9:2 NRHO: computed once per machine and code version (the correction takes ~2 CPU s,
    a quarter of a short SIL run), then read back bit for bit."""
    path = _cache_file()
    if (o := _load(path)) is not None:
        return o
    o = correct_nrho()
    _store(path, o)
    return o


def state_at_mean_anomaly(mean_anomaly_rad: float, orbit: Nrho | None = None) -> Arr:
    """CR3BP state (M, normalised) at target mean anomaly M (perilune M = 0, apolune M = π)."""
    if not math.isfinite(mean_anomaly_rad):
        raise ValueError(f"target mean anomaly: expected a finite angle, got {mean_anomaly_rad!r}")
    o = orbit or nrho_9_2()
    dt = ((mean_anomaly_rad - math.pi) % (2.0 * math.pi)) / (2.0 * math.pi) * o.period
    if dt == 0.0:
        return o.state0.copy()
    sol = solve_ivp(lambda t, y: np.concatenate((y[3:], accel_m(y[:3], y[3:], CR3BP.state(t)))),
                    (0.0, dt), o.state0, method="DOP853", rtol=RTOL, atol=ATOL)
    return sol.y[:, -1].copy()
