"""Fault families: one fault drawn per run of a campaign, from a weighted list of fault templates.

A ``fault_families:`` section (in a scenario file, or ``faults:`` of a campaign spec, which replaces it)
lists templates of the scenario's ``faults:`` entries (``ground_sim.faults``) whose fields may be draws::

    fault_families:
      - {type: none, weight: 2}                                    # a nominal run
      - {type: thruster_stuck_off, thruster: {integers: {low: 0, high: 15}},
         start_s: {uniform: {low: 20.0, high: 300.0}}}
      - {type: sensor_outage, sensor: {choice: [wac, star_tracker, gyro]},
         start_s: {uniform: {low: 20.0, high: 200.0}}, duration_s: {uniform: {low: 5.0, high: 60.0}}}

Each run picks one family (probability proportional to ``weight``, default 1; ``type: none`` injects
nothing) and draws its fields: a plain value is kept; ``{uniform: {low, high}}`` is a float in [low, high);
``{integers: {low, high}}`` an integer in [low, high] (both ends included); ``{choice: [...]}`` one of the
values. ``duration_s`` is a family field only: the fault's ``end_s`` is ``start_s + duration_s``. The
drawn entry is appended to the run's ``faults:`` list and validated like any fault there (field-named
errors, windows inside the run). The draw comes from run ``k``'s own stream (``dispersions.run_sequence``)
keyed by the section's name, so adding a family changes no other dispersion's draw, and
``ground-sim run --seed S --dispersion-index K`` repeats it alone.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import TypeAdapter, ValidationError

from ground_sim import faults as fault_models
from ground_sim.validate import ConfigError

#: The stream key of the section under a run's SeedSequence (CRC-32 of its name, like a dispersion path).
STREAM_KEY = zlib.crc32(b"fault_families")
DRAW_FORMS = ("uniform", "integers", "choice")
_FAMILY_ONLY = ("type", "weight", "duration_s")
_ADAPTER: TypeAdapter[Any] = TypeAdapter(fault_models.FaultSpec)


@dataclass(frozen=True)
class Family:
    """One template: the fault type (or ``none``), its weight and its fields (values or draws)."""

    type: str
    weight: float
    fields: dict[str, Any]


@dataclass(frozen=True)
class Families:
    families: tuple[Family, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.families)

    def to_plain(self) -> list[dict[str, Any]]:
        """The section as YAML-able data (what ``parse`` reads back to the same families)."""
        return [{"type": f.type, "weight": f.weight, **f.fields} for f in self.families]


def _is_draw(value: Any) -> bool:
    return isinstance(value, Mapping) and len(value) == 1 and next(iter(value)) in DRAW_FORMS


def _number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def _check_draw(value: Mapping[str, Any], path: str) -> None:
    form, arg = next(iter(value.items()))
    if form == "choice":
        if not isinstance(arg, list) or not arg:
            raise ConfigError(path, f"choice: expected a non-empty list of values, got {arg!r}")
        return
    if not isinstance(arg, Mapping) or set(arg) != {"low", "high"}:
        raise ConfigError(path, f"{form}: expected {{low: ..., high: ...}}, got {arg!r}")
    low, high = arg["low"], arg["high"]
    if form == "integers":
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (low, high)):
            raise ConfigError(path, f"integers: low and high must be integers, got {low!r}, {high!r}")
    elif not (_number(low) and _number(high)):
        raise ConfigError(path, f"uniform: low and high must be finite numbers, got {low!r}, {high!r}")
    if high < low:
        raise ConfigError(path, f"{form}: bounds out of order (low {low!r} > high {high!r})")


def _extreme(value: Any, which: int) -> Any:
    """A field's lowest (0) or highest (1) possible value, for checking a template before any run."""
    if not _is_draw(value):
        return value
    form, arg = next(iter(value.items()))
    if form == "choice":
        return arg[0] if which == 0 else arg[-1]
    v = arg["low"] if which == 0 else arg["high"]
    return float(v) if form == "uniform" else int(v)


def concrete(fam: Family, values: Mapping[str, Any]) -> dict[str, Any] | None:
    """The ``faults:`` entry of a family with its fields' values (None for ``type: none``)."""
    if fam.type == "none":
        return None
    entry: dict[str, Any] = {"type": fam.type}
    entry.update({k: v for k, v in values.items() if k != "duration_s"})
    if "duration_s" in values:
        entry["end_s"] = float(entry.get("start_s", 0.0)) + float(values["duration_s"])
    return entry


def validate_entry(entry: Mapping[str, Any], path: str) -> Any:
    """Validate one concrete entry as a fault (ConfigError naming ``path.field``)."""
    try:
        return _ADAPTER.validate_python(dict(entry))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = [str(p) for p in err["loc"][1:]] if len(err["loc"]) > 1 else []
        msg = "unknown field" if err["type"] == "extra_forbidden" else str(err["msg"]).removeprefix("Value error, ")
        raise ConfigError(".".join([path, *loc]), msg) from None


def parse(node: Any, path: str = "fault_families") -> Families:
    """Validate a ``fault_families:`` list; raises ConfigError (one line, naming the field)."""
    if node is None:
        return Families()
    if not isinstance(node, list):
        raise ConfigError(path, f"expected a list of fault templates, got {type(node).__name__}")
    out: list[Family] = []
    for i, raw in enumerate(node):
        where = f"{path}[{i}]"
        if not isinstance(raw, Mapping):
            raise ConfigError(where, f"expected a mapping, got {type(raw).__name__}")
        ftype = raw.get("type")
        if ftype != "none" and ftype not in fault_models.FAULT_TYPES:
            raise ConfigError(f"{where}.type", f"unknown fault type {ftype!r} (allowed: none, "
                                               f"{', '.join(fault_models.FAULT_TYPES)})")
        weight = raw.get("weight", 1.0)
        if not _number(weight) or float(weight) <= 0.0:
            raise ConfigError(f"{where}.weight", f"expected a finite number > 0, got {weight!r}")
        fields = {str(k): v for k, v in raw.items() if k not in ("type", "weight")}
        if ftype == "none" and fields:
            raise ConfigError(f"{where}.{next(iter(fields))}", "a 'none' family has no fields")
        for k, v in fields.items():
            if isinstance(v, Mapping) and not _is_draw(v):
                raise ConfigError(f"{where}.{k}", f"expected a value or one of {{{', '.join(DRAW_FORMS)}}}, "
                                                  f"got {dict(v)!r}")
            if _is_draw(v):
                _check_draw(v, f"{where}.{k}")
        if "duration_s" in fields:
            lo = _extreme(fields["duration_s"], 0)
            if not _number(lo) or float(lo) <= 0.0:
                raise ConfigError(f"{where}.duration_s", f"expected durations > 0, got {lo!r}")
            if "end_s" in fields:
                raise ConfigError(f"{where}.end_s", "give end_s or duration_s, not both")
        fam = Family(str(ftype), float(weight), fields)
        for which in (0, 1):    # both ends of every draw make a valid fault...
            entry = concrete(fam, {k: _extreme(v, which) for k, v in fields.items()})
            if entry is not None:
                validate_entry(entry, where)
        for k, v in fields.items():   # ...and so does every value of a choice
            if _is_draw(v) and next(iter(v)) == "choice" and fam.type != "none":
                for option in v["choice"]:
                    entry = concrete(fam, {**{n: _extreme(w, 0) for n, w in fields.items()}, k: option})
                    assert entry is not None
                    validate_entry(entry, where)
        out.append(fam)
    return Families(tuple(out))


def _rng(run: np.random.SeedSequence) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(run.entropy, spawn_key=(*run.spawn_key, STREAM_KEY)))


def _draw_value(value: Any, rng: np.random.Generator) -> Any:
    if not _is_draw(value):
        return value
    form, arg = next(iter(value.items()))
    if form == "choice":
        return arg[int(rng.integers(0, len(arg)))]
    if form == "integers":
        return int(rng.integers(int(arg["low"]), int(arg["high"]), endpoint=True))
    return float(rng.uniform(float(arg["low"]), float(arg["high"])))


def draw(fams: Families, run: np.random.SeedSequence) -> tuple[int, dict[str, Any] | None]:
    """Run ``run``'s family (its index) and its concrete ``faults:`` entry (None: no fault)."""
    if not fams:
        return -1, None
    rng = _rng(run)
    w = np.array([f.weight for f in fams.families])
    k = int(rng.choice(len(w), p=w / w.sum()))
    fam = fams.families[k]
    values = {name: _draw_value(fam.fields[name], rng) for name in sorted(fam.fields)}
    return k, concrete(fam, values)


def describe(entry: Mapping[str, Any] | None) -> str:
    """One line for tables: ``thruster_stuck_off thruster=7 start_s=120.3``."""
    if entry is None:
        return "none"
    parts = [str(entry["type"])]
    for k, v in entry.items():
        if k != "type":
            parts.append(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}")
    return " ".join(parts)


def check_runs(fams: Families, entries: Sequence[Mapping[str, Any] | None], duration_s: float,
               path: str) -> None:
    """Every run's drawn fault lies inside the run (the windows a template's draws can give)."""
    for k, entry in enumerate(entries):
        if entry is None:
            continue
        fault = validate_entry(entry, f"{path} (run {k})")
        try:
            fault_models.check_windows([fault], duration_s)
        except ValueError as exc:
            raise ConfigError(f"{path} (run {k})", str(exc).replace("faults[0].", "")) from None
