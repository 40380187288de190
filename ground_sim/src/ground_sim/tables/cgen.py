"""C emission of constant tables, with provenance.

Every generated ``.c`` file has the same shape::

    // header comment (what, how to regenerate)
    #include "<format header>"
    const char <provenance>[] = "generator=...; inputs={...}; sha256=<hex>";
    <data definitions>

``sha256`` is the digest of the data definitions text (everything after the provenance line), so a reader
can check a file on its own; the drift test regenerates the file and compares it byte for byte. Doubles are
printed with ``%.17g`` (exact round trip), never NaN or infinite. Nothing time- or host-dependent is written.

Constants that C needs at compile time (array sizes, static initialisers) are emitted as a generated header
instead (:func:`emit_header`): the same comment, the provenance as a string macro, then the ``#define`` lines
under the same data mark, inside an include guard.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ground_sim.tables import GENERATOR_VERSION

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
