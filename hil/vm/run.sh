#!/usr/bin/env bash
# Run one command inside the HIL micro-VM, where vcan0 is a real SocketCAN
# interface (this host's kernel has no CAN).
#
#   hil/vm/run.sh [--kvm] [--timeout S] [--port-tcp NAME=FD]... [--port-file NAME=PATH]... [--] CMD ARGS...
#
# The guest's root is this host's root over virtio-9p, so CMD sees the same
# absolute paths and its writes land on the host. CMD runs as root in the
# caller's working directory with PATH, HOME and the variables named in
# VM_PASS_ENV (space-separated); its stdin is /dev/null. Its stdout and stderr
# stream back here; the kernel's messages go to a boot log instead. The exit
# status is CMD's; 124 = timeout, 125 = the VM failed (the boot log is named).
#
# Extra virtio-serial ports for CMD (found in the guest by name under
# /sys/class/virtio-ports): --port-tcp NAME=FD makes the host end the listening
# TCP socket FD that the caller passes down (one client at a time; the guest sees
# the client's connect and close as the port's host end opening and closing);
# --port-file NAME=PATH writes what the guest sends on the port to host file PATH.
#
# Environment: VM_PASS_ENV, VM_TIMING_FILE (JSON: boot_s, command_s, total_s,
# build_s), VM_BOOT_TIMEOUT (s until vcan0 must be up, default 180),
# VM_MEM (MiB, 2048), VM_SMP (2), VM_KEEP=1 (keep the run's control directory),
# VM_VERBOSE=1 (full kernel log in the boot log), VM_BUILD_DIR (<repo>/build/vm);
# for benchmarks: VM_NO_IMAGES=1 (Python over 9p), VM_CPU, VM_KERNEL_ARGS.
# TCG is the default: a KVM guest hangs during boot on this project's machines.
set -euo pipefail
t_start=${EPOCHREALTIME/./}
here=$(cd "$(dirname "$0")" && pwd -P)
repo=$(cd "$here/../.." && pwd -P)
out=${VM_BUILD_DIR:-$repo/build/vm}

fail() { echo "vm: error: $*" >&2; exit 125; }
usage() {
  sed -n '5p' "$0" | sed 's/^# *//' >&2
  exit 125
}

kvm=0
timeout_s=3600
extra_ports=()
port_names=" vm.stdout vm.stderr vm.events "
add_port() { # add_port KIND NAME=VALUE
  local name=${2%%=*} value=${2#*=}
  [[ $2 == *=* && $name =~ ^[A-Za-z0-9._-]+$ && -n $value ]] || fail "--port-$1 wants NAME=VALUE, got '$2'"
  [[ $port_names != *" $name "* ]] || fail "virtio-serial port name '$name' used twice"
  port_names+="$name "
  local id=xp${#extra_ports[@]}
  case "$1" in
    tcp)
      [[ $value =~ ^[0-9]+$ ]] && [ -e "/proc/$$/fd/$value" ] || fail "--port-tcp $name: '$value' is not an open file descriptor"
      extra_ports+=(-chardev "socket,id=$id,fd=$value,server=on,wait=off,nodelay=on") ;;
    file)
      [ -d "$(dirname -- "$value")" ] || fail "--port-file $name: no directory for '$value'"
      extra_ports+=(-chardev "file,id=$id,path=${value//,/,,}") ;;
  esac
  extra_ports+=(-device "virtserialport,chardev=$id,name=$name")
}
while [ $# -gt 0 ]; do
  case "$1" in
    --kvm) kvm=1; shift ;;
    --timeout)
      [ $# -ge 2 ] || usage
      timeout_s=$2; shift 2 ;;
    --timeout=*) timeout_s=${1#--timeout=}; shift ;;
    --port-tcp | --port-file)
      [ $# -ge 2 ] || usage
      add_port "${1#--port-}" "$2"; shift 2 ;;
    --) shift; break ;;
    -h | --help) usage ;;
    -*) echo "vm: unknown option $1" >&2; usage ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] || usage
[[ $timeout_s =~ ^[0-9]+$ ]] && [ "$timeout_s" -gt 0 ] || fail "--timeout wants whole seconds > 0, got '$timeout_s'"
boot_timeout=${VM_BOOT_TIMEOUT:-180}
[[ $boot_timeout =~ ^[0-9]+$ ]] || fail "VM_BOOT_TIMEOUT wants whole seconds, got '$boot_timeout'"

"$here/build.sh" || fail "hil/vm/build.sh failed"

cwd=$(pwd -P)
mkdir -p "$out/runs"
ctl=$(mktemp -d "$out/runs/run.XXXXXX")
# These travel on the kernel command line and in shell files read by busybox.
for p in "$repo" "$cwd" "$ctl"; do
  [[ $p =~ ^/[A-Za-z0-9._/+@%=:,-]*$ ]] || fail "path '$p' has characters the VM hand-over does not carry (use letters, digits, ._/+@%=:,-)"
done

# --- what the guest runs: cmd.sh (host bash, inside the chroot) -------------
{
  echo "# Written by hil/vm/run.sh; the guest's /init runs it with bash in the chroot."
  printf 'export PATH=%q HOME=%q\n' "$PATH" "${HOME:-/root}"
  for v in ${VM_PASS_ENV:-}; do
    [[ $v =~ ^[A-Za-z_][A-Za-z0-9_]*$ ]] || fail "VM_PASS_ENV: '$v' is not a variable name"
    if [ -n "${!v+set}" ]; then printf 'export %s=%q\n' "$v" "${!v}"; fi
  done
  printf 'cd -- %q || exit 126\n' "$cwd"
  printf 'exec --'
  printf ' %q' "$@"
  echo
} >"$ctl/cmd.sh"

# Host paths under /tmp that must stay the host's (the guest has its own tmpfs
# /tmp): the repo (CI clones), the caller's cwd, this control directory.
tmp_binds=()
while IFS= read -r p; do
  [ -n "$p" ] || continue
  covered=0
  for b in "${tmp_binds[@]}"; do
    case "$p/" in "$b"/*) covered=1 ;; esac
  done
  [ "$covered" = 1 ] || tmp_binds+=("$p")
done < <(for p in "$repo" "$cwd" "$ctl"; do
  case "$p" in /tmp | /tmp/*) echo "$p" ;; esac
done | LC_ALL=C sort -u)

images="stdlib:/usr/lib/python3.11"
[ "${VM_NO_IMAGES:-0}" != 1 ] || images=
drives=()
[ -z "$images" ] || drives=(-drive "if=none,id=stdlib,file=${out//,/,,}/stdlib.img,format=raw,readonly=on"
  -device virtio-blk-pci,drive=stdlib,serial=stdlib)
if [ -f "$out/venv.img" ] && [ "${VM_NO_IMAGES:-0}" != 1 ]; then
  images+=" venv:$repo/.venv"
  drives+=(-drive "if=none,id=venv,file=${out//,/,,}/venv.img,format=raw,readonly=on"
    -device virtio-blk-pci,drive=venv,serial=venv)
fi
# passthrough keeps ownership and modes exactly; it needs root on the host.
if [ "$(id -u)" -eq 0 ]; then sm=passthrough; else sm=none; fi
# /usr over its own cached read-only 9p export (see guest-init.sh);
# VM_USR_CACHE=none turns that off (benchmarks).
usr_cache=${VM_USR_CACHE:-loose}
case "$usr_cache" in none) usr_cache= ;; loose | fscache | mmap) ;; *) fail "VM_USR_CACHE: none, loose, fscache or mmap, got '$usr_cache'" ;; esac
usr_share=()
[ -z "$usr_cache" ] || usr_share=(-virtfs "local,path=/usr,mount_tag=hostusr,security_model=$sm,id=hu,multidevs=remap,readonly=on")
{
  printf "VM_USR_CACHE='%s'\n" "$usr_cache"
  printf 'VM_REPO=%s\n' "$repo"
  printf "VM_TMP_BINDS='%s'\n" "${tmp_binds[*]}"
  printf "VM_IMAGES='%s'\n" "$images"
} >"$ctl/guest.env"

# --- streams: one FIFO per virtio-serial port, drained by a reader here ------
mkfifo "$ctl/out.fifo" "$ctl/err.fifo" "$ctl/ev.fifo"
cat "$ctl/out.fifo" &
out_pid=$!
cat "$ctl/err.fifo" >&2 &
err_pid=$!
usec_to_s() { printf '%d.%06d' $(($1 / 1000000)) $(($1 % 1000000)); }
events() {
  local line now
  while IFS= read -r line; do
    now=${EPOCHREALTIME/./}
    case "$line" in
      up)
        echo "$now" >"$ctl/t_up"
        printf 'vm: vcan0 up after %.1f s\n' "$(usec_to_s $((now - t_launch)))" >&2 ;;
      done\ *) echo "$now" >"$ctl/t_done" ;;
      fail\ *) echo "${line#fail }" >"$ctl/guest_failure" ;;
    esac
  done <"$ctl/ev.fifo"
}

if [ "$kvm" = 1 ]; then
  accel=(-accel kvm -cpu host)
else
  accel=(-accel tcg,thread=multi -cpu "${VM_CPU:-max}")
fi
chardev() { printf 'file,id=%s,path=%s' "$1" "${2//,/,,}"; }

kernel=$out/vmlinux
[ -f "$kernel" ] || kernel=$out/vmlinuz
# Boot-time savings measured under TCG (docs/hil-vm.md): acpi=noirq skips the
# slow AML interrupt-link set-up per PCI device, cryptomgr.notests the crypto
# self-tests; mitigations=off because a throw-away test VM needs no
# speculative-execution defences and pays for each under emulation.
kargs="acpi=noirq cryptomgr.notests mitigations=off"
[ "${VM_VERBOSE:-0}" = 1 ] || kargs+=" quiet"
kargs+=" ${VM_KERNEL_ARGS:-}"

t_launch=${EPOCHREALTIME/./}
events &
ev_pid=$!
timeout --kill-after=5 "$timeout_s" \
  qemu-system-x86_64 -nodefaults -no-user-config -display none -no-reboot \
  "${accel[@]}" -m "${VM_MEM:-2048}" -smp "${VM_SMP:-2}" \
  -kernel "$kernel" -initrd "$out/initramfs.cpio" \
  -append "console=ttyS0 panic=-1 edd=off $kargs vm.ctl=$ctl" \
  -serial "file:$ctl/boot.log" \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=$sm,id=hr,multidevs=remap" \
  "${usr_share[@]}" "${drives[@]}" \
  -device virtio-serial-pci,id=vser \
  -chardev "$(chardev vmout "$ctl/out.fifo")" -device virtserialport,chardev=vmout,name=vm.stdout \
  -chardev "$(chardev vmerr "$ctl/err.fifo")" -device virtserialport,chardev=vmerr,name=vm.stderr \
  -chardev "$(chardev vmev "$ctl/ev.fifo")" -device virtserialport,chardev=vmev,name=vm.events \
  "${extra_ports[@]}" \
  ${VM_QEMU_ARGS:-} </dev/null >"$ctl/qemu.log" 2>&1 &
vm_pid=$!

# A guest that never reaches "up" (e.g. KVM hanging in early boot) is stopped
# long before the command timeout.
(
  sleep "$boot_timeout"
  if [ ! -f "$ctl/t_up" ]; then
    echo "vcan0 not up after $boot_timeout s" >"$ctl/stopped"
    kill "$vm_pid" 2>/dev/null
  fi
) </dev/null >/dev/null 2>&1 &
dog_pid=$!

stop_vm() {
  kill "$vm_pid" 2>/dev/null || true
  wait "$vm_pid" 2>/dev/null || true
}
on_signal() {
  trap - INT TERM HUP
  echo "vm: $1 received; stopping the VM" >&2
  stop_vm
  kill "$dog_pid" "$out_pid" "$err_pid" "$ev_pid" 2>/dev/null || true
  echo "vm: control directory kept: $ctl" >&2
  exit $((128 + $2))
}
trap 'on_signal SIGINT 2' INT
trap 'on_signal SIGTERM 15' TERM
trap 'on_signal SIGHUP 1' HUP

vm_rc=0
wait "$vm_pid" || vm_rc=$?
t_end=${EPOCHREALTIME/./}
kill "$dog_pid" 2>/dev/null || true
# If QEMU died before opening a FIFO its reader still waits in open(); a
# read-write open wakes it (never blocks), and closing gives it EOF.
for f in out err ev; do exec 7<>"$ctl/$f.fifo"; exec 7>&-; done
wait "$out_pid" "$err_pid" "$ev_pid" 2>/dev/null || true
trap - INT TERM HUP

if [ -n "${VM_TIMING_FILE:-}" ] && [ -f "$ctl/t_up" ]; then
  t_up=$(cat "$ctl/t_up")
  t_done=$(cat "$ctl/t_done" 2>/dev/null || echo "$t_end")
  printf '{"boot_s": %s, "command_s": %s, "total_s": %s, "build_s": %s}\n' \
    "$(usec_to_s $((t_up - t_launch)))" "$(usec_to_s $((t_done - t_up)))" \
    "$(usec_to_s $((t_end - t_start)))" "$(usec_to_s $((t_launch - t_start)))" >"$VM_TIMING_FILE"
fi

if [ -f "$ctl/status" ]; then
  rc=$(cat "$ctl/status")
  mv -f "$ctl/boot.log" "$out/last-boot.log" 2>/dev/null || true
  if [ "${VM_KEEP:-0}" = 1 ]; then echo "vm: control directory kept: $ctl" >&2; else rm -rf "$ctl"; fi
  exit "$rc"
fi
if [ "$vm_rc" = 124 ]; then
  echo "vm: error: timed out after $timeout_s s; boot log: $ctl/boot.log" >&2
  exit 124
fi
why="the VM stopped without the command's exit status (qemu exit $vm_rc)"
[ -f "$ctl/stopped" ] && why=$(cat "$ctl/stopped")
[ -f "$ctl/guest_failure" ] && why="guest init failed: $(cat "$ctl/guest_failure")"
echo "vm: error: $why; boot log: $ctl/boot.log; qemu log: $ctl/qemu.log" >&2
exit 125
