"""Telemetry lines formatted in compiled code, byte for byte as Python formats them (``native/row_format.h``).

A telemetry line is ``repr`` of each float and ``str`` of each int, comma-separated: CPython's shortest
round-trip repr cost ~30 µs of a ~200 µs hold cycle. ``RowFormatter`` hands a batch of rows, held as
float64 in one buffer, to ``gx_format_rows`` (the shortest digits from libstdc++'s ``std::to_chars``,
CPython's layout rules around them); the same buffer is then the batch's binary telemetry
(``ColumnFile``), so a row is packed once. ``tests/python/test_row_format.py`` checks the bytes against
Python on edge cases and millions of random doubles; ``TelemetryWriter`` formats in Python whatever the
library refuses (a non-integral or huge int).
"""

from __future__ import annotations

import ctypes
import struct
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

LIBRARY_NAME = "libgx_rowfmt.so"


class RowFormatter:
    """Batches of rows of one column layout (which columns are ints) formatted in one call."""

    def __init__(self, library: Path) -> None:
        if sys.byteorder != "little":
            raise RuntimeError("the compiled telemetry formatter shares its buffer with the little-endian .npy")
        lib = ctypes.CDLL(str(library))
        vp = ctypes.c_void_p
        lib.gx_format_rows.restype = ctypes.c_size_t
        lib.gx_format_rows.argtypes = [vp, vp, ctypes.c_size_t, ctypes.c_size_t, vp, ctypes.c_size_t]
        self._format = lib.gx_format_rows
        lib.gx_row_value_max_chars.restype = ctypes.c_size_t
        lib.gx_row_value_max_chars.argtypes = []
        #: the longest text of one value (GX_ROW_VALUE_MAX_CHARS): a batch's text buffer is sized by it
        self.value_max_chars = int(lib.gx_row_value_max_chars())
        self.library = library

    def batch(self, kinds: Sequence[type], rows: int) -> RowBatch:
        """A buffer for up to ``rows`` rows whose fields have the types ``kinds`` (int or float each)."""
        return RowBatch(self, tuple(kinds), rows)


class RowBatch:
    """Rows packed as float64 (``add``), formatted and handed out as text and ``.npy`` bytes (``take``)."""

    def __init__(self, fmt: RowFormatter, kinds: tuple[type, ...], capacity: int) -> None:
        if not kinds or any(k not in (int, float) for k in kinds):
            raise ValueError("a compiled telemetry row holds ints and floats only")
        self.kinds = kinds
        self.capacity = capacity
        n = len(kinds)
        self._n_cols = n
        self._row_bytes = 8 * n
        self._values = (ctypes.c_double * (n * capacity))()
        self._bytes = memoryview(self._values).cast("B")
        flags = bytes(int(k is int) for k in kinds)
        self._is_int = (ctypes.c_uint8 * (n * capacity)).from_buffer_copy(flags * capacity)
        self._text_cap = capacity * n * (fmt.value_max_chars + 1)
        self._text = ctypes.create_string_buffer(self._text_cap)
        self._pack = struct.Struct(f"<{n}d").pack_into
        self._call = fmt._format
        self.rows: list[Sequence[Any]] = []     # the rows as given (formatted in Python if refused)

    def add(self, row: Sequence[Any]) -> None:
        """Appends one row whose types are ``kinds`` (the caller checks); the batch must not be full."""
        self._pack(self._bytes, len(self.rows) * self._row_bytes, *row)
        self.rows.append(row)

    def take(self) -> tuple[str, bytes, list[Sequence[Any]]] | None:
        """The batch's lines and its float64 bytes, and the rows; then empty. None (still full) when the
        library refused a row: the caller formats ``rows`` itself."""
        n = len(self.rows)
        length = self._call(ctypes.addressof(self._values), ctypes.addressof(self._is_int), self._n_cols, n,
                            ctypes.addressof(self._text), self._text_cap)
        if n and not length:
            return None
        rows, self.rows = self.rows, []
        return (ctypes.string_at(ctypes.addressof(self._text), length).decode("ascii"),
                bytes(self._bytes[:n * self._row_bytes]), rows)

    def clear(self) -> list[Sequence[Any]]:
        rows, self.rows = self.rows, []
        return rows
