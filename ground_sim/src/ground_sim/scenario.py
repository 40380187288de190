"""Scenario files: run-level fields, validated, and the physics sections passed on.

A scenario is a YAML mapping. This module validates the run-level fields
(name, seed, duration, control period, success criteria); the ``truth``,
``sensors`` and ``thrusters`` sections are validated by the physics loaders
in ``ground_sim.vehicle`` with the same dotted-path error messages.
Scenarios shipped with the package live in ``ground_sim/scenarios/``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ground_sim import icd
from ground_sim import validate as v

TOP_FIELDS = ("name", "description", "seed", "duration_s", "control_period_s", "ideal", "vehicle",
              "truth", "sensors", "thrusters", "flight", "commands", "success")
START_MODES = ("init", "final")
#: Control (= PWM) periods the flight node accepts (GNC_NODE_PERIOD_MIN_S / _MAX_S, flight_sw/include/gnc/node.h).
PERIOD_MIN_S, PERIOD_MAX_S = 0.05, 1.0
#: Ground commands a scenario may schedule: the ICD's GND_CMD.command values except NONE.
COMMANDS = tuple(name for name in icd.COMMANDS if name != "NONE")


@dataclass(frozen=True)
class Command:
    """A ground command (GND_CMD) sent at the first cycle whose time is >= t_s."""

    t_s: float
    command: str
SUCCESS_KINDS = ("attitude", "berthing")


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

    @property
    def cycles(self) -> int:
        return int(math.floor(self.duration_s / self.control_period_s + 1e-9))

    def vehicle_path(self) -> Path:
        """The vehicle file: a packaged name (``vehicles/<name>.yaml``) or a path."""
        p = Path(self.vehicle)
        if p.suffix in (".yaml", ".yml"):
            return p if p.is_absolute() else (self.source.parent / p)
        return Path(str(resources.files("ground_sim") / "vehicles" / f"{self.vehicle}.yaml"))

    def section(self, name: str) -> dict[str, Any]:
        node = self.raw.get(name, {})
        return dict(v.mapping(node, f"scenario.{name}"))


def scenario_dir() -> Path:
    return Path(str(resources.files("ground_sim") / "scenarios"))


def available() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def resolve(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.exists():
            raise v.ConfigError("scenario", f"file not found: {p}")
        return p
    q = scenario_dir() / f"{name_or_path}.yaml"
    if not q.exists():
        raise v.ConfigError("scenario", f"unknown scenario {name_or_path!r} (available: {', '.join(available())})")
    return q


def _success(node: Any) -> Success:
    path = "scenario.success"
    m = v.mapping(node, path)
    v.reject_unknown(m, ("kind", "att_err_deg", "pos_err_m", "speed_mps", "rate_dps", "cone_range_m"), path)
    return Success(
        kind=v.choice(m, "kind", path, SUCCESS_KINDS),
        att_err_deg=v.number(m, "att_err_deg", path, 0.5, lo=0.0, lo_open=True),
        pos_err_m=v.number(m, "pos_err_m", path, 0.10, lo=0.0, lo_open=True),
        speed_mps=v.number(m, "speed_mps", path, 0.01, lo=0.0, lo_open=True),
        rate_dps=v.number(m, "rate_dps", path, 0.05, lo=0.0, lo_open=True),
        cone_range_m=v.number(m, "cone_range_m", path, 0.0, lo=0.0),
    )


def _flight(node: Any) -> str:
    path = "scenario.flight"
    m = v.mapping(node, path)
    v.reject_unknown(m, ("start_mode",), path)
    return v.choice(m, "start_mode", path, START_MODES, "init")


def _commands(node: Any) -> tuple[Command, ...]:
    path = "scenario.commands"
    if not isinstance(node, list):
        raise v.ConfigError(path, f"expected a list of {{t_s, command}}, got {node!r}")
    out = []
    for i, item in enumerate(node):
        p = f"{path}[{i}]"
        m = v.mapping(item, p)
        v.reject_unknown(m, ("t_s", "command"), p)
        out.append(Command(t_s=v.number(m, "t_s", p, lo=0.0), command=v.choice(m, "command", p, COMMANDS)))
    if any(b.t_s < a.t_s for a, b in zip(out, out[1:])):
        raise v.ConfigError(path, "commands must be in time order")
    return tuple(out)


def load(name_or_path: str) -> Scenario:
    """Load and validate a scenario by name (packaged) or path; raises ConfigError naming the field."""
    path = resolve(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise v.ConfigError("scenario", f"{path}: not valid YAML: {exc}") from None
    m = v.mapping(raw, "scenario")
    v.reject_unknown(m, TOP_FIELDS, "scenario")
    p = "scenario"
    period = v.number(m, "control_period_s", p, lo=PERIOD_MIN_S, hi=PERIOD_MAX_S)
    duration = v.number(m, "duration_s", p, lo=period)
    name = v.get(m, "name", p)
    if not isinstance(name, str) or not name:
        raise v.ConfigError("scenario.name", f"expected a non-empty string, got {name!r}")
    vehicle = v.get(m, "vehicle", p, "heracles_lae")
    if not isinstance(vehicle, str):
        raise v.ConfigError("scenario.vehicle", f"expected a vehicle name, got {vehicle!r}")
    sc = Scenario(
        name=name,
        description=str(v.get(m, "description", p, "")),
        seed=v.integer(m, "seed", p, lo=0, hi=2**63 - 1),
        duration_s=duration,
        control_period_s=period,
        ideal=v.boolean(m, "ideal", p, False),
        vehicle=vehicle,
        success=_success(v.get(m, "success", p)),
        start_mode=_flight(v.get(m, "flight", p, {})),
        commands=_commands(v.get(m, "commands", p, [])),
        source=path,
        raw=dict(m),
    )
    if not sc.vehicle_path().exists():
        raise v.ConfigError("scenario.vehicle", f"no vehicle file {sc.vehicle_path()}")
    return sc


def with_duration(sc: Scenario, duration_s: float) -> Scenario:
    """The same scenario with another duration (``--duration``), validated like the file field."""
    d = v.as_number(duration_s, "--duration", lo=sc.control_period_s)
    raw = dict(sc.raw)
    raw["duration_s"] = d
    return dataclasses.replace(sc, duration_s=d, raw=raw)


def with_control_period(sc: Scenario, period_s: float) -> Scenario:
    """The same scenario at another control (= PWM) period, e.g. 1.0 s for the 1 Hz runs of issue 7.

    Validated like the file field; the duration stays (so the cycle count changes). The name is kept:
    the summary's ``control_period_s`` tells the variants apart.
    """
    p = v.as_number(period_s, "control_period_s", lo=PERIOD_MIN_S, hi=PERIOD_MAX_S)
    if sc.duration_s < p:
        raise v.ConfigError("control_period_s", f"{p!r} s is longer than the duration {sc.duration_s!r} s")
    raw = dict(sc.raw)
    raw["control_period_s"] = p
    return dataclasses.replace(sc, control_period_s=p, raw=raw)
