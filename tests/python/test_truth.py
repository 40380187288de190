"""Truth model: initial-state round trip, pulse delta-v independent of steps, impact event, config errors."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from ground_sim import quaternion as quat
from ground_sim.validate import ConfigError
from ground_sim.vehicle.config import load_vehicle_doc
from ground_sim.vehicle.truth import Truth, truth_config_from_mapping

VEH = load_vehicle_doc()


def _cfg(**truth: Any) -> Any:
    doc: dict[str, Any] = {"target": {"mean_anomaly_deg": 113.0},
                           "chaser": {"rho_m": [-100.0, 0.0, 0.0]}}
    doc.update(truth)
    return truth_config_from_mapping(VEH, doc)


def test_snapshot_reproduces_initial_lvlh_state() -> None:
    q = quat.from_rotvec([0.1, -0.2, 0.05])
    cfg = _cfg(chaser={"rho_m": [-1000.0, 50.0, 20.0], "rho_dot_mps": [0.1, 0.0, -0.05],
                       "q_cl": list(q), "w_cl_rps": [0.001, 0.0, -0.002]})
    s = Truth(cfg, 0).snapshot()
    assert np.allclose(s.rho_m, [-1000.0, 50.0, 20.0], atol=1e-9)
    assert np.allclose(s.rho_dot_mps, [0.1, 0.0, -0.05], atol=1e-12)
    assert np.allclose(s.q_cl, q) and np.allclose(s.w_cl_body_rps, [0.001, 0.0, -0.002], atol=1e-15)
    assert s.range_m == pytest.approx(np.linalg.norm([-1000.0, 50.0, 20.0]))
    # port-to-port at identity attitudes and zero target angles would be rho + r_pc - r_pt
    assert np.allclose(s.q_ct, quat.canonical(quat.mul(quat.conj(s.q_tl), s.q_cl)))


def _x_pulse(t_on: float) -> np.ndarray:
    on = np.zeros(16)
    on[4:8] = t_on        # the four aft axial thrusters: pure +x force, no torque
    return on


@pytest.mark.parametrize("max_step", [0.0, 0.01])
def test_ideal_pulse_delta_v_is_exact_and_step_independent(max_step: float) -> None:
    t_on = 0.137
    cfg = _cfg(thrusters={"ideal": True}, integrator={"max_step_s": max_step})
    fired, coast = Truth(cfg, 0), Truth(cfg, 0)
    r1 = fired.step(_x_pulse(t_on), 0.5)
    coast.step(np.zeros(16), 0.5)
    a, b = fired.snapshot(), coast.snapshot()
    expected = 4 * 10.0 * t_on / 1000.0
    assert r1.delta_v_mps == pytest.approx(expected, rel=1e-14)
    assert r1.segments == 2
    dv = (a.chaser_v_mps - b.chaser_v_mps)
    # body x = LVLH x at q_c/l = identity; the thrust acts along +x of the LVLH
    dv_l = a.c_lm @ dv
    assert np.linalg.norm(dv) == pytest.approx(expected, rel=1e-8)
    assert dv_l[0] == pytest.approx(expected, rel=1e-8)
    assert np.allclose(a.w_ci_body_rps, b.w_ci_body_rps, atol=1e-14)   # no torque from the symmetric set


def test_rise_fall_pulse_impulse_and_tail_carry_over() -> None:
    cfg = _cfg()
    tr, coast = Truth(cfg, 3), Truth(cfg, 3)
    on = _x_pulse(0.49)   # ends 0.49 + delay, tail runs into the next period
    tr.step(on, 0.5)
    pulses = list(tr.thrusters.pulses)
    tr.step(np.zeros(16), 0.5)
    coast.step(np.zeros(16), 0.5)
    coast.step(np.zeros(16), 0.5)
    total = sum(p.magnitude_n * (p.t_end - p.t_start) for p in pulses)   # unit DC gain
    assert tr.impulse_ns.sum() == pytest.approx(total, rel=1e-9)
    dv = np.linalg.norm(tr.snapshot().chaser_v_mps - coast.snapshot().chaser_v_mps)
    f_net = np.linalg.norm(sum(p.magnitude_n * (p.t_end - p.t_start) * p.direction for p in pulses))
    assert dv == pytest.approx(f_net / 1000.0, rel=1e-6)


def test_moon_impact_is_an_event() -> None:
    cfg = _cfg(target={"mean_anomaly_deg": 0.0},
               chaser={"rho_m": [0.0, 0.0, 1.3e6], "rho_dot_mps": [0.0, 0.0, 1500.0]})
    tr = Truth(cfg, 0)
    events: tuple[str, ...] = ()
    for _ in range(20):
        events = tr.step(np.zeros(16), 60.0).events
        if events:
            break
    assert events == ("chaser_moon_impact",)
    t_hit = tr.t
    assert np.linalg.norm(tr.snapshot().chaser_r_m) == pytest.approx(1737.4e3, abs=1.0)
    again = tr.step(np.zeros(16), 60.0)
    assert again.events == ("chaser_moon_impact",) and tr.t == t_hit


@pytest.mark.parametrize("patch,field", [
    ({"chaser": {"rho_m": [float("nan"), 0.0, 0.0]}}, "truth.chaser.rho_m[0]"),
    ({"target": {"mean_anomaly_deg": 0.0}, "chaser": {"rho_m": [0.0, 0.0, 3.0e6]}}, "truth.chaser.rho_m"),
    ({"chaser": {"rho_m": [1.0, 0.0, 0.0], "q_cl": [2.0, 0.0, 0.0, 0.0]}}, "truth.chaser.q_cl"),
    ({"target": {"state_m_mps": [1e5, 0, 0, 0, 1, 0]}}, "truth.target.state_m_mps"),
    ({"moon": {"ecc": 1.5}}, "truth.moon.ecc"),
    ({"bogus": 1}, "truth.bogus"),
])
def test_bad_truth_config_names_the_field(patch: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError) as exc:
        _cfg(**patch)
    assert exc.value.path == field


@pytest.mark.parametrize("key,value,field", [
    ("mass_kg", -3.0, "vehicle.chaser.mass_kg"),
    ("inertia_kgm2", [1100.0, -600.0, 600.0], "vehicle.chaser.inertia_kgm2[1]"),
    ("inertia_kgm2", [3000.0, 600.0, 600.0], "vehicle.chaser.inertia_kgm2"),
])
def test_bad_vehicle_config_names_the_field(key: str, value: Any, field: str) -> None:
    veh = copy.deepcopy(dict(VEH))
    veh["chaser"] = dict(veh["chaser"], **{key: value})
    with pytest.raises(ConfigError) as exc:
        truth_config_from_mapping(veh, {"target": {"mean_anomaly_deg": 113.0}, "chaser": {"rho_m": [-100, 0, 0]}})
    assert exc.value.path == field


def test_bad_command_is_refused() -> None:
    tr = Truth(_cfg(), 0)
    with pytest.raises(ValueError, match=r"on_times_s\[3\]"):
        on = np.zeros(16)
        on[3] = 0.7
        tr.step(on, 0.5)


def test_same_seed_same_run() -> None:
    a, b = Truth(_cfg(), 11), Truth(_cfg(), 11)
    on = np.linspace(0.0, 0.4, 16)
    for _ in range(3):
        a.step(on, 0.5)
        b.step(on, 0.5)
    assert np.array_equal(a.snapshot().rho_m, b.snapshot().rho_m)
    assert np.array_equal(a.snapshot().w_ci_body_rps, b.snapshot().w_ci_body_rps)
