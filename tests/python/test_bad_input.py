"""Every bad input is one line per error naming the field or path, exit 2, nothing created or deleted.

The scenario cases run ``ground-sim run`` in-process (one import of the simulator for all of them), so an
uncaught exception would fail the test as a traceback; two cases run the real console script for the exit
status. After each case: no run directory, no ``.partial``, the caller's files intact, no child process.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ground_sim import cli, scenario as scn
from ground_sim.rundir import RunDir

GROUND_SIM = Path(sys.executable).with_name("ground-sim")
BASE = scn.resolve("final_approach_short").read_text(encoding="utf-8")


def _children() -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        text = (task / "children").read_text().split()
        out |= {int(x) for x in text}
    return out


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    before = _children()
    status = cli.main(["run", *argv])
    err = capsys.readouterr().err
    assert _children() <= before, "a child process was left behind"
    return status, [line for line in err.splitlines() if line]


SCENARIO_CASES = [
    ("typo in a truth field", ("rho_dot_mps: [0.02", "rho_dott_mps: [0.02"), ["scenario.truth.chaser.rho_dott_mps"]),
    ("unknown top-level sensors", ("ideal: false", "ideal: false\nsensors: {noise: .nan}"), ["scenario.sensors"]),
    ("unknown top-level thrusters", ("ideal: false", "ideal: false\nthrusters: {}"), ["scenario.thrusters"]),
    ("reserved dispersions section", ("ideal: false", "ideal: false\ndispersions: []"), ["scenario.dispersions"]),
    ("unknown fault type", ("ideal: false", "ideal: false\nfaults: [{type: bogus}]"), ["scenario.faults[0].type"]),
    ("duplicate key", ("seed: 11", "seed: 11\nseed: 12"), ["scenario.seed: duplicate key"]),
    ("duration beyond the tick's range", ("duration_s: 900.0", "duration_s: 1.0e12"), ["scenario.duration_s"]),
    ("duration as YAML text", ("duration_s: 900.0", "duration_s: 1e12"), ["scenario.duration_s"]),
    ("nan in the initial state", ("rho_m: [-12.0, 0.4, -0.3]", "rho_m: [-12.0, .nan, -0.3]"),
     ["scenario.truth.chaser.rho_m[1]: expected a finite number"]),
    ("position beyond the sensor frame's range", ("rho_m: [-12.0, 0.4, -0.3]", "rho_m: [-70000.0, 0.4, -0.3]"),
     ["scenario.truth.chaser.rho_m[0]"]),
    ("rate beyond SNS_RATE", ("w_cl_rps: [0.0, 0.0, 0.0]", "w_cl_rps: [0.0, 0.5, 0.0]"),
     ["scenario.truth.chaser.w_cl_rps[1]"]),
    ("not a unit quaternion", ("q_cl: [1.0, 0.0, 0.0, 0.0]", "q_cl: [0.5, 0.0, 0.0, 0.0]"), ["scenario.truth.chaser"]),
    ("bool where a number goes", ("pos_err_m: 0.10", "pos_err_m: true"), ["scenario.success.pos_err_m"]),
    ("several errors at once", ("seed: 11", "seed: -1\nspeed: 3"), ["scenario.seed", "scenario.speed"]),
    ("inside the Moon", ("target: {mean_anomaly_deg: 180.0}", "target: {state_m_mps: [1000.0, 0, 0, 0, 1, 0]}"),
     ["scenario.truth.target"]),
]


@pytest.mark.parametrize("what, edit, fields", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_bad_scenario(tmp_path: Path, capsys: pytest.CaptureFixture[str], what: str, edit: tuple[str, str],
                      fields: list[str]) -> None:
    assert edit[0] in BASE
    path = tmp_path / "s.yaml"
    path.write_text(BASE.replace(edit[0], edit[1], 1), encoding="utf-8")
    status, lines = _run(["--scenario", str(path), "--out", str(tmp_path / "out")], capsys)
    assert status == 2
    assert lines and all(line.startswith("ground-sim run: ") for line in lines), lines
    for f in fields:
        assert any(line.startswith(f"ground-sim run: {f}") for line in lines), (f, lines)
    assert not (tmp_path / "out").exists() and not (tmp_path / "out.partial").exists()


def test_bad_vehicle_file_names_the_vehicle_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    veh = scn.vehicle_file("heracles_lae", Path(".")).read_text().replace("mass_kg: 1000.0", "mass_kg: -5")
    (tmp_path / "v.yaml").write_text(veh + "extra: 1\n")
    (tmp_path / "s.yaml").write_text(BASE.replace("vehicle: heracles_lae", "vehicle: v.yaml"))
    status, lines = _run(["--scenario", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out")], capsys)
    assert status == 2
    assert any("vehicle.chaser.mass_kg: expected a number > 0" in line for line in lines), lines
    assert any("vehicle.extra: unknown field" in line for line in lines), lines


@pytest.mark.parametrize("kind", ["directory", "binary", "deep", "empty"])
def test_unreadable_scenario_files(tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str) -> None:
    path = tmp_path / "s.yaml"
    if kind == "directory":
        path.mkdir()
    elif kind == "binary":
        path.write_bytes(b"name: \xff\xfe\n")
    elif kind == "deep":
        path.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    else:
        path.write_text("")
    status, lines = _run(["--scenario", str(path), "--out", str(tmp_path / "out")], capsys)
    assert status == 2 and len(lines) == 1 and lines[0].startswith("ground-sim run: scenario"), lines
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("args, needle", [
    (["--status-timeout", "-1"], "--status-timeout"),
    (["--status-timeout", "nan"], "--status-timeout"),
    (["--duration", "nan"], "--duration"),
    (["--duration", "0"], "--duration"),
    (["--duration", "1e9"], "--duration"),
    (["--realtime"], "--realtime needs --mode hil"),
])
def test_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str) -> None:
    status, lines = _run(["--scenario", "attitude_slew", "--out", str(tmp_path / "out"), *args], capsys)
    assert status == 2 and any(needle in line for line in lines), lines
    assert not (tmp_path / "out").exists()


def _prior_run(path: Path) -> None:
    from ground_sim.rundir import SUMMARY_KEYS

    rd = RunDir(path)
    rd.write_text("telemetry.csv", "cycle\n")
    rd.finish({**{k: 0 for k in SUMMARY_KEYS}, "outcome": "completed"})


@pytest.mark.parametrize("case", ["dot", "empty", "root", "home", "checkout", "file", "user-dir", "prior-run",
                                  "prior-run-with-user-file", "partial"])
def test_out_paths_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               monkeypatch: pytest.MonkeyPatch, case: str) -> None:
    from ground_sim.icd import repo_root

    monkeypatch.chdir(tmp_path)
    (tmp_path / "precious.txt").write_text("keep me")
    target = {"dot": ".", "empty": "", "root": "/", "home": str(Path.home()), "checkout": str(repo_root())}.get(case)
    force: list[str] = []
    if case == "file":
        target = "precious.txt"
    elif case == "user-dir":
        (tmp_path / "mine").mkdir()
        (tmp_path / "mine" / "notes.txt").write_text("mine")
        target, force = "mine", ["--force"]
    elif case == "prior-run":
        _prior_run(tmp_path / "prev")
        target = "prev"  # without --force
    elif case == "prior-run-with-user-file":
        _prior_run(tmp_path / "prev")
        (tmp_path / "prev" / "notes.txt").write_text("mine")
        target, force = "prev", ["--force"]
    elif case == "partial":
        (tmp_path / "run.partial").mkdir()
        (tmp_path / "run.partial" / "data.bin").write_text("x")
        target, force = "run", ["--force"]
    assert target is not None
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    status, lines = _run(["--scenario", "attitude_slew", "--out", target, *force], capsys)
    assert status == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"ground-sim run: --out {target!r}") or "--out" in lines[0], lines
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before  # nothing created, nothing deleted
    assert (tmp_path / "precious.txt").read_text() == "keep me"
    assert not list(tmp_path.rglob("summary.json")) or case.startswith("prior-run")


def test_console_script_exit_status_and_no_traceback(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(BASE.replace("seed: 11", "seed: 11\nseed: 11"))
    for argv in (["--scenario", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o")],
                 ["--scenario", "attitude_slew", "--out", "/"]):
        proc = subprocess.run([str(GROUND_SIM), "run", *argv], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2, proc.stderr
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not (tmp_path / "o").exists()
