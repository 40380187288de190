"""Glideslope generators against the thesis ([U17] Tables 4.4-4.5, seed notes 3.1) and physical invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ground_sim.tables.glideslope import (GlideslopeError, GlideslopeSpec, hablani_duration_s, hump_excursion,
                                          propagate_plan, solve_hablani, solve_lp)
from ground_sim.tables.transition import HcwModel, hcw_transition

MU_EARTH = 3.9860047e14  # m^3/s^2, [U17] GEM-T1
N_PRISMA = math.sqrt(MU_EARTH / 7011e3 ** 3)  # Table 3.1 orbit, a = 7011 km
T_THESIS = hablani_duration_s(400.0, -5.0, -0.006)  # 538.68 s (seed notes 2.2, INFERRED)
DELTA = {2: (20.0, 15.0), 4: (10.0, 5.0, 2.0, 0.5),
         10: (2.0, 1.8, 1.6, 1.4, 1.2, 1.0, 0.8, 0.6, 0.4, 0.2)}  # Table 4.3, last N=10 bound 0.2 (3.1)
GL3_COST = {2: 2.32, 4: 3.90, 10: 2.60}  # Table 4.5
GL1_COST = {2: 3.66, 4: 5.69, 10: 8.16}
GL1_EXCURSION = {2: (28.06, 1.56), 4: (11.90, 2.33, 0.56, 0.23)}  # Table 4.4
GL3_EXCURSION = {2: (14.81, 14.81), 4: (7.52, 5.0, 2.0, 0.5)}


def vbar_spec(n: int, delta: tuple[float, ...] = ()) -> GlideslopeSpec:
    return GlideslopeSpec("vbar", np.array([-500.0, -20.0]), np.zeros(2), np.array([-100.0, -20.0]), np.zeros(2),
                          T_THESIS, n, delta or DELTA[n])


def test_thesis_transfer_time() -> None:
    assert T_THESIS == pytest.approx(538.68, abs=0.01)
    assert N_PRISMA == pytest.approx(1.0754716e-3, rel=1e-7)


def test_hcw_closed_form_is_the_flow_of_hcw() -> None:
    # Phi(t2, t0) = Phi(t2, t1) Phi(t1, t0) and dPhi/dt = A Phi with the HCW matrix (Fehse axes, z = R-bar).
    w = N_PRISMA
    a = np.zeros((6, 6))
    a[0:3, 3:6] = np.eye(3)
    a[3, 5], a[5, 3] = 2 * w, -2 * w
    a[4, 1], a[5, 2] = -w * w, 3 * w * w
    phi = hcw_transition(w, 300.0, plane=False)
    np.testing.assert_allclose(hcw_transition(w, 100.0, False) @ hcw_transition(w, 200.0, False), phi, atol=1e-12)
    h = 1e-3
    dphi = (hcw_transition(w, 300.0 + h, False) - hcw_transition(w, 300.0 - h, False)) / (2 * h)
    np.testing.assert_allclose(dphi, a @ phi, atol=1e-8)


@pytest.mark.parametrize("n", [2, 4, 10])
def test_gl3_reproduces_table_4_5(n: int) -> None:
    model = HcwModel(N_PRISMA)
    plan = solve_lp(model, vbar_spec(n))
    assert plan.status == "optimal"
    assert plan.cost_inplane_mps() == pytest.approx(GL3_COST[n], rel=0.01)
    # The thesis truncates to two decimals: ours must not be below its figure by more than rounding.
    assert plan.cost_inplane_mps() >= GL3_COST[n] - 0.005
    # Every hump, propagated densely, within its bound (Lemma 4: the mid-point constraint is enough).
    assert plan.exchange_rounds == 0
    assert np.all(plan.excursion_m <= np.array(DELTA[n]) + 1e-6)
    # Open-loop execution of the impulses lands on rho_f with v_f.
    x = propagate_plan(model, plan, np.zeros(2))
    np.testing.assert_allclose(x, [-100.0, -20.0, 0.0, 0.0], atol=1e-9)
    assert len(plan.dv_mps) == n + 1


@pytest.mark.parametrize("n", [2, 4])
def test_gl3_excursions_table_4_4(n: int) -> None:
    plan = solve_lp(HcwModel(N_PRISMA), vbar_spec(n))
    np.testing.assert_allclose(plan.excursion_m, GL3_EXCURSION[n], rtol=0.005)


def test_gl3_n10_humps_saturate_at_the_end() -> None:
    plan = solve_lp(HcwModel(N_PRISMA), vbar_spec(10))
    np.testing.assert_allclose(plan.excursion_m[-3:], [0.6, 0.4, 0.2], atol=1e-6)
    np.testing.assert_allclose(plan.excursion_m[:7], 0.69, atol=0.006)


def test_gl3_n6_text_near_fig_4_11() -> None:
    plan = solve_lp(HcwModel(N_PRISMA), vbar_spec(6, (4.0,) * 6))
    assert plan.cost_inplane_mps() == pytest.approx(2.37, rel=0.01)


@pytest.mark.parametrize("n", [2, 4, 10])
def test_gl1_reproduces_table_4_5(n: int) -> None:
    plan = solve_hablani(HcwModel(N_PRISMA), vbar_spec(n), -5.0, -0.006)
    assert plan.cost_inplane_mps() == pytest.approx(GL1_COST[n], rel=0.005)
    if n in GL1_EXCURSION:
        np.testing.assert_allclose(plan.excursion_m, GL1_EXCURSION[n], rtol=0.01, atol=0.01)
    x = propagate_plan(HcwModel(N_PRISMA), plan, np.zeros(2))
    np.testing.assert_allclose(x, [-100.0, -20.0, 0.0, 0.0], atol=1e-9)


def test_gl1_n6_text() -> None:
    plan = solve_hablani(HcwModel(N_PRISMA), vbar_spec(6, (1.0,) * 6), -5.0, -0.006)
    assert plan.cost_inplane_mps() == pytest.approx(6.88, rel=0.005)


def test_lp_is_never_worse_than_hablani_inside_the_same_corridor() -> None:
    # Hablani's plan is feasible for the LP when its own excursions are the bounds, so the LP can only be cheaper.
    model = HcwModel(N_PRISMA)
    for n in (2, 4, 10):
        gl1 = solve_hablani(model, vbar_spec(n), -5.0, -0.006)
        gl3 = solve_lp(model, vbar_spec(n, tuple(float(e) + 1e-6 for e in gl1.excursion_m)))
        assert gl3.cost_inplane_mps() <= gl1.cost_inplane_mps() + 1e-9


@pytest.mark.parametrize("n", [2, 4, 10])
def test_rbar_sampled_excursion_holds_in_continuous_time(n: int) -> None:
    model = HcwModel(N_PRISMA)
    spec = GlideslopeSpec("rbar", np.array([-20.0, -500.0]), np.zeros(2), np.array([-20.0, -100.0]), np.zeros(2),
                          T_THESIS, n, DELTA[n])
    plan = solve_lp(model, spec)
    assert plan.status == "optimal"
    # Independent dense check: 5001 points per hump straight from the closed form.
    for k in range(n):
        taus = np.linspace(0.0, T_THESIS / n, 5001)
        x0 = np.concatenate([plan.rho_m[k], plan.v_plus_mps[k]])
        dx = [abs((hcw_transition(N_PRISMA, t, True) @ x0)[0] - plan.rho_m[k][0]) for t in taus]
        assert max(dx) <= DELTA[n][k] + 1e-6
    np.testing.assert_allclose(propagate_plan(model, plan, np.zeros(2)), [-20.0, -100.0, 0, 0], atol=1e-9)


def test_infeasible_corridor_is_reported_and_relaxation_is_explicit() -> None:
    model = HcwModel(N_PRISMA)
    spec = vbar_spec(2, (0.5, 0.5))
    assert solve_lp(model, spec).status == "infeasible"
    relaxed = solve_lp(model, spec, relax=True)
    assert relaxed.status == "optimal" and relaxed.relax_rounds > 0
    assert all(d > 0.5 for d in relaxed.delta_m)
    assert np.all(relaxed.excursion_m <= np.array(relaxed.delta_m) + 1e-6)


def test_3d_hcw_matches_in_plane() -> None:
    spec3 = GlideslopeSpec("vbar", np.array([-500.0, 0.0, -20.0]), np.zeros(3), np.array([-100.0, 0.0, -20.0]),
                           np.zeros(3), T_THESIS, 4, DELTA[4])
    plan3 = solve_lp(HcwModel(N_PRISMA, plane=False), spec3)
    plan2 = solve_lp(HcwModel(N_PRISMA), vbar_spec(4))
    assert plan3.cost_1norm_mps() == pytest.approx(plan2.cost_1norm_mps(), abs=1e-8)
    np.testing.assert_allclose(plan3.dv_mps[:, 1], 0.0, atol=1e-10)


def test_bad_inputs_name_the_field() -> None:
    model = HcwModel(N_PRISMA)
    bad = GlideslopeSpec("vbar", np.array([-500.0, -20.0]), np.zeros(2), np.array([-100.0, -10.0]), np.zeros(2),
                         T_THESIS, 2, (1.0, 1.0))
    with pytest.raises(GlideslopeError, match=r"rhof_m\[1\]"):
        solve_lp(model, bad)
    with pytest.raises(GlideslopeError, match="delta_m"):
        solve_lp(model, vbar_spec(2, (1.0,)))
    with pytest.raises(GlideslopeError, match="lambda_dot0_mps"):
        solve_hablani(model, vbar_spec(2), 5.0, -0.006)


def test_hump_excursion_peak_is_mid_arc_for_vbar() -> None:
    # Lemma 4 ([U17] (4.83)): for a V-bar hump between two nodes on the line the peak is at dt/2.
    model = HcwModel(N_PRISMA)
    spec = vbar_spec(4)
    plan = solve_hablani(model, spec, -5.0, -0.006)
    for k in range(4):
        _, tau = hump_excursion(model, spec, k, plan.rho_m[k], plan.v_plus_mps[k])
        assert tau == pytest.approx(T_THESIS / 8, rel=1e-6)
