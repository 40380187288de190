"""Typed models of the scenario and vehicle files: every field, its type, its unit and its range.

A scenario is validated whole at load, before any run directory or process exists: each number is
finite and within physical bounds, and what the ground puts on the bus (initial relative state, rates,
command times, the tick's simulated time) within the signal range of the ICD's DBC, so that nothing is
clamped on the wire without a word. Unknown and duplicate keys are errors. The JSON Schema of
:class:`ScenarioFile` (``ground-sim scenario-schema``) lets editors complete scenario files.

The ``faults:`` entries are the models of ``ground_sim.faults``; the ``dispersions:`` section is validated by
``ground_sim.dispersion_model`` at the same time.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from ground_sim import faults as fault_models
from ground_sim import icd
from ground_sim.dynamics.constants import MOON_ECC_DEFAULT

#: Control (= PWM) periods the flight node accepts (GNC_NODE_PERIOD_MIN_S / _MAX_S, flight_sw/include/gnc/node.h).
PERIOD_MIN_S, PERIOD_MAX_S = 0.05, 1.0
#: Top-level sections reserved for work in progress: named in the error instead of "unknown field".
RESERVED_SECTIONS: dict[str, str] = {}
START_MODES = ("init", "final")
#: Ground commands a scenario may schedule: the ICD's GND_CMD.command values except NONE.
COMMANDS = tuple(name for name in icd.COMMANDS if name != "NONE")
SUCCESS_KINDS = ("attitude", "berthing")


def wire_range(message: str, signal: str) -> tuple[float, float]:
    """The [minimum, maximum] of one DBC signal: what the codec can carry without clamping."""
    sig = icd.load_database().get_message_by_name(message).get_signal_by_name(signal)
    assert sig.minimum is not None and sig.maximum is not None, f"{message}.{signal} has no range in the DBC"
    return float(sig.minimum), float(sig.maximum)


POS_LO, POS_HI = wire_range("SNS_POS_XY", "pos_x")
VEL_LO, VEL_HI = wire_range("SNS_VEL", "vel_x")
RATE_LO, RATE_HI = wire_range("SNS_RATE", "rate_x")
SIM_TIME_MAX_S = wire_range("GND_TICK", "sim_time")[1]

# Strict: YAML `true` or "3" is not a number; ints are fine where a float is expected.
Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]


def F(default: Any = ..., **kw: Any) -> Any:
    """A finite, strictly numeric field (no bool, no string) with bounds and a description."""
    return Field(default, strict=True, allow_inf_nan=False, **kw)


Length = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1000.0, le=1000.0)]  # body-frame offsets [m]
Unit = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1.0, le=1.0)]
Vec3 = tuple[Length, Length, Length]
Dir3 = tuple[Unit, Unit, Unit]
Pos = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=POS_LO, le=POS_HI)]
Vel = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=VEL_LO, le=VEL_HI)]
Rate = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=RATE_LO, le=RATE_HI)]
Frac = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=1.0)]
Deg3 = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=90.0)]
LimitRate = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=RATE_HI)]
StateEl = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-2.0e9, le=2.0e9)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _unit_norm(v: tuple[float, ...], tol: float) -> float | None:
    n = math.sqrt(sum(x * x for x in v))
    return None if abs(n - 1.0) <= tol else n


# -- vehicle file -----------------------------------------------------------------------------------
class ThrusterPlacement(Model):
    position_m: Vec3 = Field(description="thruster position in chaser body axes [m]")
    direction: Dir3 = Field(description="unit force direction in chaser body axes")

    @model_validator(mode="after")
    def _unit(self) -> ThrusterPlacement:
        n = _unit_norm(self.direction, 1e-6)
        if n is not None:
            raise ValueError(f"direction: expected a unit vector, got norm {n:g}")
        return self


class Efficiency(Model):
    c1: float = F(ge=0.0, le=1000.0, description="efficiency model constant c1")
    c2: float = F(ge=0.0, le=1000.0, description="efficiency model constant c2")


class EfficiencyNoise(Model):
    sigma_min: Frac
    coef1: float = F(ge=0.0, le=10.0)
    coef2: float = F(ge=-10.0, le=10.0)
    sigma_sat: Frac


class Misalignment(Model):
    internal_sigma_deg: float = F(ge=0.0, le=10.0)
    external_max_deg: float = F(ge=0.0, le=10.0)


class RiseFall(Model):
    time_constant_s: float = F(ge=0.0, le=1.0)
    delay_s: float = F(ge=0.0, le=1.0)


class Thrusters(Model):
    force_n: float = F(gt=0.0, le=10000.0, description="thrust of one thruster [N]")
    layout: list[ThrusterPlacement] = Field(min_length=icd.THRUSTER_COUNT, max_length=icd.THRUSTER_COUNT,
                                            description="one entry per thruster of the ICD, in ICD order")
    min_on_time_s: float = F(ge=0.0, le=1.0)
    min_off_time_s: float = F(ge=0.0, le=1.0)
    efficiency: Efficiency
    efficiency_noise: EfficiencyNoise
    misalignment: Misalignment
    rise_fall: RiseFall


class Sensors(Model):
    ang_px_rad: float = F(gt=0.0, le=0.1)
    isl_min_range_m: float = F(gt=0.0, le=POS_HI)
    wac_max_range_m: float = F(gt=0.0, le=POS_HI)
    isl_range_sigma_frac: Frac
    far_lateral_frac_of_size: float = F(ge=0.0, le=100.0)
    wac_range_sigma_frac: Frac
    wac_lateral_sigma_frac: Frac
    wac_attitude_max_deg: float = F(ge=0.0, le=180.0)
    velocity_noise_sigma_per_s: float = F(ge=0.0, le=10.0)
    rate_noise_sigma_per_s: float = F(ge=0.0, le=10.0)
    attitude_sigma_deg: float = F(ge=0.0, le=180.0)
    dcam_max_range_m: float = F(ge=0.0, le=100.0)
    dcam_pos_floor_m: float = F(ge=0.0, le=10.0)
    dcam_pos_frac: Frac
    dcam_attitude_sigma_deg: float = F(ge=0.0, le=180.0)

    @model_validator(mode="after")
    def _bands(self) -> Sensors:
        if self.wac_max_range_m >= self.isl_min_range_m:
            raise ValueError(f"wac_max_range_m: expected < isl_min_range_m ({self.isl_min_range_m:g}), "
                             f"got {self.wac_max_range_m:g}")
        return self


Inertia = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0.0, le=1.0e9)]


class Chaser(Model):
    mass_kg: float = F(gt=0.0, le=1.0e6, description="chaser mass [kg]")
    inertia_kgm2: tuple[Inertia, Inertia, Inertia] = Field(description="principal moments of inertia [kg m^2]")
    radius_m: float = F(gt=0.0, le=100.0)
    length_m: float = F(gt=0.0, le=100.0)
    docking_port_m: Vec3
    thrusters: Thrusters
    sensors: Sensors

    @model_validator(mode="after")
    def _triangle(self) -> Chaser:
        ix, iy, iz = self.inertia_kgm2
        if ix > iy + iz or iy > ix + iz or iz > ix + iy:
            raise ValueError(f"inertia_kgm2: principal moments violate the triangle inequality: {list(self.inertia_kgm2)}")
        return self


class LimitCycle(Model):
    amplitude_deg: tuple[Deg3, Deg3, Deg3]
    rate_rps: tuple[LimitRate, LimitRate, LimitRate]
    phase: tuple[Frac, Frac, Frac] = Field(description="fraction of a period per axis")

    @model_validator(mode="after")
    def _rates(self) -> LimitCycle:
        for i in range(3):
            if self.amplitude_deg[i] > 0.0 and self.rate_rps[i] == 0.0:
                raise ValueError(f"rate_rps[{i}]: expected > 0 where the amplitude is non-zero, got 0")
        return self


class Target(Model):
    length_m: float = F(gt=0.0, le=1000.0)
    docking_port_m: Vec3
    approach_cone_half_angle_deg: float = F(gt=0.0, le=90.0)
    attitude_limit_cycle: LimitCycle


class VehicleFile(Model):
    """A vehicle file (``vehicles/*.yaml``): the chaser and the target, SI units."""

    chaser: Chaser
    target: Target


# -- scenario file ----------------------------------------------------------------------------------
class Moon(Model):
    ecc: float = F(MOON_ECC_DEFAULT, ge=0.0, le=0.9)
    nu0_rad: float = F(0.0, ge=-2 * math.pi, le=2 * math.pi)


class TargetOrbit(Model):
    mean_anomaly_deg: float | None = F(None, ge=-360.0, le=360.0,
                                       description="NRHO mean anomaly of the target at t = 0 [deg]")
    state_m_mps: tuple[StateEl, StateEl, StateEl, StateEl, StateEl, StateEl] | None = Field(
        default=None, description="target state [x, y, z, vx, vy, vz] in the Moon frame [m, m/s]")

    @model_validator(mode="after")
    def _one(self) -> TargetOrbit:
        if (self.mean_anomaly_deg is None) == (self.state_m_mps is None):
            raise ValueError("give either mean_anomaly_deg or state_m_mps (one of them)")
        return self


class ChaserState(Model):
    rho_m: tuple[Pos, Pos, Pos] = Field(description="relative position in LVLH [m] (SNS_POS range)")
    rho_dot_mps: tuple[Vel, Vel, Vel] = Field(default=(0.0, 0.0, 0.0),
                                              description="relative velocity in LVLH [m/s] (SNS_VEL range)")
    q_cl: tuple[Unit, Unit, Unit, Unit] = Field(default=(1.0, 0.0, 0.0, 0.0),
                                                description="attitude chaser w.r.t. LVLH, scalar first")
    w_cl_rps: tuple[Rate, Rate, Rate] = Field(default=(0.0, 0.0, 0.0),
                                              description="rate w.r.t. LVLH in chaser axes [rad/s] (SNS_RATE range)")

    @model_validator(mode="after")
    def _unit(self) -> ChaserState:
        n = _unit_norm(self.q_cl, 1e-2)
        if n is not None:
            raise ValueError(f"q_cl: expected a unit quaternion (within 1 %), got norm {n:g}")
        return self


class TruthThrusters(Model):
    ideal: Annotated[bool, Strict()] = False


class Integrator(Model):
    rtol: float = F(1e-11, ge=1e-14, le=1e-6)
    max_step_s: float = F(0.0, ge=0.0, le=1.0e4, description="0: no step limit")


class Truth(Model):
    moon: Moon = Moon()
    target: TargetOrbit
    chaser: ChaserState
    thrusters: TruthThrusters = TruthThrusters()
    integrator: Integrator = Integrator()


class Flight(Model):
    start_mode: Literal["init", "final"] = "init"


class CommandEntry(Model):
    t_s: float = F(ge=0.0, le=SIM_TIME_MAX_S, description="send at the first cycle with t >= t_s [s]")
    command: str = Field(json_schema_extra={"enum": list(COMMANDS)},
                         description="a GND_CMD command of the ICD")

    @model_validator(mode="after")
    def _known(self) -> CommandEntry:
        if self.command not in COMMANDS:
            raise ValueError(f"command: expected one of {', '.join(COMMANDS)}, got {self.command!r}")
        return self


class SuccessCriteria(Model):
    kind: Literal["attitude", "berthing"]
    att_err_deg: float = F(0.5, gt=0.0, le=180.0)
    pos_err_m: float = F(0.10, gt=0.0, le=1000.0)
    speed_mps: float = F(0.01, gt=0.0, le=VEL_HI)
    rate_dps: float = F(0.05, gt=0.0, le=180.0)
    cone_range_m: float = F(0.0, ge=0.0, le=POS_HI, description="0: no cone check")
    keepout_radius_m: float = F(100.0, ge=0.0, le=POS_HI,
                                description="keep-out sphere about the target centre [m]; default: HP3's range, "
                                            "the largest sphere the [B21] plan enters only in the corridor")


Seed = Annotated[int, Strict(), Field(ge=0, le=2**63 - 1)]


class ScenarioFile(Model):
    """A scenario file: what to fly, for how long, and what counts as success."""

    model_config = ConfigDict(extra="forbid", frozen=True, title="ground-sim scenario")

    name: Annotated[str, Strict(), Field(min_length=1, max_length=200)]
    description: Annotated[str, Strict(), Field(max_length=2000)] = ""
    seed: Seed
    duration_s: float = F(gt=0.0, le=SIM_TIME_MAX_S,
                          description="simulated time [s]; at most the GND_TICK sim_time range")
    control_period_s: float = F(ge=PERIOD_MIN_S, le=PERIOD_MAX_S, description="control (= PWM) period [s]")
    ideal: Annotated[bool, Strict()] = False
    vehicle: Annotated[str, Strict(), Field(min_length=1)] = Field(
        default="heracles_lae", description="packaged vehicle name or a path to a vehicle YAML file")
    truth: Truth
    flight: Flight = Flight()
    commands: list[CommandEntry] = []
    success: SuccessCriteria
    faults: list[fault_models.FaultSpec] = Field(default=[], max_length=fault_models.MAX_FAULTS,
                                                 description="faults injected by the ground (ground_sim.faults)")
    # Dispersions go here as a typed section (see RESERVED_SECTIONS).

    @model_validator(mode="after")
    def _times(self) -> ScenarioFile:
        if self.duration_s < self.control_period_s:
            raise ValueError(f"duration_s: expected >= control_period_s ({self.control_period_s:g} s), "
                             f"got {self.duration_s:g}")
        for i, (a, b) in enumerate(zip(self.commands, self.commands[1:])):
            if b.t_s < a.t_s:
                raise ValueError(f"commands[{i + 1}].t_s: commands must be in time order ({b.t_s:g} < {a.t_s:g})")
        for i, c in enumerate(self.commands):
            if c.t_s > self.duration_s:
                raise ValueError(f"commands[{i}].t_s: after the end of the run ({c.t_s:g} > {self.duration_s:g} s)")
        fault_models.check_windows(self.faults, self.duration_s)
        return self
