"""9:2 L2 NRHO by differential correction: G4 reference, closure, geometry, mean anomaly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ground_sim.dynamics import er3bp
from ground_sim.dynamics.constants import DU_M, VU_MPS
from ground_sim.dynamics.nrho import G4_PERIOD_TU, G4_STATE, correct_nrho, g4_barycentric_to_m, nrho_9_2, \
    state_at_mean_anomaly
from ground_sim.dynamics.primaries import CR3BP


def test_correction_reproduces_g4_reference() -> None:
    orb = nrho_9_2()
    assert orb.residual < 1e-12
    assert orb.period == pytest.approx(G4_PERIOD_TU, abs=1e-8)
    assert np.allclose(orb.state0, g4_barycentric_to_m(), atol=2e-9)
    assert np.allclose(orb.state0, G4_STATE, atol=1e-7)


def test_correction_converges_from_a_perturbed_guess() -> None:
    guess = G4_STATE + np.array([2e-4, 0, -3e-4, 0, 5e-4, 0])
    orb = correct_nrho(guess)
    assert np.allclose(orb.state0, nrho_9_2().state0, atol=1e-9)


def test_orbit_closes_after_one_period() -> None:
    orb = nrho_9_2()
    sol = er3bp.propagate(orb.state0, 0.0, orb.period, CR3BP, dense=True)
    d = sol.y[:, -1] - orb.state0
    dr, dv = np.linalg.norm(d[:3]) * DU_M, np.linalg.norm(d[3:]) * VU_MPS
    print(f"NRHO closure after one period: {dr:.3e} m, {dv:.3e} m/s")
    assert dr < 1.0 and dv < 1e-5
    r = np.linalg.norm(sol.sol(np.linspace(0, orb.period, 4001))[:3], axis=0) * DU_M / 1e3
    assert r.min() == pytest.approx(3225.0, abs=5.0)    # seed notes G4 perilune
    assert r.max() == pytest.approx(71169.0, abs=5.0)   # apolune
    assert orb.state0[2] < 0.0


def test_mean_anomaly_convention() -> None:
    orb = nrho_9_2()
    assert np.array_equal(state_at_mean_anomaly(math.pi), orb.state0)
    peri = state_at_mean_anomaly(0.0)
    assert np.linalg.norm(peri[:3]) * DU_M / 1e3 == pytest.approx(3225.0, abs=5.0)
    # M = 113 deg: between perilune and apolune, moving away from the Moon
    s = state_at_mean_anomaly(math.radians(113.0))
    assert float(s[:3] @ s[3:]) > 0.0


def test_memoised_orbit_is_the_corrected_orbit_bit_for_bit(tmp_path, monkeypatch):
    """The per-machine memo of the 9:2 correction gives exactly the bits of a fresh correction."""
    import ground_sim.dynamics.nrho as nrho

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    nrho.nrho_9_2.cache_clear()
    try:
        first = nrho.nrho_9_2()                    # computes and stores
        files = list((tmp_path / "ground-sim").glob("nrho-9-2-*.json"))
        assert len(files) == 1
        nrho.nrho_9_2.cache_clear()
        again = nrho.nrho_9_2()                    # reads the memo
        fresh = correct_nrho()
        for o in (first, again):
            assert o.state0.tobytes() == fresh.state0.tobytes()
            assert o.period == fresh.period and o.residual == fresh.residual
        files[0].write_text("{broken", encoding="ascii")   # a damaged memo is recomputed, not trusted
        nrho.nrho_9_2.cache_clear()
        assert nrho.nrho_9_2().state0.tobytes() == fresh.state0.tobytes()
    finally:
        nrho.nrho_9_2.cache_clear()
