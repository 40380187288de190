#!/usr/bin/env bash
# Idempotent set-up for a Debian 12 host: missing Debian packages, then the
# Python virtual environment (.venv) with the pinned ground_sim dependencies.
# Fast when nothing is missing, so every make entry point can call it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

mapfile -t pkgs < <(grep -vE '^[[:space:]]*(#|$)' scripts/apt-packages.txt)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: missing Debian packages. As root, run:" >&2
    echo "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}" >&2
    exit 1
  fi
  echo "setup: installing Debian packages: ${missing[*]}"
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

py=${PYTHON:-/usr/bin/python3}
lock=ground_sim/requirements.lock
want=$(cat "$lock" ground_sim/pyproject.toml studies/pyproject.toml | sha256sum | cut -d' ' -f1)
stamp=.venv/.setup-stamp
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: creating .venv with $py and the pinned dependencies"
  rm -rf .venv
  "$py" -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r "$lock"
  .venv/bin/pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e ground_sim
  # The studies (gnc-studies) depend on the product, never the reverse.
  .venv/bin/pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e studies
  echo "$want" > "$stamp"
fi
