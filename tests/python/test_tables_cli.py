"""The ``ground-sim tables`` command-line contract, run as a real subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

GROUND_SIM = [str(Path(sys.executable).parent / "ground-sim")]
N_PRISMA = "1.0754716151220685e-3"


def run(*args: str) -> tuple[int, str, str]:
    proc = subprocess.run(GROUND_SIM + ["tables", "glideslope", *args], capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


BASE = ("--approach", "vbar", "--model", "hcw", "--mean-motion", N_PRISMA, "--T", "538.68", "--N", "2",
        "--json")


def test_lp_plan_in_both_option_forms() -> None:
    rc1, out1, _ = run(*BASE, "--law", "lp", "--rho0", "-500,-20", "--rhof", "-100,-20", "--v0", "0,0",
                       "--vf", "0,0", "--delta", "20,15")
    rc2, out2, _ = run(*BASE, "--law=lp", "--rho0=-500,-20", "--rhof=-100,-20", "--v0=0,0", "--vf=0,0",
                       "--delta=20,15")
    assert rc1 == rc2 == 0
    a, b = json.loads(out1), json.loads(out2)
    assert a == b
    assert a["status"] == "optimal"
    assert a["cost_mps"] == pytest.approx(2.32, rel=0.01)
    assert len(a["dv_mps"]) == 3 and all(len(v) == 2 for v in a["dv_mps"])
    assert a["cost_mps"] == pytest.approx(sum(abs(x) + abs(z) for x, z in a["dv_mps"]), rel=1e-12)
    assert len(a["excursion_m"]) == 2 and max(a["excursion_m"]) <= 20.0 + 1e-6
    assert a["rho_m"][0] == [-500.0, -20.0] and a["rho_m"][-1] == [-100.0, -20.0]


def test_hablani_takes_T_from_the_profile() -> None:
    rc, out, _ = run("--law", "hablani", "--approach", "vbar", "--mean-motion", N_PRISMA, "--N", "10",
                     "--rho0", "-500,-20", "--rhof", "-100,-20", "--lambda-dot0", "-5", "--lambda-dot-f=-0.006",
                     "--json")
    assert rc == 0
    plan = json.loads(out)
    assert plan["cost_mps"] == pytest.approx(8.16, rel=0.005)
    assert plan["times_s"][-1] == pytest.approx(538.68, abs=0.01)


def test_infeasible_exits_3_with_json_and_relax_recovers() -> None:
    args = (*BASE, "--rho0=-500,-20", "--rhof=-100,-20", "--delta", "0.5,0.5")
    rc, out, _ = run(*args)
    assert rc == 3 and json.loads(out)["status"] == "infeasible"
    rc, out, _ = run(*args, "--relax")
    plan = json.loads(out)
    assert rc == 0 and plan["status"] == "optimal" and min(plan["delta_m"]) > 0.5


@pytest.mark.parametrize("bad", [
    ("--rho0=-500,-20", "--rhof=-100,-10", "--delta=1,1"),        # not a V-bar line
    ("--rho0=-500,-20", "--rhof=-100,-20", "--delta=1"),          # wrong number of bounds
    ("--rho0=-500", "--rhof=-100,-20", "--delta=1,1"),            # wrong vector length
    ("--rho0=-500,-20", "--rhof=-100,-20", "--delta=1,1", "--N=0"),
    ("--rho0=-500,-20", "--rhof=-100,-20", "--delta=1,1", "--approach=diagonal"),
    ("--rho0=-500,-20", "--rhof=-100,-20"),                       # LP without bounds
])
def test_bad_arguments_exit_2(bad: tuple[str, ...]) -> None:
    rc, out, err = run(*BASE, *bad)
    assert rc == 2, (out, err)
    assert err.strip()
