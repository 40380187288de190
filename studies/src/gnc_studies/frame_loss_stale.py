"""Attitude staleness under random frame loss: how often a run of misses of SNS_ATT or SNS_RATE outlasts
an input age (docs/fdir.md section 1, "Why 6 s").

Why: the flight coasts when the attitude or rate is older than att_hold_s and goes SAFE when it is older
than att_loss_s; at loss p per frame (independent) a miss is a lost frame or, after 3 or more lost frames
of one ID, the next one (its counter jumps beyond the E2E window of 3: rejected, it resynchronises). The
age exceeds h after m = h / T + 1 misses in a row. The rate per cycle of miss runs reaching m comes from
the Markov chain on (lost run capped at 3, miss run); ``--monte-carlo N`` checks it on N simulated cycles.

Run:  .venv/bin/gnc-studies frame-loss-stale [--loss 0.1] [--period 0.5] [--monte-carlo 50000000]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

E2E_MAX_DELTA = 3      # icd/gnc_icd.dbc E2EMaxDeltaCounter: a jump beyond it is rejected
IDS = 2                # SNS_ATT and SNS_RATE
MISSION_CYCLES = 540_000   # 75 h at 2 Hz


def run_rate(p: float, m: int) -> float:
    """Rate per cycle, one frame ID, of runs of misses reaching m (the stationary chain)."""
    n = (E2E_MAX_DELTA + 1) * m
    trans = np.zeros((n, n))
    hit = np.zeros(n)

    def idx(r: int, k: int) -> int:
        return r * m + k

    for r in range(E2E_MAX_DELTA + 1):
        for k in range(m):
            s = idx(r, k)
            lost_r = min(r + 1, E2E_MAX_DELTA)
            for prob, missed, r_next in ((p, True, lost_r), (1.0 - p, r >= E2E_MAX_DELTA, 0)):
                if not missed:
                    trans[s, idx(r_next, 0)] += prob
                elif k + 1 < m:
                    trans[s, idx(r_next, k + 1)] += prob
                else:                       # the run reaches m: counted, and counted once
                    hit[s] += prob
                    trans[s, idx(r_next, 0)] += prob
    w, v = np.linalg.eig(trans.T)
    pi = np.real(v[:, int(np.argmin(abs(w - 1.0)))])
    pi /= pi.sum()
    return float(pi @ hit)


def monte_carlo(p: float, m: int, cycles: int, seed: int = 1) -> float:
    """The same rate counted on simulated frames (one ID)."""
    lost = np.random.default_rng(seed).random(cycles) < p
    run_lost = run_miss = events = 0
    for x in lost:
        miss = bool(x) or run_lost >= E2E_MAX_DELTA
        run_lost = run_lost + 1 if x else 0
        run_miss = run_miss + 1 if miss else 0
        events += run_miss == m
    return events / cycles


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gnc-studies frame-loss-stale", description=__doc__.splitlines()[0])
    ap.add_argument("--loss", type=float, default=0.1, help="loss probability per frame (0..1)")
    ap.add_argument("--period", type=float, default=0.5, help="control period [s]")
    ap.add_argument("--monte-carlo", type=int, default=0, help="also count on this many simulated cycles (slow)")
    args = ap.parse_args(argv)
    if not 0.0 < args.loss < 1.0:
        ap.error("--loss: expected a probability in (0, 1)")
    if not args.period > 0.0:
        ap.error("--period: expected a positive period in seconds")
    print("| hold h [s] | misses m | per cycle | per 900 s run | per 75 h mission |" + (" Monte Carlo |" if args.monte_carlo else ""))
    print("|---|---|---|---|---|" + ("---|" if args.monte_carlo else ""))
    for m in range(5, 16):
        r = IDS * run_rate(args.loss, m)
        mc = f" {IDS * monte_carlo(args.loss, m, args.monte_carlo):.2e} |" if args.monte_carlo and m <= 7 else (" |" if args.monte_carlo else "")
        print(f"| {(m - 1) * args.period:.1f} | {m} | {r:.2e} | {r * 900.0 / args.period:.2g} | {r * MISSION_CYCLES:.2g} |{mc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
