"""Rendezvous sensors by range band ([B21] §5.1, eqs 20-24; seed notes 1.11, G19).

| suite | range              | range error                            | lateral (LOS) error, per axis              |
|-------|--------------------|----------------------------------------|--------------------------------------------|
| ISL   | R > isl_min (10 km)| Gaussian, σ = 3 % R                    | NAC: Gaussian, σ = 100 % target angular size|
| NAC   | 1 km < R <= 10 km  | eq (21)/G19: R(1+ε), ε ~ U(±e_R),      | eq (22): U(±α_err), α_err = atan(l/R)       |
|       |                    | e_R = 0.5 ang_px / (2 α1), α1 = atan(l/2R)|                                          |
| WAC   | R <= 1 km          | Gaussian, σ = 2 % R                    | Gaussian, σ = 0.2 % R (as an angle 0.002)   |

At WAC range the relative attitude q_c/t is measured too, with an error rotation about a
uniformly random axis by an angle uniform in [0, 5°].

Docking camera (DCAM, below ``dcam_max_range_m``, whatever the suite): the target's docking-port pattern
gives ρ (LVLH, Gaussian per axis, σ = floor + frac R) and q_c/t (error rotation vector Gaussian per
axis); it has no band of the seeds (their sensors end at 5 m), so every figure is an ASSUMPTION
(docs/gnc.md §3.3). Its draws come after every other draw of the cycle and only while it tracks, so a
run that never comes within its range draws exactly what it drew before it existed. Velocity (eq 23):
ρ̇̃ = ρ̇ + |ρ̃ - ρ| n_ρ̇; gyro (eq 24): ω̃_c/i = ω_c/i + |θ̃ - θ| n_ω with θ the chaser
attitude (q_c/l, measured with a small Gaussian error at all ranges). n are white,
per-axis Gaussian with the configured σ (1/s).

The suite is chosen from the true range only when ``hold_point_switch`` is true (and at
the first call): [B21] switches sensors only at hold points. Every random draw comes
from the generator passed in, so a run is reproducible from its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from ground_sim import quaternion as quat
from ground_sim.dynamics.vec3 import norm
from ground_sim.kernels import MeasurementGeometry
from ground_sim.vehicle.config import SensorConfig
from ground_sim.vehicle.thrusters import tilt
from ground_sim.vehicle.truth import TruthSnapshot

Arr = NDArray[np.float64]
_NO_AXIS = np.zeros(3)
_DCAM_NO_RHO = np.zeros(3)
_DCAM_NO_RHO.setflags(write=False)
_DCAM_NO_Q = quat.IDENTITY.copy()
_DCAM_NO_Q.setflags(write=False)


class Suite(str, Enum):
    NONE = "NONE"
    ISL = "ISL"
    NAC = "NAC"
    WAC = "WAC"


@dataclass(frozen=True)
class Measurement:
    t_s: float
    suite: Suite
    rho_valid: bool
    rho_m: Arr                 # measured relative position, LVLH
    rho_dot_mps: Arr           # measured relative velocity, LVLH
    range_m: float
    q_cl: Arr                  # measured chaser attitude w.r.t. LVLH
    w_ci_body_rps: Arr         # gyro
    q_ct_valid: bool           # relative attitude available (WAC only)
    q_ct: Arr
    dcam_valid: bool           # docking camera tracking the port pattern (below dcam_max_range_m)
    dcam_rho_m: Arr            # its relative position, LVLH (zero when not valid)
    dcam_q_ct: Arr             # its relative attitude q_c/t (identity when not valid)


def dcam_tracks(range_m: float, cfg: SensorConfig) -> bool:
    """The docking camera sees the target's port pattern (the controllers keep it in view)."""
    return 0.0 < range_m <= cfg.dcam_max_range_m


def dcam_measure(snap: TruthSnapshot, rng: np.random.Generator, cfg: SensorConfig) -> tuple[bool, Arr, Arr]:
    """(valid, ρ LVLH, q_c/t) of the docking camera; draws 6 normals only while it tracks."""
    r = float(snap.range_m)
    if not dcam_tracks(r, cfg):
        return False, _DCAM_NO_RHO, _DCAM_NO_Q  # shared, read-only: nothing is built per cycle far away
    sig = cfg.dcam_pos_floor_m + cfg.dcam_pos_frac * r
    rho = snap.rho_m + rng.normal(0.0, sig, size=3)
    dq = quat.from_rotvec(rng.normal(0.0, cfg.dcam_attitude_sigma_rad, size=3))
    return True, rho, quat.canonical(quat.mul(snap.q_ct, dq))


def nac_range_error_frac(range_m: float, cfg: SensorConfig) -> float:
    """Eq (20) with α1 = atan(l / 2R): bound of the NAC relative range error (3 % at 6 km)."""
    alpha1 = math.atan(cfg.target_length_m / (2.0 * range_m))
    return 0.5 * cfg.ang_px_rad / (2.0 * alpha1)


def select_suite(range_m: float, cfg: SensorConfig) -> Suite:
    if range_m > cfg.isl_min_range_m:
        return Suite.ISL
    if range_m > cfg.wac_max_range_m:
        return Suite.NAC
    return Suite.WAC


class SensorSuite:
    """Stateful sensor block: remembers the active suite between hold points."""

    def __init__(self, cfg: SensorConfig) -> None:
        self.cfg = cfg
        self.active = Suite.NONE
        self.switches = 0
        self._geometry = MeasurementGeometry()

    def _range_and_lateral(self, r: float, rng: np.random.Generator) -> tuple[float, float, float]:
        c = self.cfg
        if self.active is Suite.ISL:
            size = 2.0 * math.atan(c.target_length_m / (2.0 * r))
            sig = c.far_lateral_frac_of_size * size
            return (r * (1.0 + float(rng.normal(0.0, c.isl_range_sigma_frac))),
                    float(rng.normal(0.0, sig)), float(rng.normal(0.0, sig)))
        if self.active is Suite.NAC:
            e_r = nac_range_error_frac(r, c)
            a_err = math.atan(c.target_length_m / r)
            return (r * (1.0 + float(rng.uniform(-e_r, e_r))),
                    float(rng.uniform(-a_err, a_err)), float(rng.uniform(-a_err, a_err)))
        sig = c.wac_lateral_sigma_frac
        return (r * (1.0 + float(rng.normal(0.0, c.wac_range_sigma_frac))),
                float(rng.normal(0.0, sig)), float(rng.normal(0.0, sig)))

    def select(self, range_m: float, switch: bool) -> Suite:
        """The active suite: re-chosen from the range only when ``switch`` (or before the first)."""
        if switch or self.active is Suite.NONE:
            new = select_suite(range_m, self.cfg)
            if new is not self.active:
                self.switches += 1
            self.active = new
        return self.active

    def measure(self, snap: TruthSnapshot, rng: np.random.Generator, hold_point_switch: bool) -> Measurement:
        """One measurement: the random draws here (their order is the reproducibility contract), the
        geometry compiled (``kernels.MeasurementGeometry``: the same formulas and bits as ``measure_numpy``)."""
        c = self.cfg
        r = snap.range_m
        self.select(r, hold_point_switch)
        valid = r > 0.0 and math.isfinite(r)
        r_meas, a1, a2 = self._range_and_lateral(r, rng) if valid else (0.0, 0.0, 0.0)
        n_vel = rng.normal(0.0, c.velocity_noise_sigma_per_s, size=3)
        n_att = rng.normal(0.0, c.attitude_sigma_rad, size=3)
        n_rate = rng.normal(0.0, c.rate_noise_sigma_per_s, size=3)
        wac = self.active is Suite.WAC
        if wac:
            axis = rng.normal(size=3)
            u = float(rng.uniform(0.0, c.wac_attitude_max_rad))
        else:
            axis, u = _NO_AXIS, 0.0
        o = self._geometry(snap.rho_m, snap.rho_dot_mps, snap.q_cl, snap.w_ci_body_rps, snap.q_ct, n_vel, n_att,
                           n_rate, axis, float(r), valid, r_meas, a1, a2, math.hypot(a1, a2), wac, u)
        dcam = dcam_measure(snap, rng, c)
        return Measurement(snap.t_s, self.active, valid, o[0:3], o[3:6], float(o[17]), o[6:10], o[10:13],
                           wac, o[13:17], *dcam)

    def measure_numpy(self, snap: TruthSnapshot, rng: np.random.Generator, hold_point_switch: bool) -> Measurement:
        """The reference spelling of ``measure`` with the quaternion and vector helpers."""
        c = self.cfg
        r = snap.range_m
        self.select(r, hold_point_switch)
        valid = r > 0.0 and math.isfinite(r)
        if valid:
            r_meas, a1, a2 = self._range_and_lateral(r, rng)
            los = tilt(snap.rho_m / r, a1, a2)
            rho_m = max(r_meas, 0.0) * los
        else:
            rho_m = np.zeros(3)
        pos_err = norm(rho_m - snap.rho_m)
        rho_dot = snap.rho_dot_mps + pos_err * rng.normal(0.0, c.velocity_noise_sigma_per_s, size=3)
        dq = quat.from_rotvec(rng.normal(0.0, c.attitude_sigma_rad, size=3))
        q_cl = quat.canonical(quat.mul(snap.q_cl, dq))
        att_err = quat.angle(dq)
        w = snap.w_ci_body_rps + att_err * rng.normal(0.0, c.rate_noise_sigma_per_s, size=3)
        q_ct_valid = self.active is Suite.WAC
        if q_ct_valid:
            axis = rng.normal(size=3)
            axis /= norm(axis)
            q_ct = quat.canonical(quat.mul(snap.q_ct, quat.from_rotvec(axis * rng.uniform(0.0, c.wac_attitude_max_rad))))
        else:
            q_ct = quat.IDENTITY.copy()
        dcam = dcam_measure(snap, rng, c)
        return Measurement(snap.t_s, self.active, valid, rho_m, rho_dot, norm(rho_m), q_cl, w,
                           q_ct_valid, q_ct, *dcam)
