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
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ground_sim.row_format import RowBatch, RowFormatter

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


class ColumnFile:
    """Rows of numbers appended in batches to a NumPy ``.npy`` file: one float64 field per column.

    The array is one-dimensional with a structured dtype (``np.load(path)["t_s"]`` is a column), rows in
    the order written. The header is rewritten after every batch so the file is always a valid ``.npy``
    of the rows flushed so far; its length is fixed at open (padded for any row count), so the rewrite
    never moves the data. Integers are stored as float64 (exact up to 2**53). Reports read this file
    instead of parsing the CSV: a long run's columns load at disk speed.
    """

    MAGIC = b"\x93NUMPY\x01\x00"

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.columns = tuple(columns)
        if len(set(self.columns)) != len(self.columns) or not all(c.isascii() and c for c in self.columns):
            raise ValueError("binary telemetry needs distinct, non-empty ASCII column names")
        self.path = path
        self._descr = "[" + ", ".join(f"({c!r}, '<f8')" for c in self.columns) + "]"
        self._header_len = len(self._header_text(10 ** 18))  # room for any row count
        self._file = open(path, "wb")
        self.rows = 0
        self._write_header()

    def _header_text(self, rows: int) -> bytes:
        return f"{{'descr': {self._descr}, 'fortran_order': False, 'shape': ({rows},), }}".encode("ascii")

    def _write_header(self) -> None:
        text = self._header_text(self.rows)
        total = len(self.MAGIC) + 2 + self._header_len + 1
        pad = self._header_len + (-total) % 64 - len(text)   # the data starts 64-byte aligned
        body = text + b" " * pad + b"\n"
        self._file.seek(0)
        self._file.write(self.MAGIC + len(body).to_bytes(2, "little") + body)
        self._file.seek(0, os.SEEK_END)

    def append(self, rows: Sequence[Sequence[Any]]) -> None:
        """Append rows (numbers only; ints and floats become float64), then update the row count."""
        import numpy as np  # here: rundir is imported by light modules

        if not rows:
            return
        data = np.asarray(rows, dtype="<f8")
        if data.ndim != 2 or data.shape[1] != len(self.columns):
            raise ValueError(f"binary telemetry rows must have {len(self.columns)} numeric fields")
        self._file.write(data.tobytes())  # the data first: the header never counts rows not yet written
        self.rows += data.shape[0]
        self._write_header()
        self._file.flush()

    def append_raw(self, data: bytes, rows: int) -> None:
        """Append rows already packed as little-endian float64, ``len(columns)`` per row."""
        if rows <= 0:
            return
        if len(data) != rows * 8 * len(self.columns):
            raise ValueError(f"binary telemetry: {len(data)} bytes for {rows} rows of {len(self.columns)} columns")
        self._file.write(data)
        self.rows += rows
        self._write_header()
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


def read_column_file(path: Path, wanted: Sequence[str] | None = None, chunk_rows: int = 65_536
                     ) -> dict[str, NDArray[Any]] | None:
    """The columns of a :class:`ColumnFile` (all, or those in ``wanted``), as contiguous float64 arrays.

    Read in chunks of ``chunk_rows`` rows, so the memory beyond the returned columns stays small.
    Returns None when the file is missing or not a complete file of this kind (the caller then reads
    the CSV): a header that does not parse, or data of a length other than the header's row count.
    """
    import numpy as np

    try:
        with open(path, "rb") as f:
            version = np.lib.format.read_magic(f)
            if version != (1, 0):
                return None
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            start = f.tell()
            if (fortran or len(shape) != 1 or dtype.names is None
                    or any(dtype.fields[n][0] != np.dtype("<f8") for n in dtype.names)):
                return None
            rows = int(shape[0])
            if os.fstat(f.fileno()).st_size != start + rows * dtype.itemsize:
                return None
            names = [n for n in dtype.names if wanted is None or n in wanted]
            out = {n: np.empty(rows, dtype=np.float64) for n in names}
            done = 0
            while done < rows:
                n = min(chunk_rows, rows - done)
                chunk = np.fromfile(f, dtype=dtype, count=n)
                if chunk.shape[0] != n:
                    return None
                for name in names:
                    out[name][done:done + n] = chunk[name]
                done += n
            return out
    except (OSError, ValueError):
        return None


_PLAIN_NUMBERS = frozenset((int, float))


class TelemetryWriter:
    """Streams telemetry rows to CSV and hashes the bytes as they are written.

    Rows are formatted one by one (CSV, ``repr`` of floats) and written in batches: every
    ``BATCH_ROWS`` rows or ``BATCH_SECONDS`` of wall time, whichever comes first, so a crash loses at
    most that much and a long run does not pay a write and a hash update per row. The SHA-256 is over
    the CSV bytes only. With ``binary`` the same rows also go, batch by batch, to a :class:`ColumnFile`
    (numbers only), which the report reads.
    """

    BATCH_ROWS = 200
    BATCH_SECONDS = 1.0

    def __init__(self, path: Path, columns: Sequence[str], binary: Path | None = None,
                 formatter: RowFormatter | None = None) -> None:
        self.columns = tuple(columns)
        self._formatter = formatter         # rows of ints and floats formatted in batches, compiled
        self._batch: RowBatch | None = None
        self._file: TextIO = open(path, "w", newline="", encoding="ascii")
        self._bin = ColumnFile(binary, self.columns) if binary is not None else None
        self._sha = hashlib.sha256()
        self.rows = 0
        self._pending: list[str] = []
        self._pending_rows: list[Sequence[Any]] = []
        self._last_flush = time.monotonic()
        self._formats: dict[int, str] = {}
        self._pending.append(self._line(self.columns))
        self._flush()

    def _line(self, fields: Sequence[Any]) -> str:
        if set(map(type, fields)) <= _PLAIN_NUMBERS:
            # ints and floats only: one %-format of the row (%r of a float is its repr, of an int its str)
            self._numeric = True
            fmt = self._formats.get(len(fields))
            if fmt is None:
                fmt = self._formats[len(fields)] = ",".join(("%r",) * len(fields)) + "\n"
            return fmt % tuple(fields)
        # anything else (text, numpy scalars): the csv module's quoting rules, as before
        self._numeric = False
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_fmt(x) for x in fields])
        return buf.getvalue()

    def _flush(self) -> None:
        raw: tuple[bytes, int] | None = None
        batch = self._batch
        if batch is not None and batch.rows:
            got = batch.take()
            if got is None:   # the library refused a row (an int it cannot print exactly): Python's way
                for row in batch.clear():
                    self._pending.append(self._line(row))
                    if self._bin is not None:
                        self._pending_rows.append(row)
            else:
                text, data, rows = got
                self._pending.append(text)   # after any Python lines pending (their .npy rows go first too)
                raw = (data, len(rows))
        if self._pending:
            text = "".join(self._pending)
            self._pending.clear()
            self._sha.update(text.encode("ascii"))
            self._file.write(text)
            self._file.flush()
        if self._bin is not None and self._pending_rows:
            self._bin.append(self._pending_rows)
            self._pending_rows.clear()
        if self._bin is not None and raw is not None:
            self._bin.append_raw(*raw)
        self._last_flush = time.monotonic()

    def write(self, row: Sequence[Any]) -> None:
        if len(row) != len(self.columns):
            raise ValueError(f"telemetry row has {len(row)} fields, expected {len(self.columns)}")
        if self._formatter is not None and self._batched(row):
            return
        line = self._line(row)
        if self._bin is not None:
            if not self._numeric:
                raise ValueError("binary telemetry rows must hold plain ints and floats only "
                                 f"(got {', '.join(sorted({type(x).__name__ for x in row}))})")
            self._pending_rows.append(row)
        self._pending.append(line)
        self.rows += 1
        if len(self._pending) >= self.BATCH_ROWS or time.monotonic() - self._last_flush >= self.BATCH_SECONDS:
            self._flush()

    def _batched(self, row: Sequence[Any]) -> bool:
        """Puts a row of plain ints and floats into the compiled batch (False: another kind of row)."""
        kinds = tuple(map(type, row))
        batch = self._batch
        if batch is None or batch.kinds != kinds:
            self._flush()   # what is pending goes first, in order
            if not set(kinds) <= _PLAIN_NUMBERS:
                self._batch = None
                return False
            assert self._formatter is not None
            batch = self._batch = self._formatter.batch(kinds, self.BATCH_ROWS)
        batch.add(row)
        self.rows += 1
        if len(batch.rows) >= self.BATCH_ROWS or time.monotonic() - self._last_flush >= self.BATCH_SECONDS:
            self._flush()
        return True

    def close(self) -> str:
        if not self._file.closed:
            self._flush()
            self._file.close()
            if self._bin is not None:
                self._bin.close()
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
