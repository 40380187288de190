"""Truth model of the rendezvous: ER3BP target and chaser, chaser 6-DOF, target limit cycle.

Interface (used by the HIL/SIL drivers)::

    cfg = truth_config_from_mapping(vehicle_doc, scenario["truth"])   # or TruthConfig(...)
    truth = Truth(cfg, seed)
    truth.t                          # simulation time, s
    snap = truth.snapshot()          # TruthSnapshot: SI, LVLH / body frames (fields below)
    res = truth.step(on_times_s, period_s)   # StepResult: integrate [t, t + period]

``step`` fires thruster j over [t, t + on_times_s[j]] (PWM from the start of the
control period), integrates with every (delayed) switching instant as a breakpoint
(DOP853, tolerances ``RTOL`` and ``ATOL``), and returns the delta-v accrued
(Σ_j ∫ |F_j| dt / m, the [B21] Table 5 definition), per-thruster impulses and events.
A Moon impact stops the integration at the impact instant and is reported as the
event ``"chaser_moon_impact"`` or ``"target_moon_impact"``; later steps do nothing
and report it again.

Equations (seed notes 1.3, 1.5, 1.7, 1.9). Integrated state, SI, t in s:
``[r_t, v_t, δ, δ̇, q_c/l, ω_c/i]`` with r_t, v_t the target in M (position from the
Moon, velocity seen in M), δ = r_c - r_t and δ̇ its derivative seen in M, q_c/l the
chaser attitude w.r.t. the target LVLH and ω_c/i its inertial rate in body axes.
The chaser's absolute ER3BP motion is integrated as r_c = r_t + δ with the exact
(not linearised) gravity difference g(r_t + δ) - g(r_t) evaluated without
cancellation, so metre-level separations keep full precision at 70 000 km from the
Moon. Attitude: full Euler equations I ω̇ = N - ω × Iω with thruster torques, and
q̇_c/l = ½ q_c/l ⊗ [0; ω_c/l], ω_c/l = ω_c/i - R_cl ω_l/i (ω_l/i from the target state).
Thruster forces act on translation (rotated body -> LVLH -> M).

How it is integrated (``vehicle/truth_rhs.py``, docs/physics.md "Throughput"): the right-hand
side in float arithmetic; on each segment, variables that absorb the rise/fall transient exactly
(so a segment is usually one step); Hairer's DOP853 with the per-block ATOL. Two implementations of
the same integrator (``TruthConfig.integrator``): ``"compiled"`` (default, ``ground_sim.kernels``:
right-hand side, step loop and snapshot in C, built ahead of time, work arrays reused, no allocation
per segment) and ``"scipy"`` (``scipy.integrate.ode("dop853")`` calling the Python right-hand side, one
integrator object per truth), kept as the cross-check; both give the same bits
(``tests/python/test_truth_kernels.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import DOP853, ode
from scipy.optimize import brentq

from ground_sim import kernels as gk
from ground_sim import quaternion as quat
from ground_sim import validate as v
from ground_sim.dynamics.constants import DU_M, MOON_ECC_DEFAULT, MOON_RADIUS_M, TU_S, VU_MPS
from ground_sim.dynamics.er3bp import accel_m, jerk_m
from ground_sim.dynamics.lvlh import dcm_lm, kinematics_from, omega_li_only
from ground_sim.dynamics.nrho import state_at_mean_anomaly
from ground_sim.dynamics.primaries import MoonOrbit
from ground_sim.dynamics.vec3 import cross, mtv, mv, norm, norm4
from ground_sim.vehicle.config import VehicleConfig, vehicle_from_mapping
from ground_sim.vehicle.target_attitude import TargetLimitCycle
from ground_sim.vehicle.thrusters import N_THRUSTERS, Segment, ThrusterSet
from ground_sim.vehicle.truth_rhs import ChaserBody, SegmentDynamics

Arr = NDArray[np.float64]

RTOL: float = 1e-11
# Absolute tolerances per state block (SI): r_t, v_t, δ, δ̇, q, ω.
ATOL: Arr = np.array([1e-5] * 3 + [1e-8] * 3 + [1e-7] * 3 + [1e-10] * 3 + [1e-12] * 4 + [1e-12] * 3)
_SCALE = np.array([DU_M] * 3 + [VU_MPS] * 3)
_EPS = float(np.finfo(float).eps)
_INV_ATOL = 1.0 / ATOL
_MAX_STEPS = 1_000_000        # dop853 step limit per segment (a failure, reported, not a silent stop)
_TAIL_FIRST_STEP_T = 8.0      # first step on a segment with a rise/fall transient, in time constants
_IMPACT_EVENTS = ("chaser_moon_impact", "target_moon_impact")
INTEGRATORS = ("compiled", "scipy")
_ZERO3 = (0.0, 0.0, 0.0)


def _impact_functions(y: Arr) -> tuple[float, float]:
    """(|r_c| - R_moon, |r_t| - R_moon): the terminal events, falling through zero."""
    cx, cy, cz = y[0] + y[6], y[1] + y[7], y[2] + y[8]
    return (math.sqrt(cx * cx + cy * cy + cz * cz) - MOON_RADIUS_M,
            math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) - MOON_RADIUS_M)


@dataclass(frozen=True)
class TruthConfig:
    """Everything the truth needs; SI. Build from YAML with ``truth_config_from_mapping``."""

    vehicle: VehicleConfig
    moon: MoonOrbit
    target_state: Arr          # (6,) target [r (m), v (m/s)] in M at t = 0
    rho_m: Arr                 # chaser relative position, LVLH
    rho_dot_mps: Arr           # relative velocity seen in LVLH
    q_cl: Arr                  # chaser attitude w.r.t. LVLH (scalar first)
    w_cl_rps: Arr              # ω_c/l in chaser body axes
    ideal_thrusters: bool = False
    rtol: float = RTOL
    max_step_s: float = math.inf
    target_mean_anomaly_rad: float | None = None   # informative: how target_state was obtained
    integrator: str = "compiled"                   # INTEGRATORS: the same DOP853, compiled or scipy's


@dataclass(frozen=True)
class TruthSnapshot:
    """True state at one instant (SI; LVLH = target LVLH of seed notes 1.1)."""

    t_s: float
    rho_m: Arr                 # chaser CoM w.r.t. target CoM, LVLH
    rho_dot_mps: Arr           # seen in LVLH
    range_m: float
    q_cl: Arr
    w_ci_body_rps: Arr
    w_cl_body_rps: Arr
    q_tl: Arr
    w_tl_body_rps: Arr         # ω_t/l in target axes
    q_ct: Arr                  # q_t/l* ⊗ q_c/l
    rho_pp_m: Arr              # port-to-port position, LVLH ([B20] (9))
    rho_pp_dot_mps: Arr        # port-to-port velocity, seen in LVLH ([B20] (10))
    target_r_m: Arr            # target w.r.t. the Moon, M
    target_v_mps: Arr          # seen in M
    chaser_r_m: Arr
    chaser_v_mps: Arr
    moon_nu_rad: float         # Moon true anomaly
    c_lm: Arr                  # 3x3, M -> LVLH components
    omega_li_rps: Arr          # ω_l/i, LVLH
    omega_li_dot_rps2: Arr     # [ω̇_l/i]_L
    r_l_m: Arr                 # target position w.r.t. the Moon, LVLH (ELERM input)
    r_em_l_m: Arr              # Moon w.r.t. the Earth, LVLH (ELERM input)


@dataclass(frozen=True)
class StepResult:
    t_s: float                              # time reached (the impact time if an impact occurred)
    delta_v_mps: float                      # Σ_j ∫ |F_j| dt / m over the step
    impulse_ns: Arr                         # (16,) per-thruster ∫ |F_j| dt
    events: tuple[str, ...] = field(default=())
    segments: int = 0                       # integration segments (breakpoints + 1)


def _canonical_floats(q: Arr) -> list[float]:
    """``quat.canonical(q)`` of a float64 4-vector, in plain floats (the same operations: ``norm4``, one
    division per component, the sign of the scalar part), for the once-per-step renormalisation."""
    c = q.tolist()
    n = norm4(c)
    if not math.isfinite(n) or n == 0.0:
        quat.canonical(q)   # raises, naming the quaternion
    c = [x / n for x in c]
    return [-x for x in c] if c[0] < 0.0 else c


class Truth:
    """Truth propagation (see module docstring)."""

    def __init__(self, cfg: TruthConfig, seed: int) -> None:
        self.cfg = cfg
        veh = cfg.vehicle
        self._mass = veh.mass_kg
        self._moon = cfg.moon
        self._body = ChaserBody(cfg.moon, veh.mass_kg, veh.inertia_kgm2)
        self.thrusters = ThrusterSet(veh.thrusters, np.random.default_rng(seed), ideal=cfg.ideal_thrusters)
        self.target_attitude = TargetLimitCycle(veh.target_attitude)
        self._t = 0.0
        self._y = self._initial_state(cfg)
        self.delta_v_mps = 0.0
        self.impulse_ns = np.zeros(N_THRUSTERS)
        self.events: list[str] = []
        self._rtol = cfg.rtol
        self._max_step = cfg.max_step_s
        self._hmax = 0.0 if math.isinf(cfg.max_step_s) else cfg.max_step_s   # dop853's: 0 = no limit
        if cfg.integrator not in INTEGRATORS:
            raise ValueError(f"integrator: expected one of {', '.join(INTEGRATORS)}, got {cfg.integrator!r}")
        self.integrator = cfg.integrator
        # compiled path: the kernels' parameter vector (body, Moon and unit entries fixed here) and buffers
        ta = self.target_attitude
        self._kernels = gk.TruthKernels(
            gk.body_parameters(self._body.mu, self._body.i_rows, self._body.j_rows, self._moon), ATOL,
            (ta._amp, ta._period, ta._phase), (veh.chaser_port_m, veh.target_port_m)) \
            if self.integrator == "compiled" else None
        # scipy path: one integrator object for the whole run, its callbacks dispatching to the segment
        # being integrated (an ode object per segment kept its callbacks alive: memory grew per cycle)
        self._ode: Any = None
        self._ode_state: list[Any] = [None, None]   # current rhs; last accepted step [t, z, g, crossed]

    # -- set-up -------------------------------------------------------------------------------
    def _initial_state(self, cfg: TruthConfig) -> Arr:
        xt = cfg.target_state / _SCALE
        prim = self._moon.state(0.0)
        a = accel_m(xt[:3], xt[3:], prim)
        c, _ = omega_li_only(xt[:3], xt[3:], a, prim)
        kin = kinematics_from(xt[:3], xt[3:], a, jerk_m(xt[:3], xt[3:], a, prim), prim)
        w_lm = kin.omega_lm / TU_S
        delta = mtv(c, cfg.rho_m)
        delta_dot = mtv(c, cfg.rho_dot_mps + cross(w_lm, cfg.rho_m))
        q = quat.canonical(cfg.q_cl)
        w_ci = cfg.w_cl_rps + mv(quat.dcm(q), kin.omega_li / TU_S)
        return np.concatenate((cfg.target_state, delta, delta_dot, q, w_ci))

    @property
    def t(self) -> float:
        return self._t

    @property
    def impacted(self) -> bool:
        return bool(self.events)

    # -- dynamics -------------------------------------------------------------------------------
    def _segment(self, a: float, b: float, y: Arr, seg: Segment) -> tuple[float, Arr, str | None]:
        """Integrate one breakpoint-free segment; returns (t reached, state, impact event or None)."""
        dyn = SegmentDynamics(self._body, seg)
        # The segment variables make the forcing smooth enough that a whole segment is usually one step;
        # a rise/fall tail still couples into ω × Iω for a few T, so start those with 8 T.
        h0 = min(b - a, _TAIL_FIRST_STEP_T * seg.time_constant_s) if dyn.transient else b - a
        if self.integrator == "scipy":
            return self._segment_scipy(a, b, y, dyn, h0)
        k = self._kernels
        assert k is not None
        code, t_last = k.integrate(a, b, y, min(h0, self._max_step), self._hmax, self._rtol, _MAX_STEPS,
                                   t_a=dyn.a, tc=dyn.tc, transient=dyn.transient, k=dyn.k, f=dyn.f,
                                   force_a=seg.force_a, torque_a=seg.torque_a, inv_mass=self._body.inv_mass)
        return self._reached(code, t_last, a, b, lambda: dyn, dyn.transient)

    def _coast(self, a: float, b: float, y: Arr) -> tuple[float, Arr, str | None]:
        """``_segment`` of a period without any pulse (most of a hold), compiled path: the same kernel call
        with the same parameters (no force, no torque, no transient; k and f then enter nothing), without
        building the all-zero ``Segment`` and its ``SegmentDynamics`` (only for an impact, if one comes)."""
        k = self._kernels
        assert k is not None
        code, t_last = k.integrate(a, b, y, min(b - a, self._max_step), self._hmax, self._rtol, _MAX_STEPS,
                                   t_a=a, tc=self.thrusters.time_constant_s, transient=False, k=_ZERO3, f=_ZERO3,
                                   force_a=_ZERO3, torque_a=_ZERO3, inv_mass=self._body.inv_mass)
        return self._reached(code, t_last, a, b, lambda: SegmentDynamics(self._body, self.thrusters.segment(a, b)),
                             False)

    def _reached(self, code: int, t_last: float, a: float, b: float, dyn: Callable[[], SegmentDynamics],
                 transient: bool) -> tuple[float, Arr, str | None]:
        """The compiled integration's outcome: (t reached, state, impact event or None)."""
        k = self._kernels
        assert k is not None
        if code == gk.CROSSED:
            return self._impact(dyn(), t_last, k.last_z.copy(), b)
        if code != gk.DONE:
            raise RuntimeError(f"truth integration failed in [{a:.3f}, {b:.3f}] s: dop853 code {code}")
        if not transient:
            return b, k.z.copy(), None                          # y = z
        return b, k.state_at(b), None

    def _segment_scipy(self, a: float, b: float, y: Arr, dyn: SegmentDynamics,
                       h0: float) -> tuple[float, Arr, str | None]:
        """The scipy cross-check of ``_segment`` (``integrator: scipy``).

        Hairer's DOP853 as compiled in scipy (``scipy.integrate.ode``, "dop853"): the step loop runs in
        compiled code, where scipy's Python ``DOP853`` class spends more per step than the 12 right-hand
        side calls. It takes one scalar atol, so it integrates z / ATOL with atol = 1: the error test
        |e| <= 1 + rtol |z / ATOL| is exactly the per-block |e_y| <= ATOL + rtol |y|. After every accepted
        step the impact functions are checked; on a fall through zero that step is redone by
        ``_impact`` (dense output and brentq, as solve_ivp locates events).
        """
        st = self._ode_state
        st[0] = dyn.rhs
        st[1] = last = [a, y, _impact_functions(y), False]   # last accepted step: t, z, g; crossed
        if self._ode is None:
            def scaled(t: float, zs: Arr) -> Arr:
                return st[0](t, zs * ATOL) * _INV_ATOL

            def after_step(t: float, zs: Arr) -> int:
                rec = st[1]
                z = zs * ATOL
                g = _impact_functions(z)
                g0 = rec[2]
                if (g0[0] >= 0.0 and g[0] <= 0.0) or (g0[1] >= 0.0 and g[1] <= 0.0):
                    rec[3] = True
                    return -1               # stop; rec keeps the step's start
                rec[:3] = [t, z, g]
                return 0

            self._ode = ode(scaled).set_integrator(
                "dop853", rtol=self._rtol, atol=1.0, nsteps=_MAX_STEPS,
                max_step=0.0 if math.isinf(self._max_step) else self._max_step)
            self._ode.set_solout(after_step)
        solver = self._ode
        solver._integrator.first_step = min(h0, self._max_step)   # read by the reset in set_initial_value
        solver.set_initial_value(y * _INV_ATOL, a)
        zs = solver.integrate(b)
        if not solver.successful():
            raise RuntimeError(f"truth integration failed in [{a:.3f}, {b:.3f}] s: dop853 code "
                               f"{solver.get_return_code()}")
        if last[3]:
            return self._impact(dyn, float(last[0]), last[1], b)
        return b, dyn.to_state(b, zs * ATOL), None

    def _impact(self, dyn: SegmentDynamics, t0: float, z0: Arr, b: float) -> tuple[float, Arr, str | None]:
        """From t0 (before an impact function falls through zero) to the impact or to b.

        scipy's DOP853 class, checking every step as solve_ivp does: on a sign change g >= 0 -> g <= 0,
        brentq on the step's dense output; the earliest root wins.
        """
        solver = DOP853(dyn.rhs, t0, z0, b, rtol=self._rtol, atol=ATOL, max_step=self._max_step)
        g = _impact_functions(z0)
        while solver.status == "running":
            msg = solver.step()
            if solver.status == "failed":
                raise RuntimeError(f"truth integration failed at t = {solver.t:.3f} s: {msg}")
            g_new = _impact_functions(solver.y)
            hits = [k for k in range(2) if g[k] >= 0.0 and g_new[k] <= 0.0]
            if hits:
                sol = solver.dense_output()
                roots = [brentq(lambda t, k=k: _impact_functions(sol(t))[k], solver.t_old, solver.t,
                                xtol=4 * _EPS, rtol=4 * _EPS) for k in hits]
                first = int(np.argmin(roots))
                t_hit = float(roots[first])
                return t_hit, dyn.to_state(t_hit, sol(t_hit)), _IMPACT_EVENTS[hits[first]]
            g = g_new
        return b, dyn.to_state(b, solver.y), None

    def step(self, on_times_s: ArrayLike, period_s: float) -> StepResult:
        """Apply one PWM command over [t, t + period] and integrate (see module docstring)."""
        if self.impacted:
            return StepResult(self._t, 0.0, np.zeros(N_THRUSTERS), tuple(self.events), 0)
        self.thrusters.command(self._t, on_times_s, period_s)
        t_end = self._t + period_s
        bps = self.thrusters.breakpoints(self._t, t_end)
        imp = np.zeros(N_THRUSTERS)
        y = self._y
        segments = 0
        # no pulse at all (a coasting period): every segment's impulses are zeros, imp stays as it is
        thrust = bool(self.thrusters.pulses)
        if not thrust and self._kernels is not None:   # one segment, [t, t_end] (no switching instant)
            t_reached, y, event = self._coast(self._t, t_end, y)
            segments = 1
            if event is not None:
                self.events.append(event)
                t_end = t_reached
            bps = []
        for a, b in zip(bps[:-1], bps[1:]):
            seg = self.thrusters.segment(a, b)
            t_reached, y, event = self._segment(a, b, y, seg)
            segments += 1
            if event is not None:
                self.events.append(event)
                if thrust:
                    imp += Segment(a, t_reached, seg.time_constant_s, seg.force_a, seg.force_b, seg.torque_a,
                                   seg.torque_b, seg.mag_a, seg.mag_b).impulses()
                t_end = t_reached
                break
            if thrust:
                imp += seg.impulses()
        y[12:16] = _canonical_floats(y[12:16])
        self._y = y
        self._t = t_end
        self.thrusters.prune(t_end)
        if thrust:
            dv = float(imp.sum()) / self._mass
            self.delta_v_mps += dv
            self.impulse_ns += imp
        else:
            dv = 0.0   # 0.0 / m; adding zeros changes no sum (they are >= +0.0)
        return StepResult(t_end, dv, imp, tuple(self.events), segments)

    # -- outputs ------------------------------------------------------------------------------------
    def snapshot(self) -> TruthSnapshot:
        """The true state now (compiled with the compiled integrator; numpy with the scipy cross-check)."""
        if self.integrator == "scipy":
            return self._snapshot_numpy()
        t = self._t
        assert self._kernels is not None
        o = self._kernels.snapshot(t, self._y)     # the record (gk.SN_* layout), then q_t/l and ω_t/l
        q_tl, w_tl = o[gk.SN_SIZE:gk.SN_SIZE + 4], o[gk.SN_SIZE + 4:gk.SN_SIZE + 7]
        def v3(i: int) -> Arr:
            return o[i:i + 3]

        return TruthSnapshot(
            t_s=t, rho_m=v3(gk.SN_RHO), rho_dot_mps=v3(gk.SN_RHO_DOT), range_m=float(o[gk.SN_RANGE]),
            q_cl=o[gk.SN_Q_CL:gk.SN_Q_CL + 4], w_ci_body_rps=v3(gk.SN_W_CI), w_cl_body_rps=v3(gk.SN_W_CL),
            q_tl=q_tl, w_tl_body_rps=w_tl, q_ct=o[gk.SN_Q_CT:gk.SN_Q_CT + 4], rho_pp_m=v3(gk.SN_RHO_PP),
            rho_pp_dot_mps=v3(gk.SN_RHO_PP_DOT), target_r_m=v3(gk.SN_TR), target_v_mps=v3(gk.SN_TV),
            chaser_r_m=v3(gk.SN_CR), chaser_v_mps=v3(gk.SN_CV), moon_nu_rad=float(o[gk.SN_NU]),
            c_lm=o[gk.SN_C_LM:gk.SN_C_LM + 9].reshape(3, 3), omega_li_rps=v3(gk.SN_W_LI),
            omega_li_dot_rps2=v3(gk.SN_W_LI_DOT), r_l_m=v3(gk.SN_R_L), r_em_l_m=v3(gk.SN_R_EM_L),
        )

    def _snapshot_numpy(self) -> TruthSnapshot:
        y = self._y
        t = self._t
        prim = self._moon.state(t / TU_S)
        r, vv = y[0:3] / DU_M, y[3:6] / VU_MPS
        a = accel_m(r, vv, prim)
        kin = kinematics_from(r, vv, a, jerk_m(r, vv, a, prim), prim)
        c = kin.c_lm
        w_lm = kin.omega_lm / TU_S
        rho = mv(c, y[6:9])
        rho_dot = mv(c, y[9:12]) - cross(w_lm, rho)
        q_cl = quat.canonical(y[12:16])
        rcl = quat.dcm(q_cl)
        w_li = kin.omega_li / TU_S
        w_ci = y[16:19].copy()
        w_cl = w_ci - mv(rcl, w_li)
        q_tl, w_tl = self.target_attitude.state(t)
        rtl = quat.dcm(q_tl)
        veh = self.cfg.vehicle
        rpc, rpt = veh.chaser_port_m, veh.target_port_m
        rho_pp = rho + mtv(rcl, rpc) - mtv(rtl, rpt)
        rho_pp_dot = rho_dot + mtv(rcl, cross(w_cl, rpc)) - mtv(rtl, cross(w_tl, rpt))
        return TruthSnapshot(
            t_s=t, rho_m=rho, rho_dot_mps=rho_dot, range_m=norm(rho), q_cl=q_cl,
            w_ci_body_rps=w_ci, w_cl_body_rps=w_cl, q_tl=q_tl, w_tl_body_rps=w_tl,
            q_ct=quat.canonical(quat.mul(quat.conj(q_tl), q_cl)), rho_pp_m=rho_pp, rho_pp_dot_mps=rho_pp_dot,
            target_r_m=y[0:3].copy(), target_v_mps=y[3:6].copy(), chaser_r_m=y[0:3] + y[6:9],
            chaser_v_mps=y[3:6] + y[9:12], moon_nu_rad=prim.nu, c_lm=c, omega_li_rps=w_li,
            omega_li_dot_rps2=kin.omega_li_dot / TU_S**2, r_l_m=kin.r_l * DU_M, r_em_l_m=kin.r_em_l * DU_M,
        )


# -- configuration from YAML -----------------------------------------------------------------------------

TRUTH_FIELDS = ("moon", "target", "chaser", "thrusters", "integrator")


def truth_config_from_mapping(vehicle_doc: Mapping[str, Any], truth_doc: Mapping[str, Any],
                              path: str = "truth") -> TruthConfig:
    """Build a TruthConfig from the vehicle YAML and a scenario's ``truth`` section.

    Schema of the ``truth`` section (SI; every field validated, errors name the field)::

        moon:       {ecc: 0.0549, nu0_rad: 0.0}             # optional, these defaults
        target:     {mean_anomaly_deg: 113.0}                # or {state_m_mps: [x, y, z, vx, vy, vz]} in M
        chaser:     {rho_m: [-50000, -7602.4, 5994.6],       # LVLH
                     rho_dot_mps: [0, 0, 0], q_cl: [1, 0, 0, 0], w_cl_rps: [0, 0, 0]}
        thrusters:  {ideal: false}                           # optional
        integrator: {rtol: 1.0e-11, max_step_s: 0,           # optional; 0 = no step limit
                     method: compiled}                       # or scipy (the cross-check, same bits)
    """
    veh = vehicle_from_mapping(vehicle_doc)
    root = v.mapping(truth_doc, path)
    v.reject_unknown(root, TRUTH_FIELDS, path)
    mp = f"{path}.moon"
    moon_n = v.mapping(v.get(root, "moon", path, {}), mp)
    v.reject_unknown(moon_n, ("ecc", "nu0_rad"), mp)
    moon = MoonOrbit(ecc=v.number(moon_n, "ecc", mp, MOON_ECC_DEFAULT, lo=0.0, hi=0.9),
                     nu0=v.number(moon_n, "nu0_rad", mp, 0.0))
    tp = f"{path}.target"
    tn = v.mapping(v.get(root, "target", path), tp)
    v.reject_unknown(tn, ("mean_anomaly_deg", "state_m_mps"), tp)
    mean_anom: float | None = None
    if "state_m_mps" in tn:
        if "mean_anomaly_deg" in tn:
            raise v.ConfigError(tp, "give either mean_anomaly_deg or state_m_mps, not both")
        xt = v.vector(tn, "state_m_mps", tp, 6)
        where = f"{tp}.state_m_mps"
    else:
        mean_anom = math.radians(v.number(tn, "mean_anomaly_deg", tp))
        xt = state_at_mean_anomaly(mean_anom) * _SCALE
        where = f"{tp}.mean_anomaly_deg"
    if float(np.linalg.norm(xt[:3])) <= MOON_RADIUS_M:
        raise v.ConfigError(where, f"target position is inside the Moon (|r| = {np.linalg.norm(xt[:3]):.0f} m)")
    if float(np.linalg.norm(cross(xt[:3], xt[3:]))) == 0.0:
        raise v.ConfigError(where, "target velocity is parallel to its position: the LVLH is undefined")
    cp = f"{path}.chaser"
    cn = v.mapping(v.get(root, "chaser", path), cp)
    v.reject_unknown(cn, ("rho_m", "rho_dot_mps", "q_cl", "w_cl_rps"), cp)
    rho = v.vector(cn, "rho_m", cp, 3)
    q = v.vector(cn, "q_cl", cp, 4, [1.0, 0.0, 0.0, 0.0])
    qn = float(np.linalg.norm(q))
    if abs(qn - 1.0) > 1e-2:
        raise v.ConfigError(f"{cp}.q_cl", f"expected a unit quaternion (within 1 %), got norm {qn:g}")
    c = dcm_lm(xt[:3] / DU_M, xt[3:] / VU_MPS)
    if float(np.linalg.norm(xt[:3] + c.T @ rho)) <= MOON_RADIUS_M:
        raise v.ConfigError(f"{cp}.rho_m", f"chaser position is inside the Moon, got {list(rho)}")
    thn = v.mapping(v.get(root, "thrusters", path, {}), f"{path}.thrusters")
    v.reject_unknown(thn, ("ideal",), f"{path}.thrusters")
    ip = f"{path}.integrator"
    inn = v.mapping(v.get(root, "integrator", path, {}), ip)
    v.reject_unknown(inn, ("rtol", "max_step_s", "method"), ip)
    method = v.choice(inn, "method", ip, INTEGRATORS, "compiled")
    max_step = v.number(inn, "max_step_s", ip, 0.0, lo=0.0)
    return TruthConfig(
        vehicle=veh, moon=moon, target_state=xt, rho_m=rho,
        rho_dot_mps=v.vector(cn, "rho_dot_mps", cp, 3, [0.0, 0.0, 0.0]),
        q_cl=quat.canonical(q), w_cl_rps=v.vector(cn, "w_cl_rps", cp, 3, [0.0, 0.0, 0.0]),
        ideal_thrusters=v.boolean(thn, "ideal", f"{path}.thrusters", False),
        rtol=v.number(inn, "rtol", ip, RTOL, lo=1e-14, hi=1e-6),
        max_step_s=max_step if max_step > 0.0 else math.inf,
        target_mean_anomaly_rad=mean_anom, integrator=str(method),
    )


def with_integrator(sc: Any, method: str) -> Any:
    """The same scenario (``ground_sim.scenario.Scenario``) with ``truth.integrator.method`` set (``--integrator``)."""
    import dataclasses

    if method not in INTEGRATORS:
        raise v.ConfigError("--integrator", f"expected one of {', '.join(INTEGRATORS)}, got {method!r}")
    raw = dict(sc.raw)
    truth = dict(v.mapping(raw.get("truth", {}), "scenario.truth"))
    truth["integrator"] = {**dict(v.mapping(truth.get("integrator", {}), "scenario.truth.integrator")),
                           "method": method}
    raw["truth"] = truth
    return dataclasses.replace(sc, raw=raw)
