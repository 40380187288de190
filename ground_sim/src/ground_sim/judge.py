"""The truth judge: contact, collision, keep-out sphere and cone, from the true states of each cycle.

Hulls (from the vehicle file): the chaser is a solid cylinder of ``chaser.radius_m`` about its body x axis
and ``chaser.length_m`` long, centred on its centre of mass (its docking port is on the front face, on
the axis); the target is a sphere of diameter ``target.length_m`` about its centre of mass (its port on
the surface). They touch when the distance from the target centre to the cylinder is at most the target
radius. Between two cycles the relative state is interpolated (position and velocity linearly, attitude
by normalised linear interpolation) wherever the chaser's bounding sphere could reach the target, at
steps of at most ``CONTACT_STEP_M`` of relative motion, so a fast pass cannot jump over the target.

* First contact inside the berthing criteria of the scenario (port-to-port position and speed, relative
  attitude and rate, as the final judgement) is a **berthing contact**; any other contact, and any
  contact in a scenario that does not berth, is a **collision** (the truth has no contact dynamics, so
  the run ends there: summary outcome ``collision``, which wins over every other outcome).
* **Keep-out violation**: a cycle with the chaser's centre inside the keep-out sphere
  (``success.keepout_radius_m`` about the target centre) and outside the approach corridor, the cone of
  the vehicle's ``approach_cone_half_angle_deg`` about the target's docking axis (-x of the target body)
  with its apex at the target centre. The default radius is HP3's range (100 m): a keep-out sphere is
  entered only along the corridor, and the [B21] plan reaches HP3, the gate of its corridor on V-bar,
  by an open-loop arc from HP2 (2.2 km, 65 deg off the axis) that enters the cone only at ~133 m
  (docs/fdir.md, "Keep-out sphere"): a larger sphere (the ISS's 200 m) is crossed outside the cone by the
  seed's own transfer, a smaller one leaves the glideslope's first metres unjudged.
* **Cone violation**: the world's existing count (outside the cone within ``success.cone_range_m``);
  the judge adds the time of the first one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim import quaternion as quat
from ground_sim.dynamics.vec3 import dot, mv, norm, norm4
from ground_sim.kernels import first_possible_touch
from ground_sim.timeline import HOLD_POINTS_M
from ground_sim.vehicle.truth import TruthSnapshot

Arr = NDArray[np.float64]
CONTACT_STEP_M = 0.02        # largest relative motion between two interpolated contact checks
MAX_SUBSTEPS = 10_000
#: The compiled screen of the substeps (``kernels.first_possible_touch``, interpolating as ``interpolate``)
#: passes over a substep only when its hull gap exceeds this: far more than the last-bit differences of
#: its own arithmetic (libm's hypot, not CPython's) from the exact check, which then judges every substep
#: from the first one it does not pass.
SCREEN_MARGIN_M = 1e-6
KEEPOUT_DEFAULT_M = norm(HOLD_POINTS_M[3])   # HP3, the corridor's gate (see above)


@dataclass(frozen=True)
class Hulls:
    chaser_radius_m: float
    chaser_half_length_m: float
    target_radius_m: float

    @property
    def chaser_bounding_m(self) -> float:
        return math.hypot(self.chaser_radius_m, self.chaser_half_length_m)


@dataclass(frozen=True)
class Berthing:
    """The port criteria a contact must meet to be a berthing (the scenario's success criteria)."""

    pos_err_m: float
    speed_mps: float
    att_err_deg: float
    rate_dps: float


@dataclass(frozen=True)
class State:
    """What the judge needs of one instant (a truth snapshot or an interpolation of two)."""

    t_s: float
    rho_m: Arr
    rho_dot_mps: Arr
    q_cl: Arr
    q_tl: Arr
    rho_pp_m: Arr
    rho_pp_dot_mps: Arr
    w_ct_body_rps: Arr

    @staticmethod
    def of(s: TruthSnapshot | State) -> State:
        if isinstance(s, State):
            return s
        w_ct = s.w_cl_body_rps - mv(quat.dcm(s.q_ct), s.w_tl_body_rps)
        return State(s.t_s, s.rho_m, s.rho_dot_mps, s.q_cl, s.q_tl, s.rho_pp_m, s.rho_pp_dot_mps, w_ct)


def _blend(x: Arr, y: Arr, u: float) -> list[float]:
    """(1 - u) x + u y per component in plain floats (numpy's operations on the arrays, the same bits)."""
    w = 1.0 - u
    return [w * a + u * b for a, b in zip(x.tolist(), y.tolist())]


def _nlerp(a: Arr, b: Arr, u: float) -> Arr:
    b = b if float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) >= 0.0 else -b
    q = _blend(a, b, u)
    n = norm4(q)
    return np.array([c / n for c in q])


def interpolate(a: State, b: State, u: float) -> State:
    def lin(x: Arr, y: Arr) -> Arr:
        return np.array(_blend(x, y, u))
    return State(a.t_s + u * (b.t_s - a.t_s), lin(a.rho_m, b.rho_m), lin(a.rho_dot_mps, b.rho_dot_mps),
                 _nlerp(a.q_cl, b.q_cl, u), _nlerp(a.q_tl, b.q_tl, u), lin(a.rho_pp_m, b.rho_pp_m),
                 lin(a.rho_pp_dot_mps, b.rho_pp_dot_mps), lin(a.w_ct_body_rps, b.w_ct_body_rps))


def hull_gap_m(s: State, hulls: Hulls) -> float:
    """Distance between the hulls (<= 0: touching): target sphere against the chaser cylinder."""
    p = mv(quat.dcm(s.q_cl), -s.rho_m)      # target centre in chaser body axes (R_cl maps LVLH -> body)
    d_axial = max(0.0, abs(float(p[0])) - hulls.chaser_half_length_m)
    d_radial = max(0.0, math.hypot(float(p[1]), float(p[2])) - hulls.chaser_radius_m)
    return math.hypot(d_axial, d_radial) - hulls.target_radius_m


def segment_min_range(a: Arr, b: Arr) -> float:
    """Closest approach to the origin of the straight segment a -> b."""
    # in plain floats, numpy's element-wise operations on the arrays (the same bits)
    a_, b_ = np.asarray(a, dtype=np.float64).tolist(), np.asarray(b, dtype=np.float64).tolist()
    d = [y - x for x, y in zip(a_, b_)]
    dd = dot(d, d)
    u = 0.0 if dd == 0.0 else min(1.0, max(0.0, -dot(a_, d) / dd))
    return norm([x + u * y for x, y in zip(a_, d)])


def outside_corridor(s: State | TruthSnapshot, half_angle_rad: float) -> bool:
    """Outside the approach cone about the target's docking axis (-x of the target body), apex at its centre."""
    rho_t = mv(quat.dcm(s.q_tl), s.rho_m)
    cos_angle = -float(rho_t[0]) / max(norm(rho_t), 1e-12)
    return cos_angle < math.cos(half_angle_rad)


class Judge:
    """Fed every cycle by the world (``update``); ``summary()`` is what summary.json gains."""

    def __init__(self, hulls: Hulls, berthing: Berthing | None, keepout_radius_m: float, cone_half_angle_rad: float,
                 first: TruthSnapshot | State) -> None:
        self.hulls = hulls
        self.berthing = berthing
        self.keepout_radius_m = keepout_radius_m
        self.cone_half_angle_rad = cone_half_angle_rad
        self.collision = False
        self.first_contact_s: float | None = None
        self.contact: dict[str, Any] | None = None   # the first contact
        self.collision_s: float | None = None
        self.keepout_violations = 0
        self.keepout_first_s: float | None = None
        self.cone_first_s: float | None = None
        # The last instant as given (a snapshot); made a State (relative rate, interpolable) only near
        # the target, where contact is checked: far away that work is most of the judge's cost.
        self._prev: TruthSnapshot | State = first
        self.min_range_m = norm(first.rho_m)
        self._check_contact(State.of(first))

    def _berthing_errors(self, s: State) -> dict[str, float]:
        w = s.w_ct_body_rps
        return {"pos_err_m": norm(s.rho_pp_m), "speed_mps": norm(s.rho_pp_dot_mps),
                "att_err_deg": math.degrees(quat.angle(quat.mul(quat.conj(s.q_tl), s.q_cl))),
                "rate_dps": math.degrees(norm(w))}

    def _check_contact(self, s: State) -> bool:
        """Judge one instant; True once it is a collision. Touching outside the criteria is a collision,
        also after a berthing contact (pressing on through the target)."""
        if self.collision or hull_gap_m(s, self.hulls) > 0.0:
            return self.collision
        err = self._berthing_errors(s)
        ok = self.berthing
        berth = ok is not None and (err["pos_err_m"] <= ok.pos_err_m and err["speed_mps"] <= ok.speed_mps
                                    and err["att_err_deg"] <= ok.att_err_deg and err["rate_dps"] <= ok.rate_dps)
        if self.contact is None:
            self.first_contact_s = round(s.t_s, 6)
            self.contact = {"kind": "berthing" if berth else "collision", "t_s": round(s.t_s, 6),
                            "relative_speed_mps": norm(s.rho_dot_mps), "port_errors": err}
        if not berth:
            self.collision = True
            self.collision_s = round(s.t_s, 6)
        return self.collision

    def update(self, snap: TruthSnapshot | State, cone_violation: bool = False) -> str | None:
        """The state at the end of a cycle; returns an event ending the run (a collision) or None."""
        prev_given, self._prev = self._prev, snap
        closest = segment_min_range(prev_given.rho_m, snap.rho_m)
        self.min_range_m = min(self.min_range_m, closest)
        if cone_violation and self.cone_first_s is None:
            self.cone_first_s = round(snap.t_s, 6)
        inside = norm(snap.rho_m) < self.keepout_radius_m
        if inside and outside_corridor(snap, self.cone_half_angle_rad):
            self.keepout_violations += 1
            if self.keepout_first_s is None:
                self.keepout_first_s = round(snap.t_s, 6)
        if not self.collision:
            reach = self.hulls.target_radius_m + self.hulls.chaser_bounding_m
            if closest <= reach:
                moved = norm(snap.rho_m - prev_given.rho_m)
                n = min(MAX_SUBSTEPS, max(1, math.ceil(moved / CONTACT_STEP_M)))
                h = self.hulls
                # the substeps before `first` do not touch (compiled screen); the exact check judges from there
                first = first_possible_touch(*prev_given.rho_m.tolist(), *prev_given.q_cl.tolist(),
                                             *snap.rho_m.tolist(), *snap.q_cl.tolist(), n,
                                             h.chaser_half_length_m, h.chaser_radius_m, h.target_radius_m,
                                             SCREEN_MARGIN_M)
                if first:
                    prev, cur = State.of(prev_given), State.of(snap)
                    self._prev = cur
                    for i in range(first, n + 1):
                        if self._check_contact(interpolate(prev, cur, i / n)):
                            break
        if self.collision and self.collision_s is not None and self.collision_s > prev_given.t_s - 1e-9:
            return f"collision with the target at t = {self.collision_s:.3f} s"
        return None

    def summary(self) -> dict[str, Any]:
        return {
            "collision": self.collision,
            "first_contact_s": self.first_contact_s,
            "contact": self.contact,
            "collision_s": self.collision_s,
            "keepout_violations": self.keepout_violations,
            "keepout_first_s": self.keepout_first_s,
            "keepout_radius_m": self.keepout_radius_m,
            "cone_violation_first_s": self.cone_first_s,
            "min_range_m": self.min_range_m,
        }


def judge_for(sc: Any, vehicle_doc: Any, cone_half_angle_rad: float, first: TruthSnapshot | State) -> Judge:
    """The judge of a scenario: hulls from the vehicle file, criteria and keep-out radius from the scenario."""
    chaser, target = vehicle_doc["chaser"], vehicle_doc["target"]
    hulls = Hulls(float(chaser["radius_m"]), 0.5 * float(chaser["length_m"]), 0.5 * float(target["length_m"]))
    ok = sc.success
    berthing = (Berthing(ok.pos_err_m, ok.speed_mps, ok.att_err_deg, ok.rate_dps)
                if ok.kind == "berthing" else None)
    spec = getattr(sc, "spec", None)
    keepout = float(spec.success.keepout_radius_m) if spec is not None else KEEPOUT_DEFAULT_M
    return Judge(hulls, berthing, keepout, cone_half_angle_rad, first)
