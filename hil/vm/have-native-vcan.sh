#!/usr/bin/env bash
# Usage: have-native-vcan.sh [--channel NAME | NAME]   (default vcan0)
# Exit 0 when this host can run the HIL bus natively on that interface, else 1
# with a one-line reason on stderr (then the harness uses hil/vm/run.sh instead).
# Native means: the kernel opens AF_CAN raw sockets, and the interface exists
# and is up -- or it is a missing or down vcan* and we are root and can create
# and raise it (done here, then exit 0). A real CAN interface (can0) is never
# configured here: its bitrate is the user's (docs/user-guide.md).
# HIL_FORCE_VM=1 answers 1, to exercise the VM path on a host that has CAN.
# Exit 2: bad arguments.
set -u
no() { echo "have-native-vcan: $*" >&2; exit 1; }
usage() { echo "have-native-vcan: $*; usage: have-native-vcan.sh [--channel NAME | NAME]" >&2; exit 2; }

ch=vcan0
case $# in
  0) ;;
  1) [ "$1" != --channel ] || usage "--channel needs a name"; ch=$1 ;;
  2) [ "$1" = --channel ] || usage "unexpected arguments: $*"; ch=$2 ;;
  *) usage "unexpected arguments: $*" ;;
esac
# Interface names: at most 15 characters, no '/', no whitespace, not empty (the kernel's rule).
[[ -n $ch && ${#ch} -le 15 && $ch != -* && $ch != *[/[:space:]]* ]] || usage "not an interface name: '$ch'"

[ "${HIL_FORCE_VM:-0}" != 1 ] || no "HIL_FORCE_VM=1 is set"
# Debian's interpreter first: a python3 earlier on PATH (pyenv shims) can be
# a slow wrapper, and inside the VM only /usr is cached.
py=/usr/bin/python3
[ -x "$py" ] || py=$(command -v python3) || no "no python3 to test AF_CAN with"
# The same check the simulator's python-can Bus needs: a CAN_RAW socket.
err=$("$py" - 2>&1 <<'EOF'
import socket
try:
    socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
except (AttributeError, OSError) as exc:
    raise SystemExit(f"no AF_CAN sockets in this kernel ({exc})")
EOF
) || no "${err:-python3 cannot test AF_CAN}"

link_up() { ip -o link show dev "$ch" 2>/dev/null | grep -q '[<,]UP[,>]'; }
if ip link show dev "$ch" >/dev/null 2>&1; then
  link_up && exit 0
  if ! ip -d -o link show dev "$ch" 2>/dev/null | grep -qw vcan; then
    no "$ch is down; a real CAN interface needs its bitrate first: ip link set $ch type can bitrate 1000000; ip link set $ch up"
  fi
  [ "$(id -u)" -eq 0 ] || no "$ch exists but is down and only root can raise it"
  ip link set dev "$ch" up 2>/dev/null && link_up && exit 0
  no "$ch exists but 'ip link set $ch up' failed"
fi
case $ch in
  vcan*) ;;
  *) no "no interface $ch on this host (only vcan* interfaces are created here)" ;;
esac
[ "$(id -u)" -eq 0 ] || no "no $ch, and only root can create it"
modprobe vcan 2>/dev/null # may be built in or already loaded; ip link add tells
msg=$(ip link add dev "$ch" type vcan 2>&1) || no "cannot create $ch: ${msg:-ip link add failed}"
ip link set dev "$ch" up 2>/dev/null && link_up && exit 0
no "created $ch but could not raise it"
