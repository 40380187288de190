"""``ground-sim propagate``: absolute CR3BP/ER3BP propagation in M, optionally a relative model.

Example::

    ground-sim propagate --model er3bp --moon-ecc 0.0549 --moon-nu0 0 --units nd \
        --state=-0.0340228,0,-0.1819912,0,0.1029303,0 --duration 1.5 --json \
        --relative-model enerm --rel-state=-100,0,0,0,0,0

prints ``{"state": [...], "rel_state": [...], ...}``: the final absolute state in M
(position from the Moon, velocity seen in M) in the chosen units (nd: DU, DU/TU, TU;
si: m, m/s, s), and the chaser's final LVLH state in m, m/s. The relative model
uses its own primaries (E-models the given ellipse, C-models e = 0) and propagates
its own target from ``--state``. A Moon impact stops the propagation and is
reported (``"impact": true``). Bad arguments exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from ground_sim.dynamics.constants import DU_M, MOON_ECC_DEFAULT, MOON_RADIUS_M, TU_S, VU_MPS

# numpy/scipy and the dynamics are imported in run(): building the CLI parser stays cheap.
_MODELS = ("enerm", "elerm", "cnerm", "clerm")


def _vec6(text: str) -> list[float]:
    parts = text.split(",")
    if len(parts) != 6:
        raise argparse.ArgumentTypeError(f"expected 6 comma-separated numbers, got {text!r}")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers, got {text!r}") from None
    if not all(math.isfinite(x) for x in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def _finite(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return x


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("propagate", help="propagate an absolute state (and a relative state) in the CR3BP/ER3BP",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model", choices=("cr3bp", "er3bp"), required=True)
    p.add_argument("--moon-ecc", type=_finite, default=None, help=f"Moon eccentricity (er3bp; default {MOON_ECC_DEFAULT})")
    p.add_argument("--moon-nu0", type=_finite, default=0.0, help="Moon true anomaly at t = 0, rad")
    p.add_argument("--units", choices=("nd", "si"), required=True)
    p.add_argument("--state", type=_vec6, required=True, help="x,y,z,vx,vy,vz in M (Moon-centred, x to the Earth)")
    p.add_argument("--duration", type=_finite, required=True, help="TU (nd) or s (si)")
    p.add_argument("--relative-model", choices=_MODELS, default=None)
    p.add_argument("--rel-state", type=_vec6, default=None, help="chaser LVLH state, m and m/s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run, _parser=p)


def _fail(args: argparse.Namespace, msg: str) -> int:
    args._parser.print_usage(sys.stderr)
    print(f"ground-sim propagate: error: {msg}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ground_sim.dynamics import er3bp, relative
    from ground_sim.dynamics.primaries import MoonOrbit
    _SCALE = np.array([DU_M] * 3 + [VU_MPS] * 3)
    if args.model == "cr3bp":
        if args.moon_ecc not in (None, 0.0):
            return _fail(args, f"--moon-ecc: the CR3BP has e = 0, got {args.moon_ecc!r} (use --model er3bp)")
        ecc = 0.0
    else:
        ecc = MOON_ECC_DEFAULT if args.moon_ecc is None else args.moon_ecc
        if not 0.0 <= ecc < 1.0:
            return _fail(args, f"--moon-ecc: expected 0 <= e < 1, got {ecc!r}")
    if (args.relative_model is None) != (args.rel_state is None):
        return _fail(args, "--relative-model and --rel-state go together")
    moon = MoonOrbit(ecc=ecc, nu0=args.moon_nu0)
    s = np.array(args.state, dtype=np.float64)
    if args.units == "si":
        s0, t1 = s / _SCALE, args.duration / TU_S
    else:
        s0, t1 = s, args.duration
    if float(np.linalg.norm(s0[:3])) * DU_M <= MOON_RADIUS_M:
        return _fail(args, f"--state: position is inside the Moon (|r| = {np.linalg.norm(s0[:3]) * DU_M:.0f} m)")
    sol: Any = er3bp.propagate(s0, 0.0, t1, moon)
    if sol.status < 0:
        print(f"ground-sim propagate: integration failed: {sol.message}", file=sys.stderr)
        return 1
    impact = sol.status == 1
    t_end = float(sol.t[-1])
    yf = sol.y[:, -1]
    out: dict[str, Any] = {
        "state": (yf * _SCALE if args.units == "si" else yf).tolist(),
        "t_final": t_end * TU_S if args.units == "si" else t_end,
        "impact": impact, "model": args.model, "moon_ecc": ecc, "moon_nu0": args.moon_nu0,
        "units": args.units, "frame": "M",
    }
    if args.relative_model is not None:
        if float(np.linalg.norm(np.cross(s0[:3], s0[3:]))) == 0.0:
            return _fail(args, "--state: velocity parallel to position, the target LVLH is undefined")
        rel0 = np.array(args.rel_state) / _SCALE
        try:
            _, rf = relative.propagate_relative(args.relative_model, 0.0, t_end, s0, rel0, moon)
        except (RuntimeError, ValueError) as exc:
            print(f"ground-sim propagate: relative propagation failed: {exc}", file=sys.stderr)
            return 1
        out["rel_state"] = (rf * _SCALE).tolist()
        out["relative_model"] = args.relative_model
    if args.json:
        print(json.dumps(out))
    else:
        for k, val in out.items():
            print(f"{k}: {val}")
    return 0
