"""The scenario's thrusters reach the flight's configuration (gnc_node_config_set_thrusters).

SIL passes the model to the shared library at init and reads back what the node runs with; HIL passes
``gnc_flight --thrusters``. The node's allocation minimum on-time is the configured valves' own.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ground_sim.flight_process import flight_args
from ground_sim.link import THRUSTER_MODELS, SilLink
from ground_sim.tables.generate import repo_root
from ground_sim.vehicle.config import load_vehicle
from ground_sim.vehicle.thrusters import ideal_valves

ROOT = repo_root(Path(__file__).parent)
LIB = ROOT / "build" / "host" / "lib" / "libgnc_sil.so"


@pytest.fixture(scope="module")
def lib() -> Path:
    assert LIB.exists(), "build the host flight first (make flight)"
    return LIB


# Each SIL node holds its solver in the process's static arena (a few nodes per process, gnc/node.h):
# the nodes are made in a child process of their own.
PROBE = """
import json, sys
from pathlib import Path
from ground_sim.link import SilLink
lib = Path(sys.argv[1])
real = SilLink(lib)
ideal = SilLink(lib, "init", 1.0, "ideal")
first = (ideal.thrusters, ideal.min_on_s, ideal.period_s)
ideal.restart()
print(json.dumps({"real": [real.thrusters, real.min_on_s], "ideal": list(first), "restarted": ideal.thrusters}))
"""


def test_sil_node_runs_with_the_model_it_was_given(lib: Path) -> None:
    th = load_vehicle().thrusters
    r = subprocess.run([sys.executable, "-c", PROBE, str(lib)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["real"] == ["nonideal", th.min_on_time_s] and th.min_on_time_s == 0.010  # the default
    # ideal, at another period too: the node's allocation minimum is the ideal valves' own
    assert got["ideal"] == ["ideal", ideal_valves(th).min_on_time_s, 1.0] and got["ideal"][1] == 0.0
    assert got["restarted"] == "ideal"  # a flight restart keeps the configuration


def test_an_unknown_model_is_refused_before_the_library(lib: Path) -> None:
    with pytest.raises(ValueError, match="thrusters"):
        SilLink(lib, "init", 0.5, "perfect")
    assert THRUSTER_MODELS == {"nonideal": 0, "ideal": 1}   # gnc_thrusters_t (gnc/alloc.h)


def test_hil_flight_gets_the_model_on_its_command_line() -> None:
    args = flight_args(Path("gnc_flight"), "vcan0", realtime=False, period_s=0.5, start_mode="init",
                       thrusters="ideal")
    assert args[args.index("--thrusters") + 1] == "ideal"
    default = flight_args(Path("gnc_flight"), "vcan0", realtime=False, period_s=0.5, start_mode="init")
    assert default[default.index("--thrusters") + 1] == "nonideal"
