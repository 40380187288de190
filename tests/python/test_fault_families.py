"""Fault families of a campaign: one fault drawn per run, reproducible alone, validated before anything runs."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from ground_sim import campaign_spec, cli
from ground_sim import dispersions as disp
from ground_sim import fault_families as ff

GS = [sys.executable, "-m", "ground_sim.cli"]
FAMILIES = [
    {"type": "none", "weight": 1},
    {"type": "thruster_stuck_off", "weight": 2, "thruster": {"integers": {"low": 0, "high": 15}},
     "start_s": {"uniform": {"low": 1.0, "high": 4.0}}},
    {"type": "sensor_outage", "sensor": {"choice": ["wac", "gyro"]}, "start_s": 1.0,
     "duration_s": {"uniform": {"low": 0.5, "high": 2.0}}},
]


def test_draws_follow_the_weights_and_the_ranges_and_repeat_per_run() -> None:
    fams = ff.parse(FAMILIES)
    draws = [ff.draw(fams, disp.run_sequence(5, k)) for k in range(4000)]
    counts = Counter(k for k, _ in draws)
    # weights 1 : 2 : 1, 4000 draws: each share within 4 binomial sigmas
    for family, p in ((0, 0.25), (1, 0.5), (2, 0.25)):
        assert abs(counts[family] / 4000 - p) < 4 * np.sqrt(p * (1 - p) / 4000)
    for k, entry in draws:
        if k == 0:
            assert entry is None
        elif k == 1:
            assert entry is not None and entry["type"] == "thruster_stuck_off"
            assert 0 <= entry["thruster"] <= 15 and 1.0 <= entry["start_s"] < 4.0
        else:
            assert entry is not None and entry["sensor"] in ("wac", "gyro")
            assert 1.5 <= entry["end_s"] < 3.0 and "duration_s" not in entry
    thrusters = {e["thruster"] for k, e in draws if k == 1 and e is not None}
    assert thrusters == set(range(16))            # both ends of integers are included
    assert ff.draw(fams, disp.run_sequence(5, 17)) == draws[17]


def test_fault_families_do_not_change_the_other_draws() -> None:
    src = disp.read_source("final_approach_short")
    d = disp.parse({"truth.chaser.rho_m": {"normal": {"sigma": 1.0}}})
    plain = disp.draw_run(d, src.doc, src.vehicle_doc, 9, 3)
    faulted = disp.draw_run(d, src.doc, src.vehicle_doc, 9, 3, ff.parse(FAMILIES))
    assert plain[2].draws == faulted[2].draws and plain[2].sim_seed == faulted[2].sim_seed
    assert plain[0]["truth"] == faulted[0]["truth"]
    assert faulted[0].get("faults", []) == ([] if faulted[2].fault is None else [faulted[2].fault])


@pytest.mark.parametrize("families, needle", [
    ("[{type: thruster_stuk_off, thruster: 3}]", "campaign.faults[0].type: unknown fault type"),
    ("[{type: thruster_stuck_off, thruster: {integers: {low: 0, high: 16}}}]", "campaign.faults[0].thruster:"),
    ("[{type: frame_loss, probability: {uniform: {low: 0.0, high: 1.5}}}]", "campaign.faults[0].probability:"),
    ("[{type: frame_loss, probability: {uniform: {low: 0.5, high: 0.1}}}]", "bounds out of order"),
    ("[{type: none, weight: 0}]", "campaign.faults[0].weight: expected a finite number > 0"),
    ("[{type: sensor_outage, sensor: wac, duration_s: 5.0, end_s: 9.0}]", "give end_s or duration_s"),
    ("[{type: tick_stop, start_s: {uniform: {low: 1.0, high: 1000.0}}}]", "campaign.faults (run"),
    ("[{type: frame_loss, probability: {normal: {sigma: 1}}}]", "campaign.faults[0].probability: expected a value"),
    ("[{type: sensor_outage, sensor: {choice: [wac, lidar, gyro]}}]", "campaign.faults[0].sensor:"),
])
def test_bad_families_are_one_line_exit_2_nothing_started(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                          families: str, needle: str) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(f"scenario: final_approach_short\nruns: 40\nseed: 1\nduration_s: 20.0\nfaults: {families}\n")
    out = tmp_path / "out"
    assert cli.main(["campaign", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def test_packaged_fault_campaign_draws_every_family() -> None:
    plan = campaign_spec.prepare("faults_mc", Path("/nonexistent-out"))
    kinds = Counter(str((ff.draw(plan.fault_families, disp.run_sequence(plan.spec.seed, k))[1]
                         or {"type": "none"})["type"]) for k in range(plan.spec.runs))
    assert set(kinds) == {"none", *(f.type for f in plan.fault_families.families)}


def test_a_drawn_fault_is_applied_and_recorded_in_the_run(tmp_path: Path) -> None:
    """Run K alone with --seed/--dispersion-index applies exactly the fault the campaign draws for K."""
    scenario = tmp_path / "faulted.yaml"
    src = Path(str(campaign_spec.campaign_dir().parent / "scenarios" / "final_approach_short.yaml")).read_text()
    scenario.write_text(src.replace("duration_s: 900.0", "duration_s: 6.0")
                        + "fault_families:\n  - {type: thruster_stuck_off, thruster: {integers: {low: 0, high: 15}},"
                          " start_s: {uniform: {low: 1.0, high: 3.0}}}\n", encoding="utf-8")
    fams = ff.parse([{"type": "thruster_stuck_off", "thruster": {"integers": {"low": 0, "high": 15}},
                      "start_s": {"uniform": {"low": 1.0, "high": 3.0}}}])
    _, want = ff.draw(fams, disp.run_sequence(4, 2))
    assert want is not None
    out = tmp_path / "run"
    proc = subprocess.run([*GS, "run", "--scenario", str(scenario), "--seed", "4", "--dispersion-index", "2",
                           "--mode", "sil", "--out", str(out), "--no-progress", "--no-report"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode in (0, 1), proc.stderr
    applied = json.loads((out / "summary.json").read_text())["faults"]
    assert len(applied) == 1
    entry = applied[0]
    assert entry["type"] == "thruster_stuck_off" and entry["thruster"] == want["thruster"]
    assert entry["start_s"] == pytest.approx(want["start_s"], abs=1e-9)
    drawn = json.loads((out / "inputs" / "dispersion.json").read_text())["fault"]
    assert drawn == want
