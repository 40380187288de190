"""Where a run came from: the commit, the flight binary, the inputs and the package versions.

``record_inputs`` writes into the run directory, when the run starts: ``provenance.json`` (git commit
and dirty flag, SHA-256 of the flight binary or SIL library, Python and package versions, the command
line) and a copy of the scenario and vehicle files as they were read (``scenario.yaml``,
``vehicle.yaml``; ``scenario.effective.yaml`` too when options such as ``--duration`` changed it).
"""

from __future__ import annotations

import hashlib
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import yaml

from ground_sim.icd import repo_root
from ground_sim.rundir import RunDir
from ground_sim.scenario import Scenario
from ground_sim.validate import load_yaml

PACKAGES = ("ground-sim", "numpy", "scipy", "cantools", "python-can", "PyYAML", "matplotlib", "pydantic", "tqdm")


def sha256_of(path: Path) -> str | None:
    try:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        return h.hexdigest()
    except OSError:
        return None


def _git(*args: str) -> str | None:
    try:
        proc = subprocess.run(["git", "-C", str(repo_root()), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def collect(binary: Path) -> dict[str, Any]:
    status = _git("status", "--porcelain", "--untracked-files=no")
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty": None if status is None else bool(status),
        "flight_binary": str(binary),
        "flight_binary_sha256": sha256_of(binary),
        "python": platform.python_version(),
        "packages": versions,
        "platform": platform.platform(),
        "command": sys.argv,
    }


def record_inputs(rd: RunDir, sc: Scenario, binary: Path) -> None:
    rd.write_json("provenance.json", collect(binary))
    text = sc.source.read_text(encoding="utf-8")
    rd.write_text("scenario.yaml", text)
    if load_yaml(text) != sc.raw:
        rd.write_text("scenario.effective.yaml", "# the scenario as run, after command-line overrides\n"
                      + yaml.safe_dump(sc.raw, sort_keys=False))
    rd.write_text("vehicle.yaml", sc.vehicle_path().read_text(encoding="utf-8"))
