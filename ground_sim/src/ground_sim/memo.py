"""Results memoised per machine across processes (``$XDG_CACHE_HOME/ground-sim/``), bit for bit.

For the few deterministic computations every run would otherwise repeat at start-up (the 9:2 NRHO
correction, the thruster LUT's LPs): the key hashes the computing code, its inputs and the library
versions, so any change computes afresh; floats are stored exactly (``float.hex``); files are written
atomically (campaign workers share them); anything unreadable is computed again, never trusted.
``GROUND_SIM_CACHE=off`` disables the memo.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any


def path_for(stem: str, parts: Iterable[bytes | str | Path]) -> Path | None:
    """``<cache>/ground-sim/<stem>-<key>.json`` for the key of ``parts`` (a Path: that file's bytes), or
    None when the memo is off."""
    if os.environ.get("GROUND_SIM_CACHE", "").lower() == "off":
        return None
    h = hashlib.sha256()
    for part in parts:
        h.update(part.read_bytes() if isinstance(part, Path) else part.encode() if isinstance(part, str) else part)
        h.update(b"\0")
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ground-sim"
    return base / f"{stem}-{h.hexdigest()[:16]}.json"


def load(path: Path | None) -> Any | None:
    """The stored document, or None (absent, unreadable, memo off)."""
    if path is None:
        return None
    try:
        return json.loads(path.read_text(encoding="ascii"))
    except (OSError, ValueError):
        return None


def store(path: Path | None, doc: Any) -> None:
    """Writes ``doc`` atomically (a read-only cache: nothing stored, the same results)."""
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(doc), encoding="ascii")
        os.replace(tmp, path)
    except OSError:
        pass


def hex_floats(values: Any) -> Any:
    """Nested lists of floats as ``float.hex`` strings (exact)."""
    if isinstance(values, (list, tuple)):
        return [hex_floats(v) for v in values]
    return float(values).hex()


def floats(values: Any) -> Any:
    """The inverse of ``hex_floats``."""
    if isinstance(values, list):
        return [floats(v) for v in values]
    return float.fromhex(values)
