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


def test_binary_telemetry_holds_the_csv_values_bit_for_bit_and_leaves_the_hash(tmp_path: Path) -> None:
    import math

    import numpy as np

    from ground_sim.rundir import read_column_file

    cols = ("cycle", "t_s", "mode", "x")
    rows = [(k, 0.5 * k, -1 if k % 3 else 4, v) for k, v in
            enumerate([0.1 + 0.2, -0.0, float("nan"), 1e-310, -7.25e300, math.pi] * 50)]
    plain = TelemetryWriter(tmp_path / "a.csv", cols)
    both = TelemetryWriter(tmp_path / "b.csv", cols, binary=tmp_path / "b.npy")
    both.BATCH_ROWS = 64
    for i, r in enumerate(rows):
        plain.write(r)
        both.write(r)
        if i == 200:  # mid-run: the file on disk is a valid .npy of the rows flushed so far
            mid = np.load(tmp_path / "b.npy")
            assert 0 < mid.shape[0] <= 201 and mid.dtype.names == cols
    assert plain.close() == both.close()  # the hash is over the CSV bytes only, binary or not
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    arr = np.load(tmp_path / "b.npy")
    got = read_column_file(tmp_path / "b.npy", chunk_rows=7)
    assert got is not None and list(got) == list(cols) and arr.shape == (len(rows),)
    for line, k in zip((tmp_path / "b.csv").read_text().splitlines()[1:], range(len(rows))):
        for name, text in zip(cols, line.split(",")):
            want = np.float64(float(text))
            assert np.array_equal(want.view(np.int64), np.float64(arr[name][k]).view(np.int64)) or \
                (math.isnan(want) and math.isnan(arr[name][k]))
            assert np.float64(got[name][k]).tobytes() == np.float64(arr[name][k]).tobytes()
    only = read_column_file(tmp_path / "b.npy", wanted=["x", "cycle"])
    assert only is not None and list(only) == ["cycle", "x"]


def test_incomplete_binary_telemetry_is_not_read(tmp_path: Path) -> None:
    from ground_sim.rundir import read_column_file

    tw = TelemetryWriter(tmp_path / "t.csv", ("a", "b"), binary=tmp_path / "t.npy")
    for k in range(10):
        tw.write((k, 1.5))
    tw.close()
    data = (tmp_path / "t.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(data[:-3])   # killed mid-write: the header's row count does not match
    assert read_column_file(tmp_path / "cut.npy") is None
    assert read_column_file(tmp_path / "missing.npy") is None
    (tmp_path / "text.npy").write_text("a,b\n1,2\n")
    assert read_column_file(tmp_path / "text.npy") is None
    with pytest.raises(ValueError, match="plain ints and floats"):
        TelemetryWriter(tmp_path / "u.csv", ("a", "b"), binary=tmp_path / "u.npy").write((1, "text"))
