"""Generated C tables: no drift, self-consistent provenance, compile with the flight flags, exact round trip."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ground_sim.tables import cgen
from ground_sim.tables.generate import GLS_PATH, LUT_FAILED_PATH, LUT_PATH, XFER_PATH, generate_all, repo_root
from ground_sim.tables.icd_choices import CHOICES_PATH
from ground_sim.tables.vehicle_params import VEHICLE_PATH
from ground_sim.tables.thruster_lut import build_lut, layout_from_vehicle

ROOT = repo_root(Path(__file__).parent)
FLIGHT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow",
                "-Wstrict-prototypes", "-Wmissing-prototypes", "-O2", "-ffp-contract=off",
                f"-I{ROOT}/flight_sw/include", f"-I{ROOT}/flight_sw/src", f"-I{ROOT}/flight_sw/src/tables"]


def test_c_double_round_trips() -> None:
    rng = np.random.default_rng(3)
    for x in list(rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, 200)) + [0.0, -0.0, 1.0, 1e-5]:
        assert float(cgen.c_double(x)) == x
    with pytest.raises(ValueError):
        cgen.c_double(float("nan"))


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Every table regenerated from its inputs into a temporary directory."""
    out = tmp_path_factory.mktemp("tables")
    files = {}
    for rel, text in generate_all().items():
        files[rel] = out / Path(rel).name
        files[rel].write_text(text)
    return files


def test_generated_files_have_not_drifted(regenerated: dict[str, Path]) -> None:
    assert set(regenerated) == {LUT_PATH, LUT_FAILED_PATH, GLS_PATH, XFER_PATH, CHOICES_PATH, VEHICLE_PATH}
    for rel, path in regenerated.items():
        # equal up to the last bits of the BLAS/LAPACK kernel this CPU gets (cgen.drift)
        why = cgen.drift(path.read_text(), (ROOT / rel).read_text())
        assert why is None, f"{rel} drifted ({why}): run `ground-sim tables generate`"


@pytest.mark.parametrize("rel", [LUT_PATH, LUT_FAILED_PATH, GLS_PATH, XFER_PATH])
def test_provenance_sha256_covers_the_data(rel: str) -> None:
    text = (ROOT / rel).read_text()
    sha = re.search(r"sha256=([0-9a-f]{64})\"", text)
    assert sha is not None
    assert cgen.digest(cgen.split_data(text)) == sha.group(1)
    assert "generator=ground_sim.tables" in text and "inputs={" in text


@pytest.mark.parametrize("rel", [CHOICES_PATH, VEHICLE_PATH])
def test_generated_header_provenance_covers_the_data(rel: str) -> None:
    text = (ROOT / rel).read_text()
    sha = re.search(r"sha256=([0-9a-f]{64})\"", text)
    assert sha is not None
    assert cgen.digest(cgen.split_header_data(text)) == sha.group(1)
    assert "generator=ground_sim.tables" in text and "inputs={" in text


HARNESS = r"""
#include <stdio.h>
#include "thruster_lut.h"
int main(void)
{
    unsigned i, j;
    printf("sizeof %lu\n", (unsigned long)(sizeof gnc_thruster_lut_pos + sizeof gnc_thruster_lut_neg
        + sizeof gnc_thruster_position_m + sizeof gnc_thruster_direction + sizeof gnc_thruster_force_n));
    printf("F %.17g\n", gnc_thruster_force_n);
    for (i = 0; i < GNC_ALLOC_AXES; ++i) {
        for (j = 0; j < GNC_THRUSTER_COUNT; ++j) {
            printf("P %.17g\nN %.17g\n", gnc_thruster_lut_pos[i][j], gnc_thruster_lut_neg[i][j]);
        }
    }
    for (j = 0; j < GNC_THRUSTER_COUNT; ++j) {
        for (i = 0; i < 3; ++i) {
            printf("X %.17g\nD %.17g\n", gnc_thruster_position_m[j][i], gnc_thruster_direction[j][i]);
        }
    }
    printf("prov %s\n", gnc_thruster_lut_provenance);
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_lut_compiles_with_flight_flags_and_round_trips(tmp_path: Path, regenerated: dict[str, Path]) -> None:
    # The generator's own output (this machine's last bits; the committed file is checked against it to
    # rounding by the drift test), compiled: every double comes back bit for bit.
    (tmp_path / "h.c").write_text(HARNESS)
    exe = tmp_path / "h"
    subprocess.run(["gcc", *FLIGHT_FLAGS, "-Wno-missing-prototypes", str(tmp_path / "h.c"), str(regenerated[LUT_PATH]),
                    "-o", str(exe)], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines()
    vals: dict[str, list[float]] = {}
    for line in out:
        key, _, rest = line.partition(" ")
        if key in "FPNXD":
            vals.setdefault(key, []).append(float(rest))
    layout = layout_from_vehicle()
    lut = build_lut(layout)
    assert vals["F"] == [layout.force_n]
    assert vals["P"] == lut.pos.reshape(-1).tolist()  # bit-exact
    assert vals["N"] == lut.neg.reshape(-1).tolist()
    assert vals["X"] == layout.positions_m.reshape(-1).tolist()
    assert vals["D"] == layout.directions.reshape(-1).tolist()
    assert int(out[0].split()[1]) == 8 * (2 * 96 + 2 * 48 + 1)


MISSION_HARNESS = r"""
#include <stdio.h>
#include "glideslope_table.h"
#include "transfer_table.h"
int main(void)
{
    unsigned k;
    int i, j;
    printf("sizes %lu %lu\n", (unsigned long)sizeof gnc_gls_hp3_hp4, (unsigned long)sizeof gnc_xfer_legs);
    for (k = 0; k < gnc_gls_hp3_hp4.node_count; ++k) {
        for (i = 0; i < 3; ++i) { printf("G %.17g\n", gnc_gls_hp3_hp4.node[k].dv_mps[i]); }
    }
    for (k = 0; k < GNC_XFER_LEG_COUNT; ++k) {
        for (i = 0; i < 6; ++i) { for (j = 0; j < 6; ++j) { printf("X %.17g\n", gnc_xfer_legs[k].x_f0[i][j]); } }
        for (i = 0; i < 3; ++i) { printf("D %.17g\n", gnc_xfer_legs[k].dv1_mps[i]); }
    }
    printf("prov %s\n%s\n", gnc_gls_provenance, gnc_xfer_provenance);
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_mission_tables_compile_and_round_trip(tmp_path: Path, regenerated: dict[str, Path]) -> None:
    from ground_sim.tables import mission as M

    (tmp_path / "m.c").write_text(MISSION_HARNESS)
    exe = tmp_path / "m"
    subprocess.run(["gcc", *FLIGHT_FLAGS, "-Wno-missing-prototypes", str(tmp_path / "m.c"), str(regenerated[GLS_PATH]),
                    str(regenerated[XFER_PATH]), "-o", str(exe)], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines()
    vals: dict[str, list[float]] = {}
    for line in out[1:]:
        key, _, rest = line.partition(" ")
        if key in "GXD":
            vals.setdefault(key, []).append(float(rest))
    mission = M.default_mission()
    legs = M.transfer_legs(mission)
    assert vals["X"] == [float(x) for _, _, d in legs for x in d.x_f0.reshape(-1)]
    assert vals["D"] == [float(x) for _, _, d in legs for x in d.dv1_mps]
    _, _, plan = M.glideslope_leg(mission)
    assert vals["G"] == [float(x) for x in plan.dv_mps.reshape(-1)]
    gls_size, xfer_size = (int(x) for x in out[0].split()[1:])
    assert xfer_size == 3 * (8 + 8 * (2 + 12 + 36 + 9 + 9 + 6))
    assert gls_size >= 8 * (3 + 6 + 1 + 16 * 10 + 15 * 38)
