"""The vehicle's physical facts for the flight, as a generated C header (flight_sw/src/tables/vehicle_params.h).

The vehicle file (``vehicles/heracles_lae.yaml``, read by :mod:`ground_sim.vehicle.config`) is the one
source of the chaser's mass, inertia, size, docking port and thrusters, the target's size, port and
approach cone, and the sensor parameters. The flight takes every one of those it uses from this header
(``#define`` constants: they size arrays and initialise static data); GNC tuning derived from them
(gains, gates, limits, margins) stays in the flight modules that own it. The provenance names the file
and its sha256, so any edit of the vehicle file shows as drift until the header is regenerated.
"""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

from ground_sim.tables.cgen import c_double, emit_header
from ground_sim import validate as v
from ground_sim.vehicle.config import DEFAULT_VEHICLE, VehicleConfig, load_vehicle, load_vehicle_doc
from ground_sim.vehicle.thrusters import ideal_valves

VEHICLE_PATH = "flight_sw/src/tables/vehicle_params.h"


def _vehicle_bytes(source: str | Path | None) -> bytes:
    if source is None:
        return resources.files("ground_sim").joinpath("vehicles", DEFAULT_VEHICLE).read_bytes()
    return Path(source).read_bytes()


def _defines(veh: VehicleConfig, raw: dict[str, float]) -> list[tuple[str, str, str]]:
    """(name, C literal, comment) of every constant, in header order."""
    th, se = veh.thrusters, veh.sensors
    ideal = ideal_valves(th)
    out: list[tuple[str, str, str]] = [
        ("MASS_KG", c_double(veh.mass_kg), "chaser mass [kg] (chaser.mass_kg)"),
    ]
    for i, axis in enumerate("XYZ"):
        out.append((f"INERTIA_{axis}_KGM2", c_double(veh.inertia_kgm2[i, i]),
                    f"chaser principal moment about body {axis.lower()} [kg m^2] (chaser.inertia_kgm2[{i}])"))
    out.append(("CHASER_RADIUS_M", c_double(raw["radius_m"]), "chaser cylinder radius [m] (chaser.radius_m)"))
    for i, axis in enumerate("XYZ"):
        out.append((f"CHASER_PORT_{axis}_M", _literal(veh.chaser_port_m[i]),
                    f"chaser docking port r_pc, body {axis.lower()} [m] (chaser.docking_port_m[{i}])"))
    count = len(th.positions_m)
    out += [
        ("THRUSTER_COUNT", f"{count}U", "reaction-control thrusters (chaser.thrusters.layout)"),
        ("THRUSTER_MIN_ON_S", c_double(th.min_on_time_s),
         "shortest on-time the valves make; shorter commands are dropped [s] (thrusters.min_on_time_s)"),
        ("THRUSTER_EFF_C1", c_double(th.c1), "impulse-bit efficiency c1, [B21] eq 26 [-] (thrusters.efficiency.c1)"),
        ("THRUSTER_EFF_C2", c_double(th.c2), "impulse-bit efficiency c2, [B21] eq 26 [-] (thrusters.efficiency.c2)"),
        # The simulator's ideal valves (scenario ideal: true), for a flight configured for them.
        ("THRUSTER_IDEAL_MIN_ON_S", c_double(ideal.min_on_time_s),
         "ideal valves: shortest on-time they make [s] (vehicle.thrusters.ideal_valves)"),
        ("THRUSTER_IDEAL_EFF_C1", c_double(ideal.c1),
         "ideal valves: efficiency c1, 0 = eta 1 [-] (vehicle.thrusters.ideal_valves)"),
        ("THRUSTER_IDEAL_EFF_C2", c_double(ideal.c2),
         "ideal valves: efficiency c2 [-] (vehicle.thrusters.ideal_valves)"),
        ("TARGET_LENGTH_M", c_double(veh.target_length_m), "target length [m] (target.length_m)"),
    ]
    for i, axis in enumerate("XYZ"):
        out.append((f"TARGET_PORT_{axis}_M", _literal(veh.target_port_m[i]),
                    f"target docking port r_pt, target body {axis.lower()} [m] (target.docking_port_m[{i}])"))
    out += [
        ("CONE_HALF_ANGLE_DEG", c_double(raw["cone_deg"]),
         "approach cone half-angle [deg] (target.approach_cone_half_angle_deg)"),
        ("ANG_PX_RAD", c_double(se.ang_px_rad), "NAC pixel angular size [rad] (sensors.ang_px_rad)"),
        ("ISL_MIN_RANGE_M", c_double(se.isl_min_range_m), "ISL + NAC above this range [m] (sensors.isl_min_range_m)"),
        ("WAC_MAX_RANGE_M", c_double(se.wac_max_range_m), "WAC below this range [m] (sensors.wac_max_range_m)"),
        ("ISL_RANGE_SIGMA_FRAC", c_double(se.isl_range_sigma_frac),
         "ISL range error, 1 sigma per metre of range [-] (sensors.isl_range_sigma_frac)"),
        ("FAR_LATERAL_FRAC_OF_SIZE", c_double(se.far_lateral_frac_of_size),
         "NAC lateral error per target length [-] (sensors.far_lateral_frac_of_size)"),
        ("WAC_RANGE_SIGMA_FRAC", c_double(se.wac_range_sigma_frac),
         "WAC range error, 1 sigma per metre of range [-] (sensors.wac_range_sigma_frac)"),
        ("WAC_ATTITUDE_MAX_DEG", c_double(raw["wac_att_deg"]),
         "WAC relative-attitude error bound [deg] (sensors.wac_attitude_max_deg)"),
        ("DCAM_MAX_RANGE_M", c_double(se.dcam_max_range_m),
         "docking camera below this range [m] (sensors.dcam_max_range_m)"),
        ("DCAM_POS_FLOOR_M", c_double(se.dcam_pos_floor_m),
         "docking camera position error, 1 sigma floor per axis [m] (sensors.dcam_pos_floor_m)"),
        ("DCAM_POS_FRAC", c_double(se.dcam_pos_frac),
         "docking camera position error, 1 sigma per metre of range [-] (sensors.dcam_pos_frac)"),
        ("DCAM_ATTITUDE_SIGMA_DEG", c_double(raw["dcam_att_deg"]),
         "docking camera relative-attitude error, 1 sigma per axis [deg] (sensors.dcam_attitude_sigma_deg)"),
        ("VELOCITY_NOISE_SIGMA_PER_S", c_double(se.velocity_noise_sigma_per_s),
         "velocity error per metre of position error, eq 23 [1/s] (sensors.velocity_noise_sigma_per_s)"),
    ]
    return out


def _raw_numbers(source: str | Path | None) -> dict[str, float]:
    """Values the flight takes as the file writes them: chaser.radius_m (VehicleConfig models the thruster
    layout, not the hull) and the angles in degrees (no degree -> radian -> degree round trip)."""
    doc = load_vehicle_doc(source)
    c = v.mapping(v.get(doc, "chaser", "vehicle"), "vehicle.chaser")
    t = v.mapping(v.get(doc, "target", "vehicle"), "vehicle.target")
    s = v.mapping(v.get(c, "sensors", "vehicle.chaser"), "vehicle.chaser.sensors")
    return {"radius_m": v.number(c, "radius_m", "vehicle.chaser", lo=0.0, lo_open=True),
            "cone_deg": v.number(t, "approach_cone_half_angle_deg", "vehicle.target"),
            "wac_att_deg": v.number(s, "wac_attitude_max_deg", "vehicle.chaser.sensors"),
            "dcam_att_deg": v.number(s, "dcam_attitude_sigma_deg", "vehicle.chaser.sensors")}


def _literal(x: float) -> str:
    text = c_double(x)
    return f"({text})" if text.startswith("-") else text  # a macro's negative value in parentheses


def vehicle_params_header(source: str | Path | None = None) -> str:
    """The header text for vehicle file ``source`` (default: the packaged HERACLES LAE file)."""
    veh = load_vehicle(source)
    label = Path(source).name if source is not None else f"{DEFAULT_VEHICLE} (packaged)"
    lines = []
    for name, value, comment in _defines(veh, _raw_numbers(source)):
        lines.append(f"/** {comment} */")
        lines.append(f"#define GNC_VEHICLE_{name} {value}")
    data = "\n".join(lines) + "\n"
    inputs = {"vehicle": label, "vehicle_sha256": hashlib.sha256(_vehicle_bytes(source)).hexdigest()}
    return emit_header(title="Physical facts of the chaser, the target and the sensors (the vehicle file).",
                       guard="GNC_VEHICLE_PARAMS_H", provenance_macro="GNC_VEHICLE_PARAMS_PROVENANCE",
                       generator="ground_sim.tables", inputs=inputs, data_text=data,
                       regenerate_hint="ground-sim tables generate",
                       doc="Source: ground_sim/src/ground_sim/vehicles/heracles_lae.yaml (provenance: file and sha256).\n"
                           "SI units unless the name says otherwise; body axes are principal axes at the CoM.")
