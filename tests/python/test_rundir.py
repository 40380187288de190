"""Run directories: complete only when finished; telemetry hashed exactly as written."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from ground_sim.rundir import SUMMARY_KEYS, RunDir, TelemetryWriter


def _summary(outcome: str = "completed") -> dict[str, object]:
    s: dict[str, object] = {k: 0 for k in SUMMARY_KEYS}
    s["outcome"] = outcome
    return s


def test_unfinished_run_has_no_summary_and_no_final_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    rd = RunDir(out)
    tw = TelemetryWriter(rd.file("telemetry.csv"), ("cycle", "x"))
    tw.write((0, 1.0))
    tw.close()
    # The process dies here: nothing at `out`, and the partial folder has no summary.
    assert not out.exists()
    assert (tmp_path / "run.partial" / "telemetry.csv").exists()
    assert not (tmp_path / "run.partial" / "summary.json").exists()


def test_finish_moves_into_place_and_replaces_an_old_run_with_force(tmp_path: Path) -> None:
    out = tmp_path / "run"
    for outcome in ("failed", "completed"):
        rd = RunDir(out, force=True)
        rd.finish(_summary(outcome))
    assert (out / "summary.json").read_text().count('"completed"') == 1
    assert not (tmp_path / "run.partial").exists() and not (tmp_path / "run.old").exists()


def test_finish_refuses_incomplete_summaries(tmp_path: Path) -> None:
    rd = RunDir(tmp_path / "run")
    s = _summary()
    del s["telemetry_sha256"]
    with pytest.raises(ValueError, match="telemetry_sha256"):
        rd.finish(s)
    with pytest.raises(ValueError, match="outcome"):
        rd.finish(_summary("great"))
    assert not (tmp_path / "run").exists()


def test_telemetry_hash_is_the_hash_of_the_file_and_floats_round_trip(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    tw = TelemetryWriter(p, ("a", "b"))
    x = 0.1 + 0.2
    tw.write((1, x))
    sha = tw.close()
    assert sha == hashlib.sha256(p.read_bytes()).hexdigest()
    assert float(p.read_text().splitlines()[1].split(",")[1]) == x
    with pytest.raises(ValueError):
        TelemetryWriter(tmp_path / "u.csv", ("a",)).write((1, 2))
