"""The compiled truth kernels (C, ``ground_sim.kernels``) and scipy's dop853 give the same bits, segment by segment.

The compiled path is the default; ``integrator: {method: scipy}`` is the cross-check. Both run Hairer's
DOP853 with the same step control on the same right-hand side, so the stated bound is zero: every state
component equal after every control period, on pulse trains with rise/fall transients, ideal pulses,
and coasting; likewise every field of the compiled snapshot against the numpy one.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from ground_sim import quaternion as quat
from ground_sim import kernels as gk
from ground_sim.vehicle.config import load_vehicle_doc
from ground_sim.vehicle.truth import Truth, truth_config_from_mapping
from ground_sim.vehicle.truth_rhs import ChaserBody, SegmentDynamics

VEH = load_vehicle_doc()
MA_DEG = 141.7


def _cfg(ideal: bool, method: str = "compiled") -> Any:
    ch = {"rho_m": [-100.0, 3.0, -2.0], "rho_dot_mps": [0.02, -0.01, 0.005],
          "q_cl": list(quat.from_rotvec([0.3, -0.2, 0.5])), "w_cl_rps": [2e-3, -1e-3, 3e-3]}
    return truth_config_from_mapping(VEH, {"target": {"mean_anomaly_deg": MA_DEG}, "chaser": ch,
                                           "thrusters": {"ideal": ideal}, "integrator": {"method": method}})


@pytest.mark.parametrize("ideal", [False, True])
def test_compiled_and_scipy_integrators_agree_bit_for_bit(ideal: bool) -> None:
    cfg = _cfg(ideal)
    a, b = Truth(cfg, 11), Truth(dataclasses.replace(cfg, integrator="scipy"), 11)
    assert (a.integrator, b.integrator) == ("compiled", "scipy")
    rng = np.random.default_rng(5)
    segments = 0
    for k in range(60):
        if k % 7 == 6:
            on = np.zeros(16)                                   # coasting
        else:
            on = np.where(rng.random(16) < 0.25, rng.uniform(0.0, 0.5, 16), 0.0)
        ra, rb = a.step(on, 0.5), b.step(on, 0.5)
        segments += ra.segments
        assert ra.segments == rb.segments and ra.delta_v_mps == rb.delta_v_mps
        assert np.array_equal(a._y, b._y), (k, np.max(np.abs(a._y - b._y)))
        if k % 5 == 0:   # the compiled snapshot against the numpy one (the scipy truth's), every field
            sa, sb = a.snapshot(), b.snapshot()
            for f in dataclasses.fields(sa):
                assert np.array_equal(np.asarray(getattr(sa, f.name)), np.asarray(getattr(sb, f.name))), f.name
    assert segments > 120                                       # many pulse segments were exercised


def test_compiled_right_hand_side_equals_the_python_closure() -> None:
    truth = Truth(_cfg(False), 3)
    truth.thrusters.command(0.0, np.full(16, 0.2), 0.5)
    body = ChaserBody(truth.cfg.moon, truth.cfg.vehicle.mass_kg, truth.cfg.vehicle.inertia_kgm2)
    assert truth._kernels is not None
    p = truth._kernels.p.copy()
    rng = np.random.default_rng(9)
    for a, b in ((0.0, 0.2), (0.2, 0.5)):                       # firing, then the tails after switch-off
        seg = truth.thrusters.segment(a, b)
        dyn = SegmentDynamics(body, seg)
        assert dyn.transient
        gk.set_segment(p, t_a=dyn.a, tc=dyn.tc, transient=dyn.transient, k=dyn.k, f=dyn.f,
                       force_a=seg.force_a.tolist(), torque_a=seg.torque_a.tolist(), inv_mass=body.inv_mass)
        for _ in range(50):
            t = rng.uniform(a, b)
            z = truth._y * (1.0 + 1e-6 * rng.normal(size=19))
            assert np.array_equal(gk.rhs(t, z, p), dyn.rhs(t, z))
            y = dyn.to_state(t, z)
            k = truth._kernels
            k.z[:] = z
            k.p[:] = p
            assert np.array_equal(k.state_at(t), y)


def test_a_deep_copy_of_a_truth_steps_alone() -> None:
    """A copy (the real-time runner's warm-up world) has buffers of its own: stepping it leaves the original
    untouched, and both then step to the same bits."""
    import copy
    a = Truth(_cfg(False), 5)
    a.step(np.full(16, 0.1), 0.5)
    y0 = a._y.copy()
    b = copy.deepcopy(a)
    assert a._kernels is not None and b._kernels is not None
    assert b._kernels.z_at != a._kernels.z_at
    b.step(np.full(16, 0.3), 0.5)
    assert np.array_equal(a._y, y0) and a.t == 0.5
    c = copy.deepcopy(a)
    on = np.where(np.arange(16) % 3 == 0, 0.25, 0.0)
    a.step(on, 0.5), c.step(on, 0.5)
    assert np.array_equal(a._y, c._y)
    sa, sc = a.snapshot(), c.snapshot()
    assert all(np.array_equal(np.asarray(getattr(sa, f.name)), np.asarray(getattr(sc, f.name)))
               for f in dataclasses.fields(sa))


def test_the_library_layout_is_checked_at_load() -> None:
    import ctypes
    lib = gk.library()
    got = (ctypes.c_int32 * 128)()
    n = lib.gxk_layout(ctypes.addressof(got), 128)
    assert tuple(got[:n]) == gk._LAYOUT and n > 50


def test_unknown_integrator_is_a_config_error() -> None:
    from ground_sim.validate import ConfigError
    with pytest.raises(ConfigError, match="method"):
        _cfg(False, method="rk4")


def test_compiled_measurement_equals_the_numpy_spelling_in_every_suite() -> None:
    from ground_sim.vehicle.config import vehicle_from_mapping
    from ground_sim.vehicle.sensors import SensorSuite, Suite
    cfg = vehicle_from_mapping(VEH).sensors
    truth = Truth(_cfg(False), 4)
    rs = np.random.default_rng(2)
    seen = set()
    for k in range(90):
        truth.step(np.where(rs.random(16) < 0.2, rs.uniform(0, 0.5, 16), 0.0), 0.5)
        snap = truth.snapshot()
        f = (300.0, 3000.0, 30000.0)[k % 3] * rs.uniform(0.5, 1.5) / snap.range_m   # WAC, NAC, ISL bands
        snap = dataclasses.replace(snap, rho_m=snap.rho_m * f, range_m=float(np.linalg.norm(snap.rho_m * f)))
        a, b = SensorSuite(cfg), SensorSuite(cfg)
        ga, gb = np.random.default_rng(k), np.random.default_rng(k)
        ma, mb = a.measure(snap, ga, True), b.measure_numpy(snap, gb, True)
        seen.add(ma.suite)
        for fl in dataclasses.fields(ma):
            assert np.array_equal(np.asarray(getattr(ma, fl.name)), np.asarray(getattr(mb, fl.name))), fl.name
        assert ga.random() == gb.random()        # the same draws, in the same order
    assert seen == {Suite.WAC, Suite.NAC, Suite.ISL}


def test_compiled_pulse_axes_equal_tilt_and_cross() -> None:
    """Each firing's axis and lever (``ThrusterSet.command``) against ``thrusters.tilt`` and ``vec3.cross``,
    bit for bit, on random mounted directions (both normal-basis helpers), positions and angles (and zero)."""
    import math

    from ground_sim.dynamics.vec3 import cross
    from ground_sim.vehicle.thrusters import tilt
    rng = np.random.default_rng(8)
    d = rng.normal(size=(16, 3))
    d[:4] = [[1.0, 0.0, 0.0], [-0.95, 0.1, 0.0], [0.0, 0.0, 1.0], [0.89, 0.3, 0.2]]
    d /= np.linalg.norm(d, axis=1)[:, None]
    pos = rng.normal(size=(16, 3))
    axes = gk.PulseAxes(d, pos)
    for k in range(2000):
        j = k % 16
        a1, a2 = (rng.normal(0.0, 1e-3, size=2) if k % 50 else np.zeros(2)).tolist()
        got = axes(j, a1, a2, math.hypot(a1, a2))
        want = tilt(d[j], a1, a2)
        assert np.array_equal(got[0:3], want) and np.array_equal(got[3:6], cross(pos[j], want)), (j, a1, a2)
    with pytest.raises(IndexError):
        axes(16, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("ideal", [False, True])
def test_compiled_segment_coefficients_equal_the_python_reference(ideal: bool) -> None:
    """``ThrusterSet.segment`` (compiled) against ``segment_reference`` on every segment of random pulse
    trains, rises, falls and tails included, bit for bit."""
    from ground_sim.vehicle.config import vehicle_from_mapping
    from ground_sim.vehicle.thrusters import ThrusterSet
    ts = ThrusterSet(vehicle_from_mapping(VEH).thrusters, np.random.default_rng(4), ideal=ideal)
    rng = np.random.default_rng(6)
    segments = 0
    for k in range(200):
        t0 = 0.5 * k
        on = np.where(rng.random(16) < 0.3, rng.uniform(0.0, 0.5, 16), 0.0) if k % 5 else np.zeros(16)
        ts.command(t0, on, 0.5)
        bps = ts.breakpoints(t0, t0 + 0.5)
        for a, b in zip(bps[:-1], bps[1:]):
            got, want = ts.segment(a, b), ts.segment_reference(a, b)
            for f in dataclasses.fields(got):
                assert np.array_equal(np.asarray(getattr(got, f.name)), np.asarray(getattr(want, f.name))), f.name
            segments += 1
        ts.prune(t0 + 0.5)
    assert segments > 400
