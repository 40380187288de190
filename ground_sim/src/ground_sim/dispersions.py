"""Dispersions: random draws applied to a scenario and its vehicle file, one set per run.

A ``dispersions:`` section (in a scenario file or a campaign spec) maps dotted
paths to a distribution and a way to apply the draw::

    dispersions:
      truth.chaser.rho_m:        {normal: {sigma: [0.3, 0.1, 0.1], truncate_sigma: 3}, apply: add}
      vehicle.chaser.mass_kg:    {uniform: {low: -0.05, high: 0.05}, apply: scale}

A path starting with ``vehicle.`` points into the vehicle document
(``vehicles/<name>.yaml``); any other path points into the scenario document
(``truth.*``, ``sensors.*``, ``thrusters.*``). The target must exist in the
nominal document and be a number or a list of numbers; ``name[i]`` picks a
list element. ``add`` adds the draw to the nominal, ``scale`` multiplies the
nominal by (1 + draw), ``set`` replaces it.

The simulator itself is untouched: a dispersed run is the scenario document
(and a written copy of its vehicle file) with the draws applied, written out
as ordinary YAML and loaded by ``scenario.load``. Run ``k`` of a campaign with
seed ``s`` draws from ``SeedSequence(s).spawn(k + 1)[k]`` (the same child as
``spawn(runs)[k]``): its simulator seed comes from that child's own stream,
and each parameter from a grandchild keyed by the CRC-32 of its path, so
adding or removing one dispersion leaves the draws of the others unchanged.
"""

from __future__ import annotations

import copy
import json
import math
import re
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from scipy.special import ndtr, ndtri

from ground_sim import scenario as scn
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

def _walk(doc: Any, parts: list[str], path: str) -> tuple[Any, str | int]:
    """The container holding the target and the key of the target inside it."""
    node = doc
    keys: list[str | int] = []
    for p in parts:
        m = _SEGMENT.match(p)
        assert m is not None
        keys.append(m.group(1))
        if m.group(2) is not None:
            keys.append(int(m.group(2)))
    where = ""
    for i, key in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                raise ConfigError(f"dispersions.{path}", f"{where or 'document'} has no element [{key}]")
        elif not isinstance(node, Mapping) or key not in node:
            has = ", ".join(sorted(node)) if isinstance(node, Mapping) else type(node).__name__
            raise ConfigError(f"dispersions.{path}", f"no such field in the nominal document ({where or 'top'}"
                                                     f" has: {has})")
        if last:
            return node, key
        node = node[key]  # type: ignore[index]
        where = f"{where}[{key}]" if isinstance(key, int) else (f"{where}.{key}" if where else key)
    raise AssertionError("unreachable")


def _numeric(value: Any, path: str) -> tuple[np.ndarray, bool]:
    """The target as an array and whether it is a scalar."""
    if isinstance(value, bool):
        raise ConfigError(f"dispersions.{path}", f"target is not a number: {value!r}")
    if isinstance(value, (int, float)):
        return np.array([float(value)]), True
    if isinstance(value, list) and value and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                 for x in value):
        return np.array(value, dtype=np.float64), False
    raise ConfigError(f"dispersions.{path}", f"target is not a number or a list of numbers: {value!r}")


def run_sequence(campaign_seed: int, index: int) -> np.random.SeedSequence:
    """The stream of run ``index``: ``SeedSequence(campaign_seed).spawn(runs)[index]`` for any runs > index."""
    if index < 0:
        raise ConfigError("--dispersion-index", f"expected an integer >= 0, got {index}")
    # Built directly: spawn(n)[k] is the root's entropy with spawn_key (k,), without making k + 1 children.
    return np.random.SeedSequence(campaign_seed, spawn_key=(index,))


def _param_rng(run: np.random.SeedSequence, path: str) -> np.random.Generator:
    key = zlib.crc32(path.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence(run.entropy, spawn_key=(*run.spawn_key, key)))


@dataclass(frozen=True)
class RunDraw:
    """What one run draws: its simulator seed and, per path, the draw and the value applied."""

    index: int
    campaign_seed: int
    sim_seed: int
    draws: dict[str, list[float]]
    values: dict[str, list[float]]

    def columns(self) -> dict[str, float]:
        """One column per scalar component: ``path`` or ``path[i]``."""
        out: dict[str, float] = {}
        for path, xs in self.draws.items():
            if len(xs) == 1:
                out[path] = xs[0]
            else:
                out.update({f"{path}[{i}]": x for i, x in enumerate(xs)})
        return out


def draw_run(d: Dispersions, scenario_doc: Mapping[str, Any], vehicle_doc: Mapping[str, Any],
             campaign_seed: int, index: int) -> tuple[dict[str, Any], dict[str, Any], RunDraw]:
    """The dispersed scenario and vehicle documents of run ``index`` and what was drawn."""
    run = run_sequence(campaign_seed, index)
    sim_seed = int(np.random.default_rng(run).integers(0, SEED_MAX))
    sdoc = copy.deepcopy(dict(scenario_doc))
    vdoc = copy.deepcopy(dict(vehicle_doc))
    draws: dict[str, list[float]] = {}
    values: dict[str, list[float]] = {}
    for path in sorted(d.entries):
        entry = d.entries[path]
        parts = path.split(".")
        doc, rel = (vdoc, parts[1:]) if parts[0] == VEHICLE_ROOT else (sdoc, parts)
        holder, key = _walk(doc, rel, path)
        nominal, scalar = _numeric(holder[key], path)
        x = entry.draw(_param_rng(run, path), nominal.size, path)
        if entry.apply == "add":
            new = nominal + x
        elif entry.apply == "scale":
            new = nominal * (1.0 + x)
        else:
            new = x
        holder[key] = float(new[0]) if scalar else [float(y) for y in new]
        draws[path] = [float(y) for y in x]
        values[path] = [float(y) for y in new]
    sdoc["seed"] = sim_seed
    return sdoc, vdoc, RunDraw(index, campaign_seed, sim_seed, draws, values)


# -- scenario documents and files ------------------------------------------------------------------

@dataclass(frozen=True)
class Source:
    """A scenario document split into its nominal part, its vehicle document and its dispersions."""

    path: Path
    doc: dict[str, Any]            # without the dispersions section
    vehicle_doc: dict[str, Any]
    vehicle_ref: str               # the scenario's vehicle field, absolute when it was a relative path
    dispersions: Dispersions
    has_section: bool              # the file has a dispersions key (scenario.load would reject it)


def read_source(name_or_path: str) -> Source:
    """Read a scenario (name or path) without loading it yet; validates its dispersions section."""
    path = scn.resolve(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError("scenario", f"{path}: not valid YAML: {exc}") from None
    if not isinstance(raw, Mapping):
        raise ConfigError("scenario", f"expected a mapping, got {type(raw).__name__}")
    doc = dict(raw)
    has_section = "dispersions" in doc
    disp = parse(doc.pop("dispersions", None), "scenario.dispersions")
    vehicle = doc.get("vehicle", "heracles_lae")
    if not isinstance(vehicle, str):
        raise ConfigError("scenario.vehicle", f"expected a vehicle name, got {vehicle!r}")
    vp = Path(vehicle)
    if vp.suffix in (".yaml", ".yml"):
        vp = vp if vp.is_absolute() else (path.parent / vp).resolve()
        vehicle, vfile = str(vp), vp
    else:
        vfile = scn.scenario_dir().parent / "vehicles" / f"{vehicle}.yaml"
    if not vfile.exists():
        raise ConfigError("scenario.vehicle", f"no vehicle file {vfile}")
    vdoc = yaml.safe_load(vfile.read_text(encoding="utf-8"))
    if not isinstance(vdoc, Mapping):
        raise ConfigError("vehicle", f"{vfile}: expected a mapping")
    return Source(path.resolve(), doc, dict(vdoc), vehicle, disp, has_section)


def _dump(path: Path, data: Any, header: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110),
                   encoding="utf-8")
    tmp.replace(path)


def write_run_files(src: Source, campaign_seed: int, index: int, dest: Path) -> tuple[Path, RunDraw]:
    """Write run ``index``'s dispersed ``scenario.yaml``, ``vehicle.yaml`` and ``dispersion.json`` to dest.

    The scenario names ``vehicle.yaml`` beside it, so the folder is a self-contained, ordinary
    scenario: ``ground-sim run --scenario dest/scenario.yaml`` repeats the run without any draws.
    """
    sdoc, vdoc, rd = draw_run(src.dispersions, src.doc, src.vehicle_doc, campaign_seed, index)
    sdoc["vehicle"] = "vehicle.yaml"
    dest.mkdir(parents=True, exist_ok=True)
    note = (f"# Dispersed run {index} of campaign seed {campaign_seed}, drawn from {src.path}\n"
            f"# (ground-sim run --scenario {src.path} --seed {campaign_seed} --dispersion-index {index}).\n")
    _dump(dest / "vehicle.yaml", vdoc, note)
    _dump(dest / "scenario.yaml", sdoc, note)
    (dest / "dispersion.json").write_text(json.dumps({
        "campaign_seed": campaign_seed, "index": index, "sim_seed": rd.sim_seed, "source": str(src.path),
        "draws": rd.draws, "values": rd.values}, indent=2) + "\n", encoding="utf-8")
    return dest / "scenario.yaml", rd


def write_nominal(src: Source, dest: Path, seed: int | None) -> Path:
    """The scenario without its dispersions section (and with another seed), for a nominal run."""
    doc = dict(src.doc)
    doc["vehicle"] = src.vehicle_ref
    if seed is not None:
        doc["seed"] = seed
    dest.mkdir(parents=True, exist_ok=True)
    _dump(dest / "scenario.yaml", doc, f"# {src.path} without its dispersions section\n")
    return dest / "scenario.yaml"


def prepare_run(name_or_path: str, seed: int | None, index: int | None, workdir: Path) -> Path:
    """The scenario file ``ground-sim run`` loads for (scenario, --seed, --dispersion-index).

    Without a dispersions section, a seed or an index, the scenario's own file. With an index,
    run ``index`` of the campaign with seed ``seed`` (default: the scenario's seed); with a seed alone,
    the nominal scenario with that simulator seed. Files go to ``workdir``.
    """
    if seed is not None and not 0 <= seed <= SEED_MAX:
        raise ConfigError("--seed", f"expected an integer in [0, {SEED_MAX}], got {seed}")
    src = read_source(name_or_path)
    if index is None:
        if seed is None and not src.has_section:
            return src.path
        return write_nominal(src, workdir, seed)
    campaign_seed = seed if seed is not None else int(src.doc.get("seed", 0))
    path, _ = write_run_files(src, campaign_seed, index, workdir)
    return path

