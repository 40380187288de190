"""Δv accounting both ways (ground_sim.dv_account): commanded F t_on / m and delivered (the truth's
impulses), split per use by the allocation's force and torque duties and per flight mode."""

from __future__ import annotations

import numpy as np
import pytest

from ground_sim import scenario as scn
from ground_sim.dv_account import DeltaVAccount, _lut
from ground_sim.icd import MODES
from ground_sim.world import World

NAMES = {v: k for k, v in MODES.items()}
PERIOD = 0.5


def _account() -> tuple[DeltaVAccount, np.ndarray, np.ndarray]:
    sc = scn.load("attitude_slew")
    lut = _lut(str(sc.vehicle_path()))
    return DeltaVAccount(str(sc.vehicle_path()), 1000.0, NAMES), lut.pos, lut.neg


def _on_times(pos: np.ndarray, neg: np.ndarray, tau: np.ndarray) -> np.ndarray:
    duty = np.maximum(tau, 0.0) @ pos + np.maximum(-tau, 0.0) @ neg
    return duty * PERIOD


def test_pure_torque_is_attitude_and_pure_force_is_translation() -> None:
    acc, pos, neg = _account()
    tau = np.array([0.0, 0.0, 0.0, 0.0, 1.2, 0.0])
    on = _on_times(pos, neg, tau)
    acc.command(MODES["HOLD"], tau[:3], tau[3:], on)
    acc.deliver(on * 10.0)  # rectangular pulses: delivered = commanded
    s = acc.summary()
    assert s["commanded_mps"] == pytest.approx(on.sum() * 10.0 / 1000.0, rel=1e-15)
    assert s["commanded_attitude_mps"] == pytest.approx(s["commanded_mps"], rel=1e-15)
    assert s["commanded_translation_mps"] == 0.0
    assert s["delivered_attitude_mps"] == pytest.approx(s["commanded_mps"], rel=1e-15)
    tau = np.array([0.0, 3.0, 0.0, 0.0, 0.0, 0.0])
    on = _on_times(pos, neg, tau)
    acc.command(MODES["TRANSFER"], tau[:3], tau[3:], on)
    acc.deliver(0.5 * on * 10.0)  # half delivered (a degraded valve)
    s = acc.summary()
    t = s["by_mode"]["TRANSFER"]
    assert t["commanded_translation_mps"] == pytest.approx(on.sum() * 10.0 / 1000.0, rel=1e-15)
    assert t["commanded_attitude_mps"] == 0.0
    assert t["delivered_mps"] == pytest.approx(0.5 * t["commanded_mps"], rel=1e-15)
    assert s["by_mode"]["HOLD"]["commanded_translation_mps"] == 0.0
    # The per-mode buckets add up to the totals.
    for key in ("commanded_mps", "delivered_mps", "commanded_attitude_mps", "delivered_translation_mps"):
        assert sum(b[key] for b in s["by_mode"].values()) == pytest.approx(s[key], rel=1e-14)


def test_a_mixed_wrench_splits_each_thruster_by_its_force_and_torque_duties() -> None:
    acc, pos, neg = _account()
    force = np.array([2.0, 0.0, 0.0])
    torque = np.array([0.0, 0.0, -1.5])
    d_f = _on_times(pos, neg, np.concatenate([force, np.zeros(3)]))
    d_n = _on_times(pos, neg, np.concatenate([np.zeros(3), torque]))
    on = d_f + d_n
    assert np.any((d_f > 0) & (d_n > 0)) or np.all((d_f == 0) | (d_n == 0))
    acc.command(MODES["GLIDESLOPE"], force, torque, on)
    acc.deliver(on * 10.0)
    s = acc.summary()
    assert s["commanded_attitude_mps"] == pytest.approx(d_n.sum() * 10.0 / 1000.0, rel=1e-12)
    assert s["commanded_translation_mps"] == pytest.approx(d_f.sum() * 10.0 / 1000.0, rel=1e-12)
    assert s["firings"] == int(np.count_nonzero(on))
    assert s["firing_cycles"] == 1


def test_a_firing_without_demand_keeps_its_last_split() -> None:
    acc, pos, neg = _account()
    tau = np.array([0.0, 0.0, 0.0, 0.6, 0.0, 0.0])
    on = _on_times(pos, neg, tau)
    acc.command(MODES["HOLD"], tau[:3], tau[3:], on)
    acc.deliver(on * 10.0)
    before = acc.summary()["commanded_attitude_mps"]
    acc.command(MODES["HOLD"], np.zeros(3), np.zeros(3), on)  # a carried remainder: no demand this cycle
    acc.deliver(on * 10.0)
    s = acc.summary()
    assert s["commanded_attitude_mps"] == pytest.approx(2.0 * before, rel=1e-15)
    assert s["commanded_translation_mps"] == 0.0
    never = np.zeros_like(on)
    never[0] = 0.01  # an axial thruster, never demanded here (Nx fires tangential ones): translation
    acc.command(None, np.zeros(3), np.zeros(3), never)
    acc.deliver(never * 10.0)
    assert acc.summary()["by_mode"]["none"]["commanded_translation_mps"] == pytest.approx(1e-4, rel=1e-12)


@pytest.mark.parametrize("name, ideal", [("attitude_slew", False), ("attitude_slew_ideal", True)])
def test_world_delivered_is_the_truth_and_commanded_ignores_eta(name: str, ideal: bool) -> None:
    """Real truth steps: a 10 ms pitch pulse pair. Ideal thrusters deliver F t_on; the non-ideal valves
    deliver less (eq 26, about 0.61 of it at 10 ms); delivered equals the historical delta_v_mps."""
    w = World(scn.load(name))
    _, pos, neg = _account()
    on = np.where(pos[4] > 0.0, 0.010, 0.0)  # the pure +Ny thrusters, minimum on-time
    torque = np.array([0.0, 0.3, 0.0])
    for _ in range(4):
        w.note_command({"mode": MODES["HOLD"]}, np.zeros(3), torque, on)
        assert w.step(on, PERIOD) is None
    s = w.dv.summary()
    commanded = 4 * on.sum() * 10.0 / w.vehicle.mass_kg
    assert s["commanded_mps"] == pytest.approx(commanded, rel=1e-12)
    assert s["delivered_mps"] == pytest.approx(w.delta_v_mps, rel=1e-12)
    assert s["delivered_attitude_mps"] == pytest.approx(s["delivered_mps"], rel=1e-12)
    assert s["firings"] == 4 * int(np.count_nonzero(on))
    ratio = s["delivered_mps"] / s["commanded_mps"]
    if ideal:
        assert ratio == pytest.approx(1.0, abs=1e-9)
    else:
        assert 0.5 < ratio < 0.75


def test_compiled_split_equals_the_numpy_formula_on_random_wrenches() -> None:
    """The firing path (compiled, element by element) against the module's rule spelled with numpy: the
    duties through the LUT's superposition, the attitude fraction kept where nothing is demanded."""
    acc, pos, neg = _account()
    rng = np.random.default_rng(3)
    last = np.zeros(pos.shape[1])
    commanded = np.zeros(2)
    for _ in range(2000):
        force = rng.normal(size=3) * rng.choice((0.0, 1.0, 5.0))
        torque = rng.normal(size=3) * rng.choice((0.0, 0.5))
        on = np.where(rng.random(16) < 0.4, rng.uniform(0.0, PERIOD, 16), 0.0)
        d_f = np.maximum(np.r_[force, 0, 0, 0], 0.0) @ pos + np.maximum(-np.r_[force, 0, 0, 0], 0.0) @ neg
        d_n = np.maximum(np.r_[0, 0, 0, torque], 0.0) @ pos + np.maximum(-np.r_[0, 0, 0, torque], 0.0) @ neg
        demand = d_f + d_n
        frac = np.where(demand > 0.0, d_n / np.where(demand > 0.0, demand, 1.0), last)
        last = np.where((demand > 0.0) & (on > 0.0), frac, last)
        dv = on * acc._force_n / acc._mass
        commanded += [np.sum(dv * (1.0 - frac)), np.sum(dv * frac)]
        acc.command(MODES["FINAL"], force, torque, on)
        np.testing.assert_allclose(acc._att_frac, frac, rtol=1e-14, atol=0.0)
        np.testing.assert_array_equal(acc._kernel.last_frac, last)
        acc.deliver(np.zeros(16))
    s = acc.summary()
    assert s["commanded_translation_mps"] == pytest.approx(commanded[0], rel=1e-13)
    assert s["commanded_attitude_mps"] == pytest.approx(commanded[1], rel=1e-13)


def test_memoised_lut_is_the_built_lut_bit_for_bit(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The per-machine memo of the account's LUT gives exactly a fresh build's bits; a damaged one is rebuilt."""
    from ground_sim.tables.thruster_lut import build_lut, layout_from_vehicle

    sc = scn.load("attitude_slew")
    path = str(sc.vehicle_path())
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("GROUND_SIM_CACHE", raising=False)
    fresh = build_lut(layout_from_vehicle(path))
    _lut.cache_clear()
    try:
        first = _lut(path)                                   # builds and stores
        files = list((tmp_path / "ground-sim").glob("thruster-lut-*.json"))
        assert len(files) == 1
        _lut.cache_clear()
        again = _lut(path)                                   # reads the memo
        for lut in (first, again):
            assert lut.pos.tobytes() == fresh.pos.tobytes() and lut.neg.tobytes() == fresh.neg.tobytes()
        files[0].write_text("{broken", encoding="ascii")
        _lut.cache_clear()
        assert _lut(path).pos.tobytes() == fresh.pos.tobytes()
    finally:
        _lut.cache_clear()
