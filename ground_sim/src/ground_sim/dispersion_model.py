"""The typed model of a ``dispersions:`` section (distributions, how a draw applies, the dotted paths).

Validated with the scenario at load (``ground_sim.scenario``) and by campaign specs; drawing and applying
the draws is ``ground_sim.dispersions``. This module imports no other part of the simulator.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from scipy.special import ndtr, ndtri

from ground_sim.validate import ConfigError

SCENARIO_ROOTS = ("truth", "sensors", "thrusters")
VEHICLE_ROOT = "vehicle"
_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")
SEED_MAX = 2**63 - 1


def _numbers(value: Any, what: str) -> tuple[float, ...]:
    """A number or a non-empty list of finite numbers, as a tuple."""
    items = value if isinstance(value, (list, tuple)) else [value]
    if not items:
        raise ValueError(f"{what}: expected a number or a list of numbers, got []")
    out = []
    for x in items:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(float(x)):
            raise ValueError(f"expected a finite number or a list of them, got {value!r}")
        out.append(float(x))
    return tuple(out)


class Normal(BaseModel):
    """Gaussian: mean + sigma * z, z optionally truncated to |z| <= truncate_sigma."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    sigma: tuple[float, ...]
    mean: tuple[float, ...] = (0.0,)
    truncate_sigma: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)

    @field_validator("sigma", "mean", mode="before")
    @classmethod
    def _vec(cls, value: Any) -> tuple[float, ...]:
        return _numbers(value, "value")

    @field_validator("sigma")
    @classmethod
    def _non_negative(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        bad = [s for s in value if s < 0.0]
        if bad:
            raise ValueError(f"sigma must be >= 0, got {bad[0]!r}")
        return value


class Uniform(BaseModel):
    """Uniform on [low, high) per component."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    low: tuple[float, ...]
    high: tuple[float, ...]

    @field_validator("low", "high", mode="before")
    @classmethod
    def _vec(cls, value: Any) -> tuple[float, ...]:
        return _numbers(value, "value")

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        n = max(len(self.low), len(self.high))
        if min(len(self.low), len(self.high)) != 1 and len(self.low) != len(self.high):
            raise ValueError(f"low has {len(self.low)} values and high {len(self.high)}")
        for i in range(n):
            lo, hi = self.low[min(i, len(self.low) - 1)], self.high[min(i, len(self.high) - 1)]
            if not lo < hi:
                raise ValueError(f"bounds out of order: low {lo!r} must be < high {hi!r}")
        return self


class Entry(BaseModel):
    """One dispersed parameter: exactly one distribution and how the draw applies."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    normal: Normal | None = None
    uniform: Uniform | None = None
    apply: Literal["add", "scale", "set"] = "add"

    @model_validator(mode="after")
    def _one_distribution(self) -> Entry:
        if (self.normal is None) == (self.uniform is None):
            raise ValueError("give exactly one distribution: normal or uniform")
        return self

    def draw(self, rng: np.random.Generator, n: int, path: str) -> np.ndarray:
        """n draws (one per component of the target)."""
        if self.normal is not None:
            sigma = _broadcast(self.normal.sigma, n, f"dispersions.{path}.normal.sigma")
            mean = _broadcast(self.normal.mean, n, f"dispersions.{path}.normal.mean")
            t = self.normal.truncate_sigma
            if t is None:
                z = rng.standard_normal(n)
            else:  # inverse CDF on [Phi(-t), Phi(t)]: exact truncation, one uniform per component
                lo, hi = float(ndtr(-t)), float(ndtr(t))
                z = ndtri(lo + (hi - lo) * rng.random(n))
            return np.asarray(mean + sigma * z, dtype=np.float64)
        assert self.uniform is not None
        low = _broadcast(self.uniform.low, n, f"dispersions.{path}.uniform.low")
        high = _broadcast(self.uniform.high, n, f"dispersions.{path}.uniform.high")
        return np.asarray(low + (high - low) * rng.random(n), dtype=np.float64)


def _broadcast(values: tuple[float, ...], n: int, path: str) -> np.ndarray:
    if len(values) == 1:
        return np.full(n, values[0])
    if len(values) != n:
        raise ConfigError(path, f"expected 1 or {n} values (the target has {n}), got {len(values)}")
    return np.array(values, dtype=np.float64)


def _check_path(path: str) -> str:
    parts = path.split(".")
    if len(parts) < 2 or any(_SEGMENT.match(p) is None for p in parts):
        raise ValueError("expected a dotted path such as truth.chaser.rho_m or vehicle.chaser.mass_kg")
    if parts[0] not in SCENARIO_ROOTS + (VEHICLE_ROOT,):
        raise ValueError(f"unknown root {parts[0]!r} (allowed: {', '.join(SCENARIO_ROOTS + (VEHICLE_ROOT,))})")
    return path


class Dispersions(BaseModel):
    """The whole section: path -> entry."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    entries: dict[str, Entry] = Field(default_factory=dict)

    @field_validator("entries", mode="before")
    @classmethod
    def _paths(cls, value: Any) -> Any:
        if value is None:
            return {}
        if isinstance(value, Mapping):
            for key in value:
                if not isinstance(key, str):
                    raise ValueError(f"expected dotted-path keys, got {key!r}")
        return value

    @field_validator("entries")
    @classmethod
    def _check_paths(cls, value: dict[str, Entry]) -> dict[str, Entry]:
        for key in value:
            try:
                _check_path(key)
            except ValueError as exc:
                raise ValueError(f"[{key}] {exc}") from None
        return value


def format_error(exc: ValidationError, prefix: str) -> tuple[str, str]:
    """The first pydantic error as (dotted field path, message), for a one-line ConfigError."""
    err = exc.errors()[0]
    loc = [str(p) for p in err["loc"] if p != "entries"]
    msg = str(err["msg"]).removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown field"
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif not loc and (m := re.match(r"^\[(.+?)\] (.*)$", msg)):
        loc, msg = [m.group(1)], m.group(2)  # a bad path key: name it in the field position
    return ".".join([prefix, *loc]), msg


def parse(node: Any, path: str = "dispersions") -> Dispersions:
    """Validate a ``dispersions:`` mapping; raises ConfigError (one line, naming the field)."""
    if node is None:
        node = {}
    if not isinstance(node, Mapping):
        raise ConfigError(path, f"expected a mapping of dotted paths, got {type(node).__name__}")
    try:
        return Dispersions(entries=dict(node))
    except ValidationError as exc:
        raise ConfigError(*format_error(exc, path)) from None


def merged(base: Dispersions, override: Dispersions) -> Dispersions:
    """The scenario's dispersions with a campaign spec's entries replacing those of the same path."""
    return Dispersions(entries={**base.entries, **override.entries})


def to_plain(d: Dispersions) -> dict[str, Any]:
    """The section as plain YAML-able data (what ``parse`` reads back to the same model)."""
    return {k: e.model_dump(exclude_none=True, mode="json") for k, e in d.entries.items()}


# -- applying draws ------------------------------------------------------------------------------
