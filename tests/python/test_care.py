"""The `care` host tool (flight Newton–Kleinman solver) against scipy.linalg.solve_continuous_are."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.linalg as sl

ROOT = Path(__file__).resolve().parents[2]
CARE = ROOT / "build" / "host" / "bin" / "care"
sys.path.insert(0, str(ROOT / "tests" / "c" / "data"))
import gen_carex  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def care_binary() -> None:
    subprocess.run(["make", "-s", "build/host/bin/care"], cwd=ROOT, check=True)


def run_care(problem: dict[str, Any] | str, tmp_path: Path, *args: str) -> tuple[int, dict[str, Any] | None, str]:
    f = tmp_path / "problem.json"
    f.write_text(problem if isinstance(problem, str) else json.dumps(problem))
    p = subprocess.run([str(CARE), "--json", str(f), *args], capture_output=True, text=True, timeout=120)
    out = json.loads(p.stdout) if p.stdout.strip() else None
    return p.returncode, out, p.stderr


def as_problem(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> dict[str, Any]:
    return {"A": a.tolist(), "B": b.tolist(), "Q": q.tolist(), "R": r.tolist()}


def rel_residual(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> float:
    xg = x @ b @ np.linalg.solve(r, b.T) @ x
    res = a.T @ x + x @ a - xg + q
    return float(np.linalg.norm(res) / (np.linalg.norm(q) + 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(xg)))


def check_against_scipy(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, tmp_path: Path,
                        *args: str) -> dict[str, Any]:
    rc, out, err = run_care(as_problem(a, b, q, r), tmp_path, *args)
    assert rc == 0, err
    assert out is not None and out["status"] == "converged"
    x = np.array(out["X"])
    xs = sl.solve_continuous_are(a, b, q, r)
    assert np.linalg.norm(x - xs) / np.linalg.norm(xs) < 1e-8
    assert rel_residual(a, b, q, r, x) < 1e-10
    # Stabilising: every closed-loop eigenvalue in the open left half-plane.
    k = np.array(out["K"])
    assert np.allclose(k, np.linalg.solve(r, b.T @ x), rtol=1e-10, atol=1e-12 * np.abs(k).max())
    assert np.linalg.eigvals(a - b @ k).real.max() < 0.0
    return out


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("backend", ["klu", "dense"])
def test_random_problems_match_scipy(seed: int, backend: str, tmp_path: Path) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 17))
    m = int(rng.integers(1, n + 1))
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((n, n))
    q = c.T @ c / n + 1e-3 * np.eye(n)
    s = rng.standard_normal((m, m))
    r = s @ s.T + 0.5 * np.eye(m)
    check_against_scipy(a, b, q, r, tmp_path, "--backend", backend)


def test_double_integrator_and_unstable_chain(tmp_path: Path) -> None:
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    out = check_against_scipy(a, b, np.eye(2), np.eye(1), tmp_path)
    assert np.allclose(out["X"], [[3**0.5, 1.0], [1.0, 3**0.5]], rtol=1e-12)
    # Unstable 6-state chain (poles up to +1), sparse A: needs the stabilising start.
    n = 6
    a = np.diag(np.linspace(0.1, 1.0, n)) + np.diag(np.ones(n - 1), 1)
    b = np.zeros((n, 1))
    b[-1, 0] = 1.0
    check_against_scipy(a, b, np.eye(n), np.eye(1), tmp_path)


def sdre_problem() -> dict[str, Any]:
    p = subprocess.run([str(CARE), "--sdre-problem"], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)


@pytest.mark.parametrize("backend", ["klu", "dense"])
def test_sdre_12_state_matches_scipy(backend: str, tmp_path: Path) -> None:
    p = sdre_problem()
    a, b, q, r = (np.array(p[k]) for k in ("A", "B", "Q", "R"))
    assert a.shape == (12, 12) and b.shape == (12, 6)
    # ER3BP relative motion near L2 is unstable: the open loop has a right-half-plane pole.
    assert np.linalg.eigvals(a).real.max() > 0.0
    out = check_against_scipy(a, b, q, r, tmp_path, "--backend", backend)
    # Warm start from the answer converges at once.
    warm = dict(p, X0=out["X"])
    rc, w, _ = run_care(warm, tmp_path, "--backend", backend)
    assert rc == 0 and w is not None and w["status"] == "converged" and w["warm"] is True
    assert w["iterations"] <= 1


def test_repeat_reports_cold_and_warm_times(tmp_path: Path) -> None:
    rc, out, err = run_care(sdre_problem(), tmp_path, "--repeat", "20")
    assert rc == 0, err
    assert out is not None
    assert out["repeat_failures"] == 0
    assert 0.0 < out["solve_us_warm"] and 0.0 < out["solve_us_cold"]
    # Cold: the sign-function start is already exact here (0 Newton steps); warm is still cheaper.
    assert out["solve_us_warm_median"] < out["solve_us_cold_median"]


def test_unstabilisable_pair_is_reported(tmp_path: Path) -> None:
    # The +1 mode is not reached by B: no stabilising solution exists; scipy's answer is not one.
    a = np.array([[1.0, 0.0], [0.0, -1.0]])
    b = np.array([[0.0], [1.0]])
    rc, out, _ = run_care(as_problem(a, b, np.eye(2), np.eye(1)), tmp_path)
    assert rc == 1
    assert out is not None and out["status"] == "not_stabilisable" and out["X"] is None
    # Same with a warm start: never claims convergence.
    rc, out, _ = run_care(dict(as_problem(a, b, np.eye(2), np.eye(1)), X0=[[1.0, 0.0], [0.0, 1.0]]), tmp_path)
    assert rc == 1 and out is not None and out["status"] != "converged"


@pytest.mark.parametrize("text, needle", [
    ("{\"A\": [[1, 2], [3]]", "malformed"),
    ("{\"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[NaN]]}", "malformed"),
    ("{\"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[1e999]]}", "out of range"),
    ("{\"A\": [[0, 1]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[1]]}", "\"A\""),
    ("{\"A\": [[0]], \"B\": [[1, 2]], \"Q\": [[1]], \"R\": [[1]]}", "\"R\""),
    ("{\"A\": [[0]], \"B\": [[1]], \"Q\": [[1, 0], [0, 1]], \"R\": [[1]]}", "\"Q\""),
    ("{\"A\": [[0]], \"B\": [[1]], \"Q\": [[1]]}", "missing field \"R\""),
    ("{\"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[-1]]}", "rejected"),
    ("[1, 2]", "malformed"),
])
def test_bad_input_exits_2(text: str, needle: str, tmp_path: Path) -> None:
    rc, _, err = run_care(text, tmp_path)
    assert rc == 2
    assert needle in err


def test_size_above_compiled_bound_is_reported_as_such(tmp_path: Path) -> None:
    n = 30
    problem = as_problem(np.eye(n), np.ones((n, 1)), np.eye(n), np.eye(1))
    rc, out, err = run_care(problem, tmp_path)
    assert rc == 2 and out is None
    assert "n = 30 exceeds the compiled bound 16" in err
    assert "malformed" not in err


def test_carex_header_matches_its_generator() -> None:
    # The committed C header is exactly what gen_carex.py writes from the published definitions.
    # Data to 1e-12 (some inputs are products of published factors); the non-published reference X, kappa
    # and the residual come out of LAPACK, whose kernels OpenBLAS picks by CPU model, so on another machine they differ within the
    # example's own conditioning: X to max(1e-8, 10 kappa eps) of max|X| (the bound the solver tests use,
    # with margin), kappa to 1e-3, the residual (a diagnostic) to its order of magnitude.
    committed = _carex_arrays((ROOT / "tests" / "c" / "data" / "carex_examples.h").read_text())
    fresh = _carex_arrays(gen_carex.header())
    assert committed.keys() == fresh.keys() and committed["rows"][0] == fresh["rows"][0]
    kappas = {k: row[-2] for k, row in enumerate(fresh["rows"][1])}
    for name, vals in fresh.items():
        if name == "rows":
            continue
        old = committed[name]
        assert len(old) == len(vals), name
        k = int(name.split("_")[1])
        if name.endswith("_x") and not fresh["rows"][1][k][0]:
            bound = max(1e-8, 10.0 * kappas[k] * np.finfo(float).eps) * max(1.0, max(abs(v) for v in vals))
            assert max(abs(u - v) for u, v in zip(old, vals)) <= bound, name
        else:   # the data: published, or computed from published factors (a few of them through BLAS)
            bound = 1e-12 * max(1.0, max(abs(v) for v in vals))
            assert max(abs(u - v) for u, v in zip(old, vals)) <= bound, name
    for (exact, kap, res), (exact0, kap0, res0) in zip(fresh["rows"][1], committed["rows"][1]):
        assert exact == exact0 and (kap == kap0 or abs(kap - kap0) <= 1e-3 * abs(kap0))
        assert abs(res - res0) <= max(1e-12, 0.5 * max(res, res0))     # the same order of magnitude


def _carex_arrays(text: str) -> dict[str, Any]:
    """The header's arrays by name (values) and its table rows: (names and notes, [(ref_exact, kappa,
    residual)])."""
    import re
    out: dict[str, Any] = {}
    for m in re.finditer(r"static const double (carex_\d+_[abqrx])\[\d+\] = \{([^}]*)\};", text):
        out[m.group(1)] = [_c_value(t) for t in m.group(2).replace("\n", " ").split(",") if t.strip()]
    rows = re.findall(r'\{"([^"]*)", "([^"]*)", (\d+)U, (\d+)U, [^}]*?, (\d), (\d), ([^,]+), ([^,}]+)\},', text)
    out["rows"] = ([r[:4] + (r[5],) for r in rows], [(int(r[4]), _c_value(r[6]), _c_value(r[7])) for r in rows])
    return out


def _c_value(tok: str) -> float:
    tok = tok.strip()
    return math.inf if tok == "INFINITY" else float.fromhex(tok)


@pytest.mark.parametrize("example", [e for e in gen_carex.examples() if e.solvable], ids=lambda e: e.name)
def test_carex_through_the_tool(example: gen_carex.Example, tmp_path: Path) -> None:
    rc, out, err = run_care(as_problem(example.a, example.b, example.q, example.r), tmp_path)
    assert rc == 0, err
    assert out is not None and out["status"] == "converged"
    x = np.array(out["X"])
    xr, _ = gen_carex.reference(example)
    bound = max(1e-8, gen_carex.kappa(example, xr) * np.finfo(float).eps)
    assert np.linalg.norm(x - xr) / np.linalg.norm(xr) <= bound
    assert out["residual"] <= 1e-12
    # The certified bound holds: every closed-loop eigenvalue at or left of it.
    acl = example.a - gen_carex.g_of(example) @ x
    assert out["cl_abscissa_bound"] < 0.0
    assert np.linalg.eigvals(acl).real.max() <= out["cl_abscissa_bound"] * (1.0 - 1e-6)


def test_marginal_pole_is_accepted_and_reported(tmp_path: Path) -> None:
    e = gen_carex.ex_2_4()  # closed-loop pole at -sqrt(2) 1e-7
    rc, out, _ = run_care(as_problem(e.a, e.b, e.q, e.r), tmp_path)
    assert rc == 0 and out is not None and out["status"] == "converged"
    assert out["marginal"] is True
    assert -1.41422e-7 <= out["cl_abscissa_bound"] < 0.0  # printed to 7 digits
