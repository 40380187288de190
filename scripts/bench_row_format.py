"""Cost of the telemetry line: CPython's `%r` formatting against libgx_rowfmt (ground_sim/native/row_format.h).

    .venv/bin/python scripts/bench_row_format.py RUN/telemetry.csv [--lib build/host/lib/libgx_rowfmt.so]

Reads a run's telemetry (its rows give the values and which are ints), checks first that the library
reproduces the file's bytes (same SHA-256 as the run's telemetry_sha256), then prints thread-CPU medians
of 7 repeats: ns per value and us per 58-column row, for Python and for the library (one batch call, and
one ctypes call per row into preallocated buffers). Asserts nothing beyond the byte identity.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import os
import statistics
import struct
import time
import timeit
from pathlib import Path
from typing import Any, Callable

import numpy as np

REPO = Path(__file__).resolve().parents[1]
VALUE_MAX_CHARS = 24


def _field(text: str) -> int | float:
    return int(text) if text.lstrip("-").isdigit() else float(text)


def _median_s(fn: Callable[[], Any], number: int) -> float:
    return statistics.median(timeit.Timer(fn, timer=time.thread_time).repeat(repeat=7, number=number)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("telemetry", type=Path)
    ap.add_argument("--lib", type=Path, default=REPO / "build" / "host" / "lib" / "libgx_rowfmt.so")
    args = ap.parse_args()

    text = args.telemetry.read_bytes()
    header, body = text.split(b"\n", 1)
    rows = [tuple(_field(x) for x in line.split(",")) for line in body.decode("ascii").splitlines()]
    ncol = len(rows[0])
    fmt = ",".join(("%r",) * ncol) + "\n"
    assert "".join(fmt % r for r in rows).encode() == body, "the rows do not read back to the file"

    lib = ctypes.CDLL(str(args.lib))
    dp, u8p = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_uint8)
    lib.gx_format_row.argtypes = [dp, u8p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    lib.gx_format_row.restype = ctypes.c_size_t
    lib.gx_format_rows.argtypes = [dp, u8p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    lib.gx_format_rows.restype = ctypes.c_size_t

    values = np.array(rows, dtype=np.float64)
    flags = np.array([[type(x) is int for x in r] for r in rows], dtype=np.uint8)
    cap = len(rows) * ncol * (VALUE_MAX_CHARS + 1)
    out = ctypes.create_string_buffer(cap)
    vptr, fptr = values.ctypes.data_as(dp), flags.ctypes.data_as(u8p)

    def batch() -> int:
        return int(lib.gx_format_rows(vptr, fptr, ncol, len(rows), out, cap))

    n = batch()
    sha = hashlib.sha256(header + b"\n" + out.raw[:n]).hexdigest()
    assert out.raw[:n] == body, "the library's bytes differ from the file"
    print(f"{args.telemetry}: {len(rows)} rows x {ncol} columns, {int(flags.sum())} ints; library bytes == file, "
          f"sha256 {sha}")
    print(f"load average {os.getloadavg()}")

    floats = [x for r in rows for x in r if type(x) is float]
    nval = len(rows) * ncol
    t_repr = _median_s(lambda: list(map(repr, floats)), 20) / len(floats)
    t_pyrow = _median_s(lambda: [fmt % r for r in rows], 20) / len(rows)
    t_batch = _median_s(batch, 50) / len(rows)

    # one call per row, buffers made once (as a writer would keep them)
    row_v = (ctypes.c_double * ncol)()
    row_f = (ctypes.c_uint8 * ncol)(*flags[0].tolist())
    buf = ctypes.create_string_buffer(ncol * (VALUE_MAX_CHARS + 1))
    rcap = len(buf)
    fn, string_at = lib.gx_format_row, ctypes.string_at
    row_v[:] = rows[0]

    def call_only() -> None:
        for _ in rows:
            fn(row_v, row_f, ncol, buf, rcap)

    def fill_call_str() -> None:
        for r in rows:
            row_v[:] = r
            string_at(buf, fn(row_v, row_f, ncol, buf, rcap)).decode("ascii")

    def fill_flags_call_str() -> None:
        for r in rows:
            row_v[:] = r
            row_f[:] = [type(x) is int for x in r]
            string_at(buf, fn(row_v, row_f, ncol, buf, rcap)).decode("ascii")

    packer = struct.Struct(f"={ncol}d")  # ints pack into 'd' as well
    pack_into = packer.pack_into
    row_mv = memoryview(row_v).cast("B")  # struct writes a plain byte view faster than the ctypes array
    flag_cache: dict[tuple[type, ...], Any] = {}

    def struct_cached_flags_call_str() -> None:
        for r in rows:
            pack_into(row_mv, 0, *r)
            kinds = tuple(map(type, r))
            f = flag_cache.get(kinds)
            if f is None:
                f = flag_cache[kinds] = (ctypes.c_uint8 * ncol)(*[k is int for k in kinds])
            string_at(buf, fn(row_v, f, ncol, buf, rcap)).decode("ascii")

    t_struct = _median_s(struct_cached_flags_call_str, 10) / len(rows)
    t_call = _median_s(call_only, 10) / len(rows)
    t_row = _median_s(fill_call_str, 10) / len(rows)
    t_row_flags = _median_s(fill_flags_call_str, 10) / len(rows)

    # the writer's batch (200 rows): each row copied into a (200, ncol) block, one call per block
    block_rows = 200
    blk = np.empty((block_rows, ncol), dtype=np.float64)
    blk_f = np.ascontiguousarray(np.broadcast_to(flags[0], (block_rows, ncol)))
    blk_out = ctypes.create_string_buffer(block_rows * ncol * (VALUE_MAX_CHARS + 1))
    bcap, bptr, bfptr = len(blk_out), blk.ctypes.data_as(dp), blk_f.ctypes.data_as(u8p)
    fns = lib.gx_format_rows

    def blocks() -> None:
        for i0 in range(0, len(rows) - block_rows + 1, block_rows):
            for j in range(block_rows):
                blk[j] = rows[i0 + j]
            string_at(blk_out, fns(bptr, bfptr, ncol, block_rows, blk_out, bcap)).decode("ascii")

    nblk = (len(rows) // block_rows) * block_rows
    t_blocks = _median_s(blocks, 10) / nblk

    # full-precision values of physical scale (normal * 10**k, k = -12..8), as most of a hold's columns
    rng = np.random.default_rng(1)
    phys = (rng.normal(0.0, 1.0, (2000, ncol)) * 10.0 ** rng.integers(-12, 9, (2000, ncol))).astype(np.float64)
    phys_list = phys.ravel().tolist()
    pcap = phys.size * (VALUE_MAX_CHARS + 1)
    pout = ctypes.create_string_buffer(pcap)
    pptr = phys.ctypes.data_as(dp)
    n = lib.gx_format_rows(pptr, None, ncol, phys.shape[0], pout, pcap)
    assert pout.raw[:n] == "".join(fmt % tuple(phys_list[i:i + ncol]) for i in range(0, len(phys_list), ncol)).encode()
    t_prepr = _median_s(lambda: list(map(repr, phys_list)), 5) / phys.size
    t_pbatch = _median_s(lambda: lib.gx_format_rows(pptr, None, ncol, phys.shape[0], pout, pcap), 20) / phys.size

    print(f"{'what':58s} {'ns/value':>9s} {'us/row':>8s}")
    print(f"{'Python repr(float), random physical-scale doubles':58s} {t_prepr * 1e9:9.1f} {t_prepr * ncol * 1e6:8.2f}")
    print(f"{'C gx_format_rows, the same, one call':58s} {t_pbatch * 1e9:9.1f} {t_pbatch * ncol * 1e6:8.2f}")
    print(f"{'Python repr(float), floats of the file':58s} {t_repr * 1e9:9.1f} {t_repr * ncol * 1e6:8.2f}")
    print(f"{'Python fmt % row (the writer today)':58s} {t_pyrow / ncol * 1e9:9.1f} {t_pyrow * 1e6:8.2f}")
    print(f"{'C gx_format_rows, all rows in one call':58s} {t_batch / ncol * 1e9:9.1f} {t_batch * 1e6:8.2f}")
    print(f"{'ctypes gx_format_row per row, call only':58s} {t_call / ncol * 1e9:9.1f} {t_call * 1e6:8.2f}")
    print(f"{'  + fill c_double[58] from the tuple, + str of the line':58s} {t_row / ncol * 1e9:9.1f} "
          f"{t_row * 1e6:8.2f}")
    print(f"{'  + int flags from the row types as well':58s} {t_row_flags / ncol * 1e9:9.1f} "
          f"{t_row_flags * 1e6:8.2f}")
    print(f"{'  struct.pack_into + flags cached by the row types + str':58s} {t_struct / ncol * 1e9:9.1f} "
          f"{t_struct * 1e6:8.2f}")
    print(f"{'numpy block of 200 rows, one gx_format_rows call + str':58s} {t_blocks / ncol * 1e9:9.1f} "
          f"{t_blocks * 1e6:8.2f}")
    print(f"ratio Python row / ctypes row (fill + call + str): {t_pyrow / t_row:.1f}x; "
          f"values counted {nval}")
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
