"""The report answers "did it pass", keeps every excursion of a long run, and loads whole in a real browser."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from ground_sim import report
from ground_sim.canlog import SIL_CHANNEL

GROUND_SIM = Path(sys.executable).with_name("ground-sim")
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "run"
    proc = subprocess.run([str(GROUND_SIM), "run", "--scenario", "final_approach_short", "--duration", "20",
                           "--out", str(out), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert proc.returncode in (0, 1), proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    # One final line: outcome, the criteria with their marks, delta-v, wall time, the report.
    assert last.startswith("TIMEOUT") and "\u2717" in last and "\u0394v" in last and "wall" in last, last
    assert str(out / "report" / "index.html") in last
    return out


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.headings: list[str] = []
        self._h = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "img" and a.get("src"):
            self.refs.append(str(a["src"]))
        if tag == "a" and a.get("href"):
            self.refs.append(str(a["href"]))
        self._h = tag == "h2"

    def handle_data(self, data: str) -> None:
        if self._h:
            self.headings.append(data)
            self._h = False


def test_page_opens_with_the_criteria_and_every_reference_resolves(run_dir: Path) -> None:
    page = (run_dir / "report" / "index.html").read_text(encoding="utf-8")
    refs = _Refs()
    refs.feed(page)
    assert refs.headings[:4] == ["Success criteria", "Key figures", "\u0394v delivered and commanded", "Provenance"]
    summary = json.loads((run_dir / "summary.json").read_text())
    dv = summary["delta_v"]
    assert dv["delivered_mps"] == pytest.approx(summary["delta_v_mps"], rel=1e-12)
    assert dv["delivered_mps"] <= dv["commanded_mps"]  # non-ideal valves deliver less than F t_on
    assert "FINAL" in dv["by_mode"] and f"{dv['commanded_mps']:.4f} m/s" in page
    assert "docking-port position error" in page and "\u2717" in page
    assert not re.search(r"\d\.\d{7,}", page.split("<h2>Provenance")[0]), "unrounded numbers in the tables"
    for ref in refs.refs:
        assert (run_dir / "report" / ref).resolve().exists(), ref
    assert "cycle_time.png" not in page and "not plotted, all zero" in page  # SIL: no flight clock
    for name in ("nav_position_error.png", "final_geometry_xz.png", "trajectory_xz.png"):
        assert name in page
    prov = json.loads((run_dir / "provenance.json").read_text())
    assert re.fullmatch(r"[0-9a-f]{64}", prov["flight_binary_sha256"]) and prov["packages"]["pydantic"]
    assert (run_dir / "scenario.yaml").read_text() == (REPO / "ground_sim/src/ground_sim/scenarios/"
                                                      "final_approach_short.yaml").read_text()


def test_sil_can_log_decodes_with_cantools(run_dir: Path) -> None:
    log = (run_dir / "can.log").read_text().splitlines()
    s = json.loads((run_dir / "summary.json").read_text())
    assert len(log) == s["frames"]["tx"] + s["frames"]["rx"]
    assert all(re.fullmatch(rf"\(\d+\.\d{{6}}\) {SIL_CHANNEL} [0-9A-F]{{3}}#[0-9A-F]{{16}}", line) for line in log)
    proc = subprocess.run([sys.executable, "-m", "cantools", "decode", str(REPO / "icd" / "gnc_icd.dbc")],
                          input="\n".join(log[:400]) + "\n", capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert proc.stdout.count("GNC_STATUS(") >= 1 and "Unknown frame" not in proc.stdout


def test_envelope_keeps_every_excursion() -> None:
    t = np.arange(1_000_000) * 0.5
    y = np.sin(t / 5000.0)
    y[123_457] = 40.0    # a one-sample spike
    y[876_543] = -25.0
    env = report.envelope(t, y)
    assert env is not None
    tb, lo, hi = env
    assert tb.size <= report.ENVELOPE_BINS + 1
    assert hi.max() == 40.0 and lo.min() == -25.0
    assert report.envelope(t[:1000], y[:1000]) is None  # short series are drawn as they are


def _chromium() -> str | None:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        return None
    try:
        proc = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", "about:blank"],
                              capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return exe if proc.returncode == 0 and "<html" in proc.stdout else None


def test_report_loads_in_a_headless_browser(run_dir: Path, tmp_path: Path) -> None:
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed or cannot start headless (scripts/apt-packages.txt installs it)")
    page = (run_dir / "report" / "index.html").read_text(encoding="utf-8")
    # A copy beside the report with a script that records, after load, every image the browser failed to decode.
    probe = ("<script>window.addEventListener('load',()=>{const bad=[...document.images]"
             ".filter(i=>!(i.complete&&i.naturalWidth>0)).map(i=>i.getAttribute('src'));"
             "document.body.setAttribute('data-images',String(document.images.length));"
             "document.body.setAttribute('data-broken',bad.join(' ')||'none');});</script>")
    check = run_dir / "report" / "_browser_check.html"
    check.write_text(page.replace("</body>", probe + "</body>"), encoding="utf-8")
    try:
        proc = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
                               "--virtual-time-budget=10000", "--dump-dom", check.as_uri()],
                              capture_output=True, text=True, timeout=300)
    finally:
        check.unlink()
    assert proc.returncode == 0, proc.stderr[-2000:]
    images = re.search(r'data-images="(\d+)"', proc.stdout)
    broken = re.search(r'data-broken="([^"]*)"', proc.stdout)
    assert images and broken, proc.stdout[:2000]
    assert int(images.group(1)) == page.count("<img ") > 5
    assert broken.group(1) == "none"


def test_report_reads_the_binary_telemetry_and_it_equals_the_csv(run_dir: Path) -> None:
    from ground_sim.rundir import read_column_file

    assert read_column_file(run_dir / "telemetry.npy") is not None  # the run wrote it beside the CSV
    fast = report.read_table(run_dir, "telemetry")
    slow = report.read_csv(run_dir / "telemetry.csv")
    assert fast and set(fast) <= set(slow) and {"t_s", "rho_x_m", "t_on_15_s", "nav_sig_pos_m"} <= set(fast)
    for name, col in fast.items():
        assert col.tobytes() == slow[name].tobytes(), name  # bit for bit, NaN included
