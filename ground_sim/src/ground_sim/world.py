"""The simulated world of one run: truth, sensors and the bookkeeping of a run.

``World`` wraps the physics (``ground_sim.vehicle``) for the runner: it turns
measurements into sensor frames, applies thruster on-times, and keeps the
figures the summary reports (delta-v, minimum range, cone violations, final
errors). Telemetry rows are built here so that SIL and HIL runs of the same
scenario and seed write the same bytes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim import quaternion as quat
from ground_sim.dv_account import DeltaVAccount
from ground_sim.dynamics.vec3 import cross, dot, mv, norm, norm4
from ground_sim.icd import COMMANDS, MODES, Icd
from ground_sim.judge import judge_for, outside_corridor
from ground_sim.kernels import RowGeometry
from ground_sim.scenario import Scenario
from ground_sim.timeline import HOLD_POINTS_M
from ground_sim.vehicle.config import load_vehicle_doc
from ground_sim.vehicle.sensors import Measurement, SensorSuite, Suite, dcam_tracks
from ground_sim.vehicle.truth import Truth, TruthSnapshot, truth_config_from_mapping

Arr = NDArray[np.float64]
SUITE_CODES = {"NONE": 0, "ISL": 1, "NAC": 2, "WAC": 3}
EPHEMERIS_EVERY_S = 10.0          # the target ephemeris uplink period (GND_EPH_*, DBC cycle time)
MODE_HOLD, MODE_TRANSFER, MODE_GLIDESLOPE, MODE_FINAL = (MODES[m] for m in ("HOLD", "TRANSFER", "GLIDESLOPE", "FINAL"))


def pointing_error_deg(snap: TruthSnapshot) -> float:
    """Angle between the camera axis (chaser body x) and the line of sight to the target."""
    x_c_l = quat.dcm(snap.q_cl)[0, :]        # body x expressed in LVLH (R_cl maps L -> C)
    los = -snap.rho_m / max(norm(snap.rho_m), 1e-12)
    return math.degrees(math.atan2(norm(cross(x_c_l, los)), dot(x_c_l, los)))


def relative_attitude_deg(snap: TruthSnapshot) -> float:
    return math.degrees(quat.angle(snap.q_ct))


def _vec_part(q: Arr) -> list[float]:
    """The vector part of ``quat.canonical(q)`` in plain floats (the same operations: ``norm4``, a
    division per component, the sign of the scalar part; numpy's per-call cost dominated 3 values)."""
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else (float(c) for c in q)
    n = norm4((w, x, y, z))
    if not math.isfinite(n) or n == 0.0:
        quat.canonical(q)  # raises, naming the quaternion
    if w / n < 0.0:
        return [-(x / n), -(y / n), -(z / n)]
    return [x / n, y / n, z / n]


#: A group of ground frames: each message with its signals in the order the World supplies their values.
UplinkGroup = tuple[tuple[str, tuple[str, ...]], ...]
SENSOR_MESSAGES: UplinkGroup = (
    ("SNS_POS_XY", ("pos_x", "pos_y")),
    ("SNS_POS_Z", ("pos_z", "suite", "valid_pos", "valid_vel", "valid_att", "valid_rate", "valid_tgt_att")),
    ("SNS_VEL", ("vel_x", "vel_y", "vel_z")),
    ("SNS_ATT", ("q_x", "q_y", "q_z")),
    ("SNS_RATE", ("rate_x", "rate_y", "rate_z")),
    ("SNS_TGT_ATT", ("q_x", "q_y", "q_z")),
    ("SNS_DOCK", ("contact",)),
    ("SNS_DCAM_POS", ("pos_x", "pos_y", "pos_z", "valid")),
    ("SNS_DCAM_ATT", ("q_x", "q_y", "q_z", "valid")),
)
EPHEMERIS_MESSAGES: UplinkGroup = (
    ("GND_EPH_W", ("w_x", "w_y", "w_z", "set")),
    ("GND_EPH_WDOT", ("wdot_x", "wdot_y", "wdot_z", "set")),
    ("GND_EPH_R", ("r_target", "set")),
    ("GND_EPH_E", ("earth_x", "earth_y", "earth_z", "set")),
)
COMMAND_MESSAGES: UplinkGroup = (("GND_CMD", ("command", "seq")),)
TICK_MESSAGES: UplinkGroup = (("GND_TICK", ("cycle", "sim_time")),)


def encode_group(icd: Icd, group: UplinkGroup, values: list[float]) -> list[tuple[int, bytes]]:
    """The frames of one group, encoded by ``icd`` (saturation, counter, CRC) from its values in order."""
    frames = []
    i = 0
    for name, signals in group:
        j = i + len(signals)
        frames.append(icd.encode(name, dict(zip(signals, values[i:j]))))
        i = j
    if i != len(values):
        raise ValueError(f"{group[0][0]}..: {len(values)} values for {i} signals")
    return frames


class World:
    def __init__(self, sc: Scenario) -> None:
        self.sc = sc
        vehicle_doc = load_vehicle_doc(sc.vehicle_path())
        truth_doc = dict(sc.section("truth"))
        if sc.ideal:
            truth_doc["thrusters"] = {**dict(truth_doc.get("thrusters", {})), "ideal": True}
        cfg = truth_config_from_mapping(vehicle_doc, truth_doc, path="scenario.truth")
        self.truth = Truth(cfg, sc.seed)
        self.vehicle = cfg.vehicle
        self.sensors = SensorSuite(self.vehicle.sensors)
        # Independent stream for the sensors (the truth draws its own from the seed).
        self.sensor_rng = np.random.default_rng(np.random.SeedSequence([sc.seed, 1]))
        self.ideal_sensors = sc.ideal
        self._first_measurement = True
        self._hold_point_switch = False   # set when the flight reports arrival at a hold point
        self._last_mode = -1
        self._eph_set = 0
        self._eph_every = max(1, int(round(EPHEMERIS_EVERY_S / sc.control_period_s)))
        self._pending_commands = list(sc.commands)
        self._cmd_seq = 0
        self.commands_sent = 0
        self.delta_v_mps = 0.0
        # Delivered and commanded, per mode and per use (ground_sim.dv_account); delta_v_mps stays the
        # delivered total it always was.
        self.dv = DeltaVAccount(str(sc.vehicle_path()), self.vehicle.mass_kg, {v: k for k, v in MODES.items()})
        self.cone_violations = 0
        self.hold_point_arrivals: list[dict[str, float]] = []
        self.cone_half_angle = self.vehicle.cone_half_angle_rad
        self._row_geometry = RowGeometry()
        snap = self.truth.snapshot()
        self.min_range_m = float(snap.range_m)
        self._snap = snap
        self.truth_judge = judge_for(sc, vehicle_doc, self.cone_half_angle, snap)  # contact, keep-out

    @property
    def t(self) -> float:
        return float(self.truth.t)

    # -- sensors -> frames -----------------------------------------------------------------
    def measure(self) -> Measurement:
        s = self._snap
        # Suites switch at hold points ([B21] §5.1) and, in the continuous SDRE approach (FINAL, no
        # hold points), when the range crosses a band: the same rule as the flight's navigation.
        switch = self._first_measurement or self._hold_point_switch or self._last_mode == MODE_FINAL
        self._first_measurement = self._hold_point_switch = False
        if self.ideal_sensors:
            # Perfect sensors (as in [B21] Table 6), with the same suite bookkeeping.
            suite = self.sensors.select(float(s.range_m), switch)
            dcam = dcam_tracks(float(s.range_m), self.sensors.cfg)
            return Measurement(s.t_s, suite, True, s.rho_m.copy(), s.rho_dot_mps.copy(), float(s.range_m),
                               s.q_cl.copy(), s.w_ci_body_rps.copy(), suite is Suite.WAC, s.q_ct.copy(),
                               dcam, s.rho_m.copy(), s.q_ct.copy())
        return self.sensors.measure(s, self.sensor_rng, hold_point_switch=switch)

    def note_status(self, status: dict[str, Any] | None) -> None:
        """Sensors switch suites only at hold points ([B21] §5.1): on the flight's arrival in HOLD."""
        if not status:
            return
        mode = int(status["mode"])
        if mode == MODE_HOLD and self._last_mode in (MODE_TRANSFER, MODE_GLIDESLOPE):
            self._hold_point_switch = True
            self._record_arrival()
        self._last_mode = mode

    def _record_arrival(self) -> None:
        """Truth error against the nominal hold point the flight has just arrived at (the nearest one)."""
        s = self._snap
        errors = [norm(s.rho_m - np.array(hp)) for hp in HOLD_POINTS_M[:-1]]
        k = int(np.argmin(errors))
        self.hold_point_arrivals.append({"hp": k, "t_s": round(float(s.t_s), 3), "error_m": errors[k],
                                         "speed_mps": norm(s.rho_dot_mps)})

    def uplink(self, k: int) -> list[tuple[UplinkGroup, list[float]]]:
        """What the ground sends before tick k, as (messages, their values in order): the sensors, the
        ephemeris when due, due commands. The one source of both the Python encoding (``uplink_frames``)
        and the compiled exchange (``ground_sim.exchange``)."""
        out = [(SENSOR_MESSAGES, self.sensor_values())]
        if k % self._eph_every == 0:
            out.append((EPHEMERIS_MESSAGES, self.ephemeris_values()))
        while self._pending_commands and self._pending_commands[0].t_s <= self.t + 1e-9:
            cmd = self._pending_commands.pop(0)
            self._cmd_seq = (self._cmd_seq + 1) & 0xFF
            out.append((COMMAND_MESSAGES, [float(COMMANDS[cmd.command]), float(self._cmd_seq)]))
            self.commands_sent += 1
        return out

    def uplink_frames(self, icd: Icd, k: int) -> list[tuple[int, bytes]]:
        """Everything the ground sends before tick k, encoded frame by frame (``uplink``)."""
        return [frame for group, values in self.uplink(k) for frame in encode_group(icd, group, values)]

    def ephemeris_values(self) -> list[float]:
        """Target ephemeris uplink in the target LVLH (what the flight needs for its ELERM), EPHEMERIS_MESSAGES."""
        s = self._snap
        self._eph_set = (self._eph_set + 1) & 0xF
        eph_set = float(self._eph_set)
        earth = (-s.r_em_l_m).tolist()  # r_em is the Moon w.r.t. the Earth
        return [*s.omega_li_rps.tolist(), eph_set, *s.omega_li_dot_rps2.tolist(), eph_set,
                norm(s.r_l_m), eph_set, *earth, eph_set]

    def sensor_values(self) -> list[float]:
        """One cycle's measurement as the values of SENSOR_MESSAGES, in order."""
        m = self.measure()
        x, y, z = m.rho_m.tolist()
        valid = float(m.rho_valid)
        dcam_valid = float(m.dcam_valid)
        return [
            x, y,
            z, float(SUITE_CODES[m.suite.value]), valid, valid, 1.0, 1.0, float(m.q_ct_valid),
            *m.rho_dot_mps.tolist(),
            *_vec_part(m.q_cl),
            *m.w_ci_body_rps.tolist(),
            *_vec_part(m.q_ct),
            # The docking mechanism's soft-capture indication: the capture ring touched, from the truth
            # judge's contact geometry (hulls touching at any instant so far; the mechanism latches it).
            float(self.truth_judge.contact is not None),
            *m.dcam_rho_m.tolist(), dcam_valid,
            *_vec_part(m.dcam_q_ct), dcam_valid,
        ]

    # -- truth -------------------------------------------------------------------------------
    def note_command(self, status: dict[str, Any] | None, force_n: Arr, torque_nm: Arr, on_times_s: Arr) -> None:
        """The flight's commanded wrench and on-times of the cycle about to be flown (Δv accounting)."""
        mode = int(status["mode"]) if status else None
        self.dv.command(mode, force_n, torque_nm, on_times_s)

    def step(self, on_times_s: Arr, period_s: float) -> str | None:
        res = self.truth.step(np.asarray(on_times_s, dtype=float), period_s)
        self.delta_v_mps += float(res.delta_v_mps)
        self.dv.deliver(res.impulse_ns)
        self._snap = self.truth.snapshot()
        self.min_range_m = min(self.min_range_m, float(self._snap.range_m))
        outside = self._outside_cone(self._snap)
        self.cone_violations += int(outside)
        contact = self.truth_judge.update(self._snap, outside)
        return res.events[0] if res.events else contact

    def _outside_cone(self, snap: TruthSnapshot) -> bool:
        """Outside the approach cone (axis p = -x_T) within the scenario's cone-check range (the judge's
        corridor test, ``judge.outside_corridor``)."""
        limit = self.sc.success.cone_range_m
        if limit <= 0.0 or snap.range_m > limit:
            return False
        return outside_corridor(snap, self.cone_half_angle)

    # -- telemetry and judgement -------------------------------------------------------------
    def telemetry_row(self, k: int, status: dict[str, Any], torque: Arr, force: Arr, on_times: Arr,
                      nav: dict[str, float]) -> list[Any]:
        s = self._snap
        nan = float("nan")
        # canonical q_c/l, pointing and relative-attitude angles compiled (the same bits as
        # pointing_error_deg / relative_attitude_deg); everything in the row is a plain float or int
        g = self._row_geometry(s.q_cl, s.rho_m, s.q_ct)
        q = g[0:4].tolist()
        return [
            k, self.t, int(status.get("mode", -1)), int(status.get("solver", -1)),
            int(status.get("reason", -1)), int(status.get("sdre_iter", -1)),
            *s.rho_m.tolist(), *s.rho_dot_mps.tolist(), float(s.range_m),
            *q, *s.w_cl_body_rps.tolist(),
            math.degrees(float(g[4])), math.degrees(float(g[5])),
            *torque.tolist(), *force.tolist(), *np.asarray(on_times, dtype=float).tolist(), self.delta_v_mps,
            int(nav.get("hp_index", -1)), int(nav.get("nav_status", -1)),
            *(nav.get(key, nan) for key in ("nav_x", "nav_y", "nav_z", "nav_vx", "nav_vy", "nav_vz",
                                            "sig_pos", "sig_vel")),
            SUITE_CODES[self.sensors.active.value],
            int(status.get("att_ref", -1)), int(status.get("tgt_att", -1)),
        ]

    def final_errors(self) -> dict[str, float]:
        s = self._snap
        if self.sc.success.kind == "attitude":
            att = pointing_error_deg(s)
            rate = math.degrees(norm(s.w_cl_body_rps))
        else:
            att = relative_attitude_deg(s)
            w_ct = s.w_cl_body_rps - mv(quat.dcm(s.q_ct), s.w_tl_body_rps)
            rate = math.degrees(norm(w_ct))
        return {
            "pos_err_m": norm(s.rho_pp_m),
            "speed_mps": norm(s.rho_pp_dot_mps),
            "att_err_deg": att,
            "rate_dps": rate,
        }

    def judge(self, final: dict[str, float]) -> str:
        ok = self.sc.success
        if ok.kind == "attitude":
            return "completed" if final["att_err_deg"] <= ok.att_err_deg else "failed"
        # Berthed means the ports touched inside the criteria (the truth judge's berthing contact), not a
        # state inside them with the ports apart: a flight that declares BERTHED short of contact, or a run
        # that ends near the port, is a timeout.
        contact = self.truth_judge.contact
        touched = contact is not None and contact["kind"] == "berthing"
        berthed = (touched and final["pos_err_m"] <= ok.pos_err_m and final["speed_mps"] <= ok.speed_mps
                   and final["att_err_deg"] <= ok.att_err_deg and final["rate_dps"] <= ok.rate_dps
                   and self.cone_violations == 0)
        return "berthed" if berthed else "timeout"
