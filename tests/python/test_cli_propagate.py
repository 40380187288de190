"""``ground-sim propagate`` through the installed console script."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ground_sim.dynamics import er3bp, relative
from ground_sim.dynamics.constants import DU_M, TU_S, VU_MPS
from ground_sim.dynamics.nrho import nrho_9_2
from ground_sim.dynamics.primaries import MoonOrbit

EXE = str(Path(sys.executable).with_name("ground-sim"))
S0 = nrho_9_2().state0
SCALE = np.array([DU_M] * 3 + [VU_MPS] * 3)


def _csv(x: np.ndarray) -> str:
    return ",".join(repr(float(v)) for v in x)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([EXE, "propagate", *args], capture_output=True, text=True, timeout=60)


def _ok(*args: str) -> dict:
    p = _run(*args, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_nd_and_si_agree_and_match_the_library() -> None:
    nd = _ok("--model=er3bp", "--moon-ecc=0.0549", "--moon-nu0=0.3", "--units=nd", f"--state={_csv(S0)}",
             "--duration=0.4")
    si = _ok("--model", "er3bp", "--moon-ecc", "0.0549", "--moon-nu0", "0.3", "--units", "si",
             f"--state={_csv(S0 * SCALE)}", "--duration", repr(0.4 * TU_S))
    ref = er3bp.propagate(S0, 0.0, 0.4, MoonOrbit(0.0549, 0.3)).y[:, -1]
    assert np.allclose(nd["state"], ref, rtol=1e-12, atol=1e-15)
    assert np.allclose(np.array(si["state"]) / SCALE, ref, rtol=1e-9, atol=1e-12)
    assert nd["impact"] is False


def test_cr3bp_period_closes_and_conserves_jacobi() -> None:
    o = nrho_9_2()
    out = _ok("--model=cr3bp", "--units=nd", f"--state={_csv(o.state0)}", f"--duration={o.period!r}")
    yf = np.array(out["state"])
    assert np.linalg.norm(yf[:3] - o.state0[:3]) * DU_M < 1.0
    assert abs(er3bp.jacobi(yf) / er3bp.jacobi(o.state0) - 1.0) < 1e-10


def test_relative_state_output() -> None:
    rel = np.array([-100.0, 10.0, 5.0, 0.01, 0.0, -0.01])
    out = _ok("--model=er3bp", "--units=si", f"--state={_csv(S0 * SCALE)}", "--duration=21600",
              "--relative-model=enerm", f"--rel-state={_csv(rel)}")
    _, ref = relative.propagate_relative_si("enerm", 0.0, 21600.0, S0 * SCALE, rel, MoonOrbit())
    assert np.allclose(out["rel_state"], ref, rtol=1e-9, atol=1e-9)
    assert np.linalg.norm(np.array(out["rel_state"][:3]) - rel[:3]) > 1.0


def test_impact_is_reported_not_a_crash() -> None:
    s = np.array([3000e3, 0.0, 0.0, -2000.0, 0.0, 0.0])
    out = _ok("--model=cr3bp", "--units=si", f"--state={_csv(s)}", "--duration=86400")
    assert out["impact"] is True and out["t_final"] < 86400
    assert np.linalg.norm(out["state"][:3]) == pytest.approx(1737.4e3, rel=1e-9)


@pytest.mark.parametrize("args", [
    ("--model=er3bp", "--units=nd", "--state=1,2,3", "--duration=1"),
    ("--model=er3bp", "--units=nd", "--state=0.001,0,0,0,0.1,0", "--duration=1"),      # inside the Moon
    ("--model=cr3bp", "--moon-ecc=0.05", "--units=nd", f"--state={_csv(S0)}", "--duration=1"),
    ("--model=er3bp", "--units=nd", f"--state={_csv(S0)}", "--duration=1", "--relative-model=enerm"),
])
def test_bad_arguments_exit_2(args: tuple[str, ...]) -> None:
    p = _run(*args)
    assert p.returncode == 2
    assert "error" in p.stderr


def test_cli_model_list_matches_the_library() -> None:
    from ground_sim.commands.propagate import _MODELS
    assert _MODELS == relative.MODELS
