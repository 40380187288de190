"""Reference data for the flight navigation and guidance tests (tests/c/test_nav.c, test_guidance.c).

Writes tests/c/data/mission_golden.h from the ground simulator's physics, independently of the C code:
  * the target ephemeris (omega_l/i, its derivative, target and Earth positions w.r.t. the Moon, LVLH, SI)
    sampled along the HP2 -> HP3 leg of the default mission, from ground_sim.dynamics.lvlh.kinematics;
  * the ELERM state matrix A(t) at the same samples, from ground_sim.dynamics.relative.elerm_matrix_si
    (the C ELERM built from the ephemeris must equal it; the C test harness propagates with it);
  * a navigation run (WAC suite, 0.5 s steps) with seeded noise, an outlier and commanded accelerations,
    filtered by an independent numpy Kalman filter: matrix-exponential discretisation, batch Joseph update.
Run:  .venv/bin/python tests/c/data/mission_gen_golden.py   (deterministic; the test fails on drift from C)
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from ground_sim.dynamics.constants import DU_M, TU_S, VU_MPS
from ground_sim.dynamics.lvlh import kinematics
from ground_sim.dynamics.relative import elerm_matrix_si
from ground_sim.tables.elerm import TargetTrack
from ground_sim.tables.mission import default_mission

OUT = Path(__file__).with_name("mission_golden.h")
LEG_EPOCH_S = 187200.0   # HP2 departure of the default mission (transfer table leg 2)
LEG_SPAN_S = 50400.0  # HP2 departure to HP4 (covers the glideslope leg too)
EPH_STEP_S = 300.0
SCALE = np.array([DU_M] * 3 + [VU_MPS] * 3)


def ephemeris(track: TargetTrack, moon, t_s: float) -> np.ndarray:
    k = kinematics(t_s / TU_S, track.state_si(t_s) / SCALE, moon)
    return np.concatenate((k.omega_li / TU_S, k.omega_li_dot / TU_S**2, k.r_l * DU_M, -k.r_em_l * DU_M))


def nav_reference(eph0: np.ndarray, a_mat: np.ndarray) -> dict[str, object]:
    """Independent KF over 240 steps; mirrors gnc_nav_config_default() for the WAC suite."""
    rng = np.random.default_rng(7)
    dt, n = 0.5, 240
    b = np.vstack((np.zeros((3, 3)), np.eye(3)))
    aug = np.zeros((9, 9))
    aug[:6, :6], aug[:6, 6:] = a_mat, b
    e = expm(aug * dt)
    phi, gam = e[:6, :6], e[:6, 6:]
    x_true = np.array([-100.0, 2.0, -1.0, 0.01, -0.002, 0.001])
    accel = np.zeros((n, 3))
    accel[40:60] = [1e-3, -5e-4, 2e-4]       # a burn the filter must follow through its input
    meas, flags = np.zeros((n, 6)), np.zeros(n, dtype=int)  # flags: bit0 pos present, bit1 vel present
    for k in range(n):
        if k > 0:
            x_true = phi @ x_true + gam @ accel[k - 1]
        r = float(np.linalg.norm(x_true[:3]))
        sp = 0.005 + 0.02 * r
        sv = 1e-4 + 0.01 * math.sqrt(3.0) * sp
        meas[k, :3] = x_true[:3] + rng.normal(0.0, sp, 3)
        meas[k, 3:] = x_true[3:] + rng.normal(0.0, sv, 3)
        flags[k] = 3 if k % 4 != 3 else 1     # every 4th cycle without velocity
    meas[150, :3] += [60.0, 0.0, 0.0]         # outlier: must fail the gate
    flags[200] = 0                             # a missing cycle: prediction only
    # The filter (C defaults): q_acc 1e-12, thrust 5 %, gate 16.27, vel_init 1 m/s.
    x = np.zeros(6)
    p = np.zeros((6, 6))
    rejected = []
    for k in range(n):
        u = accel[k - 1] if k > 0 else np.zeros(3)
        if k > 0:
            x = phi @ x + gam @ u
            q = 1e-12 + (0.05 * np.linalg.norm(u)) ** 2 * dt
            qd = np.block([[np.eye(3) * dt**3 / 3, np.eye(3) * dt**2 / 2], [np.eye(3) * dt**2 / 2, np.eye(3) * dt]])
            p = phi @ p @ phi.T + q * qd
        if not flags[k] & 1:
            continue
        z = meas[k]
        sp = 0.005 + 0.02 * float(np.linalg.norm(z[:3]))
        sv = 1e-4 + 0.01 * math.sqrt(3.0) * sp
        if k == 0:
            x = np.concatenate((z[:3], z[3:] if flags[k] & 2 else np.zeros(3)))
            p = np.diag([sp**2] * 3 + [(sv if flags[k] & 2 else 1.0) ** 2] * 3)
            continue
        h = np.hstack((np.eye(3), np.zeros((3, 3))))
        nu = z[:3] - h @ x
        s = h @ p @ h.T + sp**2 * np.eye(3)
        if nu @ np.linalg.solve(s, nu) > 16.27:
            rejected.append(k)
            continue
        for blk, sig in ((0, sp), (3, sv)):
            if blk == 3 and not flags[k] & 2:
                continue
            h = np.zeros((3, 6))
            h[:, blk:blk + 3] = np.eye(3)
            nu = z[blk:blk + 3] - h @ x
            s = h @ p @ h.T + sig**2 * np.eye(3)
            if blk == 3 and nu @ np.linalg.solve(s, nu) > 16.27:
                rejected.append(k)
                continue
            kg = p @ h.T @ np.linalg.inv(s)
            x = x + kg @ nu
            ikh = np.eye(6) - kg @ h
            p = ikh @ p @ ikh.T + sig**2 * kg @ kg.T
    return {"n": n, "meas": meas, "flags": flags, "accel": accel, "x": x, "p": p, "truth": x_true,
            "rejected": rejected}


def c_array(name: str, a: np.ndarray, ctype: str = "double") -> str:
    flat = np.asarray(a).reshape(np.asarray(a).shape[0], -1) if np.asarray(a).ndim > 1 else np.asarray(a)[None, :]
    dims = "".join(f"[{d}]" for d in np.asarray(a).shape)
    rows = ["    {" + ", ".join(repr(float(v)) if ctype == "double" else str(int(v)) for v in row) + "}"
            for row in flat]
    body = ",\n".join(rows) if np.asarray(a).ndim > 1 else rows[0][5:-1]
    if np.asarray(a).ndim > 1:
        return f"static const {ctype} {name}{dims} = {{\n{body}\n}};\n"
    return f"static const {ctype} {name}{dims} = {{{body}}};\n"


def main() -> None:
    m = default_mission()
    track = TargetTrack.propagate(m.moon, m.target_epoch_si, LEG_EPOCH_S, LEG_EPOCH_S + LEG_SPAN_S)
    times = np.arange(0.0, LEG_SPAN_S + 0.5 * EPH_STEP_S, EPH_STEP_S)
    eph = np.array([ephemeris(track, m.moon, LEG_EPOCH_S + t) for t in times])
    a_ref = np.array([elerm_matrix_si(LEG_EPOCH_S + t, track.state_si(LEG_EPOCH_S + t), m.moon) for t in times])
    nav = nav_reference(eph[0], a_ref[0])
    text = [
        "/* GENERATED by tests/c/data/mission_gen_golden.py from the ground simulator - do not edit. */",
        "#ifndef MISSION_GOLDEN_H", "#define MISSION_GOLDEN_H", "",
        f"#define MG_LEG_EPOCH_S {LEG_EPOCH_S!r}", f"#define MG_EPH_STEP_S {EPH_STEP_S!r}",
        f"#define MG_EPH_COUNT {len(times)}U", f"#define MG_NAV_STEPS {nav['n']}U", "",
        "/* per sample: omega_li[3] rad/s, omega_li_dot[3] rad/s^2, r_target_moon[3] m, r_earth_moon[3] m */",
        c_array("mg_ephem", eph),
        "/* the ground simulator's ELERM A(t) (6 x 6 row-major, SI) at every sample */",
        c_array("mg_a_ref", a_ref.reshape(len(times), 36)),
        "/* navigation run: measurements [rho m, rho_dot m/s], flags (bit0 position, bit1 velocity), */",
        "/* applied accelerations (index k acts over [k, k+1]), and the reference filter's final x, P. */",
        c_array("mg_nav_meas", nav["meas"]), c_array("mg_nav_flags", nav["flags"], "unsigned"),
        c_array("mg_nav_accel", nav["accel"]), c_array("mg_nav_x", nav["x"]),
        c_array("mg_nav_p", np.asarray(nav["p"]).reshape(36)), c_array("mg_nav_truth", nav["truth"]),
        c_array("mg_nav_rejected", np.array(nav["rejected"] or [-1]), "int"),
        f"#define MG_NAV_REJECTED_COUNT {len(nav['rejected'])}U", "", "#endif", ""]
    OUT.write_text("\n".join(text))
    print(f"wrote {OUT} ({len(times)} ephemeris samples, nav rejects at {nav['rejected']})")


if __name__ == "__main__":
    main()
