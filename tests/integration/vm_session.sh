#!/usr/bin/env bash
# The HIL checks that need a real SocketCAN bus, run in ONE micro-VM boot (or natively
# where vcan0 exists): tests/integration/test_hil.py runs this through hil/vm/run.sh
# and asserts on what it leaves in OUT. Each step records its exit status; nothing here judges.
set -u
out=$1
cd "$(dirname "$0")/../.."
gs=.venv/bin/ground-sim
step() {  # step NAME CMD...: run, keep stdout+stderr and the exit status
  local name=$1; shift
  local t0=$EPOCHREALTIME
  "$@" > "$out/$name.out" 2>&1
  echo $? > "$out/$name.rc"
  echo "$name: exit $(cat "$out/$name.rc") after $(echo "$EPOCHREALTIME - $t0" | bc) s" >&2
}
step slew     $gs run --scenario attitude_slew --mode hil --inside-vm --no-progress --out "$out/slew"
step hil_short $gs run --scenario attitude_slew --mode hil --inside-vm --no-progress --duration 15 --out "$out/hil_short"
step sil_short $gs run --scenario attitude_slew --mode sil --no-progress --duration 15 --out "$out/sil_short"
step inject   .venv/bin/python tests/integration/inject_bad_frames.py "$out/inject.json"
step noiface  build/host/bin/gnc_flight --iface vcan9
step realtime $gs run --scenario attitude_slew --mode hil --inside-vm --no-progress --realtime \
                --duration "${HIL_RT_SECONDS:-60}" --out "$out/realtime"
exit 0
