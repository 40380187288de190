"""Hold-point arrival errors in the summary: recorded on the flight's TRANSFER/GLIDESLOPE -> HOLD transition,
against the nearest nominal hold point, from the truth."""

from __future__ import annotations

import numpy as np

from ground_sim import scenario as scn
from ground_sim.timeline import HOLD_POINTS_M
from ground_sim.world import World


def test_arrival_is_recorded_once_per_transition_against_the_nearest_hold_point() -> None:
    w = World(scn.load("final_approach"))          # the chaser starts at HP3, at rest
    w.note_status({"mode": 1})                     # HOLD from INIT: not an arrival
    assert w.hold_point_arrivals == []
    w.note_status({"mode": 2})                     # TRANSFER ...
    w.note_status({"mode": 1})                     # ... then HOLD: arrival
    w.note_status({"mode": 1})                     # staying in HOLD is not a new one
    assert len(w.hold_point_arrivals) == 1
    a = w.hold_point_arrivals[0]
    assert a["hp"] == 3
    assert np.isclose(a["error_m"], np.linalg.norm(np.array([-100.0, 0.0, 0.0]) - np.array(HOLD_POINTS_M[3])))
    assert a["speed_mps"] < 1e-12                   # at rest (to the LVLH transport rounding)
