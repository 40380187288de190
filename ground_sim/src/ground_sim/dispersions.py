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
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ground_sim import fault_families as ff
from ground_sim import scenario as scn
from ground_sim.validate import ConfigError

from ground_sim.dispersion_model import (  # noqa: F401  (re-exported: one import for callers)
    SCENARIO_ROOTS, VEHICLE_ROOT, _SEGMENT, SEED_MAX, _numbers, Normal, Uniform, Entry, _broadcast, _check_path, Dispersions, format_error, parse, merged, to_plain)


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
    fault: dict[str, Any] | None = None   # the fault drawn from the fault families (None: none drawn)
    family: int = -1                      # its family's index (-1: no fault_families section)

    def columns(self) -> dict[str, Any]:
        """One column per scalar component: ``path`` or ``path[i]``; with fault families, ``fault``."""
        out: dict[str, Any] = {}
        if self.family >= 0:
            out["fault"] = ff.describe(self.fault)
        for path, xs in self.draws.items():
            if len(xs) == 1:
                out[path] = xs[0]
            else:
                out.update({f"{path}[{i}]": x for i, x in enumerate(xs)})
        return out


def draw_run(d: Dispersions, scenario_doc: Mapping[str, Any], vehicle_doc: Mapping[str, Any],
             campaign_seed: int, index: int, families: ff.Families | None = None
             ) -> tuple[dict[str, Any], dict[str, Any], RunDraw]:
    """The dispersed scenario and vehicle documents of run ``index`` and what was drawn (with
    ``families``, the run's fault is appended to the scenario's ``faults:``)."""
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
    family, fault = ff.draw(families or ff.Families(), run)
    if fault is not None:
        sdoc["faults"] = [*list(sdoc.get("faults") or []), fault]
    return sdoc, vdoc, RunDraw(index, campaign_seed, sim_seed, draws, values, fault, family)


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
    fault_families: ff.Families = ff.Families()


def read_source(name_or_path: str) -> Source:
    """Read a scenario (name or path) without loading it yet; validates its dispersions section."""
    path = scn.resolve(name_or_path)
    raw = scn.read_yaml(path, "scenario")  # the scenario's own safe reader: UTF-8, duplicate keys, depth
    if not isinstance(raw, Mapping):
        raise ConfigError("scenario", f"expected a mapping, got {type(raw).__name__}")
    doc = dict(raw)
    has_section = "dispersions" in doc or "fault_families" in doc
    disp = parse(doc.pop("dispersions", None), "scenario.dispersions")
    families = ff.parse(doc.pop("fault_families", None), "scenario.fault_families")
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
    vdoc = scn.read_yaml(vfile, "vehicle")
    if not isinstance(vdoc, Mapping):
        raise ConfigError("vehicle", f"{vfile}: expected a mapping")
    return Source(path.resolve(), doc, dict(vdoc), vehicle, disp, has_section, families)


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
    sdoc, vdoc, rd = draw_run(src.dispersions, src.doc, src.vehicle_doc, campaign_seed, index, src.fault_families)
    sdoc["vehicle"] = "vehicle.yaml"
    dest.mkdir(parents=True, exist_ok=True)
    note = (f"# Dispersed run {index} of campaign seed {campaign_seed}, drawn from {src.path}\n"
            f"# (ground-sim run --scenario {src.path} --seed {campaign_seed} --dispersion-index {index}).\n")
    _dump(dest / "vehicle.yaml", vdoc, note)
    _dump(dest / "scenario.yaml", sdoc, note)
    (dest / "dispersion.json").write_text(json.dumps({
        "campaign_seed": campaign_seed, "index": index, "sim_seed": rd.sim_seed, "source": str(src.path),
        "draws": rd.draws, "values": rd.values, "fault": rd.fault}, indent=2) + "\n", encoding="utf-8")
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
    if index is None and seed is None:
        return scn.resolve(name_or_path)  # the scenario's own file: scenario.load validates all of it
    src = read_source(name_or_path)
    if index is None:
        return write_nominal(src, workdir, seed)
    campaign_seed = seed if seed is not None else int(src.doc.get("seed", 0))
    path, _ = write_run_files(src, campaign_seed, index, workdir)
    return path

