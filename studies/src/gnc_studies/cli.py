"""The ``gnc-studies`` console script: one subcommand per study.

    gnc-studies compare --out DIR [...]        allocation / sensors / PWM matrix (docs/comparisons.md)
    gnc-studies run-optimal --scenario S --out DIR   one SIL run with the per-cycle optimal allocation
    gnc-studies tables-compare [...]           LUT vs optimal fuel, table lookup vs fresh LP (docs/tables.md)
    gnc-studies target-rate [...]              berthing against the target's limit-cycle rate
    gnc-studies truth-bench [...]              truth-propagation throughput
    gnc-studies fault-matrix --out DIR [...]   every fault type x phase, one SIL run each (docs/validation.md)
    gnc-studies frame-loss-stale [...]         attitude staleness under random frame loss (docs/fdir.md)
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: subcommand -> module with ``main(argv) -> int`` (``compare`` registers an argparse sub-parser instead).
STUDIES = {"run-optimal": "alloc_optimal", "tables-compare": "tables_compare", "target-rate": "target_rate", "truth-bench": "truth_bench",
           "fault-matrix": "fault_matrix", "frame-loss-stale": "frame_loss_stale"}


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in STUDIES:
        module = importlib.import_module(f"gnc_studies.{STUDIES[args[0]]}")
        return int(module.main(args[1:]))
    from gnc_studies import compare

    parser = argparse.ArgumentParser(prog="gnc-studies", description=__doc__.splitlines()[0],
                                     epilog="studies: compare, " + ", ".join(STUDIES))
    sub = parser.add_subparsers(dest="study", required=True, metavar="STUDY")
    compare.register(sub)
    for name in STUDIES:
        sub.add_parser(name, help=f"see `gnc-studies {name} --help`", add_help=False)
    ns = parser.parse_args(args)
    return int(ns.func(ns))


if __name__ == "__main__":
    sys.exit(main())
