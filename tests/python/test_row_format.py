"""The compiled telemetry-row formatter (ground_sim/native/row_format.h, build/host/lib/libgx_rowfmt.so)
gives the same bytes as the Python simulator's line: CPython's float repr (shortest round trip, 'short'
repr style) and str(int), comma-separated, '\\n'-terminated. telemetry_sha256 is over these bytes, so
every case below is a byte-identity check, never a tolerance.
"""

from __future__ import annotations

import ctypes
import math
import os
import random
import sys
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from ground_sim.rundir import TelemetryWriter

REPO = Path(__file__).resolve().parents[2]
# GX_ROWFMT_LIB: another build of the same source (e.g. the double-conversion variant) to check
LIB = Path(os.environ.get("GX_ROWFMT_LIB", REPO / "build" / "host" / "lib" / "libgx_rowfmt.so")).resolve()
#: the longest repr of a double (sign, 17 digits, '.', 'e', sign, 3 digits): the library's
#: GX_ROW_VALUE_MAX_CHARS must be it (test_capacity_is_exact_and_the_bound_fits_the_longest_values)
VALUE_MAX_CHARS = len(repr(-2.2250738585072014e-308))
INT_LIMIT = 2**53

_u8p = ctypes.POINTER(ctypes.c_uint8)
_dp = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def lib() -> ctypes.CDLL:
    # every run formats its telemetry with it: a missing library is a build failure, not a reason to skip
    assert LIB.exists(), f"{LIB} is not built (make flight builds build/host/lib/libgx_rowfmt.so)"
    assert sys.float_repr_style == "short", "the reference is CPython's short float repr"
    so = ctypes.CDLL(str(LIB))
    so.gx_format_value.argtypes = [ctypes.c_double, ctypes.c_int, ctypes.c_char_p]
    so.gx_format_value.restype = ctypes.c_size_t
    so.gx_format_row.argtypes = [_dp, _u8p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    so.gx_format_row.restype = ctypes.c_size_t
    so.gx_format_rows.argtypes = [_dp, _u8p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_char_p,
                                  ctypes.c_size_t]
    so.gx_format_rows.restype = ctypes.c_size_t
    so.gx_row_value_max_chars.restype = ctypes.c_size_t
    return so


def _value(lib: ctypes.CDLL, v: float, is_int: bool = False) -> bytes | None:
    buf = ctypes.create_string_buffer(VALUE_MAX_CHARS)
    n = lib.gx_format_value(v, 1 if is_int else 0, buf)
    return buf.raw[:n] if n else None


def _rows(lib: ctypes.CDLL, values: np.ndarray, is_int: np.ndarray | None, cap: int | None = None) -> bytes:
    """values: (rows, cols) float64; is_int: same shape uint8 or None."""
    rows, cols = values.shape
    values = np.ascontiguousarray(values, dtype=np.float64)
    cap = rows * cols * (VALUE_MAX_CHARS + 1) if cap is None else cap
    out = ctypes.create_string_buffer(max(cap, 1))
    flags = None
    if is_int is not None:
        is_int = np.ascontiguousarray(is_int, dtype=np.uint8)
        flags = is_int.ctypes.data_as(_u8p)
    n = lib.gx_format_rows(values.ctypes.data_as(_dp), flags, cols, rows, out, cap)
    return out.raw[:n]


def _python_lines(rows: list[list[float | int]]) -> bytes:
    return "".join(",".join(("%r",) * len(r)) % tuple(r) + "\n" for r in rows).encode("ascii")


def _assert_same(lib: ctypes.CDLL, floats: list[float], width: int = 1000) -> None:
    """All of `floats` as rows of `width` values through gx_format_rows, against Python's lines."""
    pad = (-len(floats)) % width
    vals = floats + [0.0] * pad
    arr = np.array(vals, dtype=np.float64).reshape(-1, width)
    got = _rows(lib, arr, None)
    rows = [vals[i:i + width] for i in range(0, len(vals), width)]
    want = _python_lines(rows)
    if got != want:
        for v in vals:  # name the first value that differs
            assert _value(lib, v) == repr(v).encode(), (v.hex(), repr(v), _value(lib, v))
        assert got == want


def _edge_cases() -> list[float]:
    picked = [0.0, 5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308,
              1e16, 9999999999999998.0, 1e17, 1.5e16, 123456789012345680.0, 1e-4, 1e-5, 0.00012345,
              0.1, 0.2, 0.1 + 0.2, 1 / 3, 2 / 3, 0.5, 1.0, 2.0, 10.0, 100.0, 1e15, 1e22, 1e23,
              math.pi, math.e, 2.0**52 + 0.5, 2.0**53, 2.0**53 + 2, 2.0**63, 2.0**64, 4.35, 0.3,
              1e-7, 1e-300, 1e300, 1e100, 5e-310, 4.9406564584124654e-324, 1.2345678901234567e-5,
              999999999999999.9, 9999999999999999.0, 0.001, 0.0009999999999999998]
    powers_of_two = [math.ldexp(1.0, k) for k in range(-1074, 1024)]
    powers_of_ten = [float(f"1e{k}") for k in range(-320, 309)]
    # neighbours of the powers: the asymmetric rounding interval at a binade's lower edge
    neighbours = [math.nextafter(p, d) for p in powers_of_two + powers_of_ten if p > 5e-324
                  for d in (0.0, math.inf)]
    out = picked + powers_of_two + powers_of_ten + neighbours
    return out + [-v for v in out]


def test_edge_cases_equal_repr(lib: ctypes.CDLL) -> None:
    for v in _edge_cases():
        assert _value(lib, v) == repr(v).encode(), (v.hex(), repr(v))
    special = [math.nan, -math.nan, math.inf, -math.inf, float.fromhex("-0x1.8p+1023") * 0.0]
    nan_payload = np.array([0x7FF0000000000001, 0xFFF8000000000000, 0xFFFFFFFFFFFFFFFF],
                           dtype=np.uint64).view(np.float64).tolist()
    for v in special + nan_payload:
        assert _value(lib, v) == repr(v).encode(), (v, repr(v))
    assert _value(lib, -0.0) == b"-0.0" and _value(lib, 0.0) == b"0.0"
    assert _value(lib, -math.nan) == b"nan"


def test_a_million_random_doubles_equal_repr(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(20261224)
    bits = rng.integers(0, 2**64, size=1_000_000, dtype=np.uint64, endpoint=False).view(np.float64)
    _assert_same(lib, bits.tolist())
    # physical scale: uniform and normal draws times 10**k, k = -12..8 (the telemetry's units span this)
    scaled = []
    for k in range(-12, 9):
        scaled.append(rng.uniform(-1.0, 1.0, 25_000) * 10.0**k)
        scaled.append(rng.normal(0.0, 1.0, 25_000) * 10.0**k)
    physical = np.concatenate(scaled)
    assert physical.size >= 1_000_000
    _assert_same(lib, physical.tolist())


def test_halfway_values_round_to_even_digit_as_cpython(lib: ctypes.CDLL) -> None:
    # m / 2**t (m odd) has exactly t decimals, the last a 5: where the shortest repr has one decimal
    # fewer, the value is halfway between two candidates (e.g. 2**50 + 0.25 -> ...624.2, not .3).
    # CPython's dtoa takes the even digit; this checks the library does too, on real ties.
    rng = random.Random(7)
    values, ties = [], 0
    for e in range(-120, 53):
        for t in range(1, 53 - e):
            if e + t < 0 or t > 400:
                continue
            for _ in range(2):
                m = rng.randrange(2**(e + t), 2**(e + t + 1)) | 1
                v = math.ldexp(m, -t)
                if Fraction(v) != Fraction(m, 2**t):
                    continue
                values.append(v)
                r = Decimal(repr(v))
                exponent = r.as_tuple().exponent
                assert isinstance(exponent, int)
                ties += abs(Decimal(m) / Decimal(2**t) - r) * 2 == Decimal(1).scaleb(exponent)
    assert ties >= 50, "the family must contain real halfway cases"
    _assert_same(lib, values + [-v for v in values])


def test_ints_equal_str(lib: ctypes.CDLL) -> None:
    rng = random.Random(11)
    ints = [0, -1, 1, 9, 10, -10, 2**53 - 1, -(2**53 - 1), 2**31, -(2**31), 2**32, 10**15, 10**15 - 1, 2**53 - 2]
    ints += [rng.randrange(-(2**53 - 1), 2**53) for _ in range(200_000)]
    ints += [rng.randrange(-100_000, 100_000) for _ in range(100_000)]
    width = 1000
    ints += [0] * ((-len(ints)) % width)
    arr = np.array(ints, dtype=np.float64).reshape(-1, width)
    assert (arr.astype(np.int64) == np.array(ints, dtype=np.int64).reshape(-1, width)).all()
    got = _rows(lib, arr, np.ones(arr.shape, dtype=np.uint8))
    assert got == _python_lines([ints[i:i + width] for i in range(0, len(ints), width)])
    assert _value(lib, -0.0, is_int=True) == b"0"  # Python's int has no negative zero
    # not an int below 2**53: refused, never printed wrong
    for bad in (float(INT_LIMIT), -float(INT_LIMIT), 0.5, -1e300, math.nan, math.inf):
        assert _value(lib, bad, is_int=True) is None, bad


def test_random_58_column_row_equals_the_telemetry_writers_line(lib: ctypes.CDLL, tmp_path: Path) -> None:
    rng = random.Random(58)
    columns = [f"c{i}" for i in range(58)]
    for _ in range(200):
        row: list[float | int] = []
        for _c in columns:
            kind = rng.random()
            if kind < 0.25:
                row.append(rng.randrange(-(2**53 - 1), 2**53) if rng.random() < 0.2 else rng.randrange(-5, 5000))
            elif kind < 0.5:
                row.append(rng.gauss(0.0, 1.0) * 10.0 ** rng.randint(-12, 8))
            elif kind < 0.6:
                row.append(rng.choice([0.0, -0.0, math.nan, math.inf, -math.inf, 1e16, 1e-5, 5e-324]))
            else:
                row.append(rng.uniform(-1e4, 1e4))
        path = tmp_path / "t.csv"
        tw = TelemetryWriter(path, columns)
        tw.write(row)
        tw.close()
        want = path.read_bytes().split(b"\n", 1)[1]  # after the header line
        values = (ctypes.c_double * 58)(*[float(x) for x in row])
        flags = (ctypes.c_uint8 * 58)(*[type(x) is int for x in row])
        out = ctypes.create_string_buffer(58 * (VALUE_MAX_CHARS + 1))
        n = lib.gx_format_row(values, flags, 58, out, len(out))
        assert out.raw[:n] == want
        assert want == _python_lines([row])


def test_capacity_is_exact_and_the_bound_fits_the_longest_values(lib: ctypes.CDLL) -> None:
    longest = [-2.2250738585072014e-308, -1.2345678901234567e-100, -0.00012345678901234567]
    for v in longest:
        assert len(repr(v)) <= VALUE_MAX_CHARS
    assert lib.gx_row_value_max_chars() == VALUE_MAX_CHARS   # the header's bound is the longest repr
    row = np.array([longest * 20], dtype=np.float64)[:, :58]
    want = _python_lines([row[0].tolist()])
    assert _rows(lib, row, None, cap=58 * (VALUE_MAX_CHARS + 1)) == want
    assert _rows(lib, row, None, cap=len(want)) == want
    assert _rows(lib, row, None, cap=len(want) - 1) == b""
    assert _rows(lib, np.zeros((1, 3)), None, cap=12) == b"0.0,0.0,0.0\n"
    assert _rows(lib, np.zeros((1, 3)), None, cap=11) == b""
    empty = ctypes.create_string_buffer(1)
    assert lib.gx_format_row(None, None, 0, empty, 1) == 1 and empty.raw == b"\n"  # Python: "\n"
    assert lib.gx_format_row(None, None, 0, empty, 0) == 0


def test_batch_is_the_concatenation_of_rows_and_all_or_nothing(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(3)
    vals = rng.normal(0.0, 1e3, size=(50, 58))
    flags = (rng.random((50, 58)) < 0.3).astype(np.uint8)
    vals[flags == 1] = np.round(vals[flags == 1])
    rows = [[int(v) if f else float(v) for v, f in zip(r, fr)] for r, fr in zip(vals, flags)]
    want = _python_lines(rows)
    assert _rows(lib, vals, flags) == want
    assert _rows(lib, vals, flags, cap=len(want) - 1) == b""
    flags[49, 0], vals[49, 0] = 1, 0.5  # one refused value refuses the batch
    assert _rows(lib, vals, flags) == b""


def test_the_writer_with_the_formatter_writes_what_it_writes_without(lib: ctypes.CDLL, tmp_path: Path) -> None:
    """TelemetryWriter(formatter=...) against the Python writer on one stream of rows: batches of one
    column layout, a layout change, a row with text (the csv module's way), an int the library refuses
    (beyond 2**53: formatted in Python), the 200-row batch boundary; the CSV, its sha256 and the .npy
    all byte-equal."""
    from ground_sim.row_format import RowFormatter

    rng = random.Random(11)
    cols = ("k", "a", "b", "c")
    rows: list[list[object]] = []
    for k in range(1000):
        if k == 437:
            rows.append([k, 2**60 + 1, 0.5, -0.0])      # an int the double cannot hold exactly
        elif 600 <= k < 650:
            rows.append([k, rng.random(), k * 3, float("nan")])   # another layout (int in column c)
        else:
            rows.append([k, rng.uniform(-1e6, 1e6), rng.choice((1e-5, 0.1, 2.0, 1e16)), rng.randint(-9, 9)])
    shas = []
    for name, fmt in (("python", None), ("compiled", RowFormatter(LIB))):
        tw = TelemetryWriter(tmp_path / f"{name}.csv", cols, binary=tmp_path / f"{name}.npy", formatter=fmt)
        for row in rows:
            tw.write(row)
        shas.append(tw.close())
    assert shas[0] == shas[1]
    assert (tmp_path / "python.csv").read_bytes() == (tmp_path / "compiled.csv").read_bytes()
    assert (tmp_path / "python.npy").read_bytes() == (tmp_path / "compiled.npy").read_bytes()
    for name, fmt in (("python", None), ("compiled", RowFormatter(LIB))):
        tw = TelemetryWriter(tmp_path / f"text-{name}.csv", cols, formatter=fmt)
        for row in rows[:300] + [["x", "y,z", 1.0, 2]] + rows[300:400]:
            tw.write(row)
        tw.close()
    assert (tmp_path / "text-python.csv").read_bytes() == (tmp_path / "text-compiled.csv").read_bytes()
