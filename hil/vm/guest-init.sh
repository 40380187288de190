#!/bin/sh
# /init of the HIL micro-VM: PID 1, run by busybox sh from the initramfs that
# hil/vm/build.sh packs. It turns the host's own filesystem (virtio-9p) into
# the guest root, gives it a real SocketCAN vcan0, runs one command in it and
# powers off. hil/vm/run.sh is the host side; docs/hil-vm.md has the picture.
#
# Channels (no serial-console line discipline on the command's bytes):
#   ttyS0                  kernel and vm-init messages -> host boot log file
#   virtio port vm.stdout  the command's stdout        -> caller's stdout
#   virtio port vm.stderr  the command's stderr        -> caller's stderr
#   virtio port vm.events  "up", "done RC", "fail WHY" -> run.sh (timing, errors)
#   <ctl>/status on 9p     the command's exit status (authoritative)
# The kernel command line carries only vm.ctl=<host dir>; the rest of the run's
# parameters are in <ctl>/guest.env, written by run.sh.

PATH=/bin
export PATH
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev

say() { echo "vm-init: $*"; }

# Any failure powers the VM off: run.sh sees no status file and reports the
# boot log. poweroff -f needs no init system; the sleep covers its latency.
die() {
  say "FATAL: $*"
  if [ -n "$events_open" ]; then echo "fail $*" >&5; fi
  sync
  poweroff -f
  sleep 30
}

# Insert the modules in the dependency order that build.sh computed from
# modules.dep (virtio, 9p, CAN, block, ext4, virtio console).
while read -r mod; do
  insmod "/lib/modules/$mod" || die "insmod $mod"
done </etc/modules.load

ctl=
for word in $(cat /proc/cmdline); do
  case "$word" in vm.ctl=*) ctl=${word#vm.ctl=} ;; esac
done
[ -n "$ctl" ] || die "no vm.ctl= on the kernel command line"

# virtio-serial ports appear asynchronously (the host announces them after the
# driver probes); wait a bounded time for the three named ones.
port_dev() {
  for p in /sys/class/virtio-ports/*; do
    [ -r "$p/name" ] || continue
    if [ "$(cat "$p/name")" = "$1" ]; then echo "/dev/${p##*/}"; return 0; fi
  done
  return 1
}
tries=0
while :; do
  out_dev=$(port_dev vm.stdout) && err_dev=$(port_dev vm.stderr) &&
    ev_dev=$(port_dev vm.events) && [ -c "$out_dev" ] && [ -c "$err_dev" ] &&
    [ -c "$ev_dev" ] && break
  tries=$((tries + 1))
  [ "$tries" -lt 1000 ] || die "virtio-serial ports vm.stdout/vm.stderr/vm.events missing"
  usleep 10000
done
exec 5>"$ev_dev"
events_open=1

# The host root over 9p. msize 512000: fewer, larger 9p messages.
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 hostroot /mnt ||
  die "mount 9p hostroot"
[ -r "/mnt$ctl/guest.env" ] || die "no $ctl/guest.env on the host share"
# shellcheck disable=SC1090
. "/mnt$ctl/guest.env"

# Keep the host's /tmp reachable at /hosttmp before the guest's own tmpfs
# covers /mnt/tmp: the repo (CI clones), the caller's cwd or the control
# directory may live there, and their writes must land on the host.
mkdir -p /hosttmp
mount -o bind /mnt/tmp /hosttmp || die "bind host /tmp"
host_path() {
  case "$1" in
    /tmp | /tmp/*) echo "/hosttmp${1#/tmp}" ;;
    *) echo "/mnt$1" ;;
  esac
}

mount -t proc proc /mnt/proc || die "mount /proc"
mount -t sysfs sysfs /mnt/sys || die "mount /sys"
mount -o bind /dev /mnt/dev || die "bind /dev"
mkdir -p /mnt/dev/pts /mnt/dev/shm
mount -t devpts -o newinstance,ptmxmode=0666 devpts /mnt/dev/pts || die "mount /dev/pts"
# /dev/shm for Python multiprocessing; /tmp and /run local to the guest.
mount -t tmpfs -o mode=1777 shm /mnt/dev/shm || die "mount /dev/shm"
mount -t tmpfs -o mode=1777 tmp /mnt/tmp || die "mount /tmp"
for p in $VM_TMP_BINDS; do
  mkdir -p "/mnt$p" && mount -o bind "/hosttmp${p#/tmp}" "/mnt$p" || die "bind $p"
done

# /usr (Debian 12: also /bin, /lib, /sbin) from a second, read-only 9p export
# with the guest's page and dentry caches on: executables and shared libraries
# are then read once per boot instead of once per exec, and ld.so's path
# searches stay in the guest. The host's /usr is not expected to change while a
# VM runs (no apt upgrade during a test run).
if [ -n "$VM_USR_CACHE" ]; then
  mount -t 9p -o "trans=virtio,version=9p2000.L,msize=512000,ro,cache=$VM_USR_CACHE" hostusr /mnt/usr ||
    die "mount 9p hostusr"
fi

# Read-only ext4 images of the Python runtime (stdlib, .venv), each found by
# its virtio-blk serial and mounted over the same absolute path it has on the
# host: local block reads instead of thousands of 9p lookups per import.
mkdir -p /img
for spec in $VM_IMAGES; do
  serial=${spec%%:*}
  target=${spec#*:}
  dev=
  for b in /sys/block/vd*; do
    [ -r "$b/serial" ] && [ "$(cat "$b/serial")" = "$serial" ] && dev=/dev/${b##*/}
  done
  [ -n "$dev" ] || die "no virtio disk with serial $serial"
  mkdir -p "/img/$serial"
  mount -t ext4 -o ro "$dev" "/img/$serial" || die "mount $dev ($serial)"
  mount -o bind "/img/$serial" "/mnt$target" || die "bind image $serial on $target"
done

ip link set lo up || die "lo up"
ip link add dev vcan0 type vcan || die "ip link add vcan0 type vcan"
ip link set vcan0 up || die "vcan0 up"
hostname hil-vm
say "vcan0 up; running $ctl/cmd.sh"
echo up >&5

# The command: a clean environment (cmd.sh exports what run.sh passes), the
# host's own bash, stdin from /dev/null, stdout/stderr on their virtio ports.
chroot /mnt /usr/bin/env -i /bin/bash --noprofile --norc "$ctl/cmd.sh" \
  </dev/null >"$out_dev" 2>"$err_dev" 5>&-
rc=$?
echo "$rc" >"$(host_path "$ctl")/status" || die "write status"
echo "done $rc" >&5
say "command exited with $rc; powering off"
sync
poweroff -f
sleep 30
