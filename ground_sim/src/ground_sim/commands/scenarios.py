"""``ground-sim scenarios``: the packaged scenarios, one line each (name, duration, description).

``ground-sim scenario-schema`` writes the JSON Schema of scenario files, for editors that complete YAML.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ground_sim import scenario as scn
from ground_sim.validate import ConfigError


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("scenarios", help="list the packaged scenarios (name, duration, description)")
    p.set_defaults(func=main)
    q = sub.add_parser("scenario-schema", help="write the JSON Schema of scenario files",
                       description="Write the JSON Schema of scenario files (every section, field, unit and "
                                   "range) so that editors can check and complete them.")
    q.add_argument("--out", type=Path, default=None, help="file to write (default: standard output)")
    q.set_defaults(func=schema_main)


def _duration(seconds: float) -> str:
    if seconds >= 3600.0:
        return f"{seconds / 3600.0:.1f} h"
    if seconds >= 60.0:
        return f"{seconds / 60.0:.1f} min"
    return f"{seconds:.0f} s"


def main(args: argparse.Namespace) -> int:
    rows = []
    for name in scn.available():
        try:
            raw = scn.read_yaml(scn.resolve(name), "scenario")
        except ConfigError as exc:
            print(f"ground-sim scenarios: {exc}", file=sys.stderr)
            return 1
        d = float(raw.get("duration_s", 0.0))
        rows.append((name, _duration(d), str(raw.get("description", ""))))
    w = max(len(r[0]) for r in rows)
    for name, dur, desc in rows:
        print(f"{name:<{w}}  {dur:>8}  {desc}")
    return 0


def schema_text() -> str:
    from ground_sim.scenario_model import ScenarioFile

    return json.dumps(ScenarioFile.model_json_schema(), indent=2, sort_keys=True) + "\n"


def schema_main(args: argparse.Namespace) -> int:
    text = schema_text()
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
        print(args.out)
    return 0
