"""The Moon's Keplerian ellipse about the Earth in normalised units (seed notes 1.2).

With a = 1 and n = 1 the Moon's mean anomaly is M(t) = M0 + t. The frame M
(Moon-centred, x toward the Earth, z along the orbit normal) rotates with
angular velocity ω_m/i = ν̇ ẑ; the Moon's position relative to the Earth is
r_em = [-r, 0, 0] in M components. e = 0 gives the CR3BP (ν̇ = 1, r = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.constants import MOON_ECC_DEFAULT

_KEPLER_MAX_ITER = 30


@dataclass(frozen=True)
class PrimaryState:
    """Primaries' geometry at one instant, normalised units, M components."""

    nu: float               # Moon true anomaly, rad (continuous, not wrapped)
    nu_dot: float           # rad/TU
    nu_ddot: float          # rad/TU^2
    nu_dddot: float         # rad/TU^3
    r_em: float             # Earth–Moon distance, DU
    r_em_dot: float         # DU/TU
    r_em_vec: NDArray[np.float64]      # Moon w.r.t. Earth, [-r_em, 0, 0]
    r_em_vec_dot: NDArray[np.float64]  # its derivative as seen in M, [-r_em_dot, 0, 0]
    omega: NDArray[np.float64]         # ω_m/i in M, [0, 0, ν̇]
    omega_dot: NDArray[np.float64]     # [0, 0, ν̈]
    omega_ddot: NDArray[np.float64]    # [0, 0, ν⃛]


@dataclass(frozen=True)
class MoonOrbit:
    """The Moon's ellipse: eccentricity and true anomaly at t = 0 (rad)."""

    ecc: float = MOON_ECC_DEFAULT
    nu0: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ecc) and 0.0 <= self.ecc < 1.0):
            raise ValueError(f"moon.ecc: expected 0 <= e < 1, got {self.ecc!r}")
        if not math.isfinite(self.nu0):
            raise ValueError(f"moon.nu0: expected a finite angle, got {self.nu0!r}")

    @property
    def circular(self) -> bool:
        return self.ecc == 0.0

    def mean_anomaly0(self) -> float:
        e = self.ecc
        # E from ν with the half-angle form, then Kepler's equation.
        big_e = 2.0 * math.atan(math.sqrt((1.0 - e) / (1.0 + e)) * math.tan(0.5 * self.nu0))
        # keep the revolution count of nu0 so that nu(0) == nu0 exactly in branch
        turns = round((self.nu0 - big_e) / (2.0 * math.pi))
        big_e += 2.0 * math.pi * turns
        return big_e - e * math.sin(big_e)

    @cached_property
    def _m0(self) -> float:
        # The truth evaluates ν(t) ~10^4 times per second: compute the epoch's mean anomaly once.
        return self.mean_anomaly0()

    @cached_property
    def _consts(self) -> tuple[float, float, float, float, float]:
        """(p, p^1.5, p^3, √p, β) of the ellipse, p = 1 - e² (semi-latus rectum, a = 1)."""
        e = self.ecc
        p = 1.0 - e * e
        return p, p**1.5, p**3, math.sqrt(p), e / (1.0 + math.sqrt(1.0 - e * e))

    def true_anomaly(self, t: float) -> float:
        """ν(t), rad, continuous in t (no 2π wrap)."""
        e = self.ecc
        if e == 0.0:
            return self.nu0 + t
        m = self._m0 + t
        big_e = m + e * math.sin(m)
        for _ in range(_KEPLER_MAX_ITER):
            f = big_e - e * math.sin(big_e) - m
            d = f / (1.0 - e * math.cos(big_e))
            big_e -= d
            if abs(d) < 1e-15 * max(1.0, abs(big_e)):
                break
        beta = self._consts[4]
        # ν - E written without the tan(E/2) branch cut: smooth in E.
        return big_e + 2.0 * math.atan2(beta * math.sin(big_e), 1.0 - beta * math.cos(big_e))

    def scalars(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(ν, ν̇, ν̈, ν⃛, r_em, ṙ_em) at t as plain floats (the truth's hot path; ``state`` wraps them)."""
        e = self.ecc
        nu = self.true_anomaly(t)
        s, c = math.sin(nu), math.cos(nu)
        p, p15, p3, sqrt_p, _ = self._consts
        k = 1.0 + e * c
        k3 = k**3
        nu_dot = k * k / p15
        nu_ddot = -2.0 * e * s * k3 / p3
        nu_dddot = -2.0 * e * (c * k3 - 3.0 * e * s * s * k * k) / p3 * nu_dot
        return nu, nu_dot, nu_ddot, nu_dddot, p / k, e * s / sqrt_p

    def state(self, t: float) -> PrimaryState:
        nu, nu_dot, nu_ddot, nu_dddot, r, r_dot = self.scalars(t)
        return PrimaryState(
            nu=nu, nu_dot=nu_dot, nu_ddot=nu_ddot, nu_dddot=nu_dddot, r_em=r, r_em_dot=r_dot,
            r_em_vec=np.array([-r, 0.0, 0.0]), r_em_vec_dot=np.array([-r_dot, 0.0, 0.0]),
            omega=np.array([0.0, 0.0, nu_dot]), omega_dot=np.array([0.0, 0.0, nu_ddot]),
            omega_ddot=np.array([0.0, 0.0, nu_dddot]),
        )


CR3BP = MoonOrbit(ecc=0.0, nu0=0.0)
