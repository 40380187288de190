"""Sensor statistics per band (seeded; tolerances from the sample size) and hold-point switching."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ground_sim import quaternion as quat
from ground_sim.vehicle.config import load_vehicle
from ground_sim.vehicle.sensors import SensorSuite, Suite, nac_range_error_frac
from ground_sim.vehicle.truth import TruthSnapshot

CFG = load_vehicle().sensors
N = 2000
Z = 5.0   # sigma multiplier of the sampling tolerances


def _snap(rho: list[float]) -> TruthSnapshot:
    z = np.zeros(3)
    r = np.array(rho, dtype=float)
    q = quat.from_rotvec([0.02, -0.01, 0.03])
    return TruthSnapshot(0.0, r, np.array([0.01, -0.02, 0.0]), float(np.linalg.norm(r)), q, np.array([1e-3, 0, 0]),
                         z, quat.IDENTITY, z, q, r, z, z, z, z, z, 0.0, np.eye(3), z, z, z, z)


def _samples(rho: list[float], seed: int = 1) -> tuple[TruthSnapshot, list]:
    snap = _snap(rho)
    s = SensorSuite(CFG)
    rng = np.random.default_rng(seed)
    return snap, [s.measure(snap, rng, hold_point_switch=False) for _ in range(N)]


def _lateral(snap: TruthSnapshot, meas: list) -> np.ndarray:
    u = snap.rho_m / snap.range_m
    return np.array([math.acos(min(1.0, float(m.rho_m @ u) / m.range_m)) for m in meas])


def test_published_nac_range_error_curve() -> None:
    # [B21] Fig. 16 / seed notes 1.11: 3 % at 6 km with ang_px = 50 µrad, proportional to R
    assert nac_range_error_frac(6000.0, CFG) == pytest.approx(0.03, rel=1e-3)
    assert nac_range_error_frac(3000.0, CFG) == pytest.approx(0.015, rel=1e-3)


def test_isl_band_statistics() -> None:
    snap, meas = _samples([-30e3, 5e3, 2e3])
    assert {m.suite for m in meas} == {Suite.ISL}
    e = np.array([m.range_m / snap.range_m - 1.0 for m in meas])
    s = CFG.isl_range_sigma_frac
    assert abs(e.mean()) < Z * s / math.sqrt(N)
    assert abs(e.std() - s) < Z * s / math.sqrt(2 * N)
    # lateral: Rayleigh of two Gaussian axes with σ = angular size; E[angle²] = 2σ²
    size = 2 * math.atan(CFG.target_length_m / (2 * snap.range_m))
    lat2 = _lateral(snap, meas) ** 2
    assert abs(lat2.mean() / (2 * size**2) - 1.0) < Z / math.sqrt(N)
    assert not any(m.q_ct_valid for m in meas)


def test_nac_band_statistics_uniform_bounds() -> None:
    snap, meas = _samples([-5e3, 1e3, 0.5e3])
    assert {m.suite for m in meas} == {Suite.NAC}
    e = np.array([m.range_m / snap.range_m - 1.0 for m in meas])
    b = nac_range_error_frac(snap.range_m, CFG)
    assert np.max(np.abs(e)) <= b * (1 + 1e-9)
    assert np.max(np.abs(e)) > 0.99 * b
    # uniform: variance b²/3, variance of the sample variance ~ (4/45) b⁴ / N
    assert abs(e.var() - b * b / 3) < Z * math.sqrt(4 / 45 / N) * b * b
    a_err = math.atan(CFG.target_length_m / snap.range_m)
    assert np.max(_lateral(snap, meas)) <= math.sqrt(2) * a_err * (1 + 1e-9)


def test_wac_band_statistics_and_relative_attitude() -> None:
    snap, meas = _samples([-300.0, 20.0, 10.0])
    assert {m.suite for m in meas} == {Suite.WAC}
    e = np.array([m.range_m / snap.range_m - 1.0 for m in meas])
    s = CFG.wac_range_sigma_frac
    assert abs(e.std() - s) < Z * s / math.sqrt(2 * N)
    lat2 = _lateral(snap, meas) ** 2
    assert abs(lat2.mean() / (2 * CFG.wac_lateral_sigma_frac**2) - 1.0) < Z / math.sqrt(N)
    ang = np.array([quat.angle(quat.mul(quat.conj(snap.q_ct), m.q_ct)) for m in meas])
    amax = CFG.wac_attitude_max_rad
    assert all(m.q_ct_valid for m in meas) and ang.max() <= amax + 1e-12
    assert abs(ang.mean() - amax / 2) < Z * amax / math.sqrt(12 * N)


def test_velocity_and_rate_errors_follow_eqs_23_24() -> None:
    snap, meas = _samples([-300.0, 20.0, 10.0], seed=5)
    ratio = np.concatenate([(m.rho_dot_mps - snap.rho_dot_mps) / np.linalg.norm(m.rho_m - snap.rho_m) for m in meas])
    s = CFG.velocity_noise_sigma_per_s
    assert abs(ratio.std() - s) < Z * s / math.sqrt(2 * ratio.size)
    rr = []
    for m in meas:
        th = quat.angle(quat.mul(quat.conj(snap.q_cl), m.q_cl))
        rr.extend((m.w_ci_body_rps - snap.w_ci_body_rps) / th)
    rr_a = np.array(rr)
    s = CFG.rate_noise_sigma_per_s
    assert abs(rr_a.std() - s) < Z * s / math.sqrt(2 * rr_a.size)


def test_suite_switches_only_at_hold_points() -> None:
    s = SensorSuite(CFG)
    rng = np.random.default_rng(0)
    assert s.measure(_snap([-15e3, 0, 0]), rng, False).suite is Suite.ISL       # first call initialises
    assert s.measure(_snap([-5e3, 0, 0]), rng, False).suite is Suite.ISL        # no switch between HPs
    assert s.measure(_snap([-5e3, 0, 0]), rng, True).suite is Suite.NAC
    assert s.measure(_snap([-100.0, 0, 0]), rng, False).suite is Suite.NAC
    assert s.measure(_snap([-100.0, 0, 0]), rng, True).suite is Suite.WAC


def test_reproducible_for_a_seed() -> None:
    _, a = _samples([-300.0, 20.0, 10.0], seed=9)
    _, b = _samples([-300.0, 20.0, 10.0], seed=9)
    assert all(np.array_equal(x.rho_m, y.rho_m) and np.array_equal(x.q_ct, y.q_ct) for x, y in zip(a[:50], b[:50]))
    assert dataclasses.asdict(a[0]).keys() >= {"suite", "rho_m", "rho_dot_mps", "q_cl", "w_ci_body_rps", "q_ct"}
