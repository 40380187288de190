"""The truth judge on constructed trajectories: collision, berthing contact, keep-out sphere, swept checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ground_sim.judge import Berthing, Hulls, Judge, State, hull_gap_m, outside_corridor

# heracles_lae: chaser cylinder r 1.5 m x 0.8 m (port at +0.4 on body x), target sphere of 5 m (port at -2.5).
HULLS = Hulls(chaser_radius_m=1.5, chaser_half_length_m=0.4, target_radius_m=2.5)
BERTH = Berthing(pos_err_m=0.10, speed_mps=0.01, att_err_deg=1.0, rate_dps=0.05)
ID = np.array([1.0, 0.0, 0.0, 0.0])
PORT_GAP_M = 2.9   # centre-to-centre distance at port contact on the axis


def state(t: float, rho: list[float], v: list[float]) -> State:
    r, vel = np.array(rho, dtype=float), np.array(v, dtype=float)
    # Ports: chaser +0.4 x (body = LVLH here), target -2.5 x: rho_pp = rho + [2.9, 0, 0].
    return State(t, r, vel, ID.copy(), ID.copy(), r + np.array([PORT_GAP_M, 0.0, 0.0]), vel, np.zeros(3))


def fly(judge: Judge, rho0: list[float], v: list[float], t_end: float, dt: float = 0.5) -> str | None:
    event = None
    for k in range(1, int(round(t_end / dt)) + 1):
        t = k * dt
        rho = [rho0[i] + v[i] * t for i in range(3)]
        event = judge.update(state(t, rho, v)) or event
        if event:
            return event
    return event


def make(rho0: list[float], v: list[float], keepout: float = 200.0) -> Judge:
    return Judge(HULLS, BERTH, keepout, math.radians(25.0), state(0.0, rho0, v))


def test_hull_gap_is_zero_at_port_contact_on_the_axis() -> None:
    assert hull_gap_m(state(0.0, [-PORT_GAP_M, 0.0, 0.0], [0, 0, 0]), HULLS) == pytest.approx(0.0, abs=1e-12)
    assert hull_gap_m(state(0.0, [-3.0, 0.0, 0.0], [0, 0, 0]), HULLS) == pytest.approx(0.1)
    # Side by side: the cylinder's rim (1.5 m) against the sphere (2.5 m).
    assert hull_gap_m(state(0.0, [0.0, 4.5, 0.0], [0, 0, 0]), HULLS) == pytest.approx(0.5)


def test_head_on_pass_through_the_target_is_a_collision() -> None:
    j = make([-20.0, 0.0, 0.0], [2.0, 0.0, 0.0])
    event = fly(j, [-20.0, 0.0, 0.0], [2.0, 0.0, 0.0], 20.0)
    assert event is not None and "collision" in event
    s = j.summary()
    assert s["collision"] is True
    # Contact when the centre is 2.9 m from the target: t = (20 - 2.9) / 2 = 8.55 s (checks every 2 cm).
    assert s["first_contact_s"] == pytest.approx(8.55, abs=0.011)
    assert s["contact"]["kind"] == "collision"
    assert s["contact"]["relative_speed_mps"] == pytest.approx(2.0)


def test_fast_pass_is_caught_between_cycles() -> None:
    """20 m/s at 0.5 s cycles is 10 m per cycle: the end states alone straddle the target."""
    j = make([-23.0, 0.3, 0.0], [20.0, 0.0, 0.0])
    assert fly(j, [-23.0, 0.3, 0.0], [20.0, 0.0, 0.0], 2.0) is not None
    assert j.collision
    assert j.summary()["min_range_m"] == pytest.approx(0.3, abs=1e-9)


def test_slow_berthing_approach_is_not_a_collision() -> None:
    j = make([-4.0, 0.0, 0.0], [0.005, 0.0, 0.0])
    assert fly(j, [-4.0, 0.0, 0.0], [0.005, 0.0, 0.0], 225.0) is None   # to 2.5 cm past port contact
    s = j.summary()
    assert s["collision"] is False
    assert s["contact"]["kind"] == "berthing"
    assert s["first_contact_s"] == pytest.approx((4.0 - PORT_GAP_M) / 0.005, abs=0.5)
    assert s["keepout_violations"] == 0


def test_berthing_contact_too_fast_is_a_collision() -> None:
    j = make([-4.0, 0.0, 0.0], [0.05, 0.0, 0.0])   # five times the 0.01 m/s criterion
    assert fly(j, [-4.0, 0.0, 0.0], [0.05, 0.0, 0.0], 30.0) is not None
    assert j.collision


def test_near_miss_beside_the_target_is_no_contact() -> None:
    j = make([-20.0, 4.2, 0.0], [1.0, 0.0, 0.0])   # 4.2 m > 2.5 + 1.5 beside the target
    assert fly(j, [-20.0, 4.2, 0.0], [1.0, 0.0, 0.0], 40.0) is None
    s = j.summary()
    assert s["collision"] is False and s["first_contact_s"] is None
    assert s["min_range_m"] == pytest.approx(4.2, abs=1e-9)


def test_keepout_entry_outside_the_corridor_counts_and_inside_does_not() -> None:
    # Along R-bar... a pass at 100 m from the target, 90 deg off the docking axis: outside the corridor.
    side = make([-300.0, 0.0, 100.0], [10.0, 0.0, 0.0])
    fly(side, [-300.0, 0.0, 100.0], [10.0, 0.0, 0.0], 60.0)
    s = side.summary()
    # Inside the 200 m sphere where |x| < sqrt(200^2 - 100^2) = 173.2 m, outside the cone where the angle
    # off -x exceeds 25 deg: x > -100/tan(25 deg) = -214.5 m (so all of that chord), at 2 cycles per 10 m.
    chord = 2 * math.sqrt(200.0**2 - 100.0**2)
    assert s["keepout_violations"] == pytest.approx(chord / 5.0, abs=1.0)
    assert s["keepout_first_s"] == pytest.approx((300.0 - chord / 2) / 10.0, abs=0.5)
    # The same radius on the docking axis, inside the cone: no violation.
    axis = make([-300.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    fly(axis, [-300.0, 0.0, 0.0], [1.0, 0.0, 0.0], 200.0)
    assert axis.summary()["keepout_violations"] == 0
    # A smaller keep-out sphere from the scenario: the same side pass never enters it.
    small = make([-300.0, 0.0, 100.0], [10.0, 0.0, 0.0], keepout=90.0)
    fly(small, [-300.0, 0.0, 100.0], [10.0, 0.0, 0.0], 60.0)
    assert small.summary()["keepout_violations"] == 0


def test_default_keepout_sphere_is_entered_by_the_plan_only_in_the_corridor() -> None:
    """The default radius is HP3's range: HP0..HP2 lie outside it, HP3 (its boundary) and the berthing
    point on the docking axis, and the scenario's default is the judge's."""
    from ground_sim.judge import KEEPOUT_DEFAULT_M
    from ground_sim.scenario_model import SuccessCriteria
    from ground_sim.timeline import HOLD_POINTS_M

    assert SuccessCriteria.model_fields["keepout_radius_m"].default == KEEPOUT_DEFAULT_M == 100.0
    for hp in HOLD_POINTS_M[:3]:
        assert math.dist(hp, (0.0, 0.0, 0.0)) > 10 * KEEPOUT_DEFAULT_M
    hp3 = state(0.0, list(HOLD_POINTS_M[3]), [0.0, 0.0, 0.0])
    assert not outside_corridor(hp3, math.radians(25.0))


def test_the_compiled_screen_never_passes_over_a_touching_substep() -> None:
    """Random pairs of instants about the hulls' touching distance: the screen's first substep is never
    after the first substep the exact check (hull_gap_m of interpolate) finds touching, and it stops only
    where the exact gap is within its margin."""
    from ground_sim.judge import SCREEN_MARGIN_M, interpolate
    from ground_sim.kernels import first_possible_touch

    rng = np.random.default_rng(5)
    touching = 0
    for _ in range(3000):
        qa, qb = rng.normal(size=4), rng.normal(size=4) * rng.choice((1.0, -1.0))
        qa, qb = qa / np.linalg.norm(qa), qb / np.linalg.norm(qb)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        ra = d * rng.uniform(2.6, 4.5)
        rb = ra + rng.normal(size=3) * rng.choice((0.01, 0.1, 1.0))
        a = State(0.0, ra, np.zeros(3), qa, ID.copy(), ra, np.zeros(3), np.zeros(3))
        b = State(0.5, rb, np.zeros(3), qb, ID.copy(), rb, np.zeros(3), np.zeros(3))
        n = int(rng.integers(1, 60))
        gaps = [hull_gap_m(interpolate(a, b, i / n), HULLS) for i in range(1, n + 1)]
        exact = next((i for i, g in enumerate(gaps, 1) if g <= 0.0), None)
        first = first_possible_touch(*ra, *qa, *rb, *qb, n, HULLS.chaser_half_length_m, HULLS.chaser_radius_m,
                                     HULLS.target_radius_m, SCREEN_MARGIN_M)
        if exact is not None:
            touching += 1
            assert 1 <= first <= exact
        if first:
            assert gaps[first - 1] <= SCREEN_MARGIN_M * 1.001
    assert touching > 300
