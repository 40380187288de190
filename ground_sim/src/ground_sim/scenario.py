"""Scenario files: the whole file validated at load, then the run-level fields as a ``Scenario``.

A scenario is a YAML mapping. ``load`` reads it safely (size, nesting, duplicate keys), validates every
section against the typed models of ``ground_sim.scenario_model`` (the vehicle file it names included),
then builds the physics configuration once, so that an error anywhere is reported, all errors at once and
each naming its dotted path, before a run directory or a process exists. The simulator reads the
``truth`` section through ``section()`` and the vehicle file through ``vehicle_path()``, as before.
Scenarios shipped with the package live in ``ground_sim/scenarios/``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import pydantic
import yaml

from ground_sim import dispersion_model
from ground_sim import scenario_model as model
from ground_sim import validate as v

START_MODES = model.START_MODES
PERIOD_MIN_S, PERIOD_MAX_S = model.PERIOD_MIN_S, model.PERIOD_MAX_S
COMMANDS = model.COMMANDS
SUCCESS_KINDS = model.SUCCESS_KINDS
#: Limits on what a scenario or vehicle file may be before it is parsed.
MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 16
MAX_NODES = 100_000


@dataclass(frozen=True)
class Command:
    """A ground command (GND_CMD) sent at the first cycle whose time is >= t_s."""

    t_s: float
    command: str


@dataclass(frozen=True)
class Success:
    """What makes a run succeed (summary ``outcome``)."""

    kind: str                       # attitude: final pointing error; berthing: [B21]-style port criteria
    att_err_deg: float = 0.5        # final attitude (pointing) error bound
    pos_err_m: float = 0.10
    speed_mps: float = 0.01
    rate_dps: float = 0.05
    cone_range_m: float = 0.0       # count approach-cone violations inside this range (0: no check)


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    seed: int
    duration_s: float
    control_period_s: float
    ideal: bool
    vehicle: str
    success: Success
    start_mode: str
    commands: tuple[Command, ...]
    source: Path
    raw: dict[str, Any] = field(repr=False)
    spec: model.ScenarioFile | None = field(default=None, repr=False, compare=False)

    @property
    def cycles(self) -> int:
        return int(math.floor(self.duration_s / self.control_period_s + 1e-9))

    def vehicle_path(self) -> Path:
        """The vehicle file: a packaged name (``vehicles/<name>.yaml``) or a path."""
        return vehicle_file(self.vehicle, self.source)

    def section(self, name: str) -> dict[str, Any]:
        node = self.raw.get(name, {})
        return dict(v.mapping(node, f"scenario.{name}"))


def scenario_dir() -> Path:
    return Path(str(resources.files("ground_sim") / "scenarios"))


def available() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def resolve(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists() or "/" in name_or_path:
        if not p.exists():
            raise v.ConfigError("scenario", f"file not found: {p}")
        if not p.is_file():
            raise v.ConfigError("scenario", f"{p} is not a file")
        return p
    q = scenario_dir() / f"{name_or_path}.yaml"
    if not q.exists():
        raise v.ConfigError("scenario", f"unknown scenario {name_or_path!r} (available: {', '.join(available())})")
    return q


def _check_tree(node: yaml.Node, path: str, depth: int, count: list[int]) -> None:
    """Duplicate keys, nesting depth and size of a composed YAML document, naming the dotted path."""
    count[0] += 1
    if count[0] > MAX_NODES:
        raise v.ConfigError(path, f"too many YAML nodes (more than {MAX_NODES})")
    if depth > MAX_DEPTH:
        raise v.ConfigError(path, f"nested too deeply (more than {MAX_DEPTH} levels)")
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key, value in node.value:
            if not isinstance(key, yaml.ScalarNode):
                raise v.ConfigError(path, f"line {key.start_mark.line + 1}: a key must be a plain name")
            if key.value in seen:
                raise v.ConfigError(v.dotted(path, [key.value]),
                                    f"duplicate key (line {key.start_mark.line + 1})")
            seen.add(key.value)
            _check_tree(value, v.dotted(path, [key.value]), depth + 1, count)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_tree(item, v.dotted(path, [i]), depth + 1, count)


def read_yaml(path: Path, root: str) -> Any:
    """Parse a YAML file safely; every problem is a ConfigError naming ``root`` (or the path inside it)."""
    try:
        if not path.is_file():
            raise v.ConfigError(root, f"{path} is not a file")
        data = path.read_bytes()
    except OSError as exc:
        raise v.ConfigError(root, f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise v.ConfigError(root, f"{path}: larger than {MAX_FILE_BYTES // 1024} KiB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise v.ConfigError(root, f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                raise v.ConfigError(root, f"{path}: empty file")
            _check_tree(node, root, 0, [0])
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        first = " ".join(str(exc).split())
        raise v.ConfigError(root, f"{path}: not valid YAML: {first}") from None
    except RecursionError:
        raise v.ConfigError(root, f"{path}: nested too deeply") from None


def _validate(raw: Any, source: Path) -> tuple[model.ScenarioFile, Path]:
    """The whole scenario and its vehicle file, every error at once; returns the model and the vehicle file."""
    errors: list[tuple[str, str]] = []
    if not isinstance(raw, dict):
        raise v.ConfigError("scenario", f"expected a mapping of sections, got {type(raw).__name__}")
    for key, what in model.RESERVED_SECTIONS.items():
        if key in raw:
            errors.append((f"scenario.{key}", f"not supported yet ({what} is planned but not built)"))
    if "dispersions" in raw:
        # Validated here with everything else; drawn and applied per run by ground_sim.dispersions.
        try:
            dispersion_model.parse(raw["dispersions"], "scenario.dispersions")
        except v.ConfigError as exc:
            errors.append((exc.path, str(exc).removeprefix(f"{exc.path}: ")))
    if "fault_families" in raw:
        # Likewise: one fault per run of a campaign, drawn by ground_sim.fault_families.
        from ground_sim import fault_families

        try:
            fault_families.parse(raw["fault_families"], "scenario.fault_families")
        except v.ConfigError as exc:
            errors.append((exc.path, str(exc).removeprefix(f"{exc.path}: ")))
    body = {k: val for k, val in raw.items()
            if k not in model.RESERVED_SECTIONS and k not in ("dispersions", "fault_families")}
    unknown = sorted(str(k) for k in body if k not in model.ScenarioFile.model_fields)
    allowed = ", ".join(model.ScenarioFile.model_fields)
    for k in unknown:
        errors.append((f"scenario.{k}", f"unknown section (allowed: {allowed})"))
    body = {k: val for k, val in body.items() if k not in unknown}
    spec: model.ScenarioFile | None = None
    try:
        spec = model.ScenarioFile.model_validate(body)
    except pydantic.ValidationError as exc:
        errors += v.from_pydantic(exc, "scenario", model.ScenarioFile).errors
    vehicle = body.get("vehicle", "heracles_lae")
    vpath = vehicle_file(vehicle, source) if isinstance(vehicle, str) and vehicle else None
    if vpath is not None:
        try:
            vdoc = read_yaml(vpath, "vehicle")
            model.VehicleFile.model_validate(vdoc)
        except v.ConfigError as exc:
            errors.append((exc.path, str(exc).removeprefix(exc.path + ": ")))
        except pydantic.ValidationError as exc:
            errors += v.from_pydantic(exc, "vehicle", model.VehicleFile).errors
    if errors:
        raise v.ConfigErrors(errors)
    assert spec is not None and vpath is not None
    _physics(raw, vpath, spec)
    return spec, vpath


def _physics(raw: dict[str, Any], vpath: Path, spec: model.ScenarioFile) -> None:
    """Build the truth configuration the simulator will build: what needs the dynamics (inside the Moon, ...)."""
    from ground_sim.vehicle.config import load_vehicle_doc
    from ground_sim.vehicle.truth import truth_config_from_mapping

    truth_doc = dict(raw["truth"])
    if spec.ideal:
        truth_doc["thrusters"] = {**dict(truth_doc.get("thrusters", {})), "ideal": True}
    truth_config_from_mapping(load_vehicle_doc(vpath), truth_doc, path="scenario.truth")


def vehicle_file(vehicle: str, source: Path) -> Path:
    """The vehicle file: a packaged name (``vehicles/<name>.yaml``) or a path relative to the scenario."""
    p = Path(vehicle)
    if p.suffix in (".yaml", ".yml"):
        return p if p.is_absolute() else (source.parent / p)
    return Path(str(resources.files("ground_sim") / "vehicles" / f"{vehicle}.yaml"))


def _build(raw: dict[str, Any], source: Path) -> Scenario:
    spec, _ = _validate(raw, source)
    ok = spec.success
    return Scenario(
        name=spec.name, description=spec.description, seed=spec.seed, duration_s=spec.duration_s,
        control_period_s=spec.control_period_s, ideal=spec.ideal, vehicle=spec.vehicle,
        success=Success(kind=ok.kind, att_err_deg=ok.att_err_deg, pos_err_m=ok.pos_err_m, speed_mps=ok.speed_mps,
                        rate_dps=ok.rate_dps, cone_range_m=ok.cone_range_m),
        start_mode=spec.flight.start_mode,
        commands=tuple(Command(t_s=c.t_s, command=c.command) for c in spec.commands),
        source=source, raw=dict(raw), spec=spec,
    )


def load(name_or_path: str) -> Scenario:
    """Load and validate a scenario by name (packaged) or path; raises ConfigError naming each bad field."""
    path = resolve(name_or_path)
    return _build(read_yaml(path, "scenario"), path)


def with_duration(sc: Scenario, duration_s: float) -> Scenario:
    """The same scenario with another duration (``--duration``), validated like the file field."""
    d = v.as_number(duration_s, "--duration", lo=0.0, lo_open=True)
    raw = dict(sc.raw)
    raw["duration_s"] = d
    try:
        return _build(raw, sc.source)
    except v.ConfigError as exc:
        raise v.ConfigError("--duration", str(exc).replace("scenario.duration_s: ", "")) from None


def with_control_period(sc: Scenario, period_s: float) -> Scenario:
    """The same scenario at another control (= PWM) period, e.g. 1.0 s for 1 Hz comparison runs.

    Validated like the file field; the duration stays (so the cycle count changes). The name is kept:
    the summary's ``control_period_s`` tells the variants apart.
    """
    p = v.as_number(period_s, "control_period_s", lo=PERIOD_MIN_S, hi=PERIOD_MAX_S)
    if sc.duration_s < p:
        raise v.ConfigError("control_period_s", f"{p!r} s is longer than the duration {sc.duration_s!r} s")
    raw = dict(sc.raw)
    raw["control_period_s"] = p
    return _build(raw, sc.source)
