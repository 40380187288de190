#!/usr/bin/env python3
"""Summarise a cppcheck MISRA C:2012 addon report (``make misra``; informative, never fails).

Counts the findings per rule and checks each reported rule against the deviation table of
docs/analysis.md (rows ``| <rule>[, <rule>...] | ...``), naming the rules that have no documented deviation.
Usage: misra_summary.py REPORT
"""

from __future__ import annotations

import re
import sys
from collections import Counter
from pathlib import Path

FINDING = re.compile(r"\[misra-c2012-(\d+\.\d+)\]")
DEVIATION_ROW = re.compile(r"^\|\s*(\d+\.\d+(?:\s*,\s*\d+\.\d+)*)\s*\|", re.MULTILINE)
DOC = Path(__file__).resolve().parents[2] / "docs" / "analysis.md"


def rule_key(rule: str) -> tuple[int, int]:
    major, minor = rule.split(".")
    return int(major), int(minor)


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    report = Path(argv[1])
    try:
        text = report.read_text(errors="replace")
    except OSError as exc:
        print(f"misra: cannot read {report}: {exc}", file=sys.stderr)
        return 0
    counts = Counter(FINDING.findall(text))
    rows = DEVIATION_ROW.findall(DOC.read_text()) if DOC.exists() else []
    documented = {rule.strip() for row in rows for rule in row.split(",")}
    total = sum(counts.values())
    print(f"misra: {total} findings of {len(counts)} MISRA C:2012 rules in {report} (informative)")
    for rule in sorted(counts, key=rule_key):
        note = "" if rule in documented else "  <- no deviation in docs/analysis.md"
        print(f"misra:   rule {rule:>5}: {counts[rule]:5d}{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
