"""Writes carex_examples.h: the CAREX examples that fit the flight solver (n <= 16), as C99 hex floats.

Source: P. Benner, A. J. Laub, V. Mehrmann, "A collection of benchmark examples for the numerical
solution of algebraic Riccati equations I: continuous-time case", Tech. Report SPC 95_23,
TU Chemnitz-Zwickau, 1995 (the CAREX collection; its examples 1-20, default parameters). The
matrices below are built here from the published definitions; numbering "s.k" is the report's
section numbering (1.x: parameter-free, 2.x: parameter-dependent, 3.x/4.x: scalable), with the
report's index in brackets. Not included: [6] (n = 30, data file) and [20] (data file, n = 421);
the scalable examples are taken at two sizes that fit.

Reference X: the published exact solution where the report gives one, else
scipy.linalg.solve_continuous_are (scipy version recorded in the header). Also recorded: kappa,
the relative condition number of the CARE (Byers 1985): with Omega(Z) = Acl'Z + Z Acl,
    kappa = (||Omega^-1|| ||Q|| + ||Omega^-1 (Z'X + XZ)|| ||A|| + ||Omega^-1 (XZX)|| ||G||) / ||X||,
operator norms induced by the Frobenius norm, from the Kronecker matrices (SVD).

Run from the repository root:  .venv/bin/python tests/c/data/gen_carex.py
tests/python/test_care.py checks that the committed header is what this script writes.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import scipy
import scipy.linalg as sl

OUT = Path(__file__).resolve().parent / "carex_examples.h"
N_MAX = 16


@dataclasses.dataclass
class Example:
    name: str  # "2.4 [10]"
    note: str
    a: np.ndarray
    b: np.ndarray
    q: np.ndarray
    r: np.ndarray
    x_exact: np.ndarray | None = None
    solvable: bool = True  # a stabilising solution exists


def ex_1_1() -> Example:
    return Example("1.1 [1]", "double integrator", np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]),
                   np.diag([1.0, 2.0]), np.eye(1), np.array([[2.0, 1.0], [1.0, 2.0]]))


def ex_1_2() -> Example:
    q = np.array([[9.0, 6.0], [6.0, 4.0]])
    return Example("1.2 [2]", "stabilisable, not controllable, unstable A", np.array([[4.0, 3.0], [-4.5, -3.5]]),
                   np.array([[1.0], [-1.0]]), q, np.eye(1), (1.0 + np.sqrt(2.0)) * q)


def ex_1_3() -> Example:
    a = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, -1.89, 0.39, -5.53], [0.0, -0.034, -2.98, 2.43],
                  [0.034, -0.0011, -0.99, -0.21]])
    b = np.array([[0.0, 0.0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0.0]])
    q = np.array([[2.313, 2.727, 0.688, 0.023], [2.727, 4.271, 1.148, 0.323], [0.688, 1.148, 0.313, 0.102],
                  [0.023, 0.323, 0.102, 0.083]])
    return Example("1.3 [3]", "aircraft (4 states)", a, b, q, np.eye(2))


def ex_1_4() -> Example:
    a = np.zeros((8, 8))
    diag = [-0.991, -1.051, -1.118, -1.548, -1.640, -1.721, -1.823, -1.943]
    upper = [0.529, 0.596, 0.596, 0.718, 0.799, 0.901, 1.021]
    lower = [0.522, 0.522, 0.522, 0.922, 0.922, 0.922, 0.922]
    for i in range(8):
        a[i, i] = diag[i]
    for i in range(7):
        a[i, i + 1] = upper[i]
        a[i + 1, i] = lower[i]
    b = 0.001 * np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
                          [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T
    q12 = np.array([[0.5, 0.0, 0.0, 0.1], [0.1, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    q = np.block([[np.eye(4), q12], [q12.T, 0.1 * np.eye(4)]])
    return Example("1.4 [4]", "binary distillation column (8 states)", a, b, q, np.eye(2))


def ex_1_5() -> Example:
    a = np.array([
        [-4.019, 5.120, 0.0, 0.0, -2.082, 0.0, 0.0, 0.0, 0.870],
        [-0.346, 0.986, 0.0, 0.0, -2.340, 0.0, 0.0, 0.0, 0.970],
        [-7.909, 15.407, -4.069, 0.0, -6.450, 0.0, 0.0, 0.0, 2.680],
        [-21.816, 35.606, -0.339, -3.870, -17.800, 0.0, 0.0, 0.0, 7.390],
        [-60.196, 98.188, -7.907, 0.340, -53.008, 0.0, 0.0, 0.0, 20.400],
        [0.0, 0.0, 0.0, 0.0, 94.000, -147.200, 0.0, 53.200, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 94.000, -147.200, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 12.800, 0.0, -31.600, 0.0],
        [0.0, 0.0, 0.0, 0.0, 12.800, 0.0, 0.0, 18.800, -31.600]])
    b = np.zeros((9, 3))
    b[:5, 0] = [0.010, 0.003, 0.009, 0.024, 0.068]
    b[:5, 1] = [-0.011, -0.021, -0.059, -0.162, -0.445]
    b[0, 2] = -0.151
    return Example("1.5 [5]", "tubular ammonia reactor (9 states)", a, b, np.eye(9), np.eye(3))


def ex_2_1(d: float = 1e-6) -> Example:
    dd = d * d
    s = np.sqrt(1.0 + dd)
    s2 = 2.0 + s
    x = np.array([[(1.0 + s) / dd, 1.0 / s2], [1.0 / s2, (1.0 - dd / (s2 * s2)) / 4.0]])
    return Example("2.1 [7]", f"eps = {d:g}: stabilisable, not controllable, unstable A",
                   np.array([[1.0, 0.0], [0.0, -2.0]]), np.array([[d], [0.0]]), np.ones((2, 2)), np.eye(1), x)


def ex_2_2(d: float = 1e-8) -> Example:
    return Example("2.2 [8]", f"eps = {d:g}: R nearly singular", np.array([[-0.1, 0.0], [0.0, -0.02]]),
                   np.array([[0.1, 0.0], [0.001, 0.01]]), np.array([[100.0, 1000.0], [1000.0, 10000.0]]),
                   np.array([[1.0 + d, 1.0], [1.0, 1.0]]))


def ex_2_3(d: float = 1e6) -> Example:
    s = np.sqrt(1.0 + 2.0 * d)
    return Example("2.3 [9]", f"eps = {d:g}: ill-conditioned for large eps", np.array([[0.0, d], [0.0, 0.0]]),
                   np.array([[0.0], [1.0]]), np.eye(2), np.eye(1), np.array([[s / d, 1.0], [1.0, s]]))


def ex_2_4(d: float = 1e-7) -> Example:
    d1 = d + 1.0
    x1 = (2.0 * d1 + np.sqrt(2.0 * d1 * d1 + 2.0) + np.sqrt(2.0) * d) / 2.0
    x2 = x1 / (x1 - d1)
    return Example("2.4 [10]", f"eps = {d:g}: closed-loop pole near -sqrt(2) eps",
                   np.array([[d1, 1.0], [1.0, d1]]), np.eye(2), d * d * np.eye(2), np.eye(2),
                   np.array([[x1, x2], [x2, x1]]))


def ex_2_5(d: float = 0.0) -> Example:
    # X = [2 1; 1 1] for every eps, Acl = [-eps -1; 1 -eps]: stabilising only for eps > 0. At the
    # report's default eps = 0 the closed-loop poles are +-i: no stabilising solution exists.
    return Example(f"2.5 [11] eps={d:g}", f"eps = {d:g}: Q indefinite" + ("; poles +-i, not solvable" if d == 0.0 else ""),
                   np.array([[3.0 - d, 1.0], [4.0, 2.0 - d]]),
                   np.ones((2, 1)), np.array([[4.0 * d - 11.0, 2.0 * d - 5.0], [2.0 * d - 5.0, 2.0 * d - 2.0]]),
                   np.eye(1), np.array([[2.0, 1.0], [1.0, 1.0]]), solvable=d > 0.0)


def ex_2_6(d: float = 1e6) -> Example:
    c = np.eye(3) - (2.0 / 3.0) * np.ones((3, 3))
    a = d * (c @ np.diag([1.0, 2.0, 3.0]) @ c)
    q = c @ np.diag([1.0 / d, 1.0, d]) @ c
    q = (q + q.T) / 2.0
    dd = d * d
    xd = np.array([dd + np.sqrt(1.0 + dd * dd), 2.0 * dd + np.sqrt(d + 4.0 * dd * dd), 3.0 * dd + d * np.sqrt(1.0 + 9.0 * dd)])
    return Example("2.6 [12]", f"eps = {d:g}: badly scaled", a, np.eye(3), q, d * np.eye(3), c @ np.diag(xd) @ c)


def ex_2_7(d: float = 1e-6) -> Example:
    a = np.array([[0.0, 0.4, 0.0, 0.0], [0.0, 0.0, 0.345, 0.0], [0.0, -0.524 / d, -0.465 / d, 0.262 / d],
                  [0.0, 0.0, 0.0, -1.0 / d]])
    b = np.array([[0.0], [0.0], [0.0], [1.0 / d]])
    return Example("2.7 [13]", f"eps = {d:g}: stiff (fast actuator)", a, b, np.diag([1.0, 0.0, 1.0, 0.0]), np.eye(1))


def ex_2_8(d: float = 1e-6) -> Example:
    a = np.array([[-d, 1.0, 0.0, 0.0], [-1.0, -d, 0.0, 0.0], [0.0, 0.0, d, 1.0], [0.0, 0.0, -1.0, d]])
    return Example("2.8 [14]", f"eps = {d:g}: eigenvalues near the imaginary axis", a, np.ones((4, 1)),
                   np.ones((4, 4)), np.eye(1))


def ex_3_1(l: int) -> Example:
    n = 2 * l - 1
    a = np.zeros((n, n))
    b = np.zeros((n, l))
    c = np.zeros((l - 1, n))
    for i in range(1, l):
        j = 2 * i
        k = j - 1
        a[k - 1, k - 1] = -1.0
        a[j - 1, k - 1] = 1.0
        a[j - 1, j] = -1.0
        b[k - 1, i - 1] = 1.0
        c[i - 1, j - 1] = 1.0
    a[n - 1, n - 1] = -1.0
    b[n - 1, l - 1] = 1.0
    return Example(f"3.1 [15] l={l}", f"string of {l} high-speed vehicles (n = {n})", a, b, 10.0 * c.T @ c, np.eye(l))


def ex_3_2(n: int) -> Example:
    a = np.diag(np.ones(n - 1), -1) + np.diag(-2.0 * np.ones(n)) + np.diag(np.ones(n - 1), 1)
    a[n - 1, 0] = 1.0
    a[0, n - 1] = 1.0
    cv = np.cos(2.0 * np.pi * np.arange(n) / n)
    su = -2.0 * np.ones(n) + 2.0 * cv + np.sqrt(5.0 - 8.0 * cv + 4.0 * cv * cv)
    col = np.real(np.fft.fft(su)) / n
    x = sl.toeplitz(col)
    return Example(f"3.2 [16] n={n}", f"ring of {n} masses", a, np.eye(n), np.eye(n), np.eye(n), x)


def ex_4_1(n: int) -> Example:
    a = np.diag(np.ones(n - 1), 1)
    b = np.zeros((n, 1))
    b[n - 1, 0] = 1.0
    q = np.zeros((n, n))
    q[0, 0] = 1.0
    return Example(f"4.1 [17] n={n}", f"chain of {n} integrators (X[0][n-1] = 1 known)", a, b, q, np.eye(1))


def ex_4_2(n: int) -> Example:
    alpha, beta, gamma = 0.01, 1.0, 1.0
    bi, ci = (0.2, 0.3), (0.2, 0.3)
    e = np.ones(n - 1)
    mm = (np.diag(e, -1) + np.diag(4.0 * np.ones(n)) + np.diag(e, 1)) / (6.0 * (n + 1))
    a = np.linalg.solve(mm, alpha * (n + 1) * (np.diag(e, -1) - np.diag(2.0 * np.ones(n)) + np.diag(e, 1)))

    def hat(i: int, lo_hi: tuple[float, float], scale: float) -> float:
        lo = max((i - 1) / (n + 1), lo_hi[0])
        hi = min((i + 1) / (n + 1), lo_hi[1])
        if lo >= hi:
            return 0.0
        v = hi - lo
        t = min(hi, i / (n + 1))
        if lo < t:
            v += (n + 1) * (t * t - lo * lo) / 2.0 + i * (lo - t)
        t = max(lo, i / (n + 1))
        if t < hi:
            v -= (n + 1) * (hi * hi - t * t) / 2.0 + i * (t - hi)
        return scale * v

    bv = np.array([hat(i, bi, beta) for i in range(1, n + 1)])
    cv = np.array([hat(i, ci, gamma) for i in range(1, n + 1)])
    b = np.linalg.solve(mm, bv).reshape(n, 1)
    return Example(f"4.2 [18] n={n}", f"heat equation, finite elements (n = {n})", a, b, np.outer(cv, cv), np.eye(1))


def ex_4_3(l: int) -> Example:
    mu, kappa, delta = 4.0, 1.0, 4.0
    t = np.concatenate(([1.0], 2.0 * np.ones(l - 2), [1.0]))
    k = kappa * (np.diag(t) - np.diag(np.ones(l - 1), 1) - np.diag(np.ones(l - 1), -1)) / mu
    a = np.block([[np.zeros((l, l)), np.eye(l)], [-k, -delta / mu * np.eye(l)]])
    b = np.zeros((2 * l, 2))
    b[l, 0] = 1.0 / mu
    b[2 * l - 1, 1] = -1.0 / mu
    return Example(f"4.3 [19] l={l}", f"{l} masses and springs (n = {2 * l})", a, b, np.eye(2 * l), np.eye(2))


def examples() -> list[Example]:
    return [ex_1_1(), ex_1_2(), ex_1_3(), ex_1_4(), ex_1_5(), ex_2_1(), ex_2_2(), ex_2_3(), ex_2_4(), ex_2_5(), ex_2_5(1.0),
            ex_2_6(), ex_2_7(), ex_2_8(), ex_3_1(4), ex_3_1(8), ex_3_2(8), ex_3_2(16), ex_4_1(8), ex_4_1(16),
            ex_4_2(8), ex_4_2(16), ex_4_3(4), ex_4_3(8)]


def g_of(e: Example) -> np.ndarray:
    return e.b @ np.linalg.solve(e.r, e.b.T)


def residual(e: Example, x: np.ndarray) -> float:
    """Relative residual ||Res||_F / (||Q||_F + 2||A'X||_F + ||XGX||_F), as the flight solver measures it."""
    xgx = x @ g_of(e) @ x
    res = e.a.T @ x + x @ e.a - xgx + e.q
    return float(np.linalg.norm(res) / (np.linalg.norm(e.q) + 2.0 * np.linalg.norm(e.a.T @ x) + np.linalg.norm(xgx)))


def reference(e: Example) -> tuple[np.ndarray, str]:
    """The exact X where published; else scipy's X refined by Newton steps (scipy's Lyapunov solver),
    keeping the iterate of least residual (scipy alone leaves 2e-9 on 2.2 and 1e-10 on 4.1)."""
    if e.x_exact is not None:
        return e.x_exact, "exact"
    x = sl.solve_continuous_are(e.a, e.b, e.q, e.r)
    best, best_r = x, residual(e, x)
    g = g_of(e)
    for _ in range(4):
        acl = e.a - g @ x
        res = e.a.T @ x + x @ e.a - x @ g @ x + e.q
        x = x + sl.solve_continuous_lyapunov(acl.T, -res)
        x = (x + x.T) / 2.0
        r = residual(e, x)
        if r < best_r:
            best, best_r = x, r
    return best, "scipy"


def kappa(e: Example, x: np.ndarray) -> float:
    n = e.a.shape[0]
    g = g_of(e)
    acl = e.a - g @ x
    eye = np.eye(n)
    omega = np.kron(eye, acl.T) + np.kron(acl.T, eye)  # vec(Acl'Z + Z Acl), column-major vec
    if np.linalg.cond(omega) > 1e300:
        return float("inf")
    oi = np.linalg.inv(omega)
    # Theta(Z) = Omega^-1 (Z'X + XZ): vec(Z'X) = (X' (x) I) P vec(Z), P the vec permutation.
    perm = np.zeros((n * n, n * n))
    for i in range(n):
        for j in range(n):
            perm[i * n + j, j * n + i] = 1.0
    theta = oi @ (np.kron(x.T, eye) @ perm + np.kron(eye, x))
    pi = oi @ np.kron(x.T, x)
    nrm = np.linalg.norm
    num = nrm(oi, 2) * nrm(e.q, 2) + nrm(theta, 2) * nrm(e.a, 2) + nrm(pi, 2) * nrm(g, 2)
    return float(num / nrm(x, 2))


def hexf(v: float) -> str:
    return float(v).hex()


def c_double(v: float) -> str:
    return "INFINITY" if not np.isfinite(v) else hexf(v)


def c_array(values: np.ndarray) -> str:
    flat = [hexf(v) for v in np.asarray(values, dtype=float).ravel()]
    lines = []
    for i in range(0, len(flat), 6):
        lines.append("        " + ", ".join(flat[i:i + 6]) + ",")
    return "\n".join(lines)


def header() -> str:
    exs = examples()
    out = [
        "// Generated by tests/c/data/gen_carex.py: do not edit. CAREX (Benner, Laub, Mehrmann 1995),",
        f"// examples with n <= {N_MAX}; reference X exact where published, else scipy {scipy.__version__}",
        f"// (numpy {np.__version__}). kappa: Byers' relative condition number of the CARE.",
        "#ifndef CAREX_EXAMPLES_H",
        "#define CAREX_EXAMPLES_H",
        "",
        "#include <math.h>",
        "#include <stddef.h>",
        "",
        "typedef struct {",
        "    const char *name;      // \"section.k [report index]\"",
        "    const char *note;",
        "    size_t n, m;",
        "    const double *a, *b, *q, *r, *x_ref;  // row-major",
        "    int ref_exact;         // 1: published exact X, 0: scipy (Newton-refined)",
        "    int solvable;          // 0: no stabilising solution exists (closed-loop poles on the axis)",
        "    double kappa;",
        "    double ref_residual;   // relative residual of x_ref",
        "} carex_example_t;",
        "",
    ]
    for k, e in enumerate(exs):
        n, m = e.b.shape
        assert n <= N_MAX and e.a.shape == (n, n)
        x, kind = reference(e)
        for nm, v in (("a", e.a), ("b", e.b), ("q", e.q), ("r", e.r), ("x", x)):
            out.append(f"static const double carex_{k}_{nm}[{v.size}] = {{")
            out.append(c_array(v))
            out.append("};")
        e.x_ref, e.kind = x, kind  # type: ignore[attr-defined]
    out.append("")
    out.append(f"#define CAREX_COUNT {len(exs)}U")
    out.append("static const carex_example_t carex_examples[CAREX_COUNT] = {")
    for k, e in enumerate(exs):
        n, m = e.b.shape
        x = e.x_ref  # type: ignore[attr-defined]
        out.append(f"    {{\"{e.name}\", \"{e.note}\", {n}U, {m}U, carex_{k}_a, carex_{k}_b, carex_{k}_q, carex_{k}_r, "
                   f"carex_{k}_x, {1 if e.kind == 'exact' else 0}, {1 if e.solvable else 0}, {c_double(kappa(e, x))}, "  # type: ignore[attr-defined]
                   f"{hexf(residual(e, x))}}},")
    out.append("};")
    out.append("")
    out.append("#endif")
    return "\n".join(out) + "\n"


def main() -> int:
    OUT.write_text(header())
    print(f"wrote {OUT}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
