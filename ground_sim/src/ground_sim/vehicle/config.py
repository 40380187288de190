"""Vehicle configuration (``vehicles/*.yaml``) as typed, validated dataclasses, SI units.

Errors are ``ground_sim.validate.ConfigError`` naming the dotted field path and the bad value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim import validate as v
from ground_sim.dynamics.vec3 import norm
from ground_sim.icd import THRUSTER_COUNT

Arr = NDArray[np.float64]
DEFAULT_VEHICLE = "heracles_lae.yaml"


@dataclass(frozen=True)
class ThrusterConfig:
    force_n: float
    positions_m: Arr            # (16, 3) body axes
    directions: Arr             # (16, 3) unit force directions, body axes
    min_on_time_s: float
    min_off_time_s: float
    c1: float
    c2: float
    sigma_min: float
    sigma_coef1: float
    sigma_coef2: float
    sigma_sat: float
    internal_sigma_rad: float
    external_max_rad: float
    time_constant_s: float
    delay_s: float


@dataclass(frozen=True)
class SensorConfig:
    ang_px_rad: float
    isl_min_range_m: float
    wac_max_range_m: float
    isl_range_sigma_frac: float
    far_lateral_frac_of_size: float
    wac_range_sigma_frac: float
    wac_lateral_sigma_frac: float
    wac_attitude_max_rad: float
    velocity_noise_sigma_per_s: float
    rate_noise_sigma_per_s: float
    attitude_sigma_rad: float
    target_length_m: float
    dcam_max_range_m: float         # docking camera: tracked below this range (0: no docking camera)
    dcam_pos_floor_m: float         # its position error per axis, 1 sigma = floor + frac * range
    dcam_pos_frac: float
    dcam_attitude_sigma_rad: float  # its relative-attitude error per axis, 1 sigma


@dataclass(frozen=True)
class LimitCycleConfig:
    amplitude_rad: Arr          # (3,)
    rate_rps: Arr               # (3,)
    phase: Arr                  # (3,) fraction of a period


@dataclass(frozen=True)
class VehicleConfig:
    mass_kg: float
    inertia_kgm2: Arr           # (3, 3) principal axes, diagonal
    chaser_port_m: Arr          # r_pc, chaser body axes
    thrusters: ThrusterConfig
    sensors: SensorConfig
    target_length_m: float
    target_port_m: Arr          # r_pt, target body axes
    cone_half_angle_rad: float
    target_attitude: LimitCycleConfig


def _thrusters(node: Any, path: str) -> ThrusterConfig:
    n = v.mapping(node, path)
    layout = v.get(n, "layout", path)
    lp = f"{path}.layout"
    if not isinstance(layout, list) or len(layout) != THRUSTER_COUNT:
        raise v.ConfigError(lp, f"expected a list of {THRUSTER_COUNT} thrusters (the ICD's), got {layout!r:.60}")
    pos, dirs = [], []
    for i, item in enumerate(layout):
        ip = f"{lp}[{i}]"
        m = v.mapping(item, ip)
        v.reject_unknown(m, ("position_m", "direction"), ip)
        pos.append(v.vector(m, "position_m", ip, 3))
        d = v.vector(m, "direction", ip, 3)
        nd = norm(d)
        if abs(nd - 1.0) > 1e-6:
            raise v.ConfigError(f"{ip}.direction", f"expected a unit vector, got norm {nd:g}")
        dirs.append(d / nd)
    eff = v.mapping(v.get(n, "efficiency", path), f"{path}.efficiency")
    sig = v.mapping(v.get(n, "efficiency_noise", path), f"{path}.efficiency_noise")
    mis = v.mapping(v.get(n, "misalignment", path), f"{path}.misalignment")
    rf = v.mapping(v.get(n, "rise_fall", path), f"{path}.rise_fall")
    sp = f"{path}.efficiency_noise"
    return ThrusterConfig(
        force_n=v.number(n, "force_n", path, lo=0.0, lo_open=True),
        positions_m=np.array(pos), directions=np.array(dirs),
        min_on_time_s=v.number(n, "min_on_time_s", path, lo=0.0),
        min_off_time_s=v.number(n, "min_off_time_s", path, lo=0.0),
        c1=v.number(eff, "c1", f"{path}.efficiency", lo=0.0),
        c2=v.number(eff, "c2", f"{path}.efficiency", lo=0.0),
        sigma_min=v.number(sig, "sigma_min", sp, lo=0.0),
        sigma_coef1=v.number(sig, "coef1", sp, lo=0.0),
        sigma_coef2=v.number(sig, "coef2", sp),
        sigma_sat=v.number(sig, "sigma_sat", sp, lo=0.0),
        internal_sigma_rad=math.radians(v.number(mis, "internal_sigma_deg", f"{path}.misalignment", lo=0.0, hi=10.0)),
        external_max_rad=math.radians(v.number(mis, "external_max_deg", f"{path}.misalignment", lo=0.0, hi=10.0)),
        time_constant_s=v.number(rf, "time_constant_s", f"{path}.rise_fall", lo=0.0, hi=1.0),
        delay_s=v.number(rf, "delay_s", f"{path}.rise_fall", lo=0.0, hi=1.0),
    )


def _sensors(node: Any, path: str, target_length_m: float) -> SensorConfig:
    n = v.mapping(node, path)
    pos = {"lo": 0.0, "lo_open": True}
    nn = {"lo": 0.0}
    cfg = SensorConfig(
        ang_px_rad=v.number(n, "ang_px_rad", path, **pos),
        isl_min_range_m=v.number(n, "isl_min_range_m", path, **pos),
        wac_max_range_m=v.number(n, "wac_max_range_m", path, **pos),
        isl_range_sigma_frac=v.number(n, "isl_range_sigma_frac", path, **nn),
        far_lateral_frac_of_size=v.number(n, "far_lateral_frac_of_size", path, **nn),
        wac_range_sigma_frac=v.number(n, "wac_range_sigma_frac", path, **nn),
        wac_lateral_sigma_frac=v.number(n, "wac_lateral_sigma_frac", path, **nn),
        wac_attitude_max_rad=math.radians(v.number(n, "wac_attitude_max_deg", path, lo=0.0, hi=180.0)),
        velocity_noise_sigma_per_s=v.number(n, "velocity_noise_sigma_per_s", path, **nn),
        rate_noise_sigma_per_s=v.number(n, "rate_noise_sigma_per_s", path, **nn),
        attitude_sigma_rad=math.radians(v.number(n, "attitude_sigma_deg", path, lo=0.0, hi=180.0)),
        target_length_m=target_length_m,
        dcam_max_range_m=v.number(n, "dcam_max_range_m", path, **nn),
        dcam_pos_floor_m=v.number(n, "dcam_pos_floor_m", path, **nn),
        dcam_pos_frac=v.number(n, "dcam_pos_frac", path, **nn),
        dcam_attitude_sigma_rad=math.radians(v.number(n, "dcam_attitude_sigma_deg", path, lo=0.0, hi=180.0)),
    )
    if cfg.wac_max_range_m >= cfg.isl_min_range_m:
        raise v.ConfigError(f"{path}.wac_max_range_m",
                            f"expected < isl_min_range_m ({cfg.isl_min_range_m:g}), got {cfg.wac_max_range_m:g}")
    return cfg


def _limit_cycle(node: Any, path: str) -> LimitCycleConfig:
    n = v.mapping(node, path)
    amp = np.radians(v.vector(n, "amplitude_deg", path, 3, lo=0.0, hi=90.0))
    rate = v.vector(n, "rate_rps", path, 3, lo=0.0)
    for i in range(3):
        if amp[i] > 0.0 and rate[i] == 0.0:
            raise v.ConfigError(f"{path}.rate_rps[{i}]", "expected > 0 where the amplitude is non-zero, got 0")
    return LimitCycleConfig(amplitude_rad=amp, rate_rps=rate, phase=v.vector(n, "phase", path, 3))


def vehicle_from_mapping(doc: Mapping[str, Any], path: str = "vehicle") -> VehicleConfig:
    """Validate a parsed vehicle document (``chaser`` and ``target`` sections)."""
    root = v.mapping(doc, path)
    cp, tp = f"{path}.chaser", f"{path}.target"
    c = v.mapping(v.get(root, "chaser", path), cp)
    t = v.mapping(v.get(root, "target", path), tp)
    inertia = v.vector(c, "inertia_kgm2", cp, 3, lo=0.0, lo_open=True)
    ix, iy, iz = inertia
    # A rigid body's principal moments obey the triangle inequality.
    if ix > iy + iz or iy > ix + iz or iz > ix + iy:
        raise v.ConfigError(f"{cp}.inertia_kgm2", f"principal moments violate the triangle inequality: {list(inertia)}")
    length = v.number(t, "length_m", tp, lo=0.0, lo_open=True)
    return VehicleConfig(
        mass_kg=v.number(c, "mass_kg", cp, lo=0.0, lo_open=True),
        inertia_kgm2=np.diag(inertia),
        chaser_port_m=v.vector(c, "docking_port_m", cp, 3),
        thrusters=_thrusters(v.get(c, "thrusters", cp), f"{cp}.thrusters"),
        sensors=_sensors(v.get(c, "sensors", cp), f"{cp}.sensors", length),
        target_length_m=length,
        target_port_m=v.vector(t, "docking_port_m", tp, 3),
        cone_half_angle_rad=math.radians(v.number(t, "approach_cone_half_angle_deg", tp, lo=0.0, lo_open=True,
                                                  hi=90.0)),
        target_attitude=_limit_cycle(v.get(t, "attitude_limit_cycle", tp), f"{tp}.attitude_limit_cycle"),
    )


def load_vehicle_doc(source: str | Path | None = None) -> Mapping[str, Any]:
    """The parsed YAML of a vehicle file (default: the packaged HERACLES LAE file)."""
    if source is None:
        text = resources.files("ground_sim").joinpath("vehicles", DEFAULT_VEHICLE).read_text()
    else:
        text = Path(source).read_text()
    doc = v.load_yaml(text)
    return v.mapping(doc, "vehicle")


def load_vehicle(source: str | Path | None = None) -> VehicleConfig:
    return vehicle_from_mapping(load_vehicle_doc(source))
