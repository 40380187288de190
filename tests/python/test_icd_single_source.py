"""The ICD is the one source of the values that travel: a DBC edit the flight C does not follow fails the build.

Each case copies the DBC, edits its value tables, regenerates the C codec with cantools and the choice
counts with the tables generator, and compiles the flight's check unit (flight_sw/src/io/icd_checks.c)
against what was generated, with the flight's warning flags.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ground_sim.tables.generate import generate_icd_choices
from ground_sim.tables.icd_choices import CHOICES_PATH

REPO = Path(__file__).resolve().parents[2]
DBC = REPO / "icd" / "gnc_icd.dbc"
CHECKS = REPO / "flight_sw" / "src" / "io" / "icd_checks.c"
CANTOOLS = Path(sys.executable).with_name("cantools")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow", "-Wstrict-prototypes",
         "-Wmissing-prototypes", "-fsyntax-only", f"-I{REPO / 'flight_sw' / 'include'}",
         f"-I{REPO / 'flight_sw' / 'src'}", f"-I{REPO / 'flight_sw' / 'src' / 'tables'}",
         "-I/usr/include/suitesparse"]  # riccati.h includes klu.h (host KLU_CFLAGS, flight_sw/flight.mk)

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


def edit_value_table(text: str, frame_id: int, signal: str, old: str, new: str) -> str:
    """Replace ``old`` by ``new`` inside the ``VAL_ <frame_id> <signal>`` line (which must contain it)."""
    pattern = re.compile(rf"^VAL_ {frame_id} {signal} .*;$", re.MULTILINE)
    line = pattern.search(text)
    assert line is not None and old in line.group(0), f"VAL_ {frame_id} {signal}: no {old!r}"
    return text[:line.start()] + line.group(0).replace(old, new) + text[line.end():]


def build_checks(tmp: Path, dbc_text: str) -> subprocess.CompletedProcess[str]:
    """Regenerate codec and choice counts from ``dbc_text`` into tmp/c and compile the checks against them."""
    dbc = tmp / "gnc_icd.dbc"  # same stem as the real ICD: cantools names its macros after it
    dbc.write_text(dbc_text)
    out = tmp / "c"
    out.mkdir()
    subprocess.run([str(CANTOOLS), "generate_c_source", "--use-round", str(dbc), "-o", str(out)], check=True,
                   capture_output=True, text=True)
    (out / Path(CHOICES_PATH).name).write_text(generate_icd_choices(str(dbc))[CHOICES_PATH])
    return subprocess.run(["gcc", *FLAGS, f"-I{out}", str(CHECKS)], capture_output=True, text=True)


def test_the_checks_pass_on_the_icd_as_it_is(tmp_path: Path) -> None:
    # The control: the unchanged DBC through the same pipeline compiles cleanly, so the failures
    # below come from the edits, not from the regeneration.
    res = build_checks(tmp_path, DBC.read_text())
    assert res.returncode == 0, res.stderr


def test_changed_mode_value_and_added_reason_fail_the_build_naming_both(tmp_path: Path) -> None:
    text = edit_value_table(DBC.read_text(), 512, "mode", '5 "SAFE"', '9 "SAFE"')
    text = edit_value_table(text, 512, "reason", '5 "BAD_INPUT"', '5 "BAD_INPUT" 6 "THRUSTER_FAULT"')
    res = build_checks(tmp_path, text)
    assert res.returncode != 0
    assert "gnc_static_assert_mode_SAFE_differs_from_the_ICD" in res.stderr, res.stderr
    assert "gnc_static_assert_reason_count_differs_from_the_ICD" in res.stderr, res.stderr
    # Nothing else is reported: the message names exactly the two mismatches.
    named = set(re.findall(r"gnc_static_assert_(\w+)", res.stderr))
    assert named == {"mode_SAFE_differs_from_the_ICD", "reason_count_differs_from_the_ICD"}, named


def test_a_renamed_choice_fails_naming_the_missing_macro(tmp_path: Path) -> None:
    text = edit_value_table(DBC.read_text(), 263, "command", '3 "ABORT"', '3 "ABANDON"')
    res = build_checks(tmp_path, text)
    assert res.returncode != 0
    assert "GNC_ICD_GND_CMD_COMMAND_ABORT_CHOICE" in res.stderr and "undeclared" in res.stderr, res.stderr


def test_an_added_solver_status_fails_though_riccati_h_has_no_count(tmp_path: Path) -> None:
    text = edit_value_table(DBC.read_text(), 512, "solver", '5 "INVALID_INPUT"', '5 "INVALID_INPUT" 6 "TIMEOUT"')
    res = build_checks(tmp_path, text)
    assert res.returncode != 0
    assert "gnc_static_assert_solver_count_differs_from_the_ICD" in res.stderr, res.stderr
