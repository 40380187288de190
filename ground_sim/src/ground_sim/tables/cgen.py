"""C emission of constant tables, with provenance.

Every generated ``.c`` file has the same shape::

    // header comment (what, how to regenerate)
    #include "<format header>"
    const char <provenance>[] = "generator=...; inputs={...}; sha256=<hex>";
    <data definitions>

``sha256`` is the digest of the data definitions text (everything after the provenance line), so a reader
can check a file on its own. Doubles are printed with ``%.17g`` (exact round trip), never NaN or infinite.
Nothing time- or host-dependent is written on purpose, but the generators' numerics go through numpy's BLAS
and LAPACK (the NRHO correction, Riccati and least-squares solves), whose kernels OpenBLAS picks by CPU model:
on another x86-64 the same inputs give values a few ulps apart (measured: 8e-16 relative in the thruster
LUTs, 6e-12 in the transfer table, ~1e-18 m/s of LP noise in the glideslope table). The drift check
(:func:`drift`) therefore compares the text token by token: every non-numeric token and every integer
exactly, every floating-point literal to ``DRIFT_RTOL`` relative or ``DRIFT_ATOL`` absolute; the provenance
lines (whose digests follow from those last bits) are left out. The committed files are what the flight
builds, so its behaviour does not depend on the machine that last ran the generator.

Constants that C needs at compile time (array sizes, static initialisers) are emitted as a generated header
instead (:func:`emit_header`): the same comment, the provenance as a string macro, then the ``#define`` lines
under the same data mark, inside an include guard.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ground_sim.tables import GENERATOR_VERSION

DRIFT_RTOL = 1e-9     # relative: far above the ulps of LAPACK kernel choice, far below any change of input
DRIFT_ATOL = 1e-15    # absolute, for values that are zero up to solver noise (SI units)
_TOKEN = re.compile(r"-?0x[0-9a-fA-F]+(?:\.[0-9a-fA-F]*)?p[+-]?\d+|-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?|\s+|.")
PROVENANCE_MARK = "/* data: everything below this line is covered by sha256 in the provenance string */\n"


def c_double(x: float) -> str:
    """A C double literal that parses back to exactly ``x``."""
    xf = float(x)
    if not math.isfinite(xf):
        raise ValueError(f"cannot emit a non-finite double ({xf!r}) in a flight table")
    text = "%.17g" % xf
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text


def c_array(values: Any, indent: str = "    ", per_line: int = 4) -> str:
    """Brace initialiser for a nested array of doubles (any rank)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0:
        return c_double(float(arr))
    if arr.ndim == 1:
        items = [c_double(v) for v in arr]
        lines = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
        if len(lines) <= 1:
            return "{" + (lines[0] if lines else "0.0") + "}"
        return "{\n" + ",\n".join(indent + "    " + ln for ln in lines) + "\n" + indent + "}"
    inner = [indent + "    " + c_array(sub, indent + "    ", per_line) for sub in arr]
    return "{\n" + ",\n".join(inner) + "\n" + indent + "}"


def c_string(text: str) -> str:
    """A C string literal (ASCII only; quotes and backslashes escaped)."""
    if any(ord(ch) > 126 or (ord(ch) < 32) for ch in text):
        raise ValueError("provenance must be printable ASCII")
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def canonical_inputs(inputs: Mapping[str, Any]) -> str:
    """Inputs as compact, key-sorted JSON (stable across runs)."""
    def norm(v: Any) -> Any:
        if isinstance(v, (float, np.floating)):
            return float(v)  # json writes the shortest repr that round-trips
        if isinstance(v, np.ndarray):
            return [norm(x) for x in v.tolist()]
        if isinstance(v, Mapping):
            return {str(k): norm(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [norm(x) for x in v]
        return v
    return json.dumps(norm(inputs), sort_keys=True, separators=(",", ":"))


def digest(text: str) -> str:
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def emit_file(*, title: str, header: str, provenance_symbol: str, generator: str, inputs: Mapping[str, Any],
              data_text: str, regenerate_hint: str) -> str:
    """Assemble one generated C file."""
    sha = digest(data_text)
    prov = f"generator={generator} {GENERATOR_VERSION}; inputs={canonical_inputs(inputs)}; sha256={sha}"
    head = (f"/* {title}\n"
            f" * GENERATED FILE - do not edit. Regenerate with: {regenerate_hint}\n"
            f" * Format and field documentation: flight_sw/src/tables/{header}\n"
            f" * Generator: {generator} {GENERATOR_VERSION}; data sha256: {sha}\n"
            f" */\n")
    return (head + f'#include "{header}"\n\n'
            + f"const char {provenance_symbol}[] =\n    {c_string(prov)};\n\n"
            + PROVENANCE_MARK + data_text)


def _tokens(text: str) -> list[str]:
    lines = [ln for ln in text.splitlines() if "sha256" not in ln]
    return [t for t in _TOKEN.findall("\n".join(lines)) if not t.isspace()]


def _is_float(tok: str) -> bool:
    return tok[0] in "-.0123456789" and ("." in tok or "p" in tok or "e" in tok or "E" in tok) and len(tok) > 1


def _value(tok: str) -> float:
    return float.fromhex(tok) if "x" in tok else float(tok)


def drift(generated: str, committed: str) -> str | None:
    """None if ``committed`` is ``generated`` up to floating-point rounding (see the module comment), else
    the first difference, as a short message."""
    a, b = _tokens(generated), _tokens(committed)
    for i, (x, y) in enumerate(zip(a, b)):
        if x == y:
            continue
        if _is_float(x) and _is_float(y):
            u, v = _value(x), _value(y)
            if abs(u - v) <= DRIFT_ATOL + DRIFT_RTOL * max(abs(u), abs(v)):
                continue
        return f"token {i}: generated {x!r}, file {y!r}"
    if len(a) != len(b):
        return f"generated {len(a)} tokens, file {len(b)}"
    return None


def split_data(text: str) -> str:
    """The data part of a generated file (for re-checking its sha256)."""
    if PROVENANCE_MARK not in text:
        raise ValueError("not a generated table file (no data mark)")
    return text.split(PROVENANCE_MARK, 1)[1]


def struct_fields(fields: Sequence[tuple[str, str]], indent: str = "    ") -> str:
    """Designated-initialiser body ``.name = value`` for one struct (values already formatted)."""
    return "{\n" + ",\n".join(f"{indent}    .{n} = {val}" for n, val in fields) + "\n" + indent + "}"


def join_defs(defs: Iterable[str]) -> str:
    return "\n".join(defs) + "\n"


def emit_header(*, title: str, guard: str, provenance_macro: str, generator: str, inputs: Mapping[str, Any],
                data_text: str, regenerate_hint: str, doc: str = "") -> str:
    """Assemble one generated C header of ``#define`` constants (``data_text``; it must end with a newline)."""
    sha = digest(data_text)
    prov = f"generator={generator} {GENERATOR_VERSION}; inputs={canonical_inputs(inputs)}; sha256={sha}"
    doc_lines = "".join(f" * {ln}".rstrip() + "\n" for ln in doc.splitlines()) if doc else ""
    head = (f"/* {title}\n"
            f" * GENERATED FILE - do not edit. Regenerate with: {regenerate_hint}\n"
            f"{doc_lines}"
            f" * Generator: {generator} {GENERATOR_VERSION}; data sha256: {sha}\n"
            f" */\n")
    return (head + f"#ifndef {guard}\n#define {guard}\n\n"
            + f"#define {provenance_macro} \\\n    {c_string(prov)}\n\n"
            + PROVENANCE_MARK + data_text + f"\n#endif /* {guard} */\n")


def split_header_data(text: str) -> str:
    """The data part of a generated header (between the data mark and the closing include guard)."""
    data = split_data(text)
    end = data.rfind("\n#endif")
    if end < 0:
        raise ValueError("not a generated header (no closing include guard)")
    return data[:end]
