"""Validation primitives for YAML configuration (scenarios, vehicles).

Every error names the field by its dotted path and says what was expected and
what was found, e.g. ``scenario.chaser.mass_kg: expected a number > 0, got -3``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

#: PyYAML's safe loader on libyaml's parser when PyYAML has it (the same Python constructors and resolvers,
#: so the same data; ~10x faster on a vehicle file, which every run reads); the pure-Python one otherwise.
SAFE_LOADER: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_yaml(text: str) -> Any:
    """``yaml.safe_load`` of trusted-format text (vehicle files, a scenario's own text re-read)."""
    return yaml.load(text, Loader=SAFE_LOADER)  # noqa: S506 (a safe loader)


class ConfigError(ValueError):
    """A configuration value is missing, malformed or physically impossible."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


class ConfigErrors(ConfigError):
    """Several configuration errors, reported at once: one line each, ``path: message``."""

    def __init__(self, errors: Sequence[tuple[str, str]]) -> None:
        if not errors:
            raise ValueError("ConfigErrors needs at least one error")
        self.errors = [(p, " ".join(str(m).split())) for p, m in errors]
        ValueError.__init__(self, "\n".join(f"{p}: {m}" for p, m in self.errors))
        self.path = self.errors[0][0]

    def lines(self) -> list[str]:
        return [f"{p}: {m}" for p, m in self.errors]


def error_lines(exc: ConfigError) -> list[str]:
    """The one-line messages of a ConfigError (several for ConfigErrors)."""
    return exc.lines() if isinstance(exc, ConfigErrors) else [" ".join(str(exc).split())]


def dotted(root: str, loc: Sequence[str | int]) -> str:
    """``("truth", "chaser", "rho_m", 1)`` under ``scenario`` -> ``scenario.truth.chaser.rho_m[1]``."""
    out = root
    for part in loc:
        out = _join(out, part)
    return out


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _plain(err: Mapping[str, Any]) -> str:
    """A pydantic error in the words of this project's other messages."""
    kind, ctx, got = err["type"], err.get("ctx") or {}, err.get("input")
    bound = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
    if kind in bound:
        limit = next(iter(ctx.values()))
        return f"expected a number {bound[kind]} {limit:g}, got {_short(got)}"
    words = {
        "float_type": "expected a number", "int_type": "expected an integer", "bool_type": "expected true or false",
        "string_type": "expected a string", "finite_number": "expected a finite number",
        "model_type": "expected a mapping", "dict_type": "expected a mapping",
        "list_type": "expected a list", "tuple_type": "expected a list",
        "int_from_float": "expected an integer", "missing": "required field is missing",
        "string_too_short": "expected a non-empty string",
    }
    if kind == "extra_forbidden":
        return "unknown field"
    if kind == "literal_error":
        return f"expected one of {ctx.get('expected', '?')}, got {_short(got)}"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        return f"expected a list of {n} entries, got {ctx.get('actual_length', '?')}"
    if kind == "float_type" and isinstance(got, str):
        try:
            float(got)
        except ValueError:
            pass
        else:  # YAML 1.1 reads 1e12 (no dot, no sign on the exponent) as text
            return f"expected a number, got the text {got!r} (write it as {float(got):.1e})"
    if kind in words:
        return words[kind] if kind == "missing" else f"{words[kind]}, got {_short(got)}"
    return str(err.get("msg", kind))


def _tagged(tp: Any, tag: str | int) -> Any:
    """The member of a union of models whose ``type`` literal is ``tag`` (a discriminated union), or None."""
    import typing

    for member in typing.get_args(tp):
        field = getattr(member, "model_fields", {}).get("type")
        if field is not None and tag in typing.get_args(field.annotation):
            return member
    return None


def _model_union(tp: Any) -> bool:
    import typing

    return typing.get_origin(tp) is typing.Union and all(hasattr(a, "model_fields") for a in typing.get_args(tp))


def _without_tags(model: Any, loc: Sequence[str | int]) -> list[str | int]:
    """``loc`` without the tags pydantic puts after a discriminated union of models
    (``faults[0].frame_loss.probability`` is ``faults[0].probability``)."""
    import typing

    tp: Any = model
    out: list[str | int] = []
    for i, part in enumerate(loc):
        while True:  # unwrap Optional[X], list[X], tuple[X, ...], Annotated[X, ...] down to a model or a union
            if _model_union(tp):
                break
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if hasattr(tp, "model_fields") or not args:
                break
            tp = args[0]
        if typing.get_origin(tp) is typing.Union and (member := _tagged(tp, part)) is not None:
            tp = member
            continue
        out.append(part)
        if isinstance(part, int):
            continue
        fields = getattr(tp, "model_fields", None)
        if fields is None or part not in fields:
            return out + list(loc[i + 1:])
        tp = fields[part].annotation
    return out


def _fields_at(model: Any, loc: Sequence[str | int]) -> list[str]:
    """The field names of the (pydantic) model reached by ``loc`` from ``model``; [] if not a model."""
    import typing

    tp: Any = model
    for part in loc:
        while True:  # unwrap Optional[X], list[X], tuple[X, ...]
            if _model_union(tp):
                break
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if hasattr(tp, "model_fields") or not args:
                break
            tp = args[0]
        if typing.get_origin(tp) is typing.Union and (member := _tagged(tp, part)) is not None:
            tp = member
            continue
        if isinstance(part, int):
            continue
        fields = getattr(tp, "model_fields", None)
        if fields is None or part not in fields:
            return []
        tp = fields[part].annotation
    while not hasattr(tp, "model_fields") and typing.get_args(tp):
        tp = [a for a in typing.get_args(tp) if a is not type(None)][0]
    return list(getattr(tp, "model_fields", {}))


def from_pydantic(exc: Any, root: str, model: Any = None) -> ConfigErrors:
    """Every error of a pydantic ValidationError, each naming its dotted path."""
    out: list[tuple[str, str]] = []
    for err in exc.errors(include_url=False):
        raw = list(err["loc"])
        loc = _without_tags(model, raw) if model is not None else raw
        msg = _plain(err)
        if err["type"] == "extra_forbidden" and model is not None:
            allowed = _fields_at(model, raw[:-1])
            if allowed:
                msg = f"unknown field (allowed: {', '.join(allowed)})"
        if err["type"] in ("union_tag_invalid", "union_tag_not_found"):  # a discriminated union's tag
            ctx = err.get("ctx", {})
            loc.append(str(ctx.get("discriminator", "type")).strip("'"))
            msg = (f"unknown type {_short(ctx.get('tag'))} (known: {ctx.get('expected_tags')})"
                   if err["type"] == "union_tag_invalid" else "required field is missing")
        if err["type"] == "value_error":
            # Cross-field checks raise "field: message" relative to the model they check (dotted paths too).
            text = str(err.get("ctx", {}).get("error", err["msg"]))
            head, sep, tail = text.partition(": ")
            if sep and head.replace("_", "").replace("[", "").replace("]", "").replace(".", "").isalnum():
                for part in head.split("."):
                    sub = part.split("[")
                    loc.append(sub[0])
                    loc += [int(i.rstrip("]")) for i in sub[1:]]
                msg = tail
            else:
                msg = text
        elif err["type"] == "missing" and loc and isinstance(loc[-1], int):
            # A tuple too short: say so at the list, once.
            loc, msg = loc[:-1], f"too few entries (entry {loc[-1]} is missing)"
        line = (dotted(root, loc), msg)
        if line not in out:
            out.append(line)
    return ConfigErrors(out)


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
