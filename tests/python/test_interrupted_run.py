"""An interrupted run leaves no summary: its unfinished directory keeps the telemetry and says why (SIL)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

GROUND_SIM = Path(sys.executable).with_name("ground-sim")


RUN_CYCLES = 3000  # long enough (~40 s) that the signal lands mid-run even on a loaded machine


def _default_sigint() -> None:
    # A test runner started in the background (`cmd &`) inherits SIGINT ignored, and Python then installs
    # no KeyboardInterrupt handler: give the child the default disposition, as a terminal would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([str(GROUND_SIM), "run", "--scenario", "attitude_slew", "--mode", "sil",
                             "--duration", str(RUN_CYCLES * 0.5), "--no-progress", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)


def _wait_for_rows(partial: Path, rows: int, timeout_s: float = 60.0) -> None:
    end = time.monotonic() + timeout_s
    tel = partial / "telemetry.csv"
    while time.monotonic() < end:
        if tel.exists() and tel.read_text().count("\n") > rows:
            return
        time.sleep(0.05)
    raise AssertionError("run did not produce telemetry")


def _interrupted(tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "run"
    proc = _start(out)
    _wait_for_rows(tmp_path / "run.partial", 10)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "interrupted" in err
    partial = tmp_path / "run.partial"
    assert not out.exists() and not (partial / "summary.json").exists()  # never a summary that looks complete
    assert "interrupted" in (partial / "failure.txt").read_text()
    rows = (partial / "telemetry.csv").read_text().count("\n")
    assert 10 < rows < RUN_CYCLES + 1  # what was recorded is kept (header + rows)


def test_sigint_leaves_the_partial_run_with_failure_txt_and_no_summary(tmp_path: Path) -> None:
    _interrupted(tmp_path, signal.SIGINT)


def test_sigterm_is_handled_like_sigint(tmp_path: Path) -> None:
    _interrupted(tmp_path, signal.SIGTERM)


def test_sigkill_leaves_no_summary_and_no_final_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _start(out)
    _wait_for_rows(tmp_path / "run.partial", 5)
    proc.kill()
    proc.communicate(timeout=60)
    assert not out.exists()
    assert not (tmp_path / "run.partial" / "summary.json").exists()
    assert (tmp_path / "run.partial" / "telemetry.csv").exists()
