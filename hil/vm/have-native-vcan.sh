#!/usr/bin/env bash
# Exit 0 when this host can run the HIL bus natively on vcan0, else 1 with a
# one-line reason on stderr (then the harness uses hil/vm/run.sh instead).
# Native means: the kernel opens AF_CAN raw sockets, and vcan0 exists and is up
# -- or we are root and can create and raise it (done here, then exit 0).
# HIL_FORCE_VM=1 answers 1, to exercise the VM path on a host that has CAN.
set -u
no() { echo "have-native-vcan: $*" >&2; exit 1; }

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

link_up() { ip -o link show dev vcan0 2>/dev/null | grep -q '[<,]UP[,>]'; }
if ip link show dev vcan0 >/dev/null 2>&1; then
  link_up && exit 0
  [ "$(id -u)" -eq 0 ] || no "vcan0 exists but is down and only root can raise it"
  ip link set dev vcan0 up 2>/dev/null && link_up && exit 0
  no "vcan0 exists but 'ip link set vcan0 up' failed"
fi
[ "$(id -u)" -eq 0 ] || no "no vcan0, and only root can create it"
modprobe vcan 2>/dev/null # may be built in or already loaded; ip link add tells
msg=$(ip link add dev vcan0 type vcan 2>&1) || no "cannot create vcan0: ${msg:-ip link add failed}"
ip link set dev vcan0 up 2>/dev/null && link_up && exit 0
no "created vcan0 but could not raise it"
