"""Monte Carlo campaigns: Dask execution, restart, reproduction of one run, statistics, bad input.

Runs are a second of final_approach_short (2 control cycles): the subject here is the campaign machinery,
not the closed loop, and the machine is small.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import beta

from ground_sim import campaign, cli
from ground_sim import dispersions as disp
from ground_sim.campaign_results import clopper_pearson

GS = [sys.executable, "-m", "ground_sim.cli"]
SEED = 7
SPEC = """scenario: final_approach_short
runs: {runs}
seed: 7
duration_s: 1.0
dispersions:
  truth.chaser.rho_m: {{normal: {{sigma: [0.3, 0.1, 0.1], truncate_sigma: 3}}}}
  vehicle.chaser.mass_kg: {{uniform: {{low: -0.05, high: 0.05}}, apply: scale}}
  vehicle.target.attitude_limit_cycle.phase: {{uniform: {{low: 0.0, high: 1.0}}, apply: set}}
"""
QUANTS = ("pos_err_m", "speed_mps", "att_err_deg", "rate_dps", "delta_v_mps", "min_range_m")


def _spec(tmp: Path, runs: int, name: str = "mc") -> Path:
    p = tmp / f"{name}.yaml"
    p.write_text(SPEC.format(runs=runs), encoding="utf-8")
    return p


def _campaign(*args: str, timeout: float = 1500) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*GS, "campaign", *args, "--no-progress"], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def twenty(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("campaign")
    out = tmp / "mc20"
    proc = _campaign(str(_spec(tmp, 20)), "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert "dashboard: http" in proc.stdout
    return out


def _summaries(out: Path, runs: int) -> list[dict]:
    return [json.loads((out / "runs" / f"{k:05d}" / "summary.json").read_text()) for k in range(runs)]


def test_twenty_runs_on_a_local_cluster_aggregate_matches_summaries(twenty: Path) -> None:
    c = json.loads((twenty / "campaign.json").read_text())
    sums = _summaries(twenty, 20)
    assert (c["runs"], c["complete"]) == (20, 20)
    # Recomputed here from the run directories alone.
    outcomes = Counter(s["outcome"] for s in sums)
    berthed = outcomes.get("berthed", 0)
    assert c["outcomes"] == dict(outcomes)
    assert c["berthed"] == berthed and c["success_rate"] == berthed / 20
    lo = 0.0 if berthed == 0 else beta.ppf(0.025, berthed, 21 - berthed)
    hi = 1.0 if berthed == 20 else beta.ppf(0.975, berthed + 1, 20 - berthed)
    assert c["success_ci95"] == pytest.approx([lo, hi], abs=1e-12)
    for q in QUANTS:
        xs = np.array([s["final"][q] if q in s["final"] else s[q] for s in sums])
        want = [float(np.percentile(xs, p, method="inverted_cdf")) for p in (50, 90, 99, 100)]
        assert list(c["percentiles"][q].values()) == want, q
    # Every run is distinct (its own draws and seed), and the table holds what the summaries say.
    assert len({s["telemetry_sha256"] for s in sums}) == 20
    table = pq.read_table(twenty / "results.parquet").to_pylist()
    assert [r["run"] for r in table] == list(range(20))
    for r, s in zip(table, sums):
        assert r["telemetry_sha256"] == s["telemetry_sha256"] and r["outcome"] == s["outcome"]
        drawn = json.loads((twenty / "runs" / f"{r['run']:05d}" / "inputs" / "dispersion.json").read_text())
        assert r["truth.chaser.rho_m[1]"] == drawn["draws"]["truth.chaser.rho_m"][1]
        assert r["sim_seed"] == s["seed"] == drawn["sim_seed"]
    assert (twenty / "results.csv").read_text().count("\n") == 21
    page = (twenty / "report" / "index.html").read_text()
    assert "ground-sim run --scenario" in page and "--dispersion-index" in page
    assert c["throughput"]["runs_executed"] == 20 and c["throughput"]["cycles_per_s"] > 0


def test_rerun_skips_every_complete_run_and_gives_the_same_aggregate(twenty: Path) -> None:
    before = (twenty / "campaign.json").read_bytes()
    stamps = [(twenty / "runs" / f"{k:05d}" / "summary.json").stat().st_mtime_ns for k in range(20)]
    proc = _campaign(str(twenty.parent / "mc.yaml"), "--out", str(twenty), "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "0 to run, 20 already complete" in proc.stdout
    assert (twenty / "campaign.json").read_bytes() == before
    assert stamps == [(twenty / "runs" / f"{k:05d}" / "summary.json").stat().st_mtime_ns for k in range(20)]


def test_one_run_alone_gives_its_campaign_hash(twenty: Path, tmp_path: Path) -> None:
    k = 13
    want = _summaries(twenty, 20)[k]["telemetry_sha256"]
    proc = subprocess.run([*GS, "run", "--scenario", str(twenty / "scenario.yaml"), "--seed", str(SEED),
                           "--dispersion-index", str(k), "--mode", "sil", "--out", str(tmp_path / "alone"),
                           "--no-progress", "--no-report"], capture_output=True, text=True, timeout=600)
    assert proc.returncode in (0, 1), proc.stderr
    alone = json.loads((tmp_path / "alone" / "summary.json").read_text())
    assert alone["telemetry_sha256"] == want
    # The dispersed inputs are an ordinary scenario file: run as such, without any draws, the same bytes.
    proc = subprocess.run([*GS, "run", "--scenario", str(tmp_path / "alone" / "inputs" / "scenario.yaml"),
                           "--mode", "sil", "--out", str(tmp_path / "plain"), "--no-progress", "--no-report"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode in (0, 1), proc.stderr
    assert json.loads((tmp_path / "plain" / "summary.json").read_text())["telemetry_sha256"] == want


def test_draws_come_from_the_spawned_stream_of_the_run() -> None:
    d = disp.parse({"truth.chaser.rho_m": {"normal": {"sigma": 1.0}}})
    src = disp.read_source("final_approach_short")
    _, _, rd = disp.draw_run(d, src.doc, src.vehicle_doc, SEED, 5)
    child = np.random.SeedSequence(SEED).spawn(20)[5]
    assert rd.sim_seed == int(np.random.default_rng(child).integers(0, disp.SEED_MAX))
    _, _, again = disp.draw_run(d, src.doc, src.vehicle_doc, SEED, 5)
    _, _, other = disp.draw_run(d, src.doc, src.vehicle_doc, SEED, 6)
    assert again == rd and other.draws != rd.draws
    # Truncation holds and a second entry leaves the first one's draws unchanged.
    t = disp.parse({"truth.chaser.rho_m": {"normal": {"sigma": 1.0, "truncate_sigma": 0.5}},
                    "truth.moon.nu0_rad": {"uniform": {"low": 0.0, "high": 1.0}, "apply": "set"}})
    both = [disp.draw_run(t, src.doc, src.vehicle_doc, SEED, k)[2] for k in range(200)]
    assert max(abs(x) for b in both for x in b.draws["truth.chaser.rho_m"]) <= 0.5
    one = disp.parse({"truth.chaser.rho_m": {"normal": {"sigma": 1.0, "truncate_sigma": 0.5}}})
    assert disp.draw_run(one, src.doc, src.vehicle_doc, SEED, 3)[2].draws["truth.chaser.rho_m"] == \
        both[3].draws["truth.chaser.rho_m"]


def test_clopper_pearson_matches_the_published_values() -> None:
    assert clopper_pearson(1000, 1000)[0] == pytest.approx(0.9963, abs=5e-5)
    assert clopper_pearson(990, 1000)[0] == pytest.approx(0.9817, abs=5e-5)
    lo, hi = clopper_pearson(0, 20)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 20))
    assert math.isnan(clopper_pearson(0, 0)[0])


@pytest.mark.parametrize("dispersions, runs, needle", [
    ("{truth.chaser.rho_mm: {normal: {sigma: 1}}}", 3, "dispersions.truth.chaser.rho_mm: no such field"),
    ("{truth.chaser.rho_m: {normal: {sigma: 1}, aply: add}}", 3, "dispersions.truth.chaser.rho_m.aply: unknown"),
    ("{truth.chaser.rho_m: {normal: {sigma: -0.1}}}", 3, "normal.sigma: sigma must be >= 0"),
    ("{truth.moon.nu0_rad: {uniform: {low: 1.0, high: 0.5}}}", 3, "bounds out of order"),
    ("{}", 0, "campaign.runs:"),
])
def test_bad_input_is_one_line_exit_2_nothing_started(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      dispersions: str, runs: int, needle: str) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(f"scenario: final_approach_short\nruns: {runs}\nseed: 1\ndispersions: {dispersions}\n")
    out = tmp_path / "out"
    assert cli.main(["campaign", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_unreachable_scheduler_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    t0 = time.monotonic()
    status = cli.main(["campaign", str(_spec(tmp_path, 2)), "--out", str(out),
                       "--scheduler", f"tcp://127.0.0.1:{_free_port()}"])
    assert status == 2 and time.monotonic() - t0 < 60
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler: cannot reach tcp://127.0.0.1:" in err, err
    assert not out.exists()


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A real Dask cluster: `dask scheduler` and two `dask worker` processes on 127.0.0.1 over TCP."""
    dask = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    log = open(tmp_path / "cluster.log", "wb")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=log, stderr=log, start_new_session=True)]
    try:
        for name in ("w1", "w2"):
            procs.append(subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--no-nanny", "--name", name,
                                           "--no-dashboard", "--host", "127.0.0.1"],
                                          stdout=log, stderr=log, start_new_session=True))
        from distributed import Client
        with Client(addr, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
        yield addr, procs
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
        log.close()


def test_external_cluster_survives_a_killed_worker(tmp_path: Path, cluster: tuple[str, list]) -> None:
    addr, procs = cluster
    runs = 8
    out = tmp_path / "ext"
    run = subprocess.Popen([*GS, "campaign", str(_spec(tmp_path, runs)), "--out", str(out), "--scheduler", addr,
                            "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # Kill worker w1 (and with it the run it executes) once runs are under way and not all complete:
        # both workers busy, or one busy after a first run is done (a run is ~1.5 s, mostly its process's
        # start-up; under load one worker may take every run, so waiting for both alone could outlast them).
        scratch = out / "runs" / ".scratch"
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            busy = len(list(scratch.iterdir())) if scratch.exists() else 0
            done_at_kill = len(list((out / "runs").glob("0*/summary.json")))
            if busy >= 2 or (busy >= 1 and done_at_kill >= 1) or done_at_kill >= runs:
                break
            time.sleep(0.05)
        assert done_at_kill < runs
        os.killpg(procs[1].pid, signal.SIGKILL)
        stdout, stderr = run.communicate(timeout=1500)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 0, stderr
    c = json.loads((out / "campaign.json").read_text())
    assert c["complete"] == runs and sum(c["outcomes"].values()) == runs
    assert all((out / "runs" / f"{k:05d}" / "summary.json").exists() for k in range(runs))
    assert not list((out / "runs").glob("*.partial"))
