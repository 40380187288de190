"""Glideslope guidance: the fuel-optimal LP ([U17] §4.6, guidance law #3) and Hablani's law ([U17] §4.4, #1).

Both plan N coasting arcs of equal length dt = T/N between impulse nodes t_k = k dt on the straight line from
rho_0 to rho_f, plus one final impulse at t_N = T that sets the final velocity (N + 1 impulses in all).

The LP is the thesis' structure with the corrections of the seed notes:

* decision vector X = [s_1 .. s_{N-1} | v_0^+ .. v_{N-1}^+ | dV_N | d_0 .. d_N] where s_k is the free
  coordinate of node k (x for V-bar, z for R-bar) ([U17] (4.103), (4.108));
* cost c = [0; 0; 0; 1] on the slack d only, i.e. the sum of the 1-norms of all N + 1 impulses (G16);
* equalities: node-to-node transfer and final velocity, written with the general per-segment blocks
  Phi_rr, Phi_rv, Phi_vr, Phi_vv ([U17] (4.30)-(4.32)), so the same code serves HCW and per-segment ELERM
  transition matrices (G18);
* inequalities: +-dV_k <= d_k (seed notes 1.13.5) and the excursion of each hump, |eps_k(tau)| <= delta_k,
  imposed at sample instants tau in (0, dt): the mid-point only for the HCW V-bar case (Lemma 4) and a
  sampled set otherwise (G15 for R-bar, G18 for ELERM). The sample set is then refined by an exchange loop:
  the plan is propagated densely, and any instant where a hump exceeds its bound is added as a constraint
  and the LP re-solved, so the returned plan honours every bound in continuous time (to ``cut_tol_m``).

The excursion of hump k is the deviation from the glideslope line, eps = P (rho(t_k + tau) - rho_k), where
P holds the unit vectors normal to the line (z for V-bar in the plane; y and z in 3-D; x, y for R-bar).
An infeasible corridor is reported as such (status "infeasible"); Algorithm 3's relaxation (scale every
delta_k by ``relax_factor`` and re-solve) runs only when asked for.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog, minimize_scalar

from ground_sim.tables.transition import Matrix, TransitionModel

Approach = Literal["vbar", "rbar"]
Status = Literal["optimal", "infeasible"]

#: Points per hump of the dense excursion check (plus a local polish around the grid maximum).
EXCURSION_GRID = 401
#: A hump may exceed its bound by at most this much before the exchange loop adds a cut (m).
CUT_TOL_M = 1e-8
MAX_EXCHANGE_ROUNDS = 30
#: HiGHS feasibility tolerances, tighter than its defaults (1e-7) so that the bounds hold to ~1e-9 m.
HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


class GlideslopeError(ValueError):
    """A glideslope input is malformed; the message names the field."""


@dataclass(frozen=True)
class GlideslopeSpec:
    """One glideslope leg. Vectors have the model's position dimension: (x, z) in the plane or (x, y, z)."""

    approach: Approach
    rho0_m: NDArray[np.float64]
    v0_mps: NDArray[np.float64]  # velocity before the first impulse, v_0^-
    rhof_m: NDArray[np.float64]
    vf_mps: NDArray[np.float64]  # velocity after the last impulse, v_N^+
    duration_s: float  # T
    n_arcs: int  # N (the plan has N + 1 impulses)
    delta_m: tuple[float, ...] = ()  # excursion bound per hump (N values); unused by Hablani's law

    def free_index(self) -> int:
        """Index of the coordinate that moves along the line: x for V-bar, z for R-bar."""
        return 0 if self.approach == "vbar" else len(self.rho0_m) - 1

    def normal_rows(self) -> Matrix:
        """Rows of unit vectors normal to the glideslope line (the excursion directions)."""
        p = len(self.rho0_m)
        return np.eye(p)[[i for i in range(p) if i != self.free_index()]]

    def direction(self) -> NDArray[np.float64]:
        """u_gls = (rho_f - rho_0) / lambda_0 ([U17] (4.13))."""
        d = self.rhof_m - self.rho0_m
        return d / float(np.linalg.norm(d))

    def validate(self, position_dim: int, need_delta: bool) -> None:
        for name in ("rho0_m", "v0_mps", "rhof_m", "vf_mps"):
            v = getattr(self, name)
            if v.shape != (position_dim,) or not np.all(np.isfinite(v)):
                raise GlideslopeError(f"{name}: expected {position_dim} finite numbers, got {v!r}")
        if self.approach not in ("vbar", "rbar"):
            raise GlideslopeError(f"approach: expected vbar or rbar, got {self.approach!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise GlideslopeError(f"duration_s: expected a finite number > 0, got {self.duration_s!r}")
        if self.n_arcs < 1:
            raise GlideslopeError(f"n_arcs: expected an integer >= 1, got {self.n_arcs!r}")
        fi = self.free_index()
        scale = max(1.0, float(np.max(np.abs(self.rho0_m))), float(np.max(np.abs(self.rhof_m))))
        for i in range(position_dim):
            if i != fi and abs(self.rho0_m[i] - self.rhof_m[i]) > 1e-12 * scale:
                raise GlideslopeError(
                    f"rhof_m[{i}]: a {self.approach} glideslope moves only coordinate {fi}; "
                    f"rho0_m[{i}] = {float(self.rho0_m[i])!r} but rhof_m[{i}] = {float(self.rhof_m[i])!r}")
        if self.rho0_m[fi] == self.rhof_m[fi]:
            raise GlideslopeError(f"rhof_m[{fi}]: start and end coincide on the glideslope axis")
        if need_delta:
            if len(self.delta_m) != self.n_arcs:
                raise GlideslopeError(f"delta_m: expected {self.n_arcs} bounds (one per hump), got {len(self.delta_m)}")
            for k, d in enumerate(self.delta_m):
                if not (math.isfinite(d) and d > 0.0):
                    raise GlideslopeError(f"delta_m[{k}]: expected a finite number > 0, got {d!r}")

    def node_times(self) -> NDArray[np.float64]:
        return np.linspace(0.0, self.duration_s, self.n_arcs + 1)


@dataclass
class GlideslopePlan:
    """A planned leg. Arrays are per node k = 0..N (impulse instants) unless stated."""

    status: Status
    law: str
    model: str
    times_s: NDArray[np.float64]  # t_k from the leg start
    rho_m: NDArray[np.float64]  # (N+1, p) node positions
    v_plus_mps: NDArray[np.float64]  # (N+1, p) velocity just after impulse k (last = v_f)
    dv_mps: NDArray[np.float64]  # (N+1, p) impulses
    excursion_m: NDArray[np.float64]  # (N,) largest normal deviation of each hump, by dense propagation
    delta_m: tuple[float, ...] = ()  # bounds finally used (after any relaxation)
    relax_rounds: int = 0
    exchange_rounds: int = 0
    lp_variables: int = 0
    lp_equalities: int = 0
    lp_inequalities: int = 0
    extra: dict[str, float] = field(default_factory=dict)

    def cost_inplane_mps(self) -> float:
        """Sum over impulses of |dv_x| + |dv_z| (the thesis' cost)."""
        p = self.dv_mps.shape[1]
        cols = [0, 1] if p == 2 else [0, 2]
        return float(np.sum(np.abs(self.dv_mps[:, cols])))

    def cost_1norm_mps(self) -> float:
        """Sum of the 1-norms over every component (the LP objective)."""
        return float(np.sum(np.abs(self.dv_mps)))


def _blocks(phi: Matrix, p: int) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    return phi[:p, :p], phi[:p, p:], phi[p:, :p], phi[p:, p:]


def hump_excursion(model: TransitionModel, spec: GlideslopeSpec, k: int, rho_k: NDArray[np.float64],
                   v_plus_k: NDArray[np.float64], grid: int = EXCURSION_GRID,
                   polish_above_m: float = 0.0) -> tuple[float, float]:
    """(max |eps|, tau at the max) over hump k, by propagating the plan densely and polishing the peak.

    The polish (a bounded scalar search around the grid maximum) runs only when the grid maximum exceeds
    ``polish_above_m``: far below its bound a hump cannot need a cut (the grid is accurate to ~1e-5 relative).
    """
    p = model.position_dim
    times = spec.node_times()
    t0, dt = float(times[k]), float(times[k + 1] - times[k])
    prow = spec.normal_rows()
    x0 = np.concatenate([rho_k, v_plus_k])
    taus = np.linspace(0.0, dt, grid)
    phis = model.transition_grid(t0, [t0 + float(tau) for tau in taus])

    def eps_at(phi: Matrix) -> float:
        return float(np.max(np.abs(prow @ ((phi @ x0)[:p] - rho_k))))

    vals = np.array([eps_at(phi) for phi in phis])
    j = int(np.argmax(vals))
    best_tau, best = float(taus[j]), float(vals[j])
    lo, hi = float(taus[max(j - 1, 0)]), float(taus[min(j + 1, grid - 1)])
    if hi > lo and best > polish_above_m:
        res = minimize_scalar(lambda tau: -eps_at(model.transition(t0, t0 + tau)), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-9 * dt})
        if -float(res.fun) > best:
            best, best_tau = -float(res.fun), float(res.x)
    return best, best_tau


def _initial_samples(model: TransitionModel, spec: GlideslopeSpec, dt: float) -> list[float]:
    # Lemma 4 ([U17] (4.83)): for HCW V-bar the hump peaks at dt/2, which is the thesis' single constraint.
    if spec.approach == "vbar" and model.name.startswith("hcw"):
        return [0.5 * dt]
    return [dt * j / 9.0 for j in range(1, 9)]


@dataclass
class _Lp:
    """Affine maps from the LP vector X to the plan quantities, and the constraint rows."""

    n_var: int
    rho: list[tuple[Matrix, NDArray[np.float64]]]  # rho_k = R X + r
    vplus: list[Matrix]  # v_k^+ = V X, k = 0..N-1
    dvN: Matrix
    d: list[Matrix]  # slack selectors
    phis: list[Matrix]
    a_eq: Matrix
    b_eq: NDArray[np.float64]
    a_ub: Matrix
    b_ub: NDArray[np.float64]


def _build_lp(model: TransitionModel, spec: GlideslopeSpec) -> _Lp:
    p, n = model.position_dim, spec.n_arcs
    fi = spec.free_index()
    n_s = n - 1
    i_v = n_s
    i_dvn = i_v + p * n
    i_d = i_dvn + p
    n_var = i_d + p * (n + 1)

    def sel(start: int, rows: int) -> Matrix:
        m = np.zeros((rows, n_var))
        m[:, start:start + rows] = np.eye(rows)
        return m

    base = spec.rho0_m.copy()
    base[fi] = 0.0
    rho: list[tuple[Matrix, NDArray[np.float64]]] = [(np.zeros((p, n_var)), spec.rho0_m.copy())]
    for k in range(1, n):
        r = np.zeros((p, n_var))
        r[fi, k - 1] = 1.0
        rho.append((r, base.copy()))
    rho.append((np.zeros((p, n_var)), spec.rhof_m.copy()))
    vplus = [sel(i_v + p * k, p) for k in range(n)]
    dvn = sel(i_dvn, p)
    d = [sel(i_d + p * k, p) for k in range(n + 1)]
    times = spec.node_times()
    phis = [model.transition(float(times[k]), float(times[k + 1])) for k in range(n)]

    eq_a: list[Matrix] = []
    eq_b: list[NDArray[np.float64]] = []
    for k in range(n):
        prr, prv, _, _ = _blocks(phis[k], p)
        rk, ck = rho[k]
        rk1, ck1 = rho[k + 1]
        eq_a.append(rk1 - prr @ rk - prv @ vplus[k])
        eq_b.append(prr @ ck - ck1)
    _, _, pvr, pvv = _blocks(phis[n - 1], p)
    r_last, c_last = rho[n - 1]
    eq_a.append(pvr @ r_last + pvv @ vplus[n - 1] + dvn)
    eq_b.append(spec.vf_mps - pvr @ c_last)

    ub_a: list[Matrix] = []
    ub_b: list[NDArray[np.float64]] = []
    for k in range(n + 1):
        g, h = _impulse_affine(k, n, p, rho, vplus, dvn, phis, spec.v0_mps)
        for s in (1.0, -1.0):
            ub_a.append(s * g - d[k])
            ub_b.append(-s * h)
    return _Lp(n_var, rho, vplus, dvn, d, phis, np.vstack(eq_a), np.concatenate(eq_b),
               np.vstack(ub_a), np.concatenate(ub_b))


def _impulse_affine(k: int, n: int, p: int, rho: list[tuple[Matrix, NDArray[np.float64]]], vplus: list[Matrix],
                    dvn: Matrix, phis: list[Matrix], v0: NDArray[np.float64]) -> tuple[Matrix, NDArray[np.float64]]:
    """dV_k = G X + h ([U17] (4.20), (4.23) with the corrected sign of the Phi_vv term, G14)."""
    if k == n:
        return dvn, np.zeros(p)
    if k == 0:
        return vplus[0], -v0
    _, _, pvr, pvv = _blocks(phis[k - 1], p)
    r, c = rho[k - 1]
    return vplus[k] - pvr @ r - pvv @ vplus[k - 1], -(pvr @ c)


def _excursion_rows(model: TransitionModel, spec: GlideslopeSpec, lp: _Lp, k: int, taus: Sequence[float],
                    delta: float) -> tuple[Matrix, NDArray[np.float64]]:
    """Rows of |P (rho(t_k + tau) - rho_k)| <= delta for the given sample instants."""
    p = model.position_dim
    t0 = float(spec.node_times()[k])
    prow = spec.normal_rows()
    r, c = lp.rho[k]
    rows: list[Matrix] = []
    rhs: list[NDArray[np.float64]] = []
    for phi in model.transition_grid(t0, [t0 + tau for tau in taus]):
        prr, prv, _, _ = _blocks(phi, p)
        g = prow @ ((prr - np.eye(p)) @ r + prv @ lp.vplus[k])
        h = prow @ ((prr - np.eye(p)) @ c)
        for s in (1.0, -1.0):
            rows.append(s * g)
            rhs.append(delta - s * h)
    return np.vstack(rows), np.concatenate(rhs)


def _extract(lp: _Lp, x: NDArray[np.float64], spec: GlideslopeSpec, p: int) -> tuple[Matrix, Matrix, Matrix]:
    n = spec.n_arcs
    rho = np.array([r @ x + c for r, c in lp.rho])
    vp = np.array([v @ x for v in lp.vplus] + [spec.vf_mps])
    dv = np.zeros((n + 1, p))
    for k in range(n + 1):
        g, h = _impulse_affine(k, n, p, lp.rho, lp.vplus, lp.dvN, lp.phis, spec.v0_mps)
        dv[k] = g @ x + h
    return rho, vp, dv


def _solve_once(model: TransitionModel, spec: GlideslopeSpec, delta: Sequence[float]) -> GlideslopePlan:
    p, n = model.position_dim, spec.n_arcs
    lp = _build_lp(model, spec)
    times = spec.node_times()
    samples = [_initial_samples(model, spec, float(times[k + 1] - times[k])) for k in range(n)]
    cost = np.zeros(lp.n_var)
    for dk in lp.d:
        cost += dk.sum(axis=0)
    exc_cache: dict[int, tuple[Matrix, NDArray[np.float64]]] = {}
    rounds = 0
    while True:
        ex_a, ex_b = [], []
        for k in range(n):
            if k not in exc_cache:
                exc_cache[k] = _excursion_rows(model, spec, lp, k, samples[k], float(delta[k]))
            ex_a.append(exc_cache[k][0])
            ex_b.append(exc_cache[k][1])
        a_ub = np.vstack([lp.a_ub] + ex_a)
        b_ub = np.concatenate([lp.b_ub] + ex_b)
        res = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=lp.a_eq, b_eq=lp.b_eq,
                      bounds=[(None, None)] * lp.n_var, method="highs", options=HIGHS_OPTIONS)
        sizes = dict(lp_variables=lp.n_var, lp_equalities=lp.a_eq.shape[0], lp_inequalities=a_ub.shape[0])
        if res.status == 2:
            empty = np.zeros((0, p))
            return GlideslopePlan("infeasible", "lp", model.name, times, empty, empty, empty, np.zeros(0),
                                  tuple(float(d) for d in delta), exchange_rounds=rounds, **sizes)
        if res.status != 0:
            raise RuntimeError(f"HiGHS failed on the glideslope LP: status {res.status}, {res.message}")
        x = np.asarray(res.x, dtype=np.float64)
        rho, vp, dv = _extract(lp, x, spec, p)
        exc = np.zeros(n)
        added = False
        for k in range(n):
            e, tau = hump_excursion(model, spec, k, rho[k], vp[k], polish_above_m=0.999 * delta[k])
            exc[k] = e
            known = any(abs(tau - t) <= 1e-9 * float(times[1]) for t in samples[k])
            if e > delta[k] + CUT_TOL_M and rounds < MAX_EXCHANGE_ROUNDS and not known:
                samples[k].append(tau)
                exc_cache.pop(k)
                added = True
        if not added:
            return GlideslopePlan("optimal", "lp", model.name, times, rho, vp, dv, exc,
                                  tuple(float(d) for d in delta), exchange_rounds=rounds, **sizes)
        rounds += 1


def solve_lp(model: TransitionModel, spec: GlideslopeSpec, relax: bool = False, relax_factor: float = 1.5,
             max_relax_rounds: int = 40) -> GlideslopePlan:
    """Guidance law #3. With ``relax`` an infeasible corridor is widened as in Algorithm 3 until it solves."""
    spec.validate(model.position_dim, need_delta=True)
    delta = list(spec.delta_m)
    plan = _solve_once(model, spec, delta)
    rounds = 0
    while relax and plan.status == "infeasible" and rounds < max_relax_rounds:
        rounds += 1
        delta = [d * relax_factor for d in delta]
        plan = _solve_once(model, spec, delta)
    plan.relax_rounds = rounds
    return plan


def hablani_duration_s(lambda0_m: float, lambda_dot0_mps: float, lambda_dot_f_mps: float) -> float:
    """T of Hablani's exponential profile ([U17] (4.27))."""
    _check_hablani_rates(lambda_dot0_mps, lambda_dot_f_mps)
    return lambda0_m / (lambda_dot0_mps - lambda_dot_f_mps) * math.log(lambda_dot_f_mps / lambda_dot0_mps)


def _check_hablani_rates(lambda_dot0_mps: float, lambda_dot_f_mps: float) -> None:
    if not (lambda_dot0_mps < 0.0):
        raise GlideslopeError(f"lambda_dot0_mps: expected a number < 0 (closing), got {lambda_dot0_mps!r}")
    if not (lambda_dot_f_mps < 0.0):
        raise GlideslopeError(f"lambda_dot_f_mps: expected a number < 0 (closing), got {lambda_dot_f_mps!r}")
    if not (abs(lambda_dot0_mps) > abs(lambda_dot_f_mps)):
        raise GlideslopeError("lambda_dot_f_mps: Hablani's profile needs |lambda_dot0| > |lambda_dot_f|, got "
                              f"{lambda_dot0_mps!r} and {lambda_dot_f_mps!r}")


def solve_hablani(model: TransitionModel, spec: GlideslopeSpec, lambda_dot0_mps: float,
                  lambda_dot_f_mps: float) -> GlideslopePlan:
    """Guidance law #1 ([U17] (4.24)-(4.27)) plus the final braking impulse, as the thesis compares it.

    Nodes follow lambda(t_k) = lambda_0 e^{alpha t_k} + (lambda_dot_f / alpha)(e^{alpha t_k} - 1) along the
    line, rho_k = rho_f - lambda_k u_gls (G14), and each arc is the two-point solution
    v_k^+ = Phi_rv^{-1} (rho_{k+1} - Phi_rr rho_k).
    """
    p, n = model.position_dim, spec.n_arcs
    spec.validate(p, need_delta=False)
    _check_hablani_rates(lambda_dot0_mps, lambda_dot_f_mps)
    lam0 = float(np.linalg.norm(spec.rhof_m - spec.rho0_m))
    alpha = (lambda_dot0_mps - lambda_dot_f_mps) / lam0
    u = spec.direction()
    times = spec.node_times()
    lam = lam0 * np.exp(alpha * times) + lambda_dot_f_mps / alpha * (np.exp(alpha * times) - 1.0)
    lam[0], lam[-1] = lam0, 0.0  # the ends are the given points (lambda(T) = 0 when T follows (4.27))
    rho = np.array([spec.rhof_m - l * u for l in lam])
    vp = np.zeros((n + 1, p))
    dv = np.zeros((n + 1, p))
    v_minus = spec.v0_mps.copy()
    for k in range(n):
        prr, prv, pvr, pvv = _blocks(model.transition(float(times[k]), float(times[k + 1])), p)
        vp[k] = np.linalg.solve(prv, rho[k + 1] - prr @ rho[k])
        dv[k] = vp[k] - v_minus
        v_minus = pvr @ rho[k] + pvv @ vp[k]
    vp[n] = spec.vf_mps
    dv[n] = spec.vf_mps - v_minus
    exc = np.array([hump_excursion(model, spec, k, rho[k], vp[k])[0] for k in range(n)])
    plan = GlideslopePlan("optimal", "hablani", model.name, times, rho, vp, dv, exc)
    plan.extra = {"lambda_dot0_mps": lambda_dot0_mps, "lambda_dot_f_mps": lambda_dot_f_mps,
                  "hablani_T_s": hablani_duration_s(lam0, lambda_dot0_mps, lambda_dot_f_mps)}
    return plan


def propagate_plan(model: TransitionModel, plan: GlideslopePlan, v0_mps: NDArray[np.float64]) -> Matrix:
    """Execute the impulses open loop from rho_0, v_0^-; returns the state just after the last impulse.

    Used to check that a plan arrives where it was aimed (the node positions are only LP variables).
    """
    p = plan.rho_m.shape[1]
    x = np.concatenate([plan.rho_m[0], v0_mps + plan.dv_mps[0]])
    for k in range(len(plan.times_s) - 1):
        x = model.transition(float(plan.times_s[k]), float(plan.times_s[k + 1])) @ x
        x[p:] += plan.dv_mps[k + 1]
    return x
