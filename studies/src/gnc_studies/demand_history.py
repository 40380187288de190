"""A representative final-approach wrench-demand history, to compare LUT and optimal allocation.

The full closed-loop scenario (flight SDRE + simulator) is not what the table generator should depend on, so
this is a small, seeded, self-contained closed loop of the last metres before berthing:

* translation: the chaser CoM follows a minimum-jerk reference from rho0 to the port-contact distance along
  V-bar in ``duration_s``, with a PD law on navigation estimates (WAC noise: 2 % of range along the line of
  sight and 0.2 % laterally, velocity noise per [B21] eq 23) -- double-integrator plant, since over minutes at
  10 m the ELERM terms are ~1e-9 m/s^2, far below the control accelerations;
* attitude: per-axis small-angle tracking of the target's triangular limit cycle (vehicle file, seed notes G7)
  with a PD law on noisy attitude and rate.

Each control period yields one body wrench demand [Fx, Fy, Fz, Nx, Ny, Nz]. The allocators deliver the same
wrench, so one history serves both. Used for the LUT-vs-optimal fuel figure ([B21] Table 5's direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class ApproachSetup:
    mass_kg: float
    inertia_kgm2: Arr  # (3,) principal moments
    limit_amplitude_rad: Arr  # (3,)
    limit_rate_rps: Arr  # (3,)
    limit_phase: Arr  # (3,) fraction of a period
    rho0_m: Arr = field(default_factory=lambda: np.array([-10.0, 0.3, -0.2]))
    # CoM separation at port contact (chaser port 0.4 m + target port 2.5 m, vehicle file)
    rho_contact_m: Arr = field(default_factory=lambda: np.array([-2.9, 0.0, 0.0]))
    duration_s: float = 900.0
    period_s: float = 1.0
    range_sigma_frac: float = 0.02
    lateral_sigma_frac: float = 0.002
    velocity_noise_per_s: float = 0.01
    attitude_sigma_rad: float = math.radians(0.01)
    rate_sigma_rps: float = 1e-5
    trans_wn_rps: float = 0.02
    att_wn_rps: float = 0.2
    zeta: float = 0.9


def setup_from_vehicle(source: str | None = None) -> ApproachSetup:
    from ground_sim.vehicle.config import load_vehicle

    v = load_vehicle(source)
    lc = v.target_attitude
    return ApproachSetup(float(v.mass_kg), np.diag(v.inertia_kgm2).astype(np.float64),
                         np.asarray(lc.amplitude_rad, dtype=np.float64), np.asarray(lc.rate_rps, dtype=np.float64),
                         np.asarray(lc.phase, dtype=np.float64),
                         range_sigma_frac=v.sensors.wac_range_sigma_frac,
                         lateral_sigma_frac=v.sensors.wac_lateral_sigma_frac,
                         velocity_noise_per_s=v.sensors.velocity_noise_sigma_per_s,
                         attitude_sigma_rad=v.sensors.attitude_sigma_rad)


def _triangle(t: float, amp: Arr, rate: Arr, phase: Arr) -> tuple[Arr, Arr]:
    """Per-axis triangular limit cycle: angle and rate."""
    ang, rt = np.zeros(3), np.zeros(3)
    for i in range(3):
        if amp[i] == 0.0:
            continue
        per = 4.0 * amp[i] / rate[i]
        s = (t / per + phase[i]) % 1.0
        if s < 0.25:
            ang[i], rt[i] = 4.0 * amp[i] * s, rate[i]
        elif s < 0.75:
            ang[i], rt[i] = amp[i] * (2.0 - 4.0 * s), -rate[i]
        else:
            ang[i], rt[i] = amp[i] * (4.0 * s - 4.0), rate[i]
    return ang, rt


def _min_jerk(t: float, T: float, a: Arr, b: Arr) -> tuple[Arr, Arr, Arr]:
    s = min(max(t / T, 0.0), 1.0)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    d = b - a
    return a + p * d, dp * d, ddp * d


def demand_history(setup: ApproachSetup, seed: int = 1) -> Arr:
    """(cycles, 6) body wrench demands [N, N*m], one per control period."""
    rng = np.random.default_rng(seed)
    n = int(round(setup.duration_s / setup.period_s))
    dt = setup.period_s
    rho, vel = setup.rho0_m.astype(np.float64).copy(), np.zeros(3)
    ang, rate = np.zeros(3), np.zeros(3)
    wt, wa, z = setup.trans_wn_rps, setup.att_wn_rps, setup.zeta
    out = np.zeros((n, 6))
    for k in range(n):
        t = k * dt
        r = float(np.linalg.norm(rho))
        sig = np.array([setup.range_sigma_frac, setup.lateral_sigma_frac, setup.lateral_sigma_frac]) * r
        rho_hat = rho + rng.normal(size=3) * sig
        vel_hat = vel + float(np.linalg.norm(rho_hat - rho)) * setup.velocity_noise_per_s * rng.normal(size=3)
        ref, vref, aref = _min_jerk(t, setup.duration_s, setup.rho0_m, setup.rho_contact_m)
        acc = aref - wt * wt * (rho_hat - ref) - 2 * z * wt * (vel_hat - vref)
        force_l = setup.mass_kg * acc
        tgt, tgt_rate = _triangle(t, setup.limit_amplitude_rad, setup.limit_rate_rps, setup.limit_phase)
        ang_hat = ang + rng.normal(size=3) * setup.attitude_sigma_rad
        rate_hat = rate + rng.normal(size=3) * setup.rate_sigma_rps
        torque = setup.inertia_kgm2 * (-wa * wa * (ang_hat - tgt) - 2 * z * wa * (rate_hat - tgt_rate))
        # Force demand in body axes: small-angle rotation LVLH -> body by the current attitude.
        force_b = force_l - np.cross(ang, force_l)
        out[k] = np.concatenate([force_b, torque])
        # Plant over one period with the mean wrench (both allocators deliver it exactly).
        a = force_l / setup.mass_kg
        rho, vel = rho + vel * dt + 0.5 * a * dt * dt, vel + a * dt
        alpha = torque / setup.inertia_kgm2
        ang, rate = ang + rate * dt + 0.5 * alpha * dt * dt, rate + alpha * dt
    return out
