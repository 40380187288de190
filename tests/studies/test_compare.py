"""Comparison tooling: the 1 Hz PWM path, the per-cycle optimal allocation experiment, ``gnc-studies compare``.

Fast (short durations, SIL): every run goes through the ``ground-sim`` console script in its own process, as the
flight core's SuiteSparse arena holds a few nodes per process only.
"""

from __future__ import annotations

import csv
import ctypes
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ground_sim import scenario as scn
from gnc_studies.alloc_optimal import TICK_S, LpAllocator, quantise_carry
from ground_sim.icd import repo_root
from ground_sim.tables.thruster_lut import build_lut, layout_from_vehicle, lut_allocation

GROUND_SIM = Path(sys.executable).with_name("ground-sim")
STUDIES = Path(sys.executable).with_name("gnc-studies")
SIL_LIB = repo_root() / "build" / "host" / "lib" / "libgnc_sil.so"
THRUSTERS = 16
MIN_ON_S = 0.010  # node.c MIN_ON_TIME_S (the valves' minimum)

pytestmark = pytest.mark.skipif(not SIL_LIB.exists(), reason="build the flight code first (make)")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(GROUND_SIM), *args], capture_output=True, text=True, timeout=120)


def _sil(out: Path, scenario: str, duration: float, *extra: str) -> dict[str, Any]:
    proc = _run("run", "--scenario", scenario, "--mode", "sil", "--out", str(out), "--duration", repr(duration),
                "--no-progress", *extra)
    assert (out / "summary.json").exists(), proc.stderr[-2000:]
    return dict(json.loads((out / "summary.json").read_text()))


def _telemetry(run: Path) -> list[dict[str, str]]:
    with (run / "telemetry.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _on_times(row: dict[str, str]) -> np.ndarray:
    return np.array([float(row[f"t_on_{j}_s"]) for j in range(THRUSTERS)])


# -- the flight's quantisation, mirrored ------------------------------------------------------------------------

class _Table(ctypes.Structure):
    _fields_ = [("pos", ctypes.POINTER(ctypes.c_double * 16)), ("neg", ctypes.POINTER(ctypes.c_double * 16))]


class _AllocCfg(ctypes.Structure):
    _fields_ = [("pwm_period_s", ctypes.c_double), ("min_on_s", ctypes.c_double)]


class _AllocOut(ctypes.Structure):
    _fields_ = [("on_ticks", ctypes.c_uint16 * 16), ("duty", ctypes.c_double * 16), ("scale", ctypes.c_double),
                ("dropped", ctypes.c_uint8)]


@pytest.mark.parametrize("period_s", [0.5, 1.0])
def test_quantisation_mirrors_the_flight_carry_bit_for_bit(period_s: float) -> None:
    """quantise_carry == gnc_alloc_run_carry (the C of libgnc_sil.so) on random duties, remainders included."""
    lib = ctypes.CDLL(str(SIL_LIB))
    lib.gnc_alloc_run_carry.restype = ctypes.c_bool
    lib.gnc_alloc_run_carry.argtypes = [ctypes.POINTER(_Table), ctypes.POINTER(_AllocCfg),
                                        ctypes.POINTER(ctypes.c_double * 6), ctypes.POINTER(ctypes.c_double * 16),
                                        ctypes.POINTER(_AllocOut)]
    pos = (ctypes.c_double * 16 * 6)()
    neg = (ctypes.c_double * 16 * 6)()
    table = _Table(ctypes.cast(pos, ctypes.POINTER(ctypes.c_double * 16)),
                   ctypes.cast(neg, ctypes.POINTER(ctypes.c_double * 16)))
    cfg = _AllocCfg(period_s, MIN_ON_S)
    tau = (ctypes.c_double * 6)(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # duty_j = pos[0][j] exactly
    carry_c = (ctypes.c_double * 16)()
    owed = np.zeros(16)
    rng = np.random.default_rng(7)
    for k in range(400):
        # Mostly short pulses around the minimum (where the carry works), some zeros, some long ones.
        duty = rng.choice([0.0, 1.0], size=16, p=[0.3, 0.7]) * rng.uniform(0.0, 0.06, size=16)
        duty[k % 16] = rng.uniform(0.0, 1.0)
        for j in range(16):
            pos[0][j] = float(duty[j])
        out = _AllocOut()
        assert lib.gnc_alloc_run_carry(ctypes.byref(table), ctypes.byref(cfg), ctypes.byref(tau),
                                       ctypes.byref(carry_c), ctypes.byref(out))
        ticks = quantise_carry(duty, period_s, MIN_ON_S, owed)
        assert list(ticks) == list(out.on_ticks), f"cycle {k}"
        assert list(owed) == list(carry_c), f"cycle {k}"


def test_lp_allocator_reproduces_the_command_within_quantisation() -> None:
    """Unsaturated demands: the LP meets the wrench to HiGHS' tolerance; the on-times are off by at most half a
    tick per firing thruster, or by the whole (sub-minimum, deferred) pulse of a dropped one; fuel <= the LUT's."""
    layout = layout_from_vehicle()
    lut = build_lut(layout)
    b = layout.force_n * layout.b_matrix()
    rng = np.random.default_rng(3)
    for period_s in (0.5, 1.0):
        for _ in range(20):
            alloc = LpAllocator(layout, period_s, MIN_ON_S)  # fresh: no remainder carried in
            tau = np.concatenate([rng.uniform(-8.0, 8.0, 3), rng.uniform(-8.0, 8.0, 3)])
            lp = alloc.allocate(tau[:3], tau[3:])
            assert lp.scale == 1.0 and lp.residual < 1e-6
            assert np.all((lp.duty >= 0.0) & (lp.duty <= 1.0))
            assert np.all(b @ lp.duty - tau == pytest.approx(0.0, abs=1e-6))
            fired = lp.ticks > 0
            assert np.all(lp.ticks[fired] * TICK_S >= MIN_ON_S) and np.all(lp.ticks * TICK_S <= period_s)
            assert np.all(lp.duty[~fired] * period_s < MIN_ON_S + 0.5 * TICK_S)   # dropped only if sub-minimum
            err_s = np.where(fired, 0.5 * TICK_S, lp.duty * period_s)            # per-thruster on-time error bound
            delivered = b @ (lp.ticks * TICK_S / period_s)
            assert np.all(np.abs(delivered - tau) <= np.abs(b) @ err_s / period_s + 1e-9)
            assert float(np.sum(lp.duty)) <= float(np.sum(lut_allocation(lut, tau).duty)) + 1e-9


# -- runs -----------------------------------------------------------------------------------------------------

def test_optimal_allocation_run_is_physical_and_recorded(tmp_path: Path) -> None:
    run = tmp_path / "opt"
    proc = subprocess.run([str(STUDIES), "run-optimal", "--scenario", "final_approach_short", "--out", str(run),
                           "--duration", "10.0", "--no-report"], capture_output=True, text=True, timeout=120)
    assert (run / "summary.json").exists(), proc.stderr[-2000:]
    s = json.loads((run / "summary.json").read_text())
    assert s["allocation"] == "ground per-cycle LP (experiment)"
    assert s["outcome"] != "failed", s["reason"]
    exp = s["allocation_experiment"]
    assert exp["cycles"] == s["cycles"] == 20
    assert exp["lp_max_residual_unsaturated"] < 1e-6
    assert exp["min_on_s"] == MIN_ON_S and exp["nav_feedback"].startswith("none")
    # On the same demands the LP asks for less firing than the flight's LUT did.
    assert exp["commanded_dv_lp_mps"] < exp["commanded_dv_flight_lut_same_demand_mps"]
    layout = layout_from_vehicle()
    b = layout.force_n * layout.b_matrix()
    rows = _telemetry(run)
    assert len(rows) == s["cycles"]
    with (run / "allocation.csv").open(newline="") as f:
        alloc_rows = list(csv.DictReader(f))
    assert len(alloc_rows) == s["cycles"]
    assert all(float(a["lp_scale"]) <= 1.0 and float(a["lp_residual"]) < 1e-6 for a in alloc_rows)
    checked = 0
    for r, a in zip(rows, alloc_rows):
        t_on = _on_times(r)
        duty = t_on / 0.5
        assert np.all((duty >= 0.0) & (duty <= 1.0))
        ticks = t_on / TICK_S
        assert np.allclose(ticks, np.round(ticks), atol=1e-6)                    # the ICD's 0.125 ms
        assert np.all((t_on == 0.0) | (t_on >= MIN_ON_S - 1e-12))                 # the minimum on-time
        cmd = np.array([float(r[k]) for k in ("force_cmd_x_n", "force_cmd_y_n", "force_cmd_z_n",
                                               "torque_cmd_x_nm", "torque_cmd_y_nm", "torque_cmd_z_nm")])
        if float(a["lp_scale"]) < 1.0:
            continue  # saturated: the LP delivers a scaled demand
        # Within quantisation: per thruster at most one minimum pulse (carried or deferred) plus a tick.
        bound = np.abs(b) @ np.full(16, (MIN_ON_S + TICK_S) / 0.5)
        assert np.all(np.abs(b @ duty - cmd) <= bound + 1e-9)
        checked += 1
    assert checked > 0


def test_one_second_scenario_flies_at_one_second(tmp_path: Path) -> None:
    """attitude_slew at control_period_s 1.0: 1 s ticks, the node at 1 s, saturated pulses longer than 0.5 s."""
    text = (scn.resolve("attitude_slew")).read_text().replace("control_period_s: 0.5", "control_period_s: 1.0")
    path = tmp_path / "attitude_slew_1hz.yaml"
    path.write_text(text)
    assert scn.load(str(path)).control_period_s == 1.0
    s = _sil(tmp_path / "slew", str(path), 12.0)
    assert s["allocation"] == "flight LUT"
    assert s["control_period_s"] == 1.0 and s["flight_period_s"] == 1.0
    rows = _telemetry(tmp_path / "slew")
    assert len(rows) == 12 == s["cycles"]
    assert np.allclose(np.diff([float(r["t_s"]) for r in rows]), 1.0)
    t_on = np.array([_on_times(r) for r in rows])
    assert float(t_on.max()) > 0.5                      # impossible at 2 Hz
    assert float(t_on.max()) <= 1.0 and float(t_on.min()) >= 0.0


def test_scenario_api_and_out_of_range_periods() -> None:
    sc = scn.load("final_approach_short")
    one = scn.with_control_period(sc, 1.0)
    assert one.control_period_s == 1.0 and one.raw["control_period_s"] == 1.0 and sc.control_period_s == 0.5
    assert one.cycles == sc.cycles // 2
    for bad in (0.01, 1.5, math.nan):
        with pytest.raises(scn.v.ConfigError, match="control_period_s"):
            scn.with_control_period(sc, bad)


def test_actuation_strategy_is_sil_only(tmp_path: Path) -> None:
    from ground_sim.session import RunRequest, execute

    from gnc_studies.alloc_optimal import LpActuation

    req = RunRequest(scenario=scn.load("attitude_slew"), mode="hil", out=tmp_path / "x",
                     actuation=LpActuation(layout_from_vehicle()))
    with pytest.raises(ValueError, match="lockstep SIL only"):
        execute(req)
    assert not any(tmp_path.iterdir())  # refused before anything was created


def test_compare_writes_table_json_and_chart(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    proc = subprocess.run([str(STUDIES), "compare", "--out", str(out), "--duration", "1.5", "--jobs", "2"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((out / "compare.json").read_text())
    assert len(res["cases"]) == 8 and {c["case"] for c in res["cases"]} == {
        f"{a}_{i}_{h}hz" for a in ("lut", "optimal") for i in ("ideal", "nonideal") for h in (1, 2)}
    for c in res["cases"]:
        assert c["outcome"] != "error" and c["delta_v_mps"] is not None
        assert c["flight_period_s"] == c["period_s"]
        assert c["allocation"] == ("flight LUT" if c["alloc"] == "flight" else "ground per-cycle LP (experiment)")
    assert len(res["direction"]) == 12
    md = (out / "compare.md").read_text()
    assert "| Case | Outcome | Δv [m/s]" in md and "optimal, non-ideal, 1 Hz" in md and "NR" in md
    assert (out / "compare_delta_v.png").stat().st_size > 10_000
