"""Normalised Earth–Moon units of [B20] and their SI values (seed notes 1.2).

Inside ``ground_sim.dynamics`` lengths are in DU (the Moon's semi-major axis),
times in TU (1/n) and G(M_e + M_m) = 1. Everything outside is SI; convert at
the boundary with the factors below.
"""

from __future__ import annotations

MU: float = 1.215e-2                 # Moon / (Earth + Moon) mass ratio [B21] §3.2
DU_M: float = 384_400e3              # m, Moon semi-major axis [B20]
N_RADPS: float = 2.661699e-6         # rad/s, Moon mean motion [B20]
TU_S: float = 1.0 / N_RADPS          # s (375 699.5 s = 4.348 d)
VU_MPS: float = DU_M / TU_S          # m/s (1 023.157 m/s)
AU_MPS2: float = DU_M / TU_S**2      # m/s^2 (2.7233e-3 m/s^2)
MOON_ECC_DEFAULT: float = 0.0549     # seed notes G5
MOON_RADIUS_M: float = 1_737.4e3     # mean lunar radius (IAU), used for the impact event
SYNODIC_MONTH_S: float = 29.530589 * 86_400.0   # Sun-relative lunar month, sets the 9:2 NRHO period
