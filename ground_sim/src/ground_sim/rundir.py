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
OUTCOMES = ("berthed", "completed", "aborted", "timeout", "failed", "collision")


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


class OutPathError(ValueError):
    """``--out`` names a path the tool must not write to or replace (one line, naming the path)."""

    def __init__(self, path: str | os.PathLike[str], why: str) -> None:
        super().__init__(f"--out {str(path)!r}: {why}")


#: The marker a run directory of this tool carries: JSON with the entries the tool created in it.
MARKER = ".ground-sim-run"


def _marker(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads((path / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("tool") != "ground-sim" or not isinstance(data.get("entries"), list):
        return None
    return data


def _foreign(path: Path, marker: dict[str, Any]) -> list[str]:
    """Entries of a marked folder that the tool did not create."""
    ours = set(marker["entries"]) | {MARKER}
    return sorted(p.name for p in path.iterdir() if p.name not in ours)


def _remove_ours(path: Path, marker: dict[str, Any]) -> None:
    """Remove what the tool created in a marked folder, then the folder if nothing else is left."""
    for name in marker["entries"]:
        p = path / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()
    (path / MARKER).unlink(missing_ok=True)
    try:
        path.rmdir()
    except OSError:
        pass  # something appeared that the tool did not write: leave it


def _protected() -> dict[Path, str]:
    from ground_sim.icd import repo_root  # here: rundir is imported by light modules

    return {Path("/"): "the root directory", Path.cwd().resolve(): "the current directory",
            Path.home().resolve(): "the home directory", repo_root().resolve(): "the checkout root"}


def check_out(out: str | os.PathLike[str], force: bool = False) -> Path:
    """Check that ``out`` may become this run's directory; returns it resolved, or raises OutPathError.

    A new path is fine. An existing one is refused unless it is a finished run directory of this tool
    (it carries the marker) holding only what the tool wrote, and ``force`` is given. The root, home and
    current directories and the checkout root are always refused, as is the empty string.
    """
    text = os.fspath(out)
    if text.strip() == "":
        raise OutPathError(text, "empty path; name a new directory, e.g. runs/my-run")
    try:
        final = Path(text).expanduser().resolve()
    except (OSError, RuntimeError) as exc:
        raise OutPathError(text, f"cannot resolve: {exc}") from None
    why = _protected().get(final)
    if why is not None:
        raise OutPathError(text, f"is {why}; name a new directory for the run, e.g. runs/my-run")
    if final.name.endswith(".partial"):
        raise OutPathError(text, "ends in .partial, the name of a run in progress; choose another name")
    partial = final.with_name(final.name + ".partial")
    for p, what in ((final, "exists"), (partial, "has an unfinished run beside it")):
        if not (p.exists() or p.is_symlink()):
            continue
        shown = text if p is final else str(partial)
        if p.is_symlink() or not p.is_dir():
            raise OutPathError(shown, "exists and is not a directory; choose a new path")
        marker = _marker(p)
        if marker is None:
            raise OutPathError(shown, "exists and is not a run directory of ground-sim; choose a new path")
        if not force:
            hint = "a previous run" if p is final else "an interrupted run"
            raise OutPathError(shown, f"{what} ({hint}); pass --force to replace it, or choose a new path")
        foreign = _foreign(p, marker)
        if foreign:
            raise OutPathError(shown, f"holds files ground-sim did not write ({', '.join(foreign[:3])}); "
                                      "not replacing it")
    parent = final.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise OutPathError(text, f"cannot create it: {parent} is not a writable directory")
    return final


class RunDir:
    """The run folder being written (``<out>.partial``) and its final place (``<out>``).

    The tool creates ``<out>`` itself and never removes anything it did not create: every entry it makes
    is recorded in the folder's marker file, and replacing an earlier run (``force``) removes exactly
    those entries. See :func:`check_out` for what ``out`` may be.
    """

    def __init__(self, out: str | os.PathLike[str], force: bool = False) -> None:
        self.final = check_out(out, force)
        self.path = self.final.with_name(self.final.name + ".partial")
        stale = _marker(self.path) if self.path.is_dir() else None
        if stale is not None:  # check_out allowed it: force, and only the tool's own entries
            _remove_ours(self.path, stale)
        try:
            self.path.mkdir(parents=True)
        except OSError as exc:
            raise OutPathError(out, f"cannot create {self.path}: {exc.strerror or exc}") from None
        self._entries: list[str] = []
        self._note("report")
        (self.path / "report").mkdir()

    def _note(self, name: str) -> None:
        top = Path(name).parts[0]
        if top not in self._entries:
            self._entries.append(top)
            self._write_marker(complete=False)

    def _write_marker(self, complete: bool) -> None:
        from ground_sim import __version__

        data = {"tool": "ground-sim", "version": __version__, "complete": complete, "entries": self._entries}
        (self.path / MARKER).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")

    def file(self, name: str) -> Path:
        self._note(name)
        return self.path / name

    def write_text(self, name: str, text: str) -> None:
        self.file(name).write_text(text, encoding="utf-8")

    def write_json(self, name: str, data: Any) -> None:
        self._note(name)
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
        self._write_marker(complete=True)
        old = _marker(self.final) if self.final.is_dir() else None
        if old is not None:
            # Replacing an earlier run (allowed by check_out at start): move it aside, put this one in
            # place, then remove only what the tool wrote in the old one.
            aside = self.final.with_name(f"{self.final.name}.replaced-{os.getpid()}")
            os.replace(self.final, aside)
            os.replace(self.path, self.final)
            _remove_ours(aside, old)
        else:
            os.replace(self.path, self.final)
        return self.final
