#!/usr/bin/env bash
# Runs the GNC cycle bench (flight_sw/tools/gnc_bench.c) and keeps its JSON.
#   flight_sw/tools/bench_gnc.sh [--cycles N]     -> build/host/gnc_bench.json (also printed)
# The bench records closed-loop cycles of HOLD, TRANSFER, GLIDESLOPE, FINAL and SAFE, replays them
# with CPU-time and heap counting, then re-runs itself under `valgrind --tool=callgrind` for exact
# per-cycle instruction counts (about 30 s on this machine).
set -euo pipefail
cd "$(dirname "$0")/../.."
make --no-print-directory build/host/bin/gnc_bench >/dev/null
command -v valgrind >/dev/null || { echo "bench_gnc.sh: valgrind not found (scripts/apt-packages.txt)" >&2; exit 1; }
out=build/host/gnc_bench.json
build/host/bin/gnc_bench --json "$@" > "$out.tmp"
mv "$out.tmp" "$out"
cat "$out"
