"""One run, one directory, written so that a failed run never looks complete.

Everything is written into ``<out>.partial/`` while the run goes on
(telemetry is streamed, so a crash keeps the rows up to that point).
``finish()`` writes ``summary.json`` last and only then renames the folder
to ``<out>``; a run killed outright leaves only the ``.partial`` folder,
without a summary. A run that ends badly but under control (flight process
died, bus silent, interrupted) still finishes, with ``outcome`` ``failed``
or ``aborted`` and a ``reason``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

SUMMARY_KEYS = (
    "scenario", "mode", "lockstep", "seed", "cycles", "sim_time_s", "wall_time_s", "outcome",
    "final", "delta_v_mps", "min_range_m", "cone_violations", "frames", "deadline_misses", "gnc",
    "telemetry_sha256",
)
OUTCOMES = ("berthed", "completed", "aborted", "timeout", "failed")


def _fmt(value: Any) -> str:
    # repr() of a float round-trips exactly: the telemetry hash compares bits, not text rounding.
    if isinstance(value, float):
        return repr(value)
    return str(value)


class TelemetryWriter:
    """Streams telemetry rows to CSV and hashes the bytes as they are written."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.columns = tuple(columns)
        self._file: TextIO = open(path, "w", newline="", encoding="ascii")
        self._sha = hashlib.sha256()
        self.rows = 0
        self._write_line(self.columns)

    def _write_line(self, fields: Sequence[Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_fmt(f) for f in fields])
        text = buf.getvalue()
        self._sha.update(text.encode("ascii"))
        self._file.write(text)

    def write(self, row: Sequence[Any]) -> None:
        if len(row) != len(self.columns):
            raise ValueError(f"telemetry row has {len(row)} fields, expected {len(self.columns)}")
        self._write_line(row)
        self.rows += 1
        if self.rows % 10 == 0:  # a crash keeps all but the last few rows
            self._file.flush()

    def close(self) -> str:
        if not self._file.closed:
            self._file.close()
        return self._sha.hexdigest()


class RunDir:
    """The run folder being written (``<out>.partial``) and its final place (``<out>``)."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.final = Path(out).resolve()
        self.path = self.final.with_name(self.final.name + ".partial")
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.mkdir(parents=True)
        (self.path / "report").mkdir()

    def file(self, name: str) -> Path:
        return self.path / name

    def write_json(self, name: str, data: Any) -> None:
        tmp = self.path / (name + ".tmp")
        tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
        os.replace(tmp, self.path / name)

    def finish(self, summary: dict[str, Any]) -> Path:
        """Write summary.json last, then move the folder into place; returns the final path."""
        missing = [k for k in SUMMARY_KEYS if k not in summary]
        if missing:
            raise ValueError(f"summary lacks keys: {', '.join(missing)}")
        if summary["outcome"] not in OUTCOMES:
            raise ValueError(f"summary outcome {summary['outcome']!r} not in {OUTCOMES}")
        self.write_json("summary.json", summary)
        if self.final.exists():
            old = self.final.with_name(self.final.name + ".old")
            if old.exists():
                shutil.rmtree(old)
            os.replace(self.final, old)
            os.replace(self.path, self.final)
            shutil.rmtree(old)
        else:
            os.replace(self.path, self.final)
        return self.final
