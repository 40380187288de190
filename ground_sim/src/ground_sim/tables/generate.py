"""The generated C tables: what goes into each file and where it lives.

``generate_all()`` returns {repository-relative path: file text} for every generated table; the CLI writes
them (``ground-sim tables generate``) or compares them with the committed files (``--check``), and the
drift test does the same into a temporary directory. Formats are the hand-written headers in
flight_sw/src/tables/ (thruster_lut.h, glideslope_table.h, transfer_table.h); the ICD's choice counts
(icd/c/gnc_icd_choices.h) and the vehicle's physical constants (flight_sw/src/tables/vehicle_params.h)
are generated headers of their own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING
from pathlib import Path

import numpy as np
import scipy

from ground_sim.tables import GENERATOR_VERSION
from ground_sim.tables.cgen import c_array, c_double, digest, emit_file, join_defs, struct_fields
from ground_sim.tables.thruster_lut import ThrusterLayout, build_failed_luts, build_lut, layout_from_vehicle
from ground_sim.timeline import GLS_ARCS, GLS_DURATION_S, GLS_HANDOVER_M, HOLD_POINTS_M, LEG_TOF_S

GENERATOR = "ground_sim.tables"
LUT_PATH = "flight_sw/src/tables/thruster_lut.c"
LUT_FAILED_PATH = "flight_sw/src/tables/thruster_lut_failed.c"
if TYPE_CHECKING:
    from ground_sim.tables.mission import Mission

GLS_PATH = "flight_sw/src/tables/glideslope_table.c"
XFER_PATH = "flight_sw/src/tables/transfer_table.c"
THRUSTER_COUNT = 16  # GNC_THRUSTER_COUNT in thruster_lut.h
GLS_MAX_NODES = 16  # GNC_GLS_MAX_NODES in glideslope_table.h
XFER_LEG_COUNT = 3  # GNC_XFER_LEG_COUNT in transfer_table.h


def layout_digest(layout: ThrusterLayout) -> str:
    text = c_double(layout.force_n) + c_array(layout.positions_m) + c_array(layout.directions)
    return digest(text)


def thruster_lut_c(layout: ThrusterLayout, vehicle_label: str) -> str:
    if layout.count != THRUSTER_COUNT:
        raise ValueError(f"thrusters.layout: the flight format holds {THRUSTER_COUNT} thrusters, got {layout.count}")
    lut = build_lut(layout)
    data = join_defs([
        f"const double gnc_thruster_force_n = {c_double(layout.force_n)};\n",
        f"const double gnc_thruster_position_m[GNC_THRUSTER_COUNT][3] = {c_array(layout.positions_m, '', 3)};\n",
        f"const double gnc_thruster_direction[GNC_THRUSTER_COUNT][3] = {c_array(layout.directions, '', 3)};\n",
        "/* rows: Fx, Fy, Fz [per N], Nx, Ny, Nz [per N*m]; columns: thrusters 0..15 */",
        f"const double gnc_thruster_lut_pos[GNC_ALLOC_AXES][GNC_THRUSTER_COUNT] = {c_array(lut.pos, '', 4)};\n",
        f"const double gnc_thruster_lut_neg[GNC_ALLOC_AXES][GNC_THRUSTER_COUNT] = {c_array(lut.neg, '', 4)};",
    ])
    inputs = {"vehicle": vehicle_label, "thruster_data_sha256": layout_digest(layout),
              "method": "B21 eq33 min sum duty per signed unit demand, then min max duty, support re-solved",
              "solver": f"HiGHS via scipy {scipy.__version__}"}
    return emit_file(title="Thruster allocation look-up table ([B21] eq 33, seed notes G10).",
                     header="thruster_lut.h", provenance_symbol="gnc_thruster_lut_provenance", generator=GENERATOR,
                     inputs=inputs, data_text=data, regenerate_hint="ground-sim tables generate")


def thruster_lut_failed_c(layout: ThrusterLayout, vehicle_label: str) -> str:
    """The 16 single-failure tables (thruster_lut_failed.h): the nominal method on the remaining 15."""
    if layout.count != THRUSTER_COUNT:
        raise ValueError(f"thrusters.layout: the flight format holds {THRUSTER_COUNT} thrusters, got {layout.count}")
    luts = build_failed_luts(layout)
    pos = ",\n".join("    /* thruster %d isolated */ %s" % (f, c_array(lut.pos, '    ', 4)) for f, lut in enumerate(luts))
    neg = ",\n".join("    /* thruster %d isolated */ %s" % (f, c_array(lut.neg, '    ', 4)) for f, lut in enumerate(luts))
    data = join_defs([
        "/* [failed thruster][rows: Fx, Fy, Fz [per N], Nx, Ny, Nz [per N*m]][columns: thrusters 0..15] */",
        "const double gnc_thruster_lut_failed_pos[GNC_THRUSTER_COUNT][GNC_ALLOC_AXES][GNC_THRUSTER_COUNT] = {\n"
        + pos + "\n};\n",
        "const double gnc_thruster_lut_failed_neg[GNC_THRUSTER_COUNT][GNC_ALLOC_AXES][GNC_THRUSTER_COUNT] = {\n"
        + neg + "\n};",
    ])
    inputs = {"vehicle": vehicle_label, "thruster_data_sha256": layout_digest(layout),
              "method": "per isolated thruster: B21 eq33 min sum duty per signed unit demand on the other 15, "
                        "then min max duty, support re-solved",
              "solver": f"HiGHS via scipy {scipy.__version__}"}
    return emit_file(title="Thruster allocation look-up tables with one thruster isolated ([B21] eq 33, G10).",
                     header="thruster_lut_failed.h", provenance_symbol="gnc_thruster_lut_failed_provenance",
                     generator=GENERATOR, inputs=inputs, data_text=data, regenerate_hint="ground-sim tables generate")


def _mat3(m: np.ndarray) -> str:
    return c_array(m, "        ", 3)


def glideslope_c(plan_fields: dict[str, object], inputs: dict[str, object]) -> str:
    """``plan_fields`` from :func:`ground_sim.tables.mission.glideslope_table_fields`."""
    nodes = plan_fields["nodes"]
    arcs = plan_fields["arcs"]
    assert isinstance(nodes, list) and isinstance(arcs, list)
    if not 2 <= len(nodes) <= GLS_MAX_NODES:
        raise ValueError(f"glideslope: the flight format holds 2..{GLS_MAX_NODES} nodes, got {len(nodes)}")
    node_txt = []
    for nd in nodes:
        node_txt.append("        " + struct_fields([
            ("t_s", c_double(nd["t_s"])), ("rho_m", c_array(nd["rho_m"])),
            ("v_plus_mps", c_array(nd["v_plus_mps"])), ("dv_mps", c_array(nd["dv_mps"]))], "        "))
    arc_txt = []
    for a in arcs:
        arc_txt.append("        " + struct_fields([
            ("phi_rr", _mat3(a["phi_rr"])), ("phi_rv_inv", _mat3(a["phi_rv_inv"])),
            ("phi_vr", _mat3(a["phi_vr"])), ("phi_vv", _mat3(a["phi_vv"])),
            ("delta_m", c_double(a["delta_m"])), ("excursion_m", c_double(a["excursion_m"]))], "        "))
    body = struct_fields([
        ("node_count", f"{len(nodes)}u"),
        ("leg_epoch_s", c_double(plan_fields["leg_epoch_s"])),  # type: ignore[arg-type]
        ("duration_s", c_double(plan_fields["duration_s"])),  # type: ignore[arg-type]
        ("v_initial_mps", c_array(plan_fields["v_initial_mps"])),
        ("v_final_mps", c_array(plan_fields["v_final_mps"])),
        ("cost_mps", c_double(plan_fields["cost_mps"])),  # type: ignore[arg-type]
        ("node", "{\n" + ",\n".join(node_txt) + "\n    }"),
        ("arc", "{\n" + ",\n".join(arc_txt) + "\n    }"),
    ], "")
    data = f"const gnc_gls_plan_t gnc_gls_hp3_hp4 = {body};\n"
    return emit_file(title="HP3 -> HP4 fuel-optimal glideslope plan ([U17] §4.6 with ELERM arcs, seed notes G18).",
                     header="glideslope_table.h", provenance_symbol="gnc_gls_provenance", generator=GENERATOR,
                     inputs=inputs, data_text=data, regenerate_hint="ground-sim tables generate")


def transfer_c(legs: list[dict[str, object]], inputs: dict[str, object]) -> str:
    if len(legs) != XFER_LEG_COUNT:
        raise ValueError(f"transfer: the flight format holds {XFER_LEG_COUNT} legs, got {len(legs)}")
    txt = []
    for lg in legs:
        txt.append("    " + struct_fields([
            ("from_hp", f"{int(lg['from_hp'])}u"), ("to_hp", f"{int(lg['to_hp'])}u"),  # type: ignore[call-overload]
            ("leg_epoch_s", c_double(lg["leg_epoch_s"])),  # type: ignore[arg-type]
            ("duration_s", c_double(lg["duration_s"])),  # type: ignore[arg-type]
            ("rho0_m", c_array(lg["rho0_m"])), ("rhodot0_mps", c_array(lg["rhodot0_mps"])),
            ("rhof_m", c_array(lg["rhof_m"])), ("rhodotf_mps", c_array(lg["rhodotf_mps"])),
            ("x_f0", c_array(lg["x_f0"], "        ", 3)), ("y_rho_inv", _mat3(lg["y_rho_inv"])),  # type: ignore[arg-type]
            ("y_rhodot", _mat3(lg["y_rhodot"])),  # type: ignore[arg-type]
            ("dv1_mps", c_array(lg["dv1_mps"])), ("dv2_mps", c_array(lg["dv2_mps"]))], "    "))
    data = "const gnc_xfer_leg_t gnc_xfer_legs[GNC_XFER_LEG_COUNT] = {\n" + ",\n".join(txt) + "\n};\n"
    return emit_file(title="Two-impulse hold-point transfers ([B21] A1-A19 adjoint = forward ELERM STM, G11).",
                     header="transfer_table.h", provenance_symbol="gnc_xfer_provenance", generator=GENERATOR,
                     inputs=inputs, data_text=data, regenerate_hint="ground-sim tables generate")


def generate_lut(vehicle: str | None = None) -> dict[str, str]:
    layout = layout_from_vehicle(vehicle)
    label = Path(vehicle).name if vehicle else "heracles_lae.yaml (packaged)"
    return {LUT_PATH: thruster_lut_c(layout, label), LUT_FAILED_PATH: thruster_lut_failed_c(layout, label)}


def _mission_inputs(mission: Mission) -> dict[str, object]:
    return {"mission": mission.label, "moon_ecc": mission.moon.ecc, "moon_nu0_rad": mission.moon.nu0,
            "target_epoch_m_mps": [float(x) for x in mission.target_epoch_si],
            "hold_points_m": [list(hp) for hp in HOLD_POINTS_M], "hp_epochs_s": list(mission.hp_epochs_s),
            "model": "ELERM (ground_sim.dynamics.relative.elerm_matrix_si), DOP853 rtol 1e-12"}


def generate_mission(scenario: str | None = None) -> dict[str, str]:
    """The transfer and glideslope tables of a mission (the default one, or a scenario's target orbit)."""
    # The ELERM tables need the dynamics package: imported only when asked for.
    from ground_sim.tables.mission import glideslope_leg, glideslope_table_fields, mission_for, transfer_legs

    mission = mission_for(scenario)
    base = _mission_inputs(mission)
    legs = []
    for k, t0, d in transfer_legs(mission):
        legs.append({"from_hp": k, "to_hp": k + 1, "leg_epoch_s": t0, "duration_s": d.duration_s,
                     "rho0_m": d.rho0_m, "rhodot0_mps": d.rhodot0_mps, "rhof_m": d.rhof_m,
                     "rhodotf_mps": d.rhodotf_mps, "x_f0": d.x_f0, "y_rho_inv": d.y_rho_inv,
                     "y_rhodot": d.y_rhodot, "dv1_mps": d.dv1_mps, "dv2_mps": d.dv2_mps})
    xfer = transfer_c(legs, {**base, "method": "adjoint (dual system), t1 = t0, t2 = tf",
                             "tof_s": list(LEG_TOF_S[:3])})
    model, spec, plan = glideslope_leg(mission)
    gls = glideslope_c(glideslope_table_fields(model, plan, mission.leg_epoch_s(3)),
                       {**base, "law": "U17 GL#3 LP (HiGHS), per-arc ELERM, sampled + exchange excursion cuts",
                        "rho0_m": list(HOLD_POINTS_M[3]), "rhof_m": list(GLS_HANDOVER_M), "T_s": GLS_DURATION_S,
                        "N": GLS_ARCS, "delta_m": list(spec.delta_m), "generator_version": GENERATOR_VERSION})
    return {XFER_PATH: xfer, GLS_PATH: gls}


def generate_icd_choices(dbc: str | None = None) -> dict[str, str]:
    """The ICD's choice counts (default: the repository's DBC, ``ground_sim.icd.default_dbc_path``)."""
    from ground_sim.icd import default_dbc_path
    from ground_sim.tables.icd_choices import CHOICES_PATH, choices_header

    path = Path(dbc) if dbc else default_dbc_path()
    return {CHOICES_PATH: choices_header(path, "icd/gnc_icd.dbc" if dbc is None else path.name)}


def generate_vehicle_params(vehicle: str | None = None) -> dict[str, str]:
    """The flight's physical constants from the vehicle file (default: the packaged one)."""
    from ground_sim.tables.vehicle_params import VEHICLE_PATH, vehicle_params_header

    return {VEHICLE_PATH: vehicle_params_header(vehicle)}


GENERATORS: dict[str, Callable[[], dict[str, str]]] = {"lut": generate_lut, "mission": generate_mission,
                                                      "icd": generate_icd_choices,
                                                      "vehicle": generate_vehicle_params}


def generate_all() -> dict[str, str]:
    out: dict[str, str] = {}
    for gen in GENERATORS.values():
        out.update(gen())
    return out


def repo_root(start: Path | None = None) -> Path:
    """The repository root: the nearest parent holding flight_sw/src/tables."""
    here = (start or Path.cwd()).resolve()
    for p in (here, *here.parents):
        if (p / "flight_sw" / "src" / "tables").is_dir():
            return p
    pkg = Path(__file__).resolve()
    for p in pkg.parents:
        if (p / "flight_sw" / "src" / "tables").is_dir():
            return p
    raise FileNotFoundError("no repository root with flight_sw/src/tables above the working directory")
