"""Thruster model: allocation matrix, eq (26)/(27) efficiency, misalignment statistics, ideal switch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ground_sim.vehicle.config import load_vehicle
from ground_sim.vehicle.thrusters import ThrusterSet, efficiency, efficiency_sigma, ideal_valves, normal_basis

CFG = load_vehicle().thrusters
Z = 5.0


def test_layout_spans_six_dof() -> None:
    b = ThrusterSet(CFG, np.random.default_rng(0), ideal=True).b_matrix()
    assert b.shape == (6, 16) and np.linalg.matrix_rank(b) == 6


def test_efficiency_curve_eq26() -> None:
    c1, c2 = CFG.c1, CFG.c2
    for t_on in (0.01, 0.05, 0.2):
        t_off = 0.5 - t_on
        assert efficiency(t_on, t_off, c1, c2) == pytest.approx(math.exp(-c1 / (1000 * t_on + c2 / (1000 * t_off))))
    assert efficiency(0.5, 0.0, c1, c2) == 1.0
    effs = [efficiency(t, 0.5 - t, c1, c2) for t in np.linspace(0.01, 0.49, 30)]
    assert np.all(np.diff(effs) > 0)          # longer pulses are more efficient
    assert efficiency_sigma(0.01, CFG) == pytest.approx(min(max(CFG.sigma_min, CFG.sigma_coef1 * 10 ** CFG.sigma_coef2),
                                                            CFG.sigma_sat))


@pytest.mark.parametrize("t_on", [0.02, 0.3])
def test_pulse_magnitudes_follow_eq25_statistics(t_on: float) -> None:
    ts = ThrusterSet(CFG, np.random.default_rng(4))
    mags = []
    for k in range(150):
        mags.extend(p.magnitude_n for p in ts.command(k * 0.5, np.full(16, t_on), 0.5))
    m = np.array(mags)
    eta = efficiency(t_on, 0.5 - t_on, CFG.c1, CFG.c2)
    sig = efficiency_sigma(t_on, CFG)
    rel = m / (CFG.force_n * eta) - 1.0
    assert abs(rel.mean()) < Z * sig / math.sqrt(m.size)
    assert abs(rel.std() - sig) < Z * sig / math.sqrt(2 * m.size)


def test_misalignment_statistics() -> None:
    # external: uniform in ±max per normal axis, one draw per run
    ext = np.concatenate([ThrusterSet(CFG, np.random.default_rng(s)).external_angles.ravel() for s in range(100)])
    a = CFG.external_max_rad
    assert np.max(np.abs(ext)) <= a
    assert abs(ext.var() - a * a / 3) < Z * math.sqrt(4 / 45 / ext.size) * a * a
    # internal: Gaussian about the mounted direction, redrawn every firing
    ts = ThrusterSet(CFG, np.random.default_rng(8))
    comps = []
    for k in range(300):
        for p in ts.command(0.5 * k, np.full(16, 0.2), 0.5):
            e1, e2 = normal_basis(ts.mounted[p.thruster])
            comps.extend((float(p.direction @ e1), float(p.direction @ e2)))
    c = np.array(comps)
    s = CFG.internal_sigma_rad
    assert abs(c.std() - s) < Z * s / math.sqrt(2 * c.size)
    assert abs(c.mean()) < Z * s / math.sqrt(c.size)


def test_min_on_time_and_ideal_switch() -> None:
    on = np.zeros(16)
    on[0], on[1] = 0.5 * CFG.min_on_time_s, 0.5 - 0.5 * CFG.min_off_time_s
    real = ThrusterSet(CFG, np.random.default_rng(1))
    pulses = real.command(0.0, on, 0.5)
    assert [p.thruster for p in pulses] == [1] and real.dropped_min_on == 1
    assert pulses[0].t_end - pulses[0].t_start == 0.5              # min off-time: fires the whole period
    assert pulses[0].t_start == CFG.delay_s
    ideal = ThrusterSet(CFG, np.random.default_rng(1), ideal=True)
    ip = ideal.command(0.0, on, 0.5)
    assert [p.thruster for p in ip] == [0, 1]
    assert all(p.magnitude_n == CFG.force_n and np.array_equal(p.direction, CFG.directions[p.thruster])
               and p.t_start == 0.0 for p in ip)
    assert ideal.time_constant_s == 0.0 and not ideal.external_angles.any()


def test_ideal_valves_are_what_the_ideal_set_flies() -> None:
    # ideal_valves is the one ideal model: the simulator's ideal set runs on it, and the flight's
    # ideal configuration is generated from it (vehicle_params.h).
    iv = ideal_valves(CFG)
    assert iv.min_on_time_s == 0.0 and iv.min_off_time_s == 0.0 and iv.c1 == 0.0
    assert efficiency(0.001, 0.499, iv.c1, iv.c2) == 1.0 > efficiency(0.001, 0.499, CFG.c1, CFG.c2)
    ideal = ThrusterSet(CFG, np.random.default_rng(1), ideal=True)
    assert ideal.cfg.min_on_time_s == iv.min_on_time_s and ideal.cfg.c1 == iv.c1
    on = np.zeros(16)
    on[3] = 0.000125                           # one ICD tick: fired as commanded, nothing dropped
    on[5] = 0.5                                # the whole period
    ip = ideal.command(0.0, on, 0.5)
    assert [(p.thruster, p.t_end - p.t_start) for p in ip] == [(3, 0.000125), (5, 0.5)]
    assert ideal.dropped_min_on == 0
