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
import time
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
    """Streams telemetry rows to CSV and hashes the bytes as they are written.

    Rows are formatted one by one (CSV, ``repr`` of floats) and written in batches: every
    ``BATCH_ROWS`` rows or ``BATCH_SECONDS`` of wall time, whichever comes first, so a crash loses at
    most that much and a long run does not pay a write and a hash update per row.
    """

    BATCH_ROWS = 200
    BATCH_SECONDS = 1.0

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.columns = tuple(columns)
        self._file: TextIO = open(path, "w", newline="", encoding="ascii")
        self._sha = hashlib.sha256()
        self.rows = 0
        self._pending: list[str] = []
        self._last_flush = time.monotonic()
        self._pending.append(self._line(self.columns))
        self._flush()

    @staticmethod
    def _line(fields: Sequence[Any]) -> str:
        out = []
        for f in fields:
            t = type(f)
            if t is float:
                out.append(repr(f))
            elif t is int:
                out.append(str(f))
            else:
                # anything else (text, numpy scalars): the csv module's quoting rules, as before
                buf = io.StringIO()
                csv.writer(buf, lineterminator="\n").writerow([_fmt(x) for x in fields])
                return buf.getvalue()
        return ",".join(out) + "\n"

    def _flush(self) -> None:
        if self._pending:
            text = "".join(self._pending)
            self._pending.clear()
            self._sha.update(text.encode("ascii"))
            self._file.write(text)
            self._file.flush()
        self._last_flush = time.monotonic()

    def write(self, row: Sequence[Any]) -> None:
        if len(row) != len(self.columns):
            raise ValueError(f"telemetry row has {len(row)} fields, expected {len(self.columns)}")
        self._pending.append(self._line(row))
        self.rows += 1
        if len(self._pending) >= self.BATCH_ROWS or time.monotonic() - self._last_flush >= self.BATCH_SECONDS:
            self._flush()

    def close(self) -> str:
        if not self._file.closed:
            self._flush()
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
