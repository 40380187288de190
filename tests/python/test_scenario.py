"""Scenario files: every packaged scenario loads; malformed ones name the bad field."""

from __future__ import annotations

from pathlib import Path

import pytest

from ground_sim import scenario as scn
from ground_sim.validate import ConfigError

GOOD = """
name: t
seed: 1
duration_s: 10
control_period_s: 0.5
truth:
  target: {mean_anomaly_deg: 180.0}
  chaser: {rho_m: [-900.3, -1909.7, 477.7]}
success: {kind: attitude, att_err_deg: 0.5}
"""


def _write(tmp_path: Path, text: str) -> str:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return str(p)


def test_packaged_scenarios_load() -> None:
    names = scn.available()
    assert "attitude_slew" in names
    for name in names:
        sc = scn.load(name)
        assert sc.cycles >= 1


@pytest.mark.parametrize("edit, field", [
    (("duration_s: 10", "duration_s: -1"), "scenario.duration_s"),
    (("control_period_s: 0.5", "control_period_s: .nan"), "scenario.control_period_s"),
    (("seed: 1", "seed: one"), "scenario.seed"),
    (("kind: attitude", "kind: dance"), "scenario.success.kind"),
    (("seed: 1", "seed: 1\nsped: 3"), "scenario.sped"),
    (("name: t\n", ""), "scenario.name"),
])
def test_malformed_scenario_names_the_field(tmp_path: Path, edit: tuple[str, str], field: str) -> None:
    text = GOOD.replace(*edit)
    with pytest.raises(ConfigError) as exc:
        scn.load(_write(tmp_path, text))
    assert str(exc.value).startswith(field + ":"), str(exc.value)


def test_unknown_scenario_lists_the_available_ones() -> None:
    with pytest.raises(ConfigError, match="available: .*attitude_slew"):
        scn.load("no_such_scenario")


def test_cli_exits_2_naming_the_field(tmp_path: Path) -> None:
    import subprocess
    import sys

    p = _write(tmp_path, GOOD.replace("duration_s: 10", "duration_s: [1, 2]"))
    proc = subprocess.run([str(Path(sys.executable).with_name("ground-sim")), "run", "--scenario", p,
                           "--mode", "sil", "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "scenario.duration_s: expected a number" in proc.stderr
    assert not (tmp_path / "r").exists()
