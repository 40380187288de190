#!/usr/bin/env bash
# Fetch Debian's SuiteSparse source package (the same version as the host's
# libsuitesparse-dev, so every target compiles the same KLU) and unpack it with
# Debian's patches applied into build/src/suitesparse/. Idempotent: a stamp file
# records the unpacked version; a second run only checks it.
#
# Usage: scripts/fetch-suitesparse.sh [build-dir]     (default: build)
# Needs root only the first time (to add the deb-src entry and run apt-get update).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
case $build in /*) ;; *) build=$root/$build ;; esac
src=$build/src
dest=$src/suitesparse
stamp=$dest/.gnc-fetched

# The source version follows the installed binary package (bookworm: 1:5.12.0+dfsg-2).
want=$(dpkg-query -W -f='${Version}' libsuitesparse-dev 2>/dev/null || true)
if [ -z "$want" ]; then
  want=$(apt-cache policy libsuitesparse-dev | awk '/Candidate:/ {print $2}')
fi
if [ -z "$want" ] || [ "$want" = "(none)" ]; then
  echo "fetch-suitesparse: cannot tell which suitesparse version to fetch (libsuitesparse-dev unknown to apt)" >&2
  exit 1
fi
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi

# 1. A deb-src entry for bookworm main (deb822 format), added once.
list=/etc/apt/sources.list.d/gnc-debian-src.sources
if ! apt-cache showsrc suitesparse 2>/dev/null | grep -q '^Package: suitesparse'; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "fetch-suitesparse: apt has no deb-src entry for bookworm main. As root, run: $0" >&2
    exit 1
  fi
  if [ ! -f "$list" ]; then
    echo "fetch-suitesparse: adding $list"
    cat > "$list" <<'SRC'
# Added by scripts/fetch-suitesparse.sh: the cross targets build KLU from Debian's source.
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  fi
  apt-get update -q
fi

# 2. Download the .dsc, the upstream tarball and the Debian patches (no build).
mkdir -p "$src"
cd "$src"
ver=${want#*:}       # file names carry no epoch
upver=${ver%-*}
dsc=suitesparse_${ver}.dsc
if [ ! -f "$dsc" ]; then
  echo "fetch-suitesparse: downloading suitesparse=$want source"
  apt-get source -q --download-only "suitesparse=$want"
fi

# 3. Unpack with dpkg-source (checks the sizes and checksums listed in the .dsc,
#    which apt verified against the signed archive index, and applies
#    Debian's patch series), then keep only what the KLU build reads.
rm -rf "$dest" "suitesparse-$upver"
# Its output goes to a log: without debian-keyring it warns that it cannot check
# the .dsc's own signature, which is expected (apt's index is signed).
if ! dpkg-source -x "$dsc" "suitesparse-$upver" >"$src/dpkg-source.log" 2>&1; then
  cat "$src/dpkg-source.log" >&2
  exit 1
fi
mkdir -p "$dest"
for d in SuiteSparse_config AMD COLAMD BTF KLU; do
  mv "suitesparse-$upver/$d" "$dest/$d"
done
cp "suitesparse-$upver/LICENSE.txt" "$dest/" 2>/dev/null || true
rm -rf "suitesparse-$upver"
echo "$want" > "$stamp"
echo "fetch-suitesparse: suitesparse $want unpacked in $dest"
