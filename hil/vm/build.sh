#!/usr/bin/env bash
# Builds the parts of the HIL micro-VM into build/vm/ (idempotent; hil/vm/run.sh
# calls it before every boot, so the up-to-date path must stay fast):
#   kernel/        Debian's linux-image (vmlinuz + modules), unpacked, never installed
#   initramfs.cpio busybox + the CAN/virtio/9p/ext4 modules + hil/vm/guest-init.sh as /init
#   stdlib.img     read-only ext4 image of /usr/lib/python3.11
#   venv.img       read-only ext4 image of the project's .venv
#   socketcand_bridge  the guest's CAN <-> virtio-serial bridge (hil/vm/socketcand_bridge.c),
#                  statically linked: no dynamic loading under TCG emulation
# Each part carries a stamp (a hash of everything it is made from) and is rebuilt
# only when that changes. The kernel is fetched once; VM_REFRESH_KERNEL=1 fetches
# the current candidate of linux-image-amd64 again.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd -P)
repo=$(cd "$here/../.." && pwd -P)
out=${VM_BUILD_DIR:-$repo/build/vm}
venv=$repo/.venv
stdlib=/usr/lib/python3.11
mkdir -p "$out"
# One builder at a time (parallel run.sh calls share build/vm); running VMs keep
# the images they opened, since every output is replaced by rename.
exec 9>"$out/.build.lock"
flock 9

log() { echo "vm-build: $*" >&2; }
die() { echo "vm-build: error: $*" >&2; exit 1; }
hash_of() { sha256sum | cut -d' ' -f1; }
need() { command -v "$1" >/dev/null || die "missing '$1' (Debian package $2, see scripts/apt-packages.txt)"; }
need qemu-system-x86_64 qemu-system-x86
need busybox busybox-static
need depmod kmod
need mke2fs e2fsprogs
need apt-get apt
need xz xz-utils
need readelf binutils
need flock util-linux
need gcc build-essential

# Modules the guest needs, in the order they must be usable; their dependencies
# are added from modules.dep. Names as modinfo spells them (- and _ are equal).
modules=(virtio_ring virtio virtio_pci_legacy_dev virtio_pci_modern_dev virtio_pci
  netfs fscache 9pnet 9pnet_virtio 9p can can-raw can-dev vcan
  virtio_blk crc32c_generic ext4 virtio_console)

# --- 1. kernel -------------------------------------------------------------
kdir=$out/kernel
if [ ! -f "$kdir/READY" ] || [ "${VM_REFRESH_KERNEL:-0}" = 1 ]; then
  resolve() { apt-cache depends linux-image-amd64 2>/dev/null |
    awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ && !n++ { print $2 }'; }
  pkg=$(resolve)
  if [ -z "$pkg" ] && [ "$(id -u)" -eq 0 ]; then
    log "apt has no linux-image-amd64 yet; running apt-get update"
    apt-get update -q >&2
    pkg=$(resolve)
  fi
  [ -n "$pkg" ] || die "apt-cache depends linux-image-amd64 names no versioned kernel package (run apt-get update)"
  log "fetching $pkg (apt-get download; not installed)"
  rm -rf "$kdir.new" && mkdir -p "$kdir.new/deb"
  # apt fetches as its sandbox user when it may write there (no warning).
  if id _apt >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then chown _apt "$kdir.new/deb"; fi
  (cd "$kdir.new/deb" && apt-get download -q "$pkg" >&2) || die "apt-get download $pkg failed"
  deb=$(ls "$kdir.new"/deb/*.deb)
  dpkg -x "$deb" "$kdir.new/root"
  kver=$(ls "$kdir.new/root/lib/modules")
  [ -f "$kdir.new/root/boot/vmlinuz-$kver" ] || die "$deb has no boot/vmlinuz-$kver"
  # The package leaves modules.dep to its postinst; make it here.
  depmod -b "$kdir.new/root" "$kver"
  printf 'package=%s\nversion=%s\nkver=%s\n' "$pkg" "$(dpkg-deb -f "$deb" Version)" "$kver" \
    >"$kdir.new/READY"
  rm -f "$deb"
  rm -rf "$kdir" && mv "$kdir.new" "$kdir"
fi
kver=$(sed -n 's/^kver=//p' "$kdir/READY")
kroot=$kdir/root
moddir=$kroot/lib/modules/$kver
ln -sf "kernel/root/boot/vmlinuz-$kver" "$out/vmlinuz"
# The uncompressed ELF kernel boots through its PVH entry (Debian sets
# CONFIG_PVH): QEMU jumps straight into it, skipping the real-mode set-up and
# the XZ inflation that take ~7 s under TCG. run.sh falls back to vmlinuz.
if [ ! -f "$out/vmlinux" ] || [ "$out/vmlinux" -ot "$kdir/READY" ]; then
  log "extracting the uncompressed kernel for a PVH boot"
  vmlinuz=$kroot/boot/vmlinuz-$kver
  off=$(grep -abo -m1 $'\xfd7zXZ\x00' "$vmlinuz" | head -n1 | cut -d: -f1 || true)
  rm -f "$out/vmlinux"
  # (Process substitutions: xz stops reading after the stream and grep -q
  # after the match; a pipe would turn that into a SIGPIPE failure here.)
  if [ -n "$off" ] &&
    xz -dc --single-stream < <(tail -c +$((off + 1)) "$vmlinuz") >"$out/vmlinux.new" 2>/dev/null &&
    [ "$(head -c4 "$out/vmlinux.new")" = $'\x7fELF' ] &&
    grep -q 'note type: (0x00000012)' < <(readelf -n "$out/vmlinux.new"); then
    mv "$out/vmlinux.new" "$out/vmlinux"
  else
    rm -f "$out/vmlinux.new"
    log "warning: no PVH-bootable vmlinux in $vmlinuz; booting the compressed kernel (slower)"
  fi
fi

# --- 2. initramfs ------------------------------------------------------------
# Load order: depth-first over modules.dep, dependencies first, each once.
# modules.dep lists a module's full dependency closure, deepest last, so
# inserting that list in reverse and then the module is a valid order.
module_order() {
  declare -A path_of=() seen=()
  local line mod rel deps name
  while IFS= read -r line; do
    rel=${line%%:*}
    name=${rel##*/}; name=${name%.ko*}; name=${name//-/_}
    path_of[$name]=$line
  done <"$moddir/modules.dep"
  for mod in "${modules[@]}"; do
    name=${mod//-/_}
    [ -n "${path_of[$name]:-}" ] || die "module $mod not in $moddir/modules.dep (built in or renamed?)"
    line=${path_of[$name]}
    rel=${line%%:*}
    read -r -a deps <<<"${line#*:}"
    local i
    for ((i = ${#deps[@]} - 1; i >= 0; i--)); do
      [ -n "${seen[${deps[i]}]:-}" ] || { seen[${deps[i]}]=1; echo "${deps[i]}"; }
    done
    [ -n "${seen[$rel]:-}" ] || { seen[$rel]=1; echo "$rel"; }
  done
}
order=$(module_order)
ikey=$( {
  cat "$here/build.sh" "$here/guest-init.sh" "$kdir/READY"
  echo "$order"
  busybox 2>&1 | sed -n 1p # (sed reads to the end: no SIGPIPE under pipefail)
} | hash_of)
if [ "$(cat "$out/initramfs.stamp" 2>/dev/null)" != "$ikey" ] || [ ! -f "$out/initramfs.cpio" ]; then
  log "building initramfs (kernel $kver, $(echo "$order" | wc -l) modules)"
  st=$out/initramfs.d
  rm -rf "$st" && mkdir -p "$st"/{bin,dev,proc,sys,mnt,etc,lib/modules}
  cp "$(command -v busybox)" "$st/bin/busybox"
  for a in $(busybox --list); do [ "$a" = busybox ] || ln -s busybox "$st/bin/$a"; done
  : >"$st/etc/modules.load"
  while IFS= read -r rel; do
    # Flat names are unique for this set; uncompressed .ko so busybox insmod reads them.
    f=${rel##*/}
    case "$f" in
      *.ko) cp "$moddir/$rel" "$st/lib/modules/$f" ;;
      *.ko.xz) xz -dc "$moddir/$rel" >"$st/lib/modules/${f%.xz}"; f=${f%.xz} ;;
      *) die "unexpected module file $rel" ;;
    esac
    echo "$f" >>"$st/etc/modules.load"
  done <<<"$order"
  install -m 0755 "$here/guest-init.sh" "$st/init"
  # Uncompressed: under TCG the kernel would spend longer inflating it.
  (cd "$st" && find . -mindepth 1 | LC_ALL=C sort | busybox cpio -o -H newc 2>/dev/null) >"$out/initramfs.cpio.new"
  mv "$out/initramfs.cpio.new" "$out/initramfs.cpio"
  rm -rf "$st"
  echo "$ikey" >"$out/initramfs.stamp"
fi

# --- 3. Python runtime images ------------------------------------------------
# make_image NAME SRC KEY: ext4 image of directory SRC (mtimes kept, so the
# .pyc files stay valid), no journal (mounted read-only), sized with headroom.
make_image() {
  local name=$1 src=$2 key=$3 img=$out/$1.img
  if [ "$(cat "$img.stamp" 2>/dev/null)" = "$key" ] && [ -f "$img" ]; then return 0; fi
  log "building $name.img from $src"
  local kib files
  kib=$(du -sk "$src" | cut -f1)
  files=$(find "$src" | wc -l)
  rm -f "$img.new"
  mke2fs -q -F -t ext4 -O ^has_journal -L "vm-$name" -m 0 -b 4096 \
    -N $((files + files / 4 + 1024)) -E root_owner=0:0 -d "$src" \
    "$img.new" "$((kib + kib / 5 + 32768))K" >/dev/null || die "mke2fs $name.img"
  mv "$img.new" "$img"
  echo "$key" >"$img.stamp"
}
pkgver=$(dpkg-query -W -f='${Package} ${Version}\n' libpython3.11-minimal libpython3.11-stdlib python3.11-minimal 2>/dev/null || true)
make_image stdlib "$stdlib" "$( { cat "$here/build.sh"; echo "$pkgver"; } | hash_of)"
if [ -d "$venv" ]; then
  site=$venv/lib/python3.11/site-packages
  # Stale when set-up re-ran (.setup-stamp), anything was pip-installed or
  # removed (top-level entries and their mtimes) or the project's own installed
  # package changed (its dist-info and editable .pth).
  vkey=$( {
    cat "$here/build.sh" "$venv/.setup-stamp" "$venv/pyvenv.cfg" 2>/dev/null
    echo "$pkgver"
    find "$site" -maxdepth 1 -printf '%f %T@\n' | LC_ALL=C sort
    cat "$site"/ground_sim-*.dist-info/RECORD "$site"/__editable__*ground_sim* 2>/dev/null
  } | hash_of)
  make_image venv "$venv" "$vkey"
else
  log "warning: no $venv (run make setup); the guest will read Python packages over 9p"
  rm -f "$out/venv.img" "$out/venv.img.stamp"
fi

# --- 4. the CAN bridge ---------------------------------------------------------
# The project's flight warning set; static, so each start under TCG skips ld.so.
bridge_cflags="-std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wstrict-prototypes -Wmissing-prototypes -O2 -static"
bkey=$( {
  cat "$here/build.sh" "$here/socketcand_bridge.c"
  gcc --version | sed -n 1p
  dpkg-query -W -f='${Version}\n' libc6-dev 2>/dev/null || true
} | hash_of)
if [ "$(cat "$out/socketcand_bridge.stamp" 2>/dev/null)" != "$bkey" ] || [ ! -x "$out/socketcand_bridge" ]; then
  log "building socketcand_bridge"
  # shellcheck disable=SC2086
  gcc $bridge_cflags -o "$out/socketcand_bridge.new" "$here/socketcand_bridge.c" || die "compiling hil/vm/socketcand_bridge.c failed"
  mv "$out/socketcand_bridge.new" "$out/socketcand_bridge"
  echo "$bkey" >"$out/socketcand_bridge.stamp"
fi
