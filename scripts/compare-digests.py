#!/usr/bin/env python3
"""Compare the `digest <label> <n> <hash>` lines of two unit-test logs.

Used by `make TARGET=<t> test-c` to tell whether a cross target reproduces the
host's results bit for bit (tests/c/check_digest.h prints the lines). Agreement
to the tolerance is the tests' job; this only reports bit-identity, so it exits
0 unless a log is unreadable. Usage: compare-digests.py HOST_LOG TARGET_LOG
"""
from __future__ import annotations

import sys
from pathlib import Path


def read_digests(path: Path) -> dict[str, str]:
    """Label -> "<n> <hash>" for every digest line of a log."""
    digests: dict[str, str] = {}
    for line in path.read_text(errors="replace").splitlines():
        fields = line.split()
        if len(fields) == 4 and fields[0] == "digest":
            digests[fields[1]] = f"{fields[2]} {fields[3]}"
    return digests


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    reference, target = Path(argv[1]), Path(argv[2])
    if reference.resolve() == target.resolve():
        return 0
    if not reference.is_file():
        print(f"digests: no {reference} (run `make test-c` on the host first); bit-identity not checked")
        return 0
    ref, got = read_digests(reference), read_digests(target)
    same = sorted(k for k in got if ref.get(k) == got[k])
    differ = sorted(k for k in got if k in ref and ref[k] != got[k])
    missing = sorted(set(ref) ^ set(got))
    print(f"digests vs {reference}: {len(same)} bit-identical, {len(differ)} differ"
          + (f" ({', '.join(differ)})" if differ else "")
          + (f", {len(missing)} only in one log ({', '.join(missing)})" if missing else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
