"""Offline guidance tables: the data the flight code carries instead of solving LPs on board.

Modules (one responsibility each):

* ``transition``   -- state-transition models Phi(t1, t0): closed-form HCW (the thesis case) and the
                      ELERM variational equations integrated along the target orbit.
* ``glideslope``   -- fuel-optimal glideslope LP ([U17] guidance law #3, HiGHS) and Hablani's law #1.
* ``transfer``     -- two-impulse hold-point transfers: adjoint (dual system, [B21] A1-A19) and forward STM.
* ``thruster_lut`` -- thruster allocation: minimum-sum-duty LP ([B21] eq 33), the 12-entry LUT and the
                      per-cycle optimal reference.
* ``cgen``         -- C emission of constant tables with provenance (inputs, generator version, sha256).

SI units at every interface: metres, seconds, m/s, N, N*m; LVLH per Fehse (x = V-bar, y = -H, z = R-bar).
"""

from __future__ import annotations

GENERATOR_VERSION = "1.0.0"
