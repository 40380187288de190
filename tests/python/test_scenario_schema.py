"""The published JSON Schema is the one the models give, and it describes the packaged scenarios."""

from __future__ import annotations

import json
from pathlib import Path

from ground_sim import scenario as scn
from ground_sim.commands.scenarios import schema_text

SCHEMA = Path(__file__).resolve().parents[2] / "docs" / "scenario.schema.json"


def test_published_schema_has_not_drifted() -> None:
    assert SCHEMA.read_text(encoding="utf-8") == schema_text(), \
        "docs/scenario.schema.json is stale: run `ground-sim scenario-schema --out docs/scenario.schema.json`"


def test_schema_forbids_unknown_keys_and_names_the_wire_ranges() -> None:
    schema = json.loads(schema_text())
    assert schema["additionalProperties"] is False
    assert all(d.get("additionalProperties") is False for d in schema["$defs"].values() if "properties" in d)
    rho = schema["$defs"]["ChaserState"]["properties"]["rho_m"]["prefixItems"][0]
    assert rho["maximum"] == 67108.862 and rho["minimum"] == -67108.864   # SNS_POS_XY.pos_x in the DBC
    assert set(schema["properties"]) >= {"truth", "success", "commands", "flight"}
    for name in scn.available():
        assert set(scn.read_yaml(scn.resolve(name), "scenario")) <= set(schema["properties"])
