"""The vehicle file is the one source of the flight's physical constants (flight_sw/src/tables/vehicle_params.h).

A different mass in the vehicle file reaches the flight's mission configuration through generation; a hand
edit of the generated header fails the drift check of ``ground-sim tables generate --check``.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from ground_sim.tables import cgen
from ground_sim.tables.generate import generate_all, repo_root
from ground_sim.tables.vehicle_params import VEHICLE_PATH, vehicle_params_header
from ground_sim.vehicle.config import DEFAULT_VEHICLE, load_vehicle

ROOT = repo_root(Path(__file__).parent)
CORE_LIB = ROOT / "build" / "host" / "lib" / "libgnc_core.a"
GROUND_SIM = Path(sys.executable).with_name("ground-sim")
KLU = ["-lklu", "-lamd", "-lcolamd", "-lbtf", "-lsuitesparseconfig", "-lm"]

HARNESS = r"""
#include <stdio.h>
#include "gnc/mission.h"
int main(void)
{
    static gnc_mission_config_t cfg;
    gnc_mission_config_default(&cfg);
    printf("%.17g\n", cfg.mass_kg);
    return 0;
}
"""


def packaged_vehicle_text() -> str:
    return resources.files("ground_sim").joinpath("vehicles", DEFAULT_VEHICLE).read_text()


def flight_mass(tmp: Path, header_text: str) -> float:
    """gnc_mission_config_default().mass_kg with mission.c compiled against ``header_text``."""
    inc = tmp / "inc"
    inc.mkdir()
    (inc / "vehicle_params.h").write_text(header_text)
    (tmp / "h.c").write_text(HARNESS)
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-O2", "-ffp-contract=off",
             f"-I{inc}", f"-I{ROOT}/flight_sw/include", f"-I{ROOT}/flight_sw/src", f"-I{ROOT}/flight_sw/src/tables",
             f"-I{ROOT}/icd/c", "-I/usr/include/suitesparse"]
    exe = tmp / "h"
    # mission.c from source against the given header; everything else from the flight library.
    subprocess.run(["gcc", *flags, str(tmp / "h.c"), str(ROOT / "flight_sw/src/mission/mission.c"), str(CORE_LIB),
                    *KLU, "-o", str(exe)], check=True, capture_output=True, text=True)
    return float(subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_the_vehicle_mass_reaches_the_flight_through_generation(tmp_path: Path) -> None:
    assert CORE_LIB.exists(), "build the host flight library first (make)"
    text = packaged_vehicle_text()
    assert re.search(r"^  mass_kg: 1000\.0 ", text, re.MULTILINE)
    heavier = tmp_path / "heavier.yaml"
    heavier.write_text(re.sub(r"^  mass_kg: 1000\.0 ", "  mass_kg: 1234.5 ", text, count=1, flags=re.MULTILINE))
    assert load_vehicle(heavier).mass_kg == 1234.5
    header = vehicle_params_header(heavier)
    assert "#define GNC_VEHICLE_MASS_KG 1234.5\n" in header
    assert "heavier.yaml" in header  # the provenance names the source...
    assert hashlib.sha256(heavier.read_bytes()).hexdigest() in header  # ...and its sha256
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    assert flight_mass(tmp_path / "a", header) == 1234.5
    # The control: the committed header gives the vehicle file's own mass.
    assert flight_mass(tmp_path / "b", (ROOT / VEHICLE_PATH).read_text()) == load_vehicle().mass_kg == 1000.0


def test_the_ideal_valves_reach_the_header_from_the_simulator_model() -> None:
    # One source: the ideal model the simulator flies (ideal_valves), not a number typed again.
    from ground_sim.vehicle.thrusters import ideal_valves
    text = (ROOT / VEHICLE_PATH).read_text()
    th = load_vehicle().thrusters
    iv = ideal_valves(th)
    for name, value in (("THRUSTER_MIN_ON_S", th.min_on_time_s), ("THRUSTER_EFF_C1", th.c1),
                        ("THRUSTER_IDEAL_MIN_ON_S", iv.min_on_time_s), ("THRUSTER_IDEAL_EFF_C1", iv.c1),
                        ("THRUSTER_IDEAL_EFF_C2", iv.c2)):
        m = re.search(rf"^#define GNC_VEHICLE_{name} (\S+)$", text, re.MULTILINE)
        assert m is not None, name
        assert float(m.group(1)) == value, name
    assert iv.min_on_time_s == 0.0 < th.min_on_time_s and iv.c1 == 0.0 < th.c1


def test_a_hand_edit_of_the_generated_header_fails_the_drift_check(tmp_path: Path) -> None:
    for rel in generate_all():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, tmp_path / rel)
    edited = tmp_path / VEHICLE_PATH
    text = edited.read_text()
    assert "#define GNC_VEHICLE_MASS_KG 1000.0\n" in text
    edited.write_text(text.replace("#define GNC_VEHICLE_MASS_KG 1000.0\n", "#define GNC_VEHICLE_MASS_KG 1100.0\n"))
    res = subprocess.run([str(GROUND_SIM), "tables", "generate", "--check", "--root", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 1, (res.stdout, res.stderr)
    assert "vehicle_params.h" in res.stderr and "drifted" in res.stderr
    assert "thruster_lut.c" not in res.stderr  # only the edited file is reported
    # The edit also breaks the header's own provenance digest.
    sha = re.search(r"sha256=([0-9a-f]{64})\"", edited.read_text())
    assert sha is not None and cgen.digest(cgen.split_header_data(edited.read_text())) != sha.group(1)
