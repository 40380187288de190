"""``ground-sim tables``: offline guidance table generators.

Subcommands:

* ``glideslope`` -- one glideslope leg by the LP ([U17] GL#3) or Hablani's law (GL#1); prints the plan.
* ``lut``        -- the thruster look-up table ([B21] eq 33 per signed unit demand) for the vehicle file.
* ``transfer``   -- two-impulse hold-point transfer data along the scenario's target orbit.
* ``generate``   -- write the C tables (flight_sw/src/tables/*.h are hand-written formats; flight_sw/src/tables/*.c
                    are generated); ``--check`` compares instead of writing and fails on drift.

Exit codes: 0 plan found, 3 infeasible (JSON still printed), 2 bad arguments.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from typing import Any

import numpy as np

from ground_sim.tables.glideslope import (GlideslopeError, GlideslopePlan, GlideslopeSpec, hablani_duration_s,
                                          solve_hablani, solve_lp)
from ground_sim.tables.transition import HcwModel, TransitionModel

EXIT_OK, EXIT_BAD_ARGS, EXIT_INFEASIBLE = 0, 2, 3

# Value lists such as "-500,-20" must be accepted after a space as well as after "=": argparse treats only
# plain negative numbers as values, so widen its (private but long-stable) negative-number pattern on the
# subcommand parsers. The "--flag=value" form works regardless.
_NEGATIVE_LIST = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)*$")


def _accept_negative_lists(parser: argparse.ArgumentParser) -> None:
    if hasattr(parser, "_negative_number_matcher"):
        parser._negative_number_matcher = _NEGATIVE_LIST  # type: ignore[attr-defined]


class _ArgError(ValueError):
    pass


def _vec(text: str | None, name: str, n: int) -> np.ndarray:
    if text is None:
        raise _ArgError(f"{name}: required")
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError as exc:
        raise _ArgError(f"{name}: expected {n} comma-separated numbers, got {text!r}") from exc
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise _ArgError(f"{name}: expected {n} comma-separated finite numbers, got {text!r}")
    return np.array(vals)


def _plan_json(plan: GlideslopePlan) -> dict[str, Any]:
    p = plan.dv_mps.shape[1] if plan.dv_mps.size else 2
    cols = [0, 1] if p == 2 else [0, 2]
    out: dict[str, Any] = {
        "status": plan.status,
        "law": plan.law,
        "model": plan.model,
        "cost_mps": plan.cost_inplane_mps() if plan.status == "optimal" else None,
        "dv_mps": plan.dv_mps[:, cols].tolist() if plan.status == "optimal" else [],
        "rho_m": plan.rho_m[:, cols].tolist() if plan.status == "optimal" else [],
        "excursion_m": plan.excursion_m.tolist(),
        "times_s": plan.times_s.tolist(),
        "delta_m": list(plan.delta_m),
        "relax_rounds": plan.relax_rounds,
        "exchange_rounds": plan.exchange_rounds,
        "lp_size": {"variables": plan.lp_variables, "equalities": plan.lp_equalities,
                    "inequalities": plan.lp_inequalities},
    }
    if plan.status == "optimal":
        out["v_plus_mps"] = plan.v_plus_mps[:, cols].tolist()
        if p == 3:  # out-of-plane components of the ELERM plan, and the full 1-norm cost the LP minimised
            out["dv_y_mps"] = plan.dv_mps[:, 1].tolist()
            out["cost_1norm_3d_mps"] = plan.cost_1norm_mps()
    out.update(plan.extra)
    return out


def _elerm_model(args: argparse.Namespace, duration_s: float) -> TransitionModel:
    from ground_sim.tables import mission as M  # needs the dynamics package; imported only when asked for

    mission = M.mission_for(args.scenario)
    t0 = mission.leg_epoch_s(3) if args.t0 is None else args.t0
    if not (math.isfinite(t0) and t0 >= 0.0):
        raise _ArgError(f"--t0: expected seconds >= 0 after the scenario epoch, got {t0}")
    return M.leg_model(mission, t0, duration_s)


def _cmd_glideslope(args: argparse.Namespace) -> int:
    try:
        plan = _glideslope(args)
    except (_ArgError, GlideslopeError, ValueError) as exc:
        print(f"ground-sim tables glideslope: {exc}", file=sys.stderr)
        return EXIT_BAD_ARGS
    if args.json:
        print(json.dumps(_plan_json(plan)))
    else:
        _print_plan(plan)
    return EXIT_OK if plan.status == "optimal" else EXIT_INFEASIBLE


def _glideslope(args: argparse.Namespace) -> GlideslopePlan:
    model: TransitionModel | None = None
    if args.model == "hcw":
        if args.mean_motion is None:
            raise _ArgError("--mean-motion: required with --model hcw (rad/s)")
        if args.scenario is not None:
            raise _ArgError("--scenario: only with --model elerm")
        model = HcwModel(args.mean_motion)
    else:
        if args.scenario is None:
            raise _ArgError("--scenario: required with --model elerm")
        if args.mean_motion is not None:
            raise _ArgError("--mean-motion: not used with --model elerm (the scenario's orbit sets the dynamics)")
    if args.N < 1:
        raise _ArgError(f"--N: expected an integer >= 1, got {args.N}")
    rho0, rhof = _vec(args.rho0, "--rho0", 2), _vec(args.rhof, "--rhof", 2)
    v0 = _vec(args.v0, "--v0", 2) if args.v0 is not None else np.zeros(2)
    vf = _vec(args.vf, "--vf", 2) if args.vf is not None else np.zeros(2)
    lam0 = float(np.linalg.norm(rhof - rho0))
    have_rates = args.lambda_dot0 is not None and args.lambda_dot_f is not None
    if (args.lambda_dot0 is None) != (args.lambda_dot_f is None):
        raise _ArgError("--lambda-dot0 and --lambda-dot-f: give both or neither")
    t_prof = hablani_duration_s(lam0, args.lambda_dot0, args.lambda_dot_f) if have_rates else None
    if args.law == "hablani" and not have_rates:
        raise _ArgError("--lambda-dot0/--lambda-dot-f: required with --law hablani")
    if args.T is not None:
        if not (math.isfinite(args.T) and args.T > 0):
            raise _ArgError(f"--T: expected a number of seconds > 0, got {args.T}")
        if args.law == "hablani" and t_prof is not None and abs(args.T - t_prof) > 1e-3 * t_prof:
            raise _ArgError(f"--T: Hablani's profile fixes T = {t_prof:.6g} s ([U17] (4.27)), got {args.T}")
        duration = args.T
    elif t_prof is not None:
        duration = t_prof
    else:
        raise _ArgError("--T: required (or give --lambda-dot0/--lambda-dot-f to take T from [U17] (4.27))")
    delta: tuple[float, ...] = ()
    if args.law == "lp":
        if args.delta is None:
            raise _ArgError("--delta: required with --law lp (one excursion bound in m per arc)")
        delta = tuple(_vec(args.delta, "--delta", args.N).tolist())
    if model is None:
        model = _elerm_model(args, float(duration))
    if model.position_dim == 3:  # in-plane CLI inputs; y = 0 on the line
        def lift(v: np.ndarray) -> np.ndarray:
            return np.array([v[0], 0.0, v[1]])
        rho0, rhof, v0, vf = lift(rho0), lift(rhof), lift(v0), lift(vf)
    spec = GlideslopeSpec(args.approach, rho0, v0, rhof, vf, float(duration), int(args.N), delta)
    if args.law == "lp":
        return solve_lp(model, spec, relax=args.relax, relax_factor=args.relax_factor)
    return solve_hablani(model, spec, args.lambda_dot0, args.lambda_dot_f)


def _print_plan(plan: GlideslopePlan) -> None:
    print(f"status: {plan.status} ({plan.law}, {plan.model})")
    if plan.status != "optimal":
        print(f"bounds tried [m]: {', '.join(f'{d:g}' for d in plan.delta_m)}")
        return
    print(f"cost (sum of in-plane 1-norms): {plan.cost_inplane_mps():.6f} m/s")
    print(" k      t [s]        rho [m]                    dv [m/s]              hump excursion [m]")
    for k, t in enumerate(plan.times_s):
        exc = f"{plan.excursion_m[k]:.6f}" if k < len(plan.excursion_m) else ""
        print(f"{k:2d} {t:10.3f}  {np.array2string(plan.rho_m[k], precision=4):26s} "
              f"{np.array2string(plan.dv_mps[k], precision=6):28s} {exc}")


def _add_glideslope(sub: Any) -> None:
    p = sub.add_parser("glideslope", help="plan one glideslope leg (LP guidance law #3 or Hablani #1)",
                       description="In-plane LVLH: x = V-bar, z = R-bar; metres, seconds, m/s.")
    p.add_argument("--law", choices=("lp", "hablani"), default="lp")
    p.add_argument("--approach", choices=("vbar", "rbar"), required=True)
    p.add_argument("--model", choices=("hcw", "elerm"), default="hcw")
    p.add_argument("--mean-motion", type=float, help="target mean motion for HCW [rad/s]")
    p.add_argument("--scenario", help="ELERM: scenario (name or YAML path) whose target orbit is used, or "
                   "'default' for the default mission (NRHO 9:2, HP0 at M = 113 deg)")
    p.add_argument("--t0", type=float, default=None,
                   help="ELERM: leg start in s after the scenario epoch (default: the HP3 epoch, 60 h)")
    p.add_argument("--rho0", required=True, help="x,z start [m]")
    p.add_argument("--rhof", required=True, help="x,z end [m]")
    p.add_argument("--v0", help="vx,vz before the first impulse [m/s] (default 0,0)")
    p.add_argument("--vf", help="vx,vz after the last impulse [m/s] (default 0,0)")
    p.add_argument("--T", type=float, help="transfer time [s]")
    p.add_argument("--N", type=int, required=True, help="number of arcs (N + 1 impulses)")
    p.add_argument("--delta", help="d1,...,dN excursion bound of each hump [m] (LP)")
    p.add_argument("--lambda-dot0", type=float, help="Hablani initial closing rate [m/s] (< 0)")
    p.add_argument("--lambda-dot-f", type=float, help="Hablani final closing rate [m/s] (< 0)")
    p.add_argument("--relax", action="store_true", help="Algorithm 3: widen the bounds until the LP is feasible")
    p.add_argument("--relax-factor", type=float, default=1.5, help="bound growth per relaxation round")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.set_defaults(func=_cmd_glideslope)
    _accept_negative_lists(p)


def _cmd_lut(args: argparse.Namespace) -> int:
    from ground_sim.tables.thruster_lut import AXES, build_lut, layout_from_vehicle

    try:
        layout = layout_from_vehicle(args.vehicle)
    except (ValueError, OSError) as exc:
        print(f"ground-sim tables lut: {exc}", file=sys.stderr)
        return EXIT_BAD_ARGS
    lut = build_lut(layout)
    if args.json:
        print(json.dumps({"axes": list(AXES), "force_n": layout.force_n, "pos": lut.pos.tolist(),
                          "neg": lut.neg.tolist(), "b_matrix": layout.b_matrix().tolist()}))
        return EXIT_OK
    for name, table in (("+", lut.pos), ("-", lut.neg)):
        for i, axis in enumerate(AXES):
            cells = " ".join(f"{x:7.4f}" if x else "      ." for x in table[i])
            print(f"{name}{axis}: {cells}   sum {table[i].sum():.6f}")
    return EXIT_OK


def _cmd_transfer(args: argparse.Namespace) -> int:
    from ground_sim.tables import mission as M
    from ground_sim.tables.transfer import forward_transfer

    try:
        mission = M.mission_for(args.scenario)
    except (ValueError, OSError) as exc:
        print(f"ground-sim tables transfer: {exc}", file=sys.stderr)
        return EXIT_BAD_ARGS
    legs = []
    for k, t0, adj in M.transfer_legs(mission):
        fwd = forward_transfer(M.leg_model(mission, t0, adj.duration_s), adj.duration_s, adj.rho0_m,
                               adj.rhodot0_mps, adj.rhof_m, adj.rhodotf_mps)
        rel = float(max(np.max(np.abs(adj.dv1_mps - fwd.dv1_mps)), np.max(np.abs(adj.dv2_mps - fwd.dv2_mps)))
                    / max(np.linalg.norm(fwd.dv1_mps), np.linalg.norm(fwd.dv2_mps)))
        legs.append({"from_hp": k, "to_hp": k + 1, "leg_epoch_s": t0, "duration_s": adj.duration_s,
                     "dv1_mps": adj.dv1_mps.tolist(), "dv2_mps": adj.dv2_mps.tolist(),
                     "dv_total_mps": adj.total_dv_mps(), "adjoint_vs_forward_rel": rel})
    if args.json:
        print(json.dumps({"mission": mission.label, "legs": legs}))
    else:
        print(f"mission: {mission.label}")
        for lg in legs:
            print(f"HP{lg['from_hp']} -> HP{lg['to_hp']}: TOF {lg['duration_s'] / 3600:.1f} h, "
                  f"dv1 {np.round(lg['dv1_mps'], 5)} dv2 {np.round(lg['dv2_mps'], 5)} m/s, "
                  f"total {lg['dv_total_mps']:.5f} m/s, adjoint-forward {lg['adjoint_vs_forward_rel']:.1e}")
    return EXIT_OK


def _cmd_generate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ground_sim.tables import cgen
    from ground_sim.tables.generate import generate_all, repo_root

    root = Path(args.root) if args.root else repo_root()
    files = generate_all()
    drift = []
    for rel, text in files.items():
        target = (Path(args.out_dir) / Path(rel).name) if args.out_dir else root / rel
        if args.check:
            why = "missing" if not target.exists() else cgen.drift(text, target.read_text())
            if why is not None:
                drift.append(f"{target} ({why})")
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(target.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(target)
        print(f"wrote {target} ({len(text)} bytes)")
    if drift:
        print("drifted (regenerate with `ground-sim tables generate`): " + ", ".join(drift), file=sys.stderr)
        return 1
    if args.check:
        print(f"{len(files)} tables match their generators")
    return EXIT_OK


def _add_others(sub: Any) -> None:
    p = sub.add_parser("lut", help="thruster look-up table: on-times per signed unit force or torque demand ([B21] eq 33)")
    p.add_argument("--vehicle", help="vehicle YAML (default: the packaged HERACLES LAE)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_lut)
    p = sub.add_parser("transfer", help="two-impulse HP0->HP3 transfer data (adjoint and forward ELERM STM)")
    p.add_argument("--scenario", help="scenario whose target orbit is used (default: the default mission)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_transfer)
    p = sub.add_parser("generate", help="write the generated C tables under flight_sw/src/tables/")
    p.add_argument("--check", action="store_true", help="compare with the files instead of writing (floats to rounding, docs/tables.md); exit 1 on drift")
    p.add_argument("--out-dir", help="write (or compare) in this directory instead of the repository")
    p.add_argument("--root", help="repository root (default: found from the working directory)")
    p.set_defaults(func=_cmd_generate)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("tables", help="offline guidance tables (glideslope LP, transfers, thruster LUT)")
    sub = parser.add_subparsers(dest="tables_command", required=True, metavar="TABLE")
    _add_glideslope(sub)
    for extra in _EXTRA_REGISTRARS:
        extra(sub)


_EXTRA_REGISTRARS: list[Any] = [_add_others]
