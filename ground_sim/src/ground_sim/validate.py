"""Validation primitives for YAML configuration (scenarios, vehicles).

Every error names the field by its dotted path and says what was expected and
what was found, e.g. ``scenario.chaser.mass_kg: expected a number > 0, got -3``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray


class ConfigError(ValueError):
    """A configuration value is missing, malformed or physically impossible."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


_MISSING: Any = object()


def _join(path: str, key: str | int) -> str:
    return f"{path}[{key}]" if isinstance(key, int) else (f"{path}.{key}" if path else key)


def mapping(node: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise ConfigError(path, f"expected a mapping, got {type(node).__name__}")
    return node


def reject_unknown(node: Mapping[str, Any], allowed: Sequence[str], path: str) -> None:
    unknown = sorted(set(node) - set(allowed))
    if unknown:
        raise ConfigError(_join(path, str(unknown[0])), f"unknown field (allowed: {', '.join(sorted(allowed))})")


def get(node: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> Any:
    if key not in node:
        if default is _MISSING:
            raise ConfigError(_join(path, key), "required field is missing")
        return default
    return node[key]


def as_number(value: Any, path: str, *, lo: float | None = None, hi: float | None = None,
              lo_open: bool = False, hi_open: bool = False) -> float:
    """A finite real number within optional bounds (closed unless *_open)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(path, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(path, f"expected a finite number, got {value!r}")
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise ConfigError(path, f"expected a number {'>' if lo_open else '>='} {lo:g}, got {value!r}")
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise ConfigError(path, f"expected a number {'<' if hi_open else '<='} {hi:g}, got {value!r}")
    return x


def number(node: Mapping[str, Any], key: str, path: str, default: Any = _MISSING, **bounds: Any) -> float:
    value = get(node, key, path, default)
    return as_number(value, _join(path, key), **bounds)


def integer(node: Mapping[str, Any], key: str, path: str, default: Any = _MISSING,
            lo: int | None = None, hi: int | None = None) -> int:
    value = get(node, key, path, default)
    p = _join(path, key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(p, f"expected an integer, got {value!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(p, f"expected an integer in [{lo}, {hi}], got {value!r}")
    return value


def boolean(node: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> bool:
    value = get(node, key, path, default)
    if not isinstance(value, bool):
        raise ConfigError(_join(path, key), f"expected true or false, got {value!r}")
    return value


def choice(node: Mapping[str, Any], key: str, path: str, options: Sequence[str], default: Any = _MISSING) -> str:
    value = get(node, key, path, default)
    if value not in options:
        raise ConfigError(_join(path, key), f"expected one of {', '.join(options)}, got {value!r}")
    return str(value)


def vector(node: Mapping[str, Any], key: str, path: str, n: int, default: Any = _MISSING,
           **bounds: Any) -> NDArray[np.float64]:
    """A list of exactly n finite numbers, each within optional bounds."""
    value = get(node, key, path, default)
    p = _join(path, key)
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != n:
        raise ConfigError(p, f"expected a list of {n} numbers, got {value!r}")
    return np.array([as_number(v, _join(p, i), **bounds) for i, v in enumerate(value)], dtype=np.float64)
