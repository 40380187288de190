"""The mission timeline: hold points, transfer times and holds, defined once.

[B21] §7: hold points HP0..HP4 in LVLH (HP4 is berthing at the target); legs HP0 -> HP1 -> HP2 -> HP3 of
40 h, 12 h and 8 h are two-impulse transfers; HP3 -> HP4 (6 h, 100 m on V-bar) is the glideslope to the
SDRE hand-over point 10 m short of the target in its first 5 h, the last hour left to the SDRE.

Each hold point is held before its departure (``HOLD_S``; [B21] gives the transfer times only). The holds let
the navigation converge before an open-loop leg flown on the estimate at departure: 5 h at HP0 for the ISL's
3 % range noise at 50 km, 2 h at HP2 where the filter restarts on the NAC, 1 h at HP1 and HP3.

The table generators (``ground_sim.tables.mission``), the world's arrival bookkeeping and the report read
these; the flight gets them through the generated tables.
"""

from __future__ import annotations

HOUR = 3600.0

#: HP0..HP4, LVLH [m] (x = V-bar, y = -H, z = R-bar).
HOLD_POINTS_M: tuple[tuple[float, float, float], ...] = (
    (-50_000.0, -7_602.4, 5_994.6), (-11_457.3, -7_602.4, 5_994.6), (-900.3, -1_909.7, 477.7),
    (-100.0, 0.0, 0.0), (0.0, 0.0, 0.0))
HOLD_POINT_NAMES: tuple[str, ...] = tuple(f"HP{k}" for k in range(len(HOLD_POINTS_M)))
LEG_TOF_S: tuple[float, ...] = (40 * HOUR, 12 * HOUR, 8 * HOUR, 6 * HOUR)  # HPk -> HPk+1
HOLD_S: tuple[float, ...] = (5 * HOUR, 1 * HOUR, 2 * HOUR, 1 * HOUR)       # at HPk before its departure

GLS_HANDOVER_M: tuple[float, float, float] = (-10.0, 0.0, 0.0)  # glideslope end, the SDRE takes over
GLS_DURATION_S = 5 * HOUR
GLS_ARCS = 10


def departure_epochs_s() -> tuple[float, ...]:
    """Planned departures from HP0..HP3 and the nominal HP4 time, s after the scenario epoch."""
    out, t = [], 0.0
    for hold, tof in zip(HOLD_S, LEG_TOF_S):
        t += hold
        out.append(t)
        t += tof
    return (*out, t)
