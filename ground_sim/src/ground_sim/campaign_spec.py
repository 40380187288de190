"""Campaign specs: the YAML a campaign starts from, validated, and the plan derived from it.

``prepare`` checks a spec against its scenario (every run's draws included)
without writing anything, and builds the text of ``DIR/scenario.yaml``: the
scenario with the spec's dispersions merged in, so run ``k`` is exactly
``ground-sim run --scenario DIR/scenario.yaml --seed SEED --dispersion-index k``.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ground_sim import dispersions as disp
from ground_sim import fault_families as ff
from ground_sim import scenario as scn
from ground_sim.validate import ConfigError

RUN_DIGITS = 5


class Spec(BaseModel):
    """A campaign spec file."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    scenario: str = Field(min_length=1)
    runs: int = Field(gt=0, le=10**RUN_DIGITS)
    seed: int = Field(ge=0, le=disp.SEED_MAX)
    description: str = ""
    duration_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)   # override the scenario's
    run_timeout_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)  # wall limit of one run
    dispersions: dict[str, Any] = Field(default_factory=dict)
    faults: list[Any] | None = None   # fault families drawn per run (replace the scenario's fault_families)

    @field_validator("runs", "seed", mode="before")
    @classmethod
    def _integer(cls, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"expected an integer, got {value!r}")
        return value


def campaign_dir() -> Path:
    return Path(str(resources.files("ground_sim") / "campaigns"))


def available() -> list[str]:
    return sorted(p.stem for p in campaign_dir().glob("*.yaml"))


def resolve_spec(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ConfigError("campaign", f"file not found: {p}")
        return p
    q = campaign_dir() / f"{name_or_path}.yaml"
    if not q.exists():
        raise ConfigError("campaign", f"unknown campaign {name_or_path!r} (available: {', '.join(available())})")
    return q


def load_spec(name_or_path: str) -> tuple[Path, Spec]:
    path = resolve_spec(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError("campaign", f"{path}: not valid YAML: {exc}") from None
    if not isinstance(raw, dict):
        raise ConfigError("campaign", f"{path}: expected a mapping, got {type(raw).__name__}")
    try:
        spec = Spec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(*disp.format_error(exc, "campaign")) from None
    return path, spec


@dataclass(frozen=True)
class Plan:
    """A validated campaign, ready to run into ``out``."""

    name: str
    spec_path: Path
    spec: Spec
    out: Path
    scenario_text: str          # DIR/scenario.yaml: the scenario with the merged dispersions
    scenario_name: str
    dispersions: disp.Dispersions
    fault_families: ff.Families = ff.Families()

    @property
    def scenario_file(self) -> Path:
        return self.out / "scenario.yaml"

    def run_dir(self, index: int) -> Path:
        return self.out / "runs" / f"{index:0{RUN_DIGITS}d}"

    def command(self, index: int, out: Path | None = None) -> list[str]:
        """The ``ground-sim run`` arguments of run ``index`` (without the program)."""
        return ["run", "--scenario", str(self.scenario_file), "--seed", str(self.spec.seed),
                "--dispersion-index", str(index), "--mode", "sil",
                "--out", str(out if out is not None else self.run_dir(index))]

    def reproduce(self, index: int) -> str:
        """The one command that repeats run ``index`` alone."""
        args = self.command(index, Path(f"runs/repro-{index:0{RUN_DIGITS}d}"))
        return "ground-sim " + " ".join(args)


def prepare(spec_name: str, out: Path) -> Plan:
    """Validate a spec against its scenario; nothing is written. Raises ConfigError (one line)."""
    spec_path, spec = load_spec(spec_name)
    src = disp.read_source(spec.scenario)
    override = disp.parse(spec.dispersions, "campaign.dispersions")
    merged = disp.merged(src.dispersions, override)
    doc = dict(src.doc)
    doc["vehicle"] = src.vehicle_ref
    if spec.duration_s is not None:
        doc["duration_s"] = float(spec.duration_s)
    doc["dispersions"] = disp.to_plain(merged)
    families = (ff.parse(spec.faults, "campaign.faults") if spec.faults is not None else src.fault_families)
    if families:
        doc["fault_families"] = families.to_plain()
    text = (f"# Campaign {spec_path.stem}: {src.path} with the campaign's dispersions merged in.\n"
            f"# Run K: ground-sim run --scenario <this file> --seed {spec.seed} --dispersion-index K --mode sil\n"
            + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=110))
    plan = Plan(spec_path.stem, spec_path.resolve(), spec, out.resolve(), text, str(doc.get("name", "")), merged,
                families)
    _check_draws(plan, src, doc)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", f"{out} exists and is not a directory")
    existing = plan.scenario_file
    if existing.exists() and not _same_campaign(existing.read_text(encoding="utf-8"), text):
        raise ConfigError("--out", f"{out} holds another campaign (its scenario.yaml differs); choose another --out")
    return plan


def _same_campaign(a: str, b: str) -> bool:
    """Same scenario, dispersions and seed (the spec's name and run count may differ: runs extend)."""
    def key(t: str) -> list[str]:
        return [line for line in t.splitlines() if not line.startswith("# Campaign ")]
    return key(a) == key(b)


def _check_draws(plan: Plan, src: disp.Source, doc: dict[str, Any]) -> None:
    """The dispersed documents load: run 0 in full, every run's vehicle document (paths, shapes, physics)."""
    from ground_sim.vehicle.config import vehicle_from_mapping
    from ground_sim.vehicle.truth import truth_config_from_mapping

    base = dict(doc)
    base.pop("dispersions")
    base.pop("fault_families", None)
    if plan.fault_families:     # every run's fault inside the run, named by run, before anything loads
        none = disp.Dispersions(entries={})
        drawn = [disp.draw_run(none, base, {}, plan.spec.seed, k, plan.fault_families)[2].fault
                 for k in range(plan.spec.runs)]
        ff.check_runs(plan.fault_families, drawn, float(base.get("duration_s", 0.0)), "campaign.faults")
    scratch = Path(tempfile.mkdtemp(prefix="ground-sim-campaign-check-"))
    try:
        source = disp.Source(src.path, base, src.vehicle_doc, src.vehicle_ref, plan.dispersions, False,
                             plan.fault_families)
        path, _ = disp.write_run_files(source, plan.spec.seed, 0, scratch)
        scn.load(str(path))
        # The truth loader builds the target's orbit (slow): run 0 only; the vehicle loader is cheap.
        sdoc, vdoc, _ = disp.draw_run(plan.dispersions, base, src.vehicle_doc, plan.spec.seed, 0)
        truth_config_from_mapping(vdoc, dict(sdoc.get("truth", {})), path="scenario.truth")
        for k in range(plan.spec.runs):
            _, vdoc, _ = disp.draw_run(plan.dispersions, base, src.vehicle_doc, plan.spec.seed, k)
            try:
                vehicle_from_mapping(vdoc)
            except ConfigError as exc:
                raise ConfigError(f"run {k}", f"its draws give an invalid vehicle: {exc}") from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
