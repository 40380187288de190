"""Thruster LUT ([B21] eq 33, G10): exact unit demands, optimality, and the LUT-vs-optimal direction."""

from __future__ import annotations

import numpy as np
import pytest

from ground_sim.tables.thruster_lut import (ThrusterLayout, build_failed_luts, build_lut, layout_from_vehicle,
                                            lut_allocation, optimal_allocation)


@pytest.fixture(scope="module")
def layout() -> ThrusterLayout:
    return layout_from_vehicle()


@pytest.fixture(scope="module")
def lut(layout: ThrusterLayout):  # type: ignore[no-untyped-def]
    return build_lut(layout)


def test_layout_spans_the_wrench_space(layout: ThrusterLayout) -> None:
    b = layout.b_matrix()
    assert b.shape == (6, 16)
    assert np.linalg.matrix_rank(b) == 6
    # Column i = [d_i; p_i x d_i].
    np.testing.assert_allclose(b[3:, 0], np.cross(layout.positions_m[0], layout.directions[0]))


def test_lut_reproduces_every_signed_unit_demand_exactly(layout: ThrusterLayout, lut) -> None:  # type: ignore[no-untyped-def]
    for i in range(6):
        for sign, table in ((1.0, lut.pos), (-1.0, lut.neg)):
            e = np.zeros(6)
            e[i] = sign
            assert np.all(table[i] >= 0.0) and np.all(table[i] <= 1.0)
            np.testing.assert_allclose(layout.wrench(table[i]), e, rtol=0, atol=1e-15)
            assert lut_allocation(lut, e).duty == pytest.approx(table[i], abs=0)


def test_lut_entries_are_lp_optimal(layout: ThrusterLayout, lut) -> None:  # type: ignore[no-untyped-def]
    for i in range(6):
        for sign, table in ((1.0, lut.pos), (-1.0, lut.neg)):
            e = np.zeros(6)
            e[i] = sign
            assert table[i].sum() == pytest.approx(optimal_allocation(layout, e).duty.sum(), rel=1e-9)
    # Physical floor: |F| = 1 N needs at least 1/10 of one 10 N thruster; 1 N*m on a 1.5 m lever 1/15.
    np.testing.assert_allclose(lut.pos[:3].sum(axis=1), 0.1, rtol=1e-12)
    np.testing.assert_allclose(lut.pos[3].sum(), 1 / 15, rtol=1e-12)


def test_optimal_never_costs_more_than_lut_and_both_deliver(layout: ThrusterLayout, lut) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(7)
    worse = 0
    for _ in range(40):
        tau = rng.normal(size=6) * np.array([2, 2, 2, 3, 3, 3])
        opt = optimal_allocation(layout, tau)
        tab = lut_allocation(lut, tau)
        assert opt.scale == 1.0 and tab.scale == 1.0
        np.testing.assert_allclose(layout.wrench(opt.duty), tau, atol=1e-8)
        np.testing.assert_allclose(layout.wrench(tab.duty), tau, atol=1e-12)
        assert opt.duty.sum() <= tab.duty.sum() + 1e-9
        worse += tab.duty.sum() > opt.duty.sum() * (1 + 1e-6)
    assert worse > 20  # mixed force+torque demands: the LUT pays for not combining thrusters


def test_saturated_demand_is_scaled_uniformly(layout: ThrusterLayout, lut) -> None:  # type: ignore[no-untyped-def]
    tau = np.array([100.0, 0, 0, 0, 0, 30.0])  # beyond 4 x 10 N
    tab = lut_allocation(lut, tau)
    opt = optimal_allocation(layout, tau)
    assert tab.scale < 1.0 and opt.scale < 1.0
    assert np.max(tab.duty) == pytest.approx(1.0) and np.max(opt.duty) <= 1.0 + 1e-12
    np.testing.assert_allclose(layout.wrench(tab.duty), tab.scale * tau, atol=1e-10)
    np.testing.assert_allclose(layout.wrench(opt.duty), opt.scale * tau, atol=1e-7)
    assert opt.scale >= tab.scale - 1e-9  # the LP reaches at least as far


def test_rank_deficient_layout_is_rejected() -> None:
    from ground_sim.tables.thruster_lut import AllocationError

    pos = np.zeros((4, 3))
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
    with pytest.raises(AllocationError, match="rank"):
        build_lut(ThrusterLayout(10.0, pos, dirs))


def test_every_single_failure_table_spans_the_wrench_space_without_the_isolated_thruster(
        layout: ThrusterLayout, lut) -> None:  # type: ignore[no-untyped-def]
    failed = build_failed_luts(layout)
    assert len(failed) == layout.count
    for f, fl in enumerate(failed):
        assert np.all(fl.pos[:, f] == 0.0) and np.all(fl.neg[:, f] == 0.0)  # never commanded
        for i in range(6):
            for sign, table in ((1.0, fl.pos), (-1.0, fl.neg)):
                e = np.zeros(6)
                e[i] = sign
                assert np.all(table[i] >= 0.0) and np.all(table[i] <= 1.0)
                np.testing.assert_allclose(layout.wrench(table[i]), e, rtol=0, atol=1e-14)
                # one thruster fewer never costs less than the nominal optimum
                assert float(np.sum(table[i])) >= float(np.sum((lut.pos if sign > 0 else lut.neg)[i])) - 1e-12
